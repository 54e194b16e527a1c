//! Stereo benchmark: disparity per shared Middlebury pair, on one thread (a rayon pool of 1) and on
//! all cores, per pair and per megapixel-disparity (width x height x ndisp / 1e6); the census
//! transform alone as the baseline in the same run; and the planning path (the object box of the
//! synthetic-size ROI, here the central third of the frame plus margin) against the full frame; then
//! the lift stage's plane fit (RANSAC and the least-squares refit) on clouds of object points.
//!
//! `cargo bench --bench stereo` prints the tables of medians (15 runs each, after 2 warm-ups);
//! `cargo bench --bench stereo -- plane` only the plane fit's (it needs no shared data).

use graspd::geometry::Point3;
use graspd::lift::fit_plane;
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
    plane_fit();
    if std::env::args().any(|a| a == "plane") {
        return;
    }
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

/// A tilted plane seen at 0.7 m (1 mm of depth noise, every tenth point an outlier 5-25 mm off),
/// `n` points on a grid as the object's pixels would give them.
fn plane_cloud(n: usize) -> Vec<Point3> {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|i| {
            let (x, y) = ((i % side) as f64 * 2e-4 - 0.05, (i / side) as f64 * 2e-4 - 0.05);
            let noise_m = (uniform() - 0.5) * 2e-3;
            let outlier_m = if i % 10 == 0 { 5e-3 + 0.02 * uniform() } else { 0.0 };
            Point3::new(x, y, 0.7 + 0.1 * x - 0.25 * y + noise_m + outlier_m)
        })
        .collect()
}

/// The pipeline's plane fit (200 RANSAC samples, 2 mm) on clouds of the sizes small and large
/// objects give.
fn plane_fit() {
    println!("| object points | plane fit (RANSAC 200 + refit) |");
    println!("|---|---|");
    for n in [2_000, 20_000, 100_000] {
        let points = plane_cloud(n);
        let ms = median_ms(|| {
            black_box(fit_plane(black_box(&points), 2e-3, 200));
        });
        println!("| {n} | {:.3} ms |", ms);
    }
}
