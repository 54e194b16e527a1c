//! A photo of ten separated objects through the real server: every object planned with
//! `max_valid=0&best=3` (what a cell that reads only the scene's best asks for), against the
//! single-object plan of the same image in the same run (`objects=largest&segmentation=otsu`, the
//! front end before multi-object scenes, same listing parameters).
//!
//! `cargo bench --bench scene_speed [-- IMAGE]`: the image defaults to the project's own
//! ten-object scene, `tests/data/scenes/ten_objects/rgb.png`. Prints, per case, the median and 90th
//! percentile of the whole request (client clock, loopback, one request at a time), the objects and
//! valid grasps found, and the median share of the server's `timings_ms.mask` (the segmentation
//! stages) in its `timings_ms.total`.

#[path = "server.rs"]
mod server;

use server::{percentile, sequential_client, start_server, stop_server};
use std::time::Instant;

const WARMUP: usize = 5;
const REQUESTS: usize = 41;

struct Case {
    name: &'static str,
    query: &'static str,
}

const CASES: &[Case] = &[
    // The front end before scenes: Otsu, the largest component, nothing split.
    Case {
        name: "single object (otsu, largest)",
        query: "objects=largest&segmentation=otsu&split_touching=off&max_valid=0&best=3",
    },
    // The same with the split of touching parts, which cuts every component before the largest
    // is chosen.
    Case {
        name: "single object, split on",
        query: "objects=largest&segmentation=otsu&max_valid=0&best=3",
    },
    Case {
        name: "every object (defaults)",
        query: "max_valid=0&best=3",
    },
];

struct Figures {
    latencies_ms: Vec<f64>,
    mask_share: Vec<f64>,
    objects: u64,
    valid: u64,
}

async fn measure(client: &reqwest::Client, url: &str, png: &[u8]) -> Figures {
    let mut figures = Figures {
        latencies_ms: Vec::new(),
        mask_share: Vec::new(),
        objects: 0,
        valid: 0,
    };
    for i in 0..WARMUP + REQUESTS {
        let t = Instant::now();
        let answer = client
            .post(url)
            .header("content-type", "image/png")
            .body(png.to_vec())
            .send()
            .await
            .expect("the server answers");
        assert!(answer.status().is_success(), "{}", answer.status());
        let body = answer.bytes().await.expect("a body");
        let elapsed_ms = t.elapsed().as_secs_f64() * 1e3;
        let db: serde_json::Value = serde_json::from_slice(&body).expect("JSON");
        if i < WARMUP {
            continue;
        }
        figures.latencies_ms.push(elapsed_ms);
        let timings = &db["timings_ms"];
        let (mask, total) = (timings["mask"].as_f64(), timings["total"].as_f64());
        if let (Some(mask), Some(total)) = (mask, total)
            && total > 0.0
        {
            figures.mask_share.push(mask / total);
        }
        figures.objects = db["counts"]["objects_planned"].as_u64().unwrap_or(0);
        figures.valid = db["counts"]["valid"].as_u64().unwrap_or(0);
    }
    figures.latencies_ms.sort_by(f64::total_cmp);
    figures.mask_share.sort_by(f64::total_cmp);
    figures
}

fn main() {
    let image = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .unwrap_or_else(|| {
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/tests/data/scenes/ten_objects/rgb.png"
            )
            .into()
        });
    let png = std::fs::read(&image).unwrap_or_else(|e| panic!("{image}: {e}"));
    let (child, addr) = start_server();
    let (runtime, client) = sequential_client();
    println!("scene_speed: {image}, {REQUESTS} requests per case after {WARMUP} warm-up, one at a time");
    println!(
        "{:<32} {:>10} {:>10} {:>8} {:>8} {:>12}",
        "case", "median ms", "p90 ms", "objects", "valid", "mask share"
    );
    let mut medians = Vec::new();
    for case in CASES {
        let url = format!("http://{addr}/v1/plan?{}", case.query);
        let f = runtime.block_on(measure(&client, &url, &png));
        let median = percentile(&f.latencies_ms, 50.0);
        medians.push(median);
        println!(
            "{:<32} {:>10.2} {:>10.2} {:>8} {:>8} {:>11.1}%",
            case.name,
            median,
            percentile(&f.latencies_ms, 90.0),
            f.objects,
            f.valid,
            100.0 * percentile(&f.mask_share, 50.0)
        );
    }
    // The first case is the baseline, the last the scene plan.
    println!(
        "ratio every object / single object (medians): {:.2}",
        medians[medians.len() - 1] / medians[0]
    );
    stop_server(child);
}
