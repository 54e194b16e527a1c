//! Benchmark inputs: the project's own test images (`tests/data/images`, drawn by
//! `examples/test_images`) and, when `../shared/data` is present, the real MPEG-7 silhouettes
//! (read there, never copied), each on a canvas of a given size. Each benchmark uses some of these.

#![allow(dead_code)]

use image::imageops::FilterType;
use image::{DynamicImage, GrayImage, ImageFormat};
use std::io::Cursor;
use std::path::{Path, PathBuf};

pub fn png(image: &GrayImage) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    DynamicImage::ImageLuma8(image.clone())
        .write_to(&mut out, ImageFormat::Png)
        .expect("png encodes");
    out.into_inner()
}

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The committed test image `name` (e.g. "hammer", drawn at 640x480): unchanged at its own size,
/// otherwise scaled smoothly (it has grey edges) to fit the canvas and padded with its top-left
/// pixel's level (its background).
pub fn test_image_on_canvas(name: &str, width: u32, height: u32) -> GrayImage {
    let path = manifest().join(format!("tests/data/images/{name}.png"));
    let src = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_luma8();
    if src.dimensions() == (width, height) {
        return src;
    }
    let background = *src.get_pixel(0, 0);
    centred(&src, width, height, 1.0, FilterType::Triangle, background)
}

/// The path of a real MPEG-7 silhouette (e.g. "hammer-1") in `../shared/data`, if it is there.
pub fn shared_silhouette(name: &str) -> Option<PathBuf> {
    let path = manifest().join(format!("../shared/data/silhouettes_mpeg7/mpeg7_{name}.png"));
    path.exists().then_some(path)
}

/// A binary silhouette scaled (nearest, so it stays binary) to fit 80% of the canvas, centred on a
/// black canvas.
pub fn silhouette_on_canvas(path: &Path, width: u32, height: u32) -> GrayImage {
    let src = image::open(path).expect("silhouette decodes").to_luma8();
    centred(&src, width, height, 0.8, FilterType::Nearest, image::Luma([0]))
}

/// `src` scaled by `filter` to fill `fill` of the canvas (keeping its aspect), centred on a canvas
/// of `background`.
fn centred(
    src: &GrayImage,
    width: u32,
    height: u32,
    fill: f64,
    filter: FilterType,
    background: image::Luma<u8>,
) -> GrayImage {
    let scale = (fill * width as f64 / src.width() as f64).min(fill * height as f64 / src.height() as f64);
    let (w, h) = (
        (src.width() as f64 * scale) as u32,
        (src.height() as f64 * scale) as u32,
    );
    let scaled = image::imageops::resize(src, w, h, filter);
    let mut canvas = GrayImage::from_pixel(width, height, background);
    image::imageops::overlay(
        &mut canvas,
        &scaled,
        ((width - w) / 2) as i64,
        ((height - h) / 2) as i64,
    );
    canvas
}
