//! Census transform (Zabih & Woodfill 1994): each pixel becomes a bit string, one bit per neighbour
//! in a `block x block` window, set when the neighbour is darker than the centre. The matching cost
//! of two pixels is the Hamming distance of their strings (popcount of the xor), which depends only
//! on the order of grey values and so survives gain and offset differences between the cameras.
//!
//! The image is padded by replicating its border, so every pixel has a full window and the inner
//! loops run over x with no clamping. A window has `block^2 - 1` neighbours, a multiple of 8 for
//! every odd block, so the code is built a byte at a time: eight comparisons over a row in 8-bit
//! lanes (32 per AVX2 vector), then one shift-or of the byte into the 64-bit codes.

use super::simd::{Isa, dispatch};
use image::GrayImage;
use rayon::prelude::*;

/// Largest supported window side: 7 x 7 - 1 = 48 bits fit a `u64`.
pub const MAX_CENSUS_BLOCK: u32 = 7;

/// The census codes of a grey image, row-major, one `u64` per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct CensusImage {
    pub width: usize,
    pub height: usize,
    pub codes: Vec<u64>,
}

impl CensusImage {
    pub fn row(&self, y: usize) -> &[u64] {
        &self.codes[y * self.width..(y + 1) * self.width]
    }
}

/// Bits per code for a `block x block` window (the centre compares with itself, so it is left out).
pub fn census_bits(block: u32) -> u32 {
    block * block - 1
}

/// The census transform of `gray` with an odd `block` in `3..=MAX_CENSUS_BLOCK`.
pub fn census_transform(gray: &GrayImage, block: u32) -> CensusImage {
    census_transform_with(Isa::detect(), gray, block)
}

/// [`census_transform`] with the given kernels (the tests compare the portable ones with AVX2).
pub(super) fn census_transform_with(isa: Isa, gray: &GrayImage, block: u32) -> CensusImage {
    let (width, height) = (gray.width() as usize, gray.height() as usize);
    let r = (block.clamp(3, MAX_CENSUS_BLOCK) / 2) as usize;
    let padded_width = width + 2 * r;
    let raw = gray.as_raw();
    // Replicate the border: padded(x, y) = gray(clamp(x - r), clamp(y - r)).
    let mut padded = vec![0u8; padded_width * (height + 2 * r)];
    for (py, row) in padded.chunks_exact_mut(padded_width).enumerate() {
        let y = py.saturating_sub(r).min(height.saturating_sub(1));
        let src = &raw[y * width..(y + 1) * width];
        for (px, out) in row.iter_mut().enumerate() {
            *out = src[px.saturating_sub(r).min(width - 1)];
        }
    }
    let mut codes = vec![0u64; width * height];
    if width == 0 {
        return CensusImage { width, height, codes };
    }
    let side = 2 * r + 1;
    // The window offsets in raster order without the centre: bit 47 (for 7 x 7) is the first.
    let offsets: Vec<(usize, usize)> = (0..side)
        .flat_map(|dy| (0..side).map(move |dx| (dy, dx)))
        .filter(|&o| o != (r, r))
        .collect();
    codes.par_chunks_mut(width).enumerate().for_each(|(y, out)| {
        let rows = Rows {
            padded: &padded,
            padded_width,
            width,
            y,
            r,
        };
        let mut byte = vec![0u8; width];
        dispatch!(isa, census_row(&rows, &offsets, &mut byte, out))
    });
    CensusImage { width, height, codes }
}

/// The padded image around one output row.
struct Rows<'a> {
    padded: &'a [u8],
    padded_width: usize,
    width: usize,
    y: usize,
    r: usize,
}

impl Rows<'_> {
    /// The `width` padded pixels at window offset (dy, dx) of the output row.
    #[inline(always)]
    fn at(&self, (dy, dx): (usize, usize)) -> &[u8] {
        &self.padded[(self.y + dy) * self.padded_width + dx..][..self.width]
    }
}

/// The codes of one row; `byte` is scratch of the row's width.
#[inline(always)]
fn census_row(rows: &Rows<'_>, offsets: &[(usize, usize)], byte: &mut [u8], out: &mut [u64]) {
    let centre = rows.at((rows.r, rows.r));
    for group in offsets.chunks_exact(8) {
        let n = [0, 1, 2, 3, 4, 5, 6, 7].map(|k| rows.at(group[k]));
        for (x, (b, &c)) in byte.iter_mut().zip(centre).enumerate() {
            let mut v = 0u8;
            for nk in &n {
                v = (v << 1) | u8::from(nk[x] < c);
            }
            *b = v;
        }
        for (code, &b) in out.iter_mut().zip(byte.iter()) {
            *code = (*code << 8) | u64::from(b);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Rows;

    #[target_feature(enable = "avx2,popcnt")]
    pub(super) fn census_row(rows: &Rows<'_>, offsets: &[(usize, usize)], byte: &mut [u8], out: &mut [u64]) {
        super::census_row(rows, offsets, byte, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn bits_follow_the_window_in_raster_order_first_neighbour_highest() {
        // 3 x 3: neighbours (0,0) (1,0) (2,0) (0,1) (2,1) (0,2) (1,2) (2,2) give bits 7 .. 0.
        let mut g = GrayImage::from_pixel(3, 3, image::Luma([100]));
        g.put_pixel(0, 0, image::Luma([10]));
        g.put_pixel(2, 2, image::Luma([10]));
        assert_eq!(census_transform(&g, 3).codes[4], 0b1000_0001);
    }

    #[test]
    fn a_pixel_brighter_than_all_neighbours_has_every_bit_set() {
        let mut g = GrayImage::new(5, 5);
        g.put_pixel(2, 2, image::Luma([200]));
        let c = census_transform(&g, 5);
        assert_eq!(c.codes[2 * 5 + 2], (1u64 << 24) - 1);
        assert_eq!(c.codes[2 * 5 + 2].count_ones(), census_bits(5));
    }

    proptest! {
        #[test]
        fn census_codes_are_invariant_under_a_brightness_offset(
            pixels in proptest::collection::vec(0u8..=200, 7 * 6),
            offset in 0u8..=55,
            block in prop::sample::select(vec![3u32, 5, 7]),
        ) {
            let a = GrayImage::from_raw(7, 6, pixels.clone()).unwrap();
            let b = GrayImage::from_raw(7, 6, pixels.iter().map(|p| p + offset).collect()).unwrap();
            prop_assert_eq!(census_transform(&a, block), census_transform(&b, block));
        }

        #[test]
        fn portable_and_detected_kernels_give_the_same_codes(
            pixels in proptest::collection::vec(any::<u8>(), 37 * 5),
            block in prop::sample::select(vec![3u32, 5, 7]),
        ) {
            let g = GrayImage::from_raw(37, 5, pixels).unwrap();
            prop_assert_eq!(
                census_transform_with(Isa::Portable, &g, block),
                census_transform_with(Isa::detect(), &g, block)
            );
        }
    }
}
