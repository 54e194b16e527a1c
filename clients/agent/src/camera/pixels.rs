//! Raw camera buffers to 8-bit grey (luma): GREY rows are copied, YUYV (Y0 U Y1 V for every two
//! pixels, 4:2:2) keeps its luma bytes, the even bytes of each row. Rows may be padded to
//! `stride_bytes`; the padding is dropped. Chroma is discarded because the planner uses grey images.

use crate::config::PixelFormat;

/// The `width_px` x `height_px` luma image in a raw buffer of `format`, rows `stride_bytes` apart
/// (0 means packed). Errors say how many bytes were expected and found.
pub fn luma_from_raw(
    format: PixelFormat,
    width_px: u32,
    height_px: u32,
    stride_bytes: u32,
    data: &[u8],
) -> Result<Vec<u8>, String> {
    let (width, height) = (width_px as usize, height_px as usize);
    let row_bytes = width * format.bytes_per_pixel();
    let stride = if stride_bytes == 0 {
        row_bytes
    } else {
        stride_bytes as usize
    };
    if width == 0 || height == 0 {
        return Err(format!("{width_px} x {height_px} px frame is empty"));
    }
    if format == PixelFormat::Yuyv && !width.is_multiple_of(2) {
        return Err(format!("YUYV frame is {width_px} px wide; it must be even"));
    }
    if stride < row_bytes {
        return Err(format!(
            "stride {stride} bytes is shorter than a {width_px} px {format:?} row ({row_bytes} bytes)"
        ));
    }
    // The last row needs no padding after it.
    let needed = stride * (height - 1) + row_bytes;
    if data.len() < needed {
        return Err(format!(
            "{format:?} buffer of {width_px} x {height_px} px (stride {stride}) has {} bytes, needs {needed}",
            data.len()
        ));
    }
    let mut luma = Vec::with_capacity(width * height);
    for row_index in 0..height {
        let row = &data[row_index * stride..row_index * stride + row_bytes];
        match format {
            PixelFormat::Grey => luma.extend_from_slice(row),
            PixelFormat::Yuyv => luma.extend(row.iter().step_by(2).copied()),
        }
    }
    Ok(luma)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn yuyv_keeps_exactly_the_luma_bytes_of_each_pixel() {
        // 4 x 2 px: per row two macropixels Y0 U Y1 V; chroma values 128/200 must not leak.
        let data = [
            10, 128, 20, 200, 30, 128, 40, 200, // row 0
            50, 128, 60, 200, 70, 128, 80, 200, // row 1
        ];
        let luma = luma_from_raw(PixelFormat::Yuyv, 4, 2, 0, &data).expect("convert");
        assert_eq!(luma, vec![10, 20, 30, 40, 50, 60, 70, 80]);
    }

    #[test]
    fn padded_rows_lose_their_padding() {
        // GREY 3 x 2 px with a 5-byte stride; the last row comes without padding.
        let grey = luma_from_raw(PixelFormat::Grey, 3, 2, 5, &[1, 2, 3, 99, 99, 4, 5, 6]).expect("grey");
        assert_eq!(grey, vec![1, 2, 3, 4, 5, 6]);
        // YUYV 2 x 2 px with a 6-byte stride.
        let yuyv =
            luma_from_raw(PixelFormat::Yuyv, 2, 2, 6, &[7, 0, 8, 0, 99, 99, 9, 0, 10, 0]).expect("yuyv");
        assert_eq!(yuyv, vec![7, 8, 9, 10]);
    }

    #[test]
    fn short_buffer_odd_yuyv_width_and_narrow_stride_are_refused() {
        let err = luma_from_raw(PixelFormat::Yuyv, 4, 2, 0, &[0; 15]).expect_err("short");
        assert!(err.contains("has 15 bytes, needs 16"), "{err}");
        let err = luma_from_raw(PixelFormat::Yuyv, 3, 1, 0, &[0; 6]).expect_err("odd");
        assert!(err.contains("must be even"), "{err}");
        let err = luma_from_raw(PixelFormat::Grey, 4, 1, 3, &[0; 4]).expect_err("stride");
        assert!(err.contains("stride 3 bytes"), "{err}");
        assert!(luma_from_raw(PixelFormat::Grey, 0, 1, 0, &[]).is_err());
    }

    proptest! {
        #[test]
        fn converted_frames_have_one_byte_per_pixel_and_copy_grey_exactly(
            half_width in 1u32..8, height in 1u32..6, pad in 0u32..4, seed in any::<u8>()
        ) {
            let width = half_width * 2;
            let stride = width * 2 + pad;
            let data: Vec<u8> = (0..stride * height).map(|i| (i as u8).wrapping_mul(31) ^ seed).collect();
            let luma = luma_from_raw(PixelFormat::Yuyv, width, height, stride, &data).expect("yuyv");
            prop_assert_eq!(luma.len(), (width * height) as usize);
            for (k, &y) in luma.iter().enumerate() {
                let (i, j) = (k as u32 % width, k as u32 / width);
                prop_assert_eq!(y, data[(j * stride + 2 * i) as usize]);
            }
            let grey = luma_from_raw(PixelFormat::Grey, width, height, stride, &data).expect("grey");
            for (k, &g) in grey.iter().enumerate() {
                let (i, j) = (k as u32 % width, k as u32 / width);
                prop_assert_eq!(g, data[(j * stride + i) as usize]);
            }
        }
    }
}
