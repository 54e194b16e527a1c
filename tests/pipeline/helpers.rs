//! Drawing test images in code and planning them through the public entry point.

use graspd::database::{GraspDatabase, SceneObject};
use graspd::decode::DecodeLimits;
use graspd::geometry::{Point2, point_in_polygon};
use graspd::params::PlanParams;
use graspd::pipeline::plan_bytes;
use image::{DynamicImage, GrayImage, ImageFormat, Luma};
use std::io::Cursor;
use std::path::PathBuf;

/// A white-on-black image of the polygon (pixel centre inside => 255).
pub fn draw_polygon(width: u32, height: u32, vertices: &[Point2]) -> GrayImage {
    GrayImage::from_fn(width, height, |x, y| {
        let centre = Point2::new(x as f64 + 0.5, y as f64 + 0.5);
        Luma([if point_in_polygon(centre, vertices) {
            255
        } else {
            0
        }])
    })
}

pub fn png_bytes(image: &GrayImage) -> Vec<u8> {
    encode(DynamicImage::ImageLuma8(image.clone()), ImageFormat::Png)
}

pub fn encode(image: DynamicImage, format: ImageFormat) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    image
        .write_to(&mut out, format)
        .expect("encoding to memory succeeds");
    out.into_inner()
}

/// Plan a PNG-encoded drawing of one shape with the given parameter pairs on top of the defaults
/// and `split_touching=off` (a star's lobes on narrow necks look like touching parts): its only
/// object.
pub fn plan_png(image: &GrayImage, pairs: &[(&str, &str)]) -> SceneObject {
    let mut params = PlanParams::from_pairs(pairs.iter().copied()).expect("test parameters are valid");
    if !pairs.iter().any(|(name, _)| *name == "split_touching") {
        params.split_touching = graspd::params::SplitTouching::Off;
    }
    let db = plan_bytes(&png_bytes(image), None, &params, &DecodeLimits::default())
        .expect("a drawn shape plans")
        .database;
    only_object(db)
}

/// The one object of a database of one shape (fails the test otherwise).
pub fn only_object(db: GraspDatabase) -> SceneObject {
    assert_eq!(db.objects.len(), 1, "one object expected: {:?}", db.warnings);
    db.objects.into_iter().next().expect("checked")
}

pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

pub fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}
