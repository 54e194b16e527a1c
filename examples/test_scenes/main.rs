//! Writes the project's own multi-object test scenes (drawn by [`draw`]):
//! `cargo run --example test_scenes`.
//!
//! For each scene, `tests/data/scenes/<name>/`:
//! - `rgb.png`: the picture, 8-bit RGB, 640 x 480;
//! - `labels.png`: 8-bit grey, 0 = background, k = the k-th part (its visible pixels);
//! - `background.png` (fixed-cell scenes only): the empty scene, another noise seed.
//!
//! The pipeline tests (`tests/pipeline/test_scenes.rs`) draw the scenes again and require the
//! committed files to hold the same pixels.

mod draw;
// Only the shape algebra, the supersampling constant and the generator of the single-object drawing
// are used (by `draw`), not its six images.
#[allow(dead_code)]
#[path = "../test_images/draw.rs"]
mod single;

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ExtendedColorType, ImageEncoder};
use std::path::{Path, PathBuf};

/// PNG at the best compression with adaptive filters: the noisy pictures are most of the bytes.
fn save_png(path: &Path, bytes: &[u8], width: u32, height: u32, colour: ExtendedColorType) -> u64 {
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Best, FilterType::Adaptive)
        .write_image(bytes, width, height, colour)
        .expect("PNG encodes");
    std::fs::write(path, &out).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    out.len() as u64
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/scenes");
    let mut total = 0;
    for scene in draw::scenes() {
        let dir = root.join(scene.name);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let (w, h) = (draw::WIDTH_PX, draw::HEIGHT_PX);
        let mut sizes = vec![
            save_png(
                &dir.join("rgb.png"),
                &scene.render(),
                w,
                h,
                ExtendedColorType::Rgb8,
            ),
            save_png(
                &dir.join("labels.png"),
                &scene.labels(),
                w,
                h,
                ExtendedColorType::L8,
            ),
        ];
        if let Some(background) = scene.background() {
            let path = dir.join("background.png");
            sizes.push(save_png(&path, &background, w, h, ExtendedColorType::Rgb8));
        }
        let bytes: u64 = sizes.iter().sum();
        total += bytes;
        println!(
            "{} ({} parts, {} files, {bytes} bytes)",
            dir.display(),
            scene.parts.len(),
            sizes.len()
        );
    }
    println!("total {total} bytes");
}
