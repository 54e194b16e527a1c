//! Census transform (Zabih & Woodfill 1994): each pixel becomes a bit string, one bit per neighbour
//! in a `block x block` window, set when the neighbour is darker than the centre. The matching cost
//! of two pixels is the Hamming distance of their strings (popcount of the xor), which depends only
//! on the order of grey values and so survives gain and offset differences between the cameras.
//!
//! The image is padded by replicating its border, so every pixel has a full window and the inner
//! loop runs over x with no clamping (the compiler vectorises it).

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
    codes.par_chunks_mut(width).enumerate().for_each(|(y, out)| {
        let centre = &padded[(y + r) * padded_width + r..][..width];
        for dy in 0..=2 * r {
            let line = &padded[(y + dy) * padded_width..][..padded_width];
            for dx in 0..=2 * r {
                if dy == r && dx == r {
                    continue;
                }
                let neighbour = &line[dx..dx + width];
                for ((code, &n), &c) in out.iter_mut().zip(neighbour).zip(centre) {
                    *code = (*code << 1) | u64::from(n < c);
                }
            }
        }
    });
    CensusImage { width, height, codes }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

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
    }
}
