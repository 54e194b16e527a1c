//! Bad and awkward input: each gives a typed error or an empty result with a warning, never a panic.

use crate::helpers::{draw_polygon, encode, only_object, p, png_bytes};
use graspd::decode::DecodeLimits;
use graspd::error::InputError;
use graspd::params::PlanParams;
use graspd::pipeline::{Plan, plan_bytes};
use image::{DynamicImage, GrayImage, ImageBuffer, ImageFormat, Luma, Rgba};

fn plan(bytes: &[u8]) -> Result<Plan, InputError> {
    plan_bytes(bytes, None, &PlanParams::default(), &DecodeLimits::default())
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut body = kind.to_vec();
    body.extend(data);
    let mut out = (data.len() as u32).to_be_bytes().to_vec();
    out.extend(&body);
    out.extend(crc32(&body).to_be_bytes());
    out
}

/// A PNG signature and a valid IHDR chunk claiming `width` x `height`; with `body`, also a tiny
/// IDAT (an empty zlib stream) and IEND, so that only the claimed size is wrong.
fn png_header_claiming(width: u32, height: u32, body: bool) -> Vec<u8> {
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 0, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    out.extend(chunk(b"IHDR", &ihdr));
    if body {
        out.extend(chunk(b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]));
        out.extend(chunk(b"IEND", &[]));
    }
    out
}

fn square(width: u32) -> GrayImage {
    let (a, b) = (width as f64 * 0.25, width as f64 * 0.75);
    draw_polygon(width, width, &[p(a, a), p(b, a), p(b, b), p(a, b)])
}

fn warning_codes(plan: &Plan) -> Vec<&'static str> {
    plan.database.warnings.iter().map(|w| w.code).collect()
}

#[test]
fn undecodable_bytes_are_an_undecodable_image_error() {
    assert_eq!(
        plan(b"GIF89a or maybe not").unwrap_err().code(),
        "undecodable_image"
    );
}

#[test]
fn a_truncated_png_is_an_undecodable_image_error() {
    let noise = GrayImage::from_fn(64, 64, |x, y| Luma([((x * 31 + y * 17) % 251) as u8]));
    let bytes = png_bytes(&noise);
    let err = plan(&bytes[..bytes.len() / 2]).unwrap_err();
    assert_eq!(err.code(), "undecodable_image", "{err}");
}

#[test]
fn a_header_claiming_100000_by_100000_pixels_is_refused_before_decoding() {
    for body in [false, true] {
        let err = plan(&png_header_claiming(100_000, 100_000, body)).unwrap_err();
        assert!(
            matches!(
                err,
                InputError::ImageTooLarge {
                    width: 100_000,
                    height: 100_000,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("100000x100000"), "{err}");
    }
}

#[test]
fn an_empty_body_is_an_empty_image_error() {
    assert_eq!(plan(b"").unwrap_err(), InputError::EmptyImage);
}

#[test]
fn a_one_pixel_image_has_no_object_and_says_so() {
    let plan = plan(&png_bytes(&GrayImage::from_pixel(1, 1, Luma([200])))).unwrap();
    assert!(plan.database.objects.is_empty());
    assert!(plan.database.best.is_empty());
    assert!(
        warning_codes(&plan).contains(&"no_object_found"),
        "{:?}",
        plan.database.warnings
    );
}

#[test]
fn all_black_and_all_white_images_have_no_object_and_say_so() {
    for value in [0u8, 255] {
        let plan = plan(&png_bytes(&GrayImage::from_pixel(64, 48, Luma([value])))).unwrap();
        assert!(plan.database.objects.is_empty(), "value {value}");
        assert!(!plan.database.warnings.is_empty(), "value {value}");
    }
}

#[test]
fn an_rgba_png_with_a_transparent_background_plans_the_opaque_object() {
    let rgba = ImageBuffer::from_fn(80, 80, |x, y| {
        if (20..60).contains(&x) && (20..60).contains(&y) {
            Rgba([240, 200, 90, 255])
        } else {
            Rgba([255, 255, 255, 0])
        }
    });
    // A colour picture, but a silhouette (a part half the image wide is wider than the surface
    // model's window): Otsu's threshold, as for a one-channel image.
    let otsu = PlanParams::from_pairs([("segmentation", "otsu")]).unwrap();
    let bytes = encode(DynamicImage::ImageRgba8(rgba), ImageFormat::Png);
    let plan = plan_bytes(&bytes, None, &otsu, &DecodeLimits::default()).unwrap();
    let object = only_object(plan.database);
    // The blur rounds the four corner pixels off a 40 x 40 square (tolerance 4 px).
    assert!(
        (object.features.area_px - 1600.0).abs() <= 4.0,
        "{}",
        object.features.area_px
    );
    assert_eq!(object.segments.len(), 4);
}

#[test]
fn a_sixteen_bit_png_plans_like_its_eight_bit_version() {
    let eight = square(80);
    let sixteen: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_fn(80, 80, |x, y| Luma([eight.get_pixel(x, y).0[0] as u16 * 257]));
    let a = only_object(plan(&png_bytes(&eight)).unwrap().database);
    let b = only_object(
        plan(&encode(DynamicImage::ImageLuma16(sixteen), ImageFormat::Png))
            .unwrap()
            .database,
    );
    assert_eq!(a.segments, b.segments);
    assert_eq!(a.regions, b.regions);
}

#[test]
fn jpeg_bmp_tiff_and_pnm_encodings_of_one_drawing_all_plan() {
    let gray = square(96);
    for format in [
        ImageFormat::Jpeg,
        ImageFormat::Bmp,
        ImageFormat::Tiff,
        ImageFormat::Pnm,
    ] {
        let bytes = encode(DynamicImage::ImageLuma8(gray.clone()), format);
        let db = only_object(
            plan(&bytes)
                .unwrap_or_else(|e| panic!("{format:?}: {e}"))
                .database,
        );
        assert_eq!(db.segments.len(), 4, "{format:?}");
    }
}

#[test]
fn a_mask_of_the_wrong_size_is_refused_with_both_sizes() {
    let image = png_bytes(&square(64));
    let mask = png_bytes(&square(32));
    let err = plan_bytes(
        &image,
        Some(&mask),
        &PlanParams::default(),
        &DecodeLimits::default(),
    )
    .unwrap_err();
    assert_eq!(err.code(), "mask_size_mismatch");
    assert!(
        err.to_string().contains("32x32") && err.to_string().contains("64x64"),
        "{err}"
    );
}

#[test]
fn a_client_mask_replaces_segmentation() {
    // The image is uniform grey: only the mask says where the object is.
    let image = png_bytes(&GrayImage::from_pixel(64, 64, Luma([128])));
    let mask = png_bytes(&square(64));
    let plan = plan_bytes(
        &image,
        Some(&mask),
        &PlanParams::default(),
        &DecodeLimits::default(),
    )
    .unwrap();
    assert_eq!(only_object(plan.database).features.area_px, 32.0 * 32.0);
}
