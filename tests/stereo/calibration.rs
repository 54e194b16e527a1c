//! Calibration parsing on the shared Middlebury calib.txt files, in all three shapes, and the
//! stereo refusals.

use crate::middlebury::{PAIRS, pair_dir};
use graspd::decode::DecodeLimits;
use graspd::pipeline::disparity_bytes;
use graspd::stereo::{Calibration, StereoParams};
use serde_json::json;

#[test]
#[cfg_attr(
    shared_data_missing,
    ignore = "needs ../shared/data/stereo_middeval3_q (absent at build time; after adding it, touch build.rs)"
)]
fn the_three_calibration_shapes_agree_on_the_shared_pairs() {
    for name in PAIRS {
        let path = pair_dir(name).join("calib.txt");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mb = Calibration::from_middlebury(&text).unwrap();
        let ours = Calibration::from_json(&json!({
            "fx": mb.fx, "fy": mb.fy, "cx": mb.cx, "cy": mb.cy,
            "baseline_m": mb.baseline_m, "doffs_px": mb.doffs_px
        }))
        .unwrap();
        let cxr = mb.cx + mb.doffs_px;
        let ros = Calibration::from_json(&json!({
            "left": {"K": [mb.fx, 0, mb.cx, 0, mb.fy, mb.cy, 0, 0, 1],
                     "P": [mb.fx, 0, mb.cx, 0, 0, mb.fy, mb.cy, 0, 0, 0, 1, 0]},
            "right": {"k": [mb.fx, 0, cxr, 0, mb.fy, mb.cy, 0, 0, 1],
                      "p": [mb.fx, 0, cxr, -mb.fx * mb.baseline_m, 0, mb.fy, mb.cy, 0, 0, 0, 1, 0]}
        }))
        .unwrap();
        for c in [ours, ros] {
            for (a, b) in [
                (c.fx, mb.fx),
                (c.cx, mb.cx),
                (c.cy, mb.cy),
                (c.baseline_m, mb.baseline_m),
                (c.doffs_px, mb.doffs_px),
            ] {
                assert!(
                    (a - b).abs() < 1e-9 * b.abs().max(1.0),
                    "{name}: {a} vs {b} (tolerance 1e-9 relative)"
                );
            }
        }
        assert!(
            mb.baseline_m > 0.05 && mb.baseline_m < 0.3,
            "{name}: baseline in metres"
        );
    }
}

#[test]
fn ros_pairs_that_are_not_rectified_are_refused() {
    let cam = |fx: f64, fy: f64, cy: f64, tx: f64| json!({"K": [fx, 0, 100, 0, fy, cy, 0, 0, 1], "P": [fx, 0, 100, tx, 0, fy, cy, 0, 0, 0, 1, 0]});
    for right in [
        cam(500.0, 510.0, 80.0, -50.0),
        cam(500.0, 500.0, 82.0, -50.0),
        cam(520.0, 500.0, 80.0, -50.0),
        cam(500.0, 500.0, 80.0, 50.0),
    ] {
        let err = Calibration::from_json(&json!({"left": cam(500.0, 500.0, 80.0, 0.0), "right": right}))
            .unwrap_err();
        assert_eq!(err.code(), "invalid_calibration", "{err}");
    }
    let err = Calibration::from_json(&json!({"left": {"K": [1, 2]}, "right": {}})).unwrap_err();
    assert_eq!(err.code(), "invalid_calibration");
}

#[test]
fn a_pair_of_different_sizes_is_refused() {
    let png = |w: u32, h: u32| {
        let mut out = Vec::new();
        image::GrayImage::new(w, h)
            .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    };
    let err = disparity_bytes(
        &png(20, 10),
        &png(20, 12),
        &StereoParams::default(),
        &DecodeLimits::default(),
    )
    .unwrap_err();
    assert_eq!(err.code(), "stereo_size_mismatch");
    assert!(err.to_string().contains("20x12"), "{err}");
}
