//! Seed inputs for the fuzz targets: `cargo run --example fuzz_seeds` writes `fuzz/seeds/<target>/`.
//!
//! - `plan_bytes`: the test images of `tests/data/images` (drawn by `examples/test_images`) scaled
//!   to fit two sizes of 32-88 px, in every format graspd decodes (PNG grey, grey+alpha, RGB, 16-bit; JPEG; BMP;
//!   TIFF; PGM; PPM), each prefixed with the options byte `fuzz/harness.rs` reads (segmentation,
//!   polarity, self-mask, blur), and every seventh one also cut to half its length.
//! - `params`: query strings and `params` objects, valid and not.
//!
//! The fuzzers start from these; the corpora they grow are minimised into `fuzz/corpus/<target>/`
//! (fuzz/README.md). The seeds themselves are not committed.

use image::imageops::FilterType;
use image::{DynamicImage, ImageFormat};
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// (file extension, conversion, container).
type Format = (&'static str, fn(&DynamicImage) -> DynamicImage, ImageFormat);

const FORMATS: &[Format] = &[
    (
        "png",
        |im| DynamicImage::ImageLuma8(im.to_luma8()),
        ImageFormat::Png,
    ),
    (
        "la.png",
        |im| DynamicImage::ImageLumaA8(im.to_luma_alpha8()),
        ImageFormat::Png,
    ),
    (
        "rgb.png",
        |im| DynamicImage::ImageRgb8(im.to_rgb8()),
        ImageFormat::Png,
    ),
    (
        "16.png",
        |im| DynamicImage::ImageLuma16(im.to_luma16()),
        ImageFormat::Png,
    ),
    (
        "jpg",
        |im| DynamicImage::ImageLuma8(im.to_luma8()),
        ImageFormat::Jpeg,
    ),
    (
        "bmp",
        |im| DynamicImage::ImageLuma8(im.to_luma8()),
        ImageFormat::Bmp,
    ),
    (
        "tiff",
        |im| DynamicImage::ImageLuma8(im.to_luma8()),
        ImageFormat::Tiff,
    ),
    (
        "pgm",
        |im| DynamicImage::ImageLuma8(im.to_luma8()),
        ImageFormat::Pnm,
    ),
    (
        "ppm",
        |im| DynamicImage::ImageRgb8(im.to_rgb8()),
        ImageFormat::Pnm,
    ),
];

const PARAMS: &[&[u8]] = &[
    b"",
    b"format=png",
    b"format=json&finger_radius_px=8",
    b"finger_radius_px=6&blur_sigma=1.4&segmentation=canny&polarity=dark_object",
    b"fit_tolerance_px=1.5&merge_angle_deg=3&min_area_px=10&roi=1,2,30,40",
    b"friction=0.3&best=3&max_hand_span_px=120&cone_length_px=15&max_rejected=0",
    b"rank_by=robustness&max_triplets=1000",
    b"polarity=light_object&rank_by=epsilon",
    b"finger_radius_px=NaN",
    b"blur_sigma=inf&roi=5,5,5,9",
    b"best=2.5&best=3",
    b"fingers=3",
    b"format=gif",
    b"max_triplets=100000000",
    b"roi=%31,2,3,4",
    b"\n{\"finger_radius_px\": 4, \"blur_sigma\": \"2.5\", \"roi\": [0, 0, 10, 10]}",
    b"friction=0.4\n{\"segmentation\": \"otsu\", \"max_hand_span_px\": 1e6}",
    b"friction=0.4\n{\"friction\": 0.4}",
    b"\n{\"polarity\": 3}",
    b"\n[1, 2]",
    b"\nnot json",
    b"\n{\"max_triplets\": 1000001}",
    b"\n{\"min_area_px\": 1e12, \"merge_angle_deg\": 89.999, \"fit_tolerance_px\": 0.1}",
];

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn plan_bytes_seeds(root: &Path, out: &Path) -> usize {
    std::fs::create_dir_all(out).expect("the seed folder is created");
    let mut images: Vec<PathBuf> = std::fs::read_dir(root.join("tests/data/images"))
        .expect("tests/data/images")
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    images.sort();
    let mut n = 0;
    for (k, path) in images.iter().enumerate() {
        let stem = path.file_stem().expect("a file name").to_string_lossy();
        let source = image::open(path).expect("a test image decodes");
        for side in [32 + 16 * (k as u32 % 4), 88 - 16 * (k as u32 % 4)] {
            let small = source.resize(side, side, FilterType::Triangle);
            for (ext, convert, format) in FORMATS {
                let mut bytes = vec![(n % 32) as u8];
                let mut encoded = Cursor::new(Vec::new());
                convert(&small)
                    .write_to(&mut encoded, *format)
                    .expect("encodes to memory");
                bytes.extend(encoded.into_inner());
                write(&out.join(format!("{stem}_{side}.{ext}")), &bytes);
                if n % 7 == 0 {
                    write(
                        &out.join(format!("{stem}_{side}_cut.{ext}")),
                        &bytes[..bytes.len() / 2],
                    );
                }
                n += 1;
            }
        }
    }
    n
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let seeds = root.join("fuzz/seeds");
    let images = plan_bytes_seeds(&root, &seeds.join("plan_bytes"));
    let params = seeds.join("params");
    std::fs::create_dir_all(&params).expect("the seed folder is created");
    for (k, data) in PARAMS.iter().enumerate() {
        write(&params.join(format!("seed_{k:02}")), data);
    }
    println!(
        "{}: {images} image seeds (and cut ones), {} parameter seeds",
        seeds.display(),
        PARAMS.len()
    );
}
