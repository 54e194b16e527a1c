//! An RGB-D frame of ten parts on a table through the real server: `/v1/plan/rgbd` with
//! `max_valid=0&best=3` (every object found by depth, planned and lifted into 3-D), against the
//! same colour image through `/v1/plan` in the same run (the colour route, no depth).
//!
//! `cargo bench --bench rgbd_speed`: the frame is the renderer's `ten_objects` scene (640 x 480,
//! `examples/test_rgbd_scenes/render.rs`), rendered when the benchmark starts. Prints, per case,
//! the median and 90th percentile of the whole request (client clock, loopback, one request at a
//! time), the objects planned, and the median shares of the server's `timings_ms.mask` (the scene
//! step: on RGB-D the support plane, heights, depth jumps, outline refinement and splits) and
//! `timings_ms.lift` in its `timings_ms.total`.

#[path = "server.rs"]
mod server;

#[path = "../../examples/test_rgbd_scenes/render.rs"]
#[allow(dead_code)]
mod render;

use server::{percentile, sequential_client, start_server, stop_server};
use std::time::Instant;

const WARMUP: usize = 5;
const REQUESTS: usize = 41;
const QUERY: &str = "max_valid=0&best=3";

struct Figures {
    latencies_ms: Vec<f64>,
    mask_share: Vec<f64>,
    lift_share: Vec<f64>,
    objects: u64,
}

async fn measure(send: impl Fn() -> reqwest::RequestBuilder) -> Figures {
    let mut f = Figures {
        latencies_ms: Vec::new(),
        mask_share: Vec::new(),
        lift_share: Vec::new(),
        objects: 0,
    };
    for i in 0..WARMUP + REQUESTS {
        let t = Instant::now();
        let answer = send().send().await.expect("the server answers");
        assert!(answer.status().is_success(), "{}", answer.status());
        let body = answer.bytes().await.expect("a body");
        let elapsed_ms = t.elapsed().as_secs_f64() * 1e3;
        if i < WARMUP {
            continue;
        }
        let db: serde_json::Value = serde_json::from_slice(&body).expect("JSON");
        f.latencies_ms.push(elapsed_ms);
        let timings = &db["timings_ms"];
        let total = timings["total"].as_f64().unwrap_or(0.0);
        if total > 0.0 {
            f.mask_share.push(timings["mask"].as_f64().unwrap_or(0.0) / total);
            f.lift_share.push(timings["lift"].as_f64().unwrap_or(0.0) / total);
        }
        f.objects = db["counts"]["objects_planned"].as_u64().unwrap_or(0);
    }
    f.latencies_ms.sort_by(f64::total_cmp);
    f.mask_share.sort_by(f64::total_cmp);
    f.lift_share.sort_by(f64::total_cmp);
    f
}

fn main() {
    let scene = render::ten_objects();
    let frame = render::render(&scene);
    let (color, depth) = (frame.color_png(), frame.depth_png());
    let camera = serde_json::json!({"fx": render::FX, "fy": render::FY, "cx": render::CX, "cy": render::CY})
        .to_string();
    let (child, addr) = start_server();
    let (runtime, client) = sequential_client();
    println!(
        "rgbd_speed: the rendered {} frame (640 x 480, {} parts), {REQUESTS} requests per case after {WARMUP} warm-up, one at a time, {QUERY}",
        scene.name,
        scene.parts.len()
    );
    println!(
        "{:<28} {:>10} {:>10} {:>8} {:>11} {:>11}",
        "case", "median ms", "p90 ms", "objects", "mask share", "lift share"
    );
    let colour_url = format!("http://{addr}/v1/plan?{QUERY}");
    let rgbd_url = format!("http://{addr}/v1/plan/rgbd?{QUERY}");
    let cases: [(&str, Figures); 2] = [
        (
            "colour only (/v1/plan)",
            runtime.block_on(measure(|| {
                client
                    .post(&colour_url)
                    .header("content-type", "image/png")
                    .body(color.clone())
            })),
        ),
        (
            "RGB-D (/v1/plan/rgbd)",
            runtime.block_on(measure(|| {
                let form = reqwest::multipart::Form::new()
                    .part(
                        "color",
                        reqwest::multipart::Part::bytes(color.clone()).file_name("rgb.png"),
                    )
                    .part(
                        "depth",
                        reqwest::multipart::Part::bytes(depth.clone()).file_name("depth.png"),
                    )
                    .text("camera", camera.clone());
                client.post(&rgbd_url).multipart(form)
            })),
        ),
    ];
    for (name, f) in &cases {
        println!(
            "{:<28} {:>10.2} {:>10.2} {:>8} {:>10.1}% {:>10.1}%",
            name,
            percentile(&f.latencies_ms, 50.0),
            percentile(&f.latencies_ms, 90.0),
            f.objects,
            100.0 * percentile(&f.mask_share, 50.0),
            100.0 * percentile(&f.lift_share, 50.0)
        );
    }
    println!(
        "ratio RGB-D / colour only (medians): {:.2}",
        percentile(&cases[1].1.latencies_ms, 50.0) / percentile(&cases[0].1.latencies_ms, 50.0)
    );
    stop_server(child);
}
