//! Writes the project's own test images (drawn by [`draw`]): `cargo run --example test_images`.
//!
//! - `tests/data/images/<name>.png`: the six silhouettes, 8-bit grey, anti-aliased and noisy;
//! - `tests/data/masks/<name>.png`: each one's ideal segmentation (0 or 255, no noise), for the
//!   requests that send a client mask;
//! - `clients/python/tests/data/spoon.jpg`: the spoon as JPEG (quality 90), for the Python client.
//!
//! The pipeline tests (`tests/pipeline/test_images.rs`) draw the images again and require the
//! committed files to hold the same pixels.

mod draw;

use image::codecs::jpeg::JpegEncoder;
use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let images = root.join("tests/data/images");
    let masks = root.join("tests/data/masks");
    for dir in [&images, &masks] {
        std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    }
    for image in draw::test_images() {
        let picture = image.render();
        let path = images.join(format!("{}.png", image.name));
        picture
            .save(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mask_path = masks.join(format!("{}.png", image.name));
        image
            .mask()
            .save(&mask_path)
            .unwrap_or_else(|e| panic!("{}: {e}", mask_path.display()));
        println!("{} ({}x{})", path.display(), picture.width(), picture.height());
        if image.name == "spoon" {
            let jpeg_path = root.join("clients/python/tests/data/spoon.jpg");
            let mut bytes = Vec::new();
            JpegEncoder::new_with_quality(&mut bytes, 90)
                .encode_image(&picture)
                .expect("JPEG encodes");
            std::fs::write(&jpeg_path, bytes).unwrap_or_else(|e| panic!("{}: {e}", jpeg_path.display()));
            println!("{}", jpeg_path.display());
        }
    }
}
