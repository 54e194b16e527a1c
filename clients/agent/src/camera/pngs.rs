//! PNG handling a frame source needs: the size from the header, and splitting a side-by-side frame
//! (left half | right half) into two PNGs. Decoding is limited so a hostile camera cannot exhaust memory.

use std::io::Cursor;

/// Largest decoded frame accepted, bytes (two 4K RGBA images side by side fit).
const MAX_DECODED_BYTES: usize = 128 * 1024 * 1024;

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

/// Width and height from the IHDR chunk, without decoding pixels.
pub fn png_size(bytes: &[u8]) -> Result<(u32, u32), String> {
    if bytes.len() < 24 || bytes[..8] != PNG_SIGNATURE || &bytes[12..16] != b"IHDR" {
        return Err(format!(
            "not a PNG ({} bytes, no PNG signature and IHDR)",
            bytes.len()
        ));
    }
    let be = |at: usize| u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    let (w, h) = (be(16), be(20));
    if w == 0 || h == 0 {
        return Err(format!("PNG of {w} x {h} px is empty"));
    }
    Ok((w, h))
}

/// Whether the PNG's IHDR says 16-bit grey (colour type 0, bit depth 16): the depth format of
/// `/v1/plan/rgbd`. Err with what it is otherwise (e.g. "8-bit RGB").
pub fn check_gray16(bytes: &[u8]) -> Result<(), String> {
    png_size(bytes)?;
    let (bit_depth, color_type) = (bytes[24], bytes[25]);
    if (bit_depth, color_type) == (16, 0) {
        return Ok(());
    }
    let color = match color_type {
        0 => "grey",
        2 => "RGB",
        3 => "palette",
        4 => "grey + alpha",
        6 => "RGBA",
        _ => "unknown colour type",
    };
    Err(format!(
        "{bit_depth}-bit {color}; a depth frame must be 16-bit grey"
    ))
}

/// A decoded 8-bit image: `channels` interleaved samples per pixel, rows top to bottom.
struct Decoded {
    width: u32,
    height: u32,
    color: png::ColorType,
    channels: usize,
    data: Vec<u8>,
}

fn decode8(bytes: &[u8]) -> Result<Decoded, String> {
    let mut decoder = png::Decoder::new_with_limits(
        Cursor::new(bytes),
        png::Limits {
            bytes: MAX_DECODED_BYTES,
        },
    );
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| format!("PNG header: {e}"))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| "PNG too large to decode".to_string())?;
    if size > MAX_DECODED_BYTES {
        return Err(format!(
            "decoded PNG would be {size} bytes (limit {MAX_DECODED_BYTES})"
        ));
    }
    let mut data = vec![0; size];
    let info = reader
        .next_frame(&mut data)
        .map_err(|e| format!("PNG data: {e}"))?;
    data.truncate(info.buffer_size());
    let channels = info.color_type.samples();
    Ok(Decoded {
        width: info.width,
        height: info.height,
        color: info.color_type,
        channels,
        data,
    })
}

fn encode8(width: u32, height: u32, color: png::ColorType, data: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(color);
    encoder.set_depth(png::BitDepth::Eight);
    // Frames go over a LAN once: fast compression beats small files.
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(|e| format!("PNG encode: {e}"))?;
    writer
        .write_image_data(data)
        .map_err(|e| format!("PNG encode: {e}"))?;
    writer.finish().map_err(|e| format!("PNG encode: {e}"))?;
    Ok(out)
}

/// Split the rows of a decoded side-by-side image (`channels` interleaved 8-bit samples per pixel) into
/// its (left, right) halves. The width must be even. The PNG path and the V4L2 source share this.
pub fn split_halves(
    data: &[u8],
    width_px: u32,
    height_px: u32,
    channels: usize,
) -> Result<(Vec<u8>, Vec<u8>), String> {
    if !width_px.is_multiple_of(2) {
        return Err(format!(
            "side-by-side frame is {width_px} px wide; it must be even"
        ));
    }
    let row_bytes = width_px as usize * channels;
    let expected = row_bytes * height_px as usize;
    if data.len() != expected || row_bytes == 0 {
        return Err(format!(
            "side-by-side frame of {width_px} x {height_px} px x {channels} has {} bytes, expected {expected}",
            data.len()
        ));
    }
    let half_bytes = row_bytes / 2;
    let mut left = Vec::with_capacity(expected / 2);
    let mut right = Vec::with_capacity(expected / 2);
    for row in data.chunks_exact(row_bytes) {
        left.extend_from_slice(&row[..half_bytes]);
        right.extend_from_slice(&row[half_bytes..]);
    }
    Ok((left, right))
}

/// Split a side-by-side frame into (left, right) PNGs of half its width. The width must be even.
pub fn split_side_by_side(bytes: &[u8]) -> Result<(Vec<u8>, Vec<u8>, u32, u32), String> {
    let image = decode8(bytes)?;
    let (left, right) = split_halves(&image.data, image.width, image.height, image.channels)?;
    let w = image.width / 2;
    Ok((
        encode8(w, image.height, image.color, &left)?,
        encode8(w, image.height, image.color, &right)?,
        w,
        image.height,
    ))
}

/// Encode an 8-bit grey image (tests and the V4L2 source).
pub fn encode_gray8(width: u32, height: u32, data: &[u8]) -> Result<Vec<u8>, String> {
    encode8(width, height, png::ColorType::Grayscale, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_by_side_frame_splits_into_its_two_halves() {
        // 4 x 2 grey: left half 10/20, right half 30/40 per row.
        let data = [10, 11, 30, 31, 20, 21, 40, 41];
        let sbs = encode_gray8(4, 2, &data).expect("encode");
        let (left, right, w, h) = split_side_by_side(&sbs).expect("split");
        assert_eq!((w, h), (2, 2));
        assert_eq!(png_size(&left), Ok((2, 2)));
        let l = decode8(&left).expect("left");
        let r = decode8(&right).expect("right");
        assert_eq!(l.data, vec![10, 11, 20, 21]);
        assert_eq!(r.data, vec![30, 31, 40, 41]);
    }

    #[test]
    fn odd_width_side_by_side_frame_is_refused() {
        let sbs = encode_gray8(3, 1, &[1, 2, 3]).expect("encode");
        let err = split_side_by_side(&sbs).expect_err("odd width");
        assert!(err.contains("3 px wide"), "{err}");
    }

    #[test]
    fn raw_rows_split_into_halves_and_a_short_buffer_is_refused() {
        let (l, r) = split_halves(&[1, 2, 3, 4, 5, 6, 7, 8], 4, 2, 1).expect("split");
        assert_eq!((l, r), (vec![1, 2, 5, 6], vec![3, 4, 7, 8]));
        let err = split_halves(&[1, 2, 3], 4, 1, 1).expect_err("short");
        assert!(err.contains("has 3 bytes, expected 4"), "{err}");
    }

    #[test]
    fn only_16_bit_grey_passes_as_depth() {
        let gray8 = encode_gray8(2, 2, &[0; 4]).expect("encode");
        let err = check_gray16(&gray8).expect_err("8-bit");
        assert!(err.contains("8-bit grey"), "{err}");
        let mut gray16 = Vec::new();
        let mut encoder = png::Encoder::new(&mut gray16, 2, 1);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Sixteen);
        let mut writer = encoder.write_header().expect("header");
        writer.write_image_data(&[0, 1, 2, 3]).expect("data");
        writer.finish().expect("finish");
        assert_eq!(check_gray16(&gray16), Ok(()));
        let rgb = encode8(1, 1, png::ColorType::Rgb, &[1, 2, 3]).expect("encode");
        assert!(check_gray16(&rgb).expect_err("rgb").contains("8-bit RGB"));
    }

    #[test]
    fn bytes_that_are_not_png_have_no_size() {
        assert!(png_size(b"GIF89a...................").is_err());
        assert!(png_size(&[]).is_err());
    }
}
