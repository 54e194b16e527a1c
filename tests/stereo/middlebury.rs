//! The four shared Middlebury 2014 quarter-size pairs: bad-2.0 on non-occluded pixels with known
//! ground truth (a pixel without a disparity counts as bad) held under committed thresholds. Read
//! from ../shared/data when present (never copied); ignored when it was absent at build time
//! (build.rs), and failing when it is absent under CI=true.

use graspd::stereo::{DisparityMap, DisparityParams, disparity_map};
use image::GrayImage;
use std::path::PathBuf;
use std::time::Instant;

pub const PAIRS: &[&str] = &["Adirondack", "ArtL", "Playtable", "Teddy"];

/// Our measured bad-2.0 (%) with the defaults (five paths, background fill) plus one point: 4.81,
/// 10.59, 15.66, 5.32 measured. OpenCV StereoSGBM (block 5, five paths) scores 16.4, 32.6, 19.3, 15.7.
const BAD2_THRESHOLD_PCT: &[f64] = &[5.8, 11.6, 16.7, 6.3];

pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/stereo_middeval3_q")
}

pub struct Pair {
    pub left: GrayImage,
    pub right: GrayImage,
    pub gt: Vec<f32>,
    pub nonocc: Vec<bool>,
    pub ndisp: u32,
}

/// The pair's folder; panics, naming it, when it is absent (the tests that call this are ignored
/// when the data was absent at build time, except under CI=true, where they must run).
pub fn pair_dir(name: &str) -> PathBuf {
    let dir = data_dir().join(name);
    assert!(
        dir.is_dir(),
        "{} is absent (with CI=true the real-image tests run and fail instead of being ignored)",
        dir.display()
    );
    dir
}

pub fn load(name: &str) -> Pair {
    let dir = pair_dir(name);
    let grey = |f: &str| image::open(dir.join(f)).expect("image decodes").to_luma8();
    let gt16 = image::open(dir.join("disp0GT_x256.png"))
        .expect("gt decodes")
        .to_luma16();
    let mask = grey("mask0nocc.png");
    let calib_txt = std::fs::read_to_string(dir.join("calib.txt")).expect("calib.txt");
    let ndisp = calib_txt
        .split_whitespace()
        .find_map(|t| t.strip_prefix("ndisp=").map(str::to_string))
        .and_then(|v| if v.is_empty() { None } else { v.parse().ok() })
        .or_else(|| {
            let i = calib_txt.find("ndisp=")?;
            calib_txt[i + 6..].split_whitespace().next()?.parse().ok()
        })
        .expect("ndisp in calib.txt");
    Pair {
        left: grey("im0.png"),
        right: grey("im1.png"),
        gt: gt16.as_raw().iter().map(|&v| f32::from(v) / 256.0).collect(),
        nonocc: mask.as_raw().iter().map(|&v| v == 255).collect(),
        ndisp,
    }
}

/// (bad-2.0 %, density % of valid pixels over the evaluated ones).
pub fn score(map: &DisparityMap, pair: &Pair) -> (f64, f64) {
    let (mut total, mut bad, mut valid) = (0usize, 0usize, 0usize);
    for ((&d, &gt), &nonocc) in map.disparity.iter().zip(&pair.gt).zip(&pair.nonocc) {
        if !nonocc || gt <= 0.0 {
            continue;
        }
        total += 1;
        if d >= 0.0 {
            valid += 1;
            if (d - gt).abs() > 2.0 {
                bad += 1;
            }
        } else {
            bad += 1;
        }
    }
    let pct = |n: usize| 100.0 * n as f64 / total.max(1) as f64;
    (pct(bad), pct(valid))
}

pub fn params_for(pair: &Pair) -> DisparityParams {
    DisparityParams {
        min_disparity: 0,
        num_disparities: pair.ndisp,
        ..DisparityParams::default()
    }
}

#[test]
#[cfg_attr(
    shared_data_missing,
    ignore = "needs ../shared/data/stereo_middeval3_q (absent at build time; after adding it, touch build.rs)"
)]
fn middlebury_bad_2_stays_under_its_committed_threshold() {
    for (name, &threshold) in PAIRS.iter().zip(BAD2_THRESHOLD_PCT) {
        let pair = load(name);
        let started = Instant::now();
        let map = disparity_map(&pair.left, &pair.right, &params_for(&pair)).expect("pair matches");
        let ms = started.elapsed().as_secs_f64() * 1e3;
        let (bad2, density) = score(&map, &pair);
        println!("{name}: bad-2.0 {bad2:.2} % (threshold {threshold}), density {density:.1} %, {ms:.0} ms");
        // The matcher's own density (before the fill), for BENCHMARKS.md; release builds only, so
        // that the test profile stays fast.
        if !cfg!(debug_assertions) {
            let unfilled = DisparityParams {
                fill_invalid: false,
                ..params_for(&pair)
            };
            let map = disparity_map(&pair.left, &pair.right, &unfilled).expect("pair matches");
            let (bad2, density) = score(&map, &pair);
            println!("  without the fill: bad-2.0 {bad2:.2} %, density {density:.1} %");
        }
        assert!(
            bad2 <= threshold,
            "{name}: bad-2.0 {bad2:.2} % over {threshold} %"
        );
    }
}
