//! Benchmark inputs drawn from the shared test data: silhouettes on a canvas of a given size.

use image::imageops::FilterType;
use image::{DynamicImage, GrayImage, ImageFormat};
use std::io::Cursor;
use std::path::Path;

pub fn png(image: &GrayImage) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    DynamicImage::ImageLuma8(image.clone())
        .write_to(&mut out, ImageFormat::Png)
        .expect("png encodes");
    out.into_inner()
}

/// The silhouette scaled (nearest) to fit 80% of the canvas, centred on a black canvas.
pub fn silhouette_on_canvas(path: &Path, width: u32, height: u32) -> GrayImage {
    let src = image::open(path).expect("silhouette decodes").to_luma8();
    let scale = (0.8 * width as f64 / src.width() as f64).min(0.8 * height as f64 / src.height() as f64);
    let (w, h) = (
        (src.width() as f64 * scale) as u32,
        (src.height() as f64 * scale) as u32,
    );
    let scaled = image::imageops::resize(&src, w, h, FilterType::Nearest);
    let mut canvas = GrayImage::new(width, height);
    image::imageops::overlay(
        &mut canvas,
        &scaled,
        ((width - w) / 2) as i64,
        ((height - h) / 2) as i64,
    );
    canvas
}
