//! Decoding: image bytes to one grey channel and its colour (or a client's labels), with size
//! limits checked from the header first.
//!
//! Accepted: PNG, JPEG, BMP, TIFF and PNM, 8 or 16 bits, grey, grey+alpha, RGB or RGBA. The format is
//! sniffed from the bytes, never trusted from a name. Width, height and pixel count are read from
//! the header and refused before any pixel buffer is allocated, so a decompression bomb costs
//! nothing; the decoder's own allocation limit backs that up.
//!
//! Conversion: colour becomes luma (Rec. 709 weights, as the `image` crate does); alpha is
//! composited over black, so transparent pixels read as black. Images deeper than 8 bits are
//! stretched linearly from their own [min, max] to [0, 255] before quantising: Otsu's threshold is
//! invariant under that stretch, and a 16-bit image using a narrow band of its range keeps its
//! contrast instead of collapsing to a few grey levels.

use crate::error::InputError;
use image::{DynamicImage, GrayImage, ImageDecoder, ImageFormat, ImageReader, Limits, RgbImage};
use std::io::Cursor;

/// Size limits for decoding. Defaults: 8192 px per side, 40 megapixels, 1 GiB of decoder memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DecodeLimits {
    pub max_side_px: u32,
    pub max_pixels: u64,
    pub max_alloc_bytes: u64,
}

impl Default for DecodeLimits {
    fn default() -> Self {
        Self {
            max_side_px: 8192,
            max_pixels: 40_000_000,
            max_alloc_bytes: 1 << 30,
        }
    }
}

/// Decode `bytes` into a grey image, refusing anything over `limits` before decoding pixels.
pub fn decode_gray(bytes: &[u8], limits: &DecodeLimits) -> Result<GrayImage, InputError> {
    decode_image(bytes, limits).map(|(image, _)| to_gray(image))
}

/// A decoded photo: its grey channel (the geometry's input) and its colour (the segmentation's).
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    pub gray: GrayImage,
    pub rgb: RgbImage,
    /// Whether the file had colour channels (RGB or RGBA), not one grey channel.
    pub colour: bool,
}

impl Picture {
    /// The picture of a decoded image (see the module doc for both conversions).
    pub fn of(image: DynamicImage) -> Self {
        let rgb = to_rgb(&image);
        let colour = image.color().has_color();
        Self {
            gray: to_gray(image),
            rgb,
            colour,
        }
    }
}

impl Picture {
    /// The picture of a grey image alone (its colour is the grey, and it counts as one-channel).
    pub fn from_gray(gray: &GrayImage) -> Self {
        Self::of(DynamicImage::ImageLuma8(gray.clone()))
    }
}

/// Decode `bytes` into grey and colour, refusing anything over `limits` before decoding pixels.
pub fn decode_picture(bytes: &[u8], limits: &DecodeLimits) -> Result<Picture, InputError> {
    decode_image(bytes, limits).map(|(image, _)| Picture::of(image))
}

/// A client's label image: one `u32` per pixel, 0 = background, each other value one object.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LabelImage {
    pub width: u32,
    pub height: u32,
    /// Row-major labels.
    pub labels: Vec<u32>,
}

/// Decode a client mask as labels: grey values (8 or 16 bits, alpha ignored) or, for colour images,
/// each distinct RGB colour. A lossy (JPEG) mask cannot carry exact labels (its edges hold every
/// value in between), so it is read as binary: object where its grey is at least 128.
pub fn decode_labels(bytes: &[u8], limits: &DecodeLimits) -> Result<LabelImage, InputError> {
    let (image, format) = decode_image(bytes, limits)?;
    let (width, height) = (image.width(), image.height());
    let labels: Vec<u32> = if format == ImageFormat::Jpeg {
        to_gray(image)
            .as_raw()
            .iter()
            .map(|&v| u32::from(v >= 128))
            .collect()
    } else {
        match image {
            DynamicImage::ImageLuma8(g) => g.as_raw().iter().map(|&v| u32::from(v)).collect(),
            DynamicImage::ImageLumaA8(g) => g.as_raw().chunks_exact(2).map(|p| u32::from(p[0])).collect(),
            DynamicImage::ImageLuma16(g) => g.as_raw().iter().map(|&v| u32::from(v)).collect(),
            DynamicImage::ImageLumaA16(g) => g.as_raw().chunks_exact(2).map(|p| u32::from(p[0])).collect(),
            other => other
                .to_rgb8()
                .as_raw()
                .chunks_exact(3)
                .map(|p| u32::from(p[0]) << 16 | u32::from(p[1]) << 8 | u32::from(p[2]))
                .collect(),
        }
    };
    Ok(LabelImage {
        width,
        height,
        labels,
    })
}

/// The checked decode shared by every reader: the image and the format sniffed from its bytes.
/// A depth frame: one depth along the optical axis per pixel, m (0 = no data), row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthFrame {
    pub width: u32,
    pub height: u32,
    pub z_m: Vec<f32>,
}

impl DepthFrame {
    /// Pixels with depth.
    pub fn valid_count(&self) -> usize {
        self.z_m.iter().filter(|&&z| z > 0.0).count()
    }
}

/// A depth image: 16-bit grey (PNG or TIFF), each value times `scale_m` metres along the optical axis,
/// 0 = no data. An 8-bit or colour image is refused (`invalid_depth`): its values cannot be
/// distances at any useful resolution, and it is most often the colour image sent twice.
pub fn decode_depth(bytes: &[u8], scale_m: f64, limits: &DecodeLimits) -> Result<DepthFrame, InputError> {
    let (image, _) = decode_image(bytes, limits)?;
    let (width, height) = (image.width(), image.height());
    let DynamicImage::ImageLuma16(values) = image else {
        return Err(InputError::InvalidDepth {
            detail: format!(
                "a depth image must be 16-bit grey (millimetres by default), not {:?}",
                image.color()
            ),
        });
    };
    let z_m = values
        .into_raw()
        .into_iter()
        .map(|v| (f64::from(v) * scale_m) as f32)
        .collect();
    Ok(DepthFrame { width, height, z_m })
}

fn decode_image(bytes: &[u8], limits: &DecodeLimits) -> Result<(DynamicImage, ImageFormat), InputError> {
    if bytes.is_empty() {
        return Err(InputError::EmptyImage);
    }
    if let Some((width, height)) = png_header_size(bytes) {
        check_size(width, height, limits)?;
    }
    let undecodable = |e: &dyn std::fmt::Display| InputError::UndecodableImage {
        detail: e.to_string(),
    };
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| undecodable(&e))?;
    let Some(format) = reader.format() else {
        return Err(InputError::UndecodableImage {
            detail: "unrecognised format (expected PNG, JPEG, BMP, TIFF or PNM)".into(),
        });
    };
    let mut decoder_limits = Limits::default();
    decoder_limits.max_image_width = Some(limits.max_side_px);
    decoder_limits.max_image_height = Some(limits.max_side_px);
    decoder_limits.max_alloc = Some(limits.max_alloc_bytes);
    // Our own pixel check below runs before the decoder's, so that an oversized header is reported
    // as too large rather than as a decoder failure.
    reader.no_limits();
    let mut decoder = reader.into_decoder().map_err(|e| undecodable(&e))?;
    let (width, height) = decoder.dimensions();
    check_size(width, height, limits)?;
    if width == 0 || height == 0 {
        return Err(InputError::UndecodableImage {
            detail: format!("the image has no pixels ({width}x{height})"),
        });
    }
    decoder.set_limits(decoder_limits).map_err(|e| undecodable(&e))?;
    let image = DynamicImage::from_decoder(decoder).map_err(|e| undecodable(&e))?;
    Ok((image, format))
}

/// Width and height from a PNG's IHDR chunk (bytes 16..24), which must come first. Read before
/// the decoder starts, so that a bomb is refused even when the rest of the file is missing.
fn png_header_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let header = bytes.get(..24)?;
    if &header[..8] != b"\x89PNG\r\n\x1a\n" || &header[12..16] != b"IHDR" {
        return None;
    }
    let word = |i: usize| u32::from_be_bytes([header[i], header[i + 1], header[i + 2], header[i + 3]]);
    Some((word(16), word(20)))
}

fn check_size(width: u32, height: u32, limits: &DecodeLimits) -> Result<(), InputError> {
    let pixels = width as u64 * height as u64;
    if width > limits.max_side_px || height > limits.max_side_px || pixels > limits.max_pixels {
        return Err(InputError::ImageTooLarge {
            width: width as u64,
            height: height as u64,
            pixels,
            max_pixels: limits.max_pixels,
            max_side_px: limits.max_side_px as u64,
        });
    }
    Ok(())
}

/// Eight-bit colour from any decoded image: alpha composited over black as for grey; deeper
/// images are scaled by the `image` crate (their full range to 0..=255, not stretched: the
/// segmentation's threshold comes from the image's own noise, not its range).
pub fn to_rgb(image: &DynamicImage) -> RgbImage {
    match image {
        DynamicImage::ImageRgb8(rgb) => rgb.clone(),
        DynamicImage::ImageLumaA8(_) | DynamicImage::ImageRgba8(_) => {
            let rgba = image.to_rgba8();
            let (w, h) = rgba.dimensions();
            let data = rgba
                .as_raw()
                .chunks_exact(4)
                .flat_map(|p| {
                    let a = p[3] as u16;
                    [0, 1, 2].map(|c| ((p[c] as u16 * a + 127) / 255) as u8)
                })
                .collect();
            RgbImage::from_raw(w, h, data).expect("buffer has w * h pixels")
        }
        other => other.to_rgb8(),
    }
}

/// One grey channel from any decoded image (see the module doc for the conversion).
pub fn to_gray(image: DynamicImage) -> GrayImage {
    match image {
        DynamicImage::ImageLuma8(g) => g,
        DynamicImage::ImageLumaA8(_) | DynamicImage::ImageRgba8(_) => {
            let la = image.to_luma_alpha8();
            let (w, h) = la.dimensions();
            let data = la
                .as_raw()
                .chunks_exact(2)
                .map(|p| ((p[0] as u16 * p[1] as u16 + 127) / 255) as u8)
                .collect();
            GrayImage::from_raw(w, h, data).expect("buffer has w * h pixels")
        }
        DynamicImage::ImageRgb8(_) => image.to_luma8(),
        deep => {
            let la = deep.to_luma_alpha32f();
            let (w, h) = la.dimensions();
            let values: Vec<f32> = la.as_raw().chunks_exact(2).map(|p| p[0] * p[1]).collect();
            let (lo, hi) = values
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            let scale = if hi > lo { 255.0 / (hi - lo) } else { 0.0 };
            let data = values
                .iter()
                .map(|&v| ((v - lo) * scale).round().clamp(0.0, 255.0) as u8)
                .collect();
            GrayImage::from_raw(w, h, data).expect("buffer has w * h pixels")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{ImageBuffer, ImageFormat, Luma, Rgba};

    fn encode(image: DynamicImage, format: ImageFormat) -> Vec<u8> {
        let mut out = Cursor::new(Vec::new());
        image.write_to(&mut out, format).unwrap();
        out.into_inner()
    }

    #[test]
    fn sixteen_bit_grey_with_a_narrow_range_is_stretched_to_full_contrast() {
        let img: ImageBuffer<Luma<u16>, Vec<u16>> =
            ImageBuffer::from_fn(8, 4, |x, _| Luma([1000 + (x as u16 % 2) * 40]));
        let bytes = encode(DynamicImage::ImageLuma16(img), ImageFormat::Png);
        let gray = decode_gray(&bytes, &DecodeLimits::default()).unwrap();
        assert_eq!(gray.get_pixel(0, 0).0[0], 0);
        assert_eq!(gray.get_pixel(1, 0).0[0], 255);
    }

    #[test]
    fn transparent_rgba_pixels_read_as_black() {
        let img = ImageBuffer::from_fn(4, 4, |x, _| {
            if x < 2 {
                Rgba([255, 255, 255, 0])
            } else {
                Rgba([255, 255, 255, 255])
            }
        });
        let bytes = encode(DynamicImage::ImageRgba8(img), ImageFormat::Png);
        let gray = decode_gray(&bytes, &DecodeLimits::default()).unwrap();
        assert_eq!((gray.get_pixel(0, 0).0[0], gray.get_pixel(3, 0).0[0]), (0, 255));
    }

    #[test]
    fn a_header_over_the_pixel_limit_is_refused_before_decoding() {
        let img = GrayImage::new(300, 200);
        let bytes = encode(DynamicImage::ImageLuma8(img), ImageFormat::Png);
        let limits = DecodeLimits {
            max_pixels: 50_000,
            ..DecodeLimits::default()
        };
        let err = decode_gray(&bytes, &limits).unwrap_err();
        assert!(
            matches!(
                err,
                InputError::ImageTooLarge {
                    width: 300,
                    height: 200,
                    ..
                }
            ),
            "{err}"
        );
    }

    #[test]
    fn garbage_and_empty_bodies_are_typed_errors() {
        assert_eq!(
            decode_gray(b"", &DecodeLimits::default()).unwrap_err(),
            InputError::EmptyImage
        );
        let err = decode_gray(b"definitely not an image", &DecodeLimits::default()).unwrap_err();
        assert_eq!(err.code(), "undecodable_image");
    }
}
