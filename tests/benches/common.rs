//! Helpers shared by the benchmarks: where the data is, and criterion's medians read back for the
//! summary tables.

use std::path::PathBuf;

pub fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Criterion's median estimate for `group/id`, in milliseconds, from its JSON output.
pub fn median_ms(group: &str, id: &str) -> Option<f64> {
    let dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| manifest().join("target"));
    let path = dir
        .join("criterion")
        .join(group)
        .join(id)
        .join("new/estimates.json");
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    Some(v["median"]["point_estimate"].as_f64()? / 1e6)
}

/// The decoded picture a grey image stands for (grey and its colour), made once outside the timed
/// loops so that `pipeline::vision` is measured without the conversion.
pub fn picture_of(gray: &image::GrayImage) -> graspd::decode::Picture {
    graspd::decode::Picture::of(image::DynamicImage::ImageLuma8(gray.clone()))
}

/// The scene input of `picture` with no client mask and no background: what `/v1/plan` sees for
/// a raw image body.
pub fn scene_input(picture: &graspd::decode::Picture) -> graspd::scene::SceneInput<'_> {
    graspd::scene::SceneInput {
        picture,
        labels: None,
        background: None,
        depth: None,
    }
}
