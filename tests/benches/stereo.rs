//! Stereo benchmark: disparity per shared Middlebury pair, on one thread (a rayon pool of 1) and on
//! all cores, per pair and per megapixel-disparity (width x height x ndisp / 1e6); the census
//! transform alone as the baseline in the same run; and the planning path (the object box of the
//! synthetic-size ROI, here the central third of the frame plus margin) against the full frame.
//!
//! `cargo bench --bench stereo` prints one table of medians (15 runs each, after 2 warm-ups).

use graspd::params::Roi;
use graspd::stereo::census::census_transform;
use graspd::stereo::{DisparityParams, disparity_map, disparity_map_roi};
use image::GrayImage;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

const PAIRS: &[&str] = &["Adirondack", "ArtL", "Playtable", "Teddy"];
const RUNS: usize = 15;

fn median_ms(mut f: impl FnMut()) -> f64 {
    for _ in 0..2 {
        f();
    }
    let mut times: Vec<f64> = (0..RUNS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[RUNS / 2]
}

fn ndisp(calib: &str) -> Option<u32> {
    let i = calib.find("ndisp=")?;
    calib[i + 6..].split_whitespace().next()?.parse().ok()
}

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/stereo_middeval3_q");
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool of 1");
    let all = rayon::ThreadPoolBuilder::new().build().expect("default pool");
    println!(
        "| pair | size | ndisp | census x2, 1 thread | disparity, 1 thread | ns per px-disparity | disparity, {} threads | ROI (1/3 box + 24 px), 1 thread |",
        all.current_num_threads()
    );
    println!("|---|---|---|---|---|---|---|---|");
    for name in PAIRS {
        let path = dir.join(name);
        let (Ok(l), Ok(r), Ok(calib)) = (
            image::open(path.join("im0.png")),
            image::open(path.join("im1.png")),
            std::fs::read_to_string(path.join("calib.txt")),
        ) else {
            println!("skipped: {} is absent", path.display());
            continue;
        };
        let (left, right): (GrayImage, GrayImage) = (l.to_luma8(), r.to_luma8());
        let Some(nd) = ndisp(&calib) else { continue };
        let params = DisparityParams {
            num_disparities: nd,
            ..DisparityParams::default()
        };
        let (w, h) = left.dimensions();
        let census = one.install(|| {
            median_ms(|| {
                black_box(census_transform(&left, params.block_size));
                black_box(census_transform(&right, params.block_size));
            })
        });
        let single = one.install(|| median_ms(|| drop(black_box(disparity_map(&left, &right, &params)))));
        let multi = all.install(|| median_ms(|| drop(black_box(disparity_map(&left, &right, &params)))));
        let roi = Roi {
            x0: (w / 3).saturating_sub(24),
            y0: (h / 3).saturating_sub(24),
            x1: 2 * w / 3 + 24,
            y1: 2 * h / 3 + 24,
        };
        let roi_ms =
            one.install(|| median_ms(|| drop(black_box(disparity_map_roi(&left, &right, &params, roi)))));
        let mpd = f64::from(w) * f64::from(h) * f64::from(nd) / 1e6;
        println!(
            "| {name} | {w}x{h} | {nd} | {census:.1} ms | {single:.1} ms | {:.2} | {multi:.1} ms | {roi_ms:.1} ms |",
            single * 1e6 / (mpd * 1e6)
        );
    }
}
