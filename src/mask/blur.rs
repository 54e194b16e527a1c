//! Gaussian low-pass (paper, visual information phase): a separable convolution with a sampled,
//! normalised Gaussian, clamp-to-edge borders.
//!
//! G(k) = exp(-k^2 / (2 sigma^2)) / sum_{j=-r..r} exp(-j^2 / (2 sigma^2)) for k in [-r, r], with
//! radius r = ceil(3 sigma); the 2-D kernel is G(i) G(j), applied as a horizontal pass and then a
//! vertical one. Pixels beyond the image read as the nearest edge pixel, so a constant image stays
//! constant and no intensity leaks in from outside.
//!
//! Kept over imageproc 0.27's `gaussian_blur_f32`, which is 10x slower at 640x480 and 1280x960
//! and answers 1 grey lower on average (its kernel stops at 2 sigma and each pass truncates to u8).
//!
//! Speed: both passes walk along rows with the symmetric taps folded,
//! `acc[x] += G(k) (row[x - k] + row[x + k])`, one tap at a time over a whole row, which the
//! compiler vectorises. The horizontally filtered rows live in a ring of 2r + 1 rows rather than
//! a second image, so the working set stays in cache and the extra memory is O(r width). Cost:
//! r + 1 multiply-adds per pixel and pass, linear in the pixel count.
//!
//! Arithmetic: 16-bit fixed point, which runs 8 pixels per SSE2 instruction where f32 runs 4.
//! Taps are W(k) = round(G(k) 2^16) with the centre W(0) = 2^16 - 2 sum W(k), so the weights sum
//! to exactly 2^16; values are grey * 2^7 (Q8.7), a pair `row[x - k] + row[x + k]` fits in 16
//! bits, and each tap is one high-half multiply floor(pair W(k) / 2^16). The r + 1 truncations of
//! a pass lose less than r + 1 units of 2^-7 grey; adding half of that back centres the error, so
//! a pixel is within (r + 2) / 128 grey of the exact convolution before the final rounding, and a
//! constant image comes back exactly while that bound is below half a grey level. Beyond
//! [`FIXED_POINT_MAX_RADIUS`] (sigma above 16) the same passes run in f32 instead.

use image::GrayImage;

/// Largest kernel radius run in fixed point; (r + 2) / 128 stays well below half a grey level.
pub const FIXED_POINT_MAX_RADIUS: usize = 48;

/// Fraction bits of the fixed-point grey values (Q8.7: 255 * 2^7 * 2 fits in 16 bits).
const GREY_SHIFT: u32 = 7;

/// The right half of the normalised kernel: `half[k]` = G(k) for k = 0..=r (G is symmetric).
/// Empty when `sigma_px` is not positive (no blur).
pub fn gaussian_half_kernel(sigma_px: f64) -> Vec<f32> {
    gaussian_half_kernel_f64(sigma_px)
        .iter()
        .map(|&v| v as f32)
        .collect()
}

fn gaussian_half_kernel_f64(sigma_px: f64) -> Vec<f64> {
    if !(sigma_px > 0.0 && sigma_px.is_finite()) {
        return Vec::new();
    }
    let radius = (3.0 * sigma_px).ceil() as usize;
    let two_sigma_sq = 2.0 * sigma_px * sigma_px;
    let raw: Vec<f64> = (0..=radius)
        .map(|k| (-((k * k) as f64) / two_sigma_sq).exp())
        .collect();
    // The full kernel counts every off-centre tap twice.
    let total = raw[0] + 2.0 * raw[1..].iter().sum::<f64>();
    raw.iter().map(|&v| v / total).collect()
}

/// The fixed-point half kernel (see the module doc), or `None` when the radius is above
/// [`FIXED_POINT_MAX_RADIUS`] or the centre tap would not fit in 16 bits (sigma so small that
/// the rounded kernel is the identity).
fn fixed_point_half_kernel(sigma_px: f64) -> Option<Vec<u16>> {
    let half = gaussian_half_kernel_f64(sigma_px);
    if half.len() < 2 || half.len() - 1 > FIXED_POINT_MAX_RADIUS {
        return None;
    }
    let taps: Vec<u32> = half[1..].iter().map(|&g| (g * 65536.0).round() as u32).collect();
    let centre = 65536u32.checked_sub(2 * taps.iter().sum::<u32>())?;
    std::iter::once(centre)
        .chain(taps)
        .map(|w| u16::try_from(w).ok())
        .collect()
}

/// Gaussian low-pass of standard deviation `sigma_px` (0 or less: an unchanged copy).
pub fn gaussian_blur(gray: &GrayImage, sigma_px: f64) -> GrayImage {
    let (width, height) = gray.dimensions();
    let w = width as usize;
    if width == 0 || height == 0 {
        return gray.clone();
    }
    let mut out = vec![0u8; w * height as usize];
    if let Some(fixed) = fixed_point_half_kernel(sigma_px) {
        let round = 1u16 << (GREY_SHIFT - 1);
        blur_rows_fixed(gray, &fixed, |y, row| {
            for (o, &v) in out[y * w..(y + 1) * w].iter_mut().zip(row) {
                *o = ((v + round) >> GREY_SHIFT).min(255) as u8;
            }
        });
    } else {
        let half = gaussian_half_kernel(sigma_px);
        if half.len() < 2 {
            return gray.clone();
        }
        blur_rows_f32(gray, &half, |y, row| {
            for (o, &v) in out[y * w..(y + 1) * w].iter_mut().zip(row) {
                // Saturating float-to-int conversion: values are in [0, 255] up to rounding error.
                *o = (v + 0.5) as u8;
            }
        });
    }
    GrayImage::from_raw(width, height, out).unwrap_or_else(|| gray.clone())
}

/// The value type of one implementation of the passes.
trait Arithmetic: Copy + Default {
    type Weight: Copy;
    /// The fixed offset added to every accumulator (the truncation compensation).
    fn bias(taps: usize) -> Self;
    fn from_grey(v: u8) -> Self;
    /// `acc + w (a + b)`.
    fn tap(acc: Self, a: Self, b: Self, w: Self::Weight) -> Self;
    /// `acc + w c`.
    fn centre(acc: Self, c: Self, w: Self::Weight) -> Self;
}

impl Arithmetic for u16 {
    type Weight = u16;
    fn bias(taps: usize) -> Self {
        (taps / 2) as u16
    }
    fn from_grey(v: u8) -> Self {
        (v as u16) << GREY_SHIFT
    }
    #[inline(always)]
    fn tap(acc: Self, a: Self, b: Self, w: u16) -> Self {
        // a + b <= 2 (255 * 2^7 + bias) < 2^16, and the accumulator stays below 2^15 + bias.
        acc + (((a + b) as u32 * w as u32) >> 16) as u16
    }
    #[inline(always)]
    fn centre(acc: Self, c: Self, w: u16) -> Self {
        acc + ((c as u32 * w as u32) >> 16) as u16
    }
}

impl Arithmetic for f32 {
    type Weight = f32;
    fn bias(_taps: usize) -> Self {
        0.0
    }
    fn from_grey(v: u8) -> Self {
        v as f32
    }
    #[inline(always)]
    fn tap(acc: Self, a: Self, b: Self, w: f32) -> Self {
        acc + w * (a + b)
    }
    #[inline(always)]
    fn centre(acc: Self, c: Self, w: f32) -> Self {
        acc + w * c
    }
}

/// The separable blur in fixed point; `sink(y, row)` receives each output row in Q8.7.
pub(crate) fn blur_rows_fixed(gray: &GrayImage, half: &[u16], sink: impl FnMut(usize, &[u16])) {
    blur_rows(gray, half, sink);
}

/// The separable blur in f32; `sink(y, row)` receives each output row, unrounded.
pub(crate) fn blur_rows_f32(gray: &GrayImage, half: &[f32], sink: impl FnMut(usize, &[f32])) {
    blur_rows(gray, half, sink);
}

/// Run the separable blur with kernel `half` and hand each finished output row to `sink(y, row)`,
/// in order of y. Does nothing for an empty kernel or image.
fn blur_rows<T: Arithmetic>(gray: &GrayImage, half: &[T::Weight], mut sink: impl FnMut(usize, &[T])) {
    let (w, h) = (gray.width() as usize, gray.height() as usize);
    let Some((&centre_weight, taps)) = half.split_first() else {
        return;
    };
    if w == 0 || h == 0 {
        return;
    }
    let r = taps.len();
    let bias = T::bias(r + 1);
    let src = gray.as_raw();
    // Rows y - r ..= y + r (clamped) are needed for output row y: at most min(2r + 1, h) distinct
    // consecutive source rows, so slot `s % ring_rows` never collides while a row is still needed.
    let ring_rows = (2 * r + 1).min(h);
    let mut ring = vec![T::default(); ring_rows * w];
    let mut padded = vec![T::default(); w + 2 * r];
    let mut acc = vec![T::default(); w];
    let mut next_source_row = 0usize;
    for y in 0..h {
        while next_source_row <= (y + r).min(h - 1) {
            let row = &src[next_source_row * w..(next_source_row + 1) * w];
            let (first, last) = (T::from_grey(row[0]), T::from_grey(row[w - 1]));
            padded[..r].fill(first);
            for (p, &v) in padded[r..r + w].iter_mut().zip(row) {
                *p = T::from_grey(v);
            }
            padded[r + w..].fill(last);
            let slot = next_source_row % ring_rows;
            let out = &mut ring[slot * w..(slot + 1) * w];
            for (o, &c) in out.iter_mut().zip(&padded[r..r + w]) {
                *o = T::centre(bias, c, centre_weight);
            }
            for (k, &wk) in (1..=r).zip(taps) {
                let left = &padded[r - k..r - k + w];
                let right = &padded[r + k..r + k + w];
                for ((o, &a), &b) in out.iter_mut().zip(left).zip(right) {
                    *o = T::tap(*o, a, b, wk);
                }
            }
            next_source_row += 1;
        }
        let row_of = |s: usize| {
            let slot = s % ring_rows;
            &ring[slot * w..(slot + 1) * w]
        };
        for (a, &c) in acc.iter_mut().zip(row_of(y)) {
            *a = T::centre(bias, c, centre_weight);
        }
        for (k, &wk) in (1..=r).zip(taps) {
            let up = row_of(y.saturating_sub(k));
            let down = row_of((y + k).min(h - 1));
            for ((a, &u), &d) in acc.iter_mut().zip(up).zip(down) {
                *a = T::tap(*a, u, d, wk);
            }
        }
        sink(y, &acc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blur_f32(gray: &GrayImage, sigma_px: f64) -> Vec<f32> {
        let half = gaussian_half_kernel(sigma_px);
        let mut out = Vec::new();
        blur_rows_f32(gray, &half, |_, row| out.extend_from_slice(row));
        out
    }

    /// The fixed-point passes' output, in grey levels (Q8.7 / 128).
    fn blur_fixed(gray: &GrayImage, sigma_px: f64) -> Vec<f64> {
        let half = fixed_point_half_kernel(sigma_px).unwrap();
        let mut out = Vec::new();
        blur_rows_fixed(gray, &half, |_, row| {
            out.extend(row.iter().map(|&v| v as f64 / 128.0))
        });
        out
    }

    /// The exact 2-D convolution with clamped borders, in f64.
    fn reference(gray: &GrayImage, sigma_px: f64) -> Vec<f64> {
        let half = gaussian_half_kernel_f64(sigma_px);
        let (w, h) = gray.dimensions();
        let r = half.len() as i64 - 1;
        let clamp = |v: i64, n: u32| v.clamp(0, n as i64 - 1) as u32;
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let mut sum = 0f64;
                for j in -r..=r {
                    for i in -r..=r {
                        let weight = half[i.unsigned_abs() as usize] * half[j.unsigned_abs() as usize];
                        let p = gray.get_pixel(clamp(x as i64 + i, w), clamp(y as i64 + j, h)).0[0];
                        sum += weight * p as f64;
                    }
                }
                out.push(sum);
            }
        }
        out
    }

    #[test]
    fn the_kernel_has_radius_three_sigma_sums_to_one_and_decreases() {
        for sigma in [0.3, 1.0, 1.4, 2.5, 50.0] {
            let half = gaussian_half_kernel(sigma);
            assert_eq!(half.len(), (3.0 * sigma).ceil() as usize + 1, "sigma {sigma}");
            let total: f64 = half[0] as f64 + 2.0 * half[1..].iter().map(|&v| v as f64).sum::<f64>();
            assert!(
                (total - 1.0).abs() < 1e-5,
                "sigma {sigma}: sum {total} (tolerance 1e-5)"
            );
            assert!(half.windows(2).all(|p| p[0] >= p[1]), "sigma {sigma}");
        }
        assert!(gaussian_half_kernel(0.0).is_empty());
        assert!(gaussian_half_kernel(f64::NAN).is_empty());
    }

    #[test]
    fn a_constant_image_stays_exactly_constant_at_every_sigma() {
        for (w, h) in [(1, 1), (7, 3), (40, 25)] {
            for sigma in [0.5, 1.4, 4.0, 50.0] {
                let gray = GrayImage::from_pixel(w, h, image::Luma([173]));
                let out = gaussian_blur(&gray, sigma);
                assert!(out.pixels().all(|p| p.0[0] == 173), "{w}x{h} sigma {sigma}");
            }
        }
    }

    #[test]
    fn an_impulse_keeps_its_sum_and_spreads_as_the_kernel() {
        let mut gray = GrayImage::new(41, 41);
        gray.put_pixel(20, 20, image::Luma([255]));
        let sigma = 1.4;
        let out = blur_f32(&gray, sigma);
        let total: f64 = out.iter().map(|&v| v as f64).sum();
        assert!(
            (total - 255.0).abs() < 255.0 * 1e-5,
            "sum {total}, expected 255 (relative tolerance 1e-5)"
        );
        // The 2-D kernel is separable: the value at (20 + i, 20 + j) is 255 G(i) G(j).
        let half = gaussian_half_kernel(sigma);
        for (i, j) in [(0usize, 0usize), (1, 0), (2, 3), (4, 4)] {
            let expected = 255.0 * half[i] * half[j];
            let got = out[(20 + j) * 41 + 20 + i];
            assert!(
                (got - expected).abs() < 1e-4,
                "({i}, {j}): {got} vs {expected} (tolerance 1e-4)"
            );
        }
        // Through the fixed-point path and rounded to u8, each pixel is off by at most
        // 0.5 + (r + 2) / 128 grey, and pixels off the support round to 0.
        let rounded: i64 = gaussian_blur(&gray, sigma).pixels().map(|p| p.0[0] as i64).sum();
        let support = out.iter().filter(|&&v| v > 1e-3).count() as f64;
        let bound = (0.5 + 7.0 / 128.0) * support;
        assert!(
            (rounded as f64 - 255.0).abs() <= bound,
            "rounded sum {rounded}, expected 255 within {bound} ({support} px of support)"
        );
    }

    #[test]
    fn both_arithmetics_match_a_direct_two_dimensional_convolution() {
        // Widths around the vectoriser's block sizes exercise full and remainder paths.
        for (w, h, sigma) in [
            (13u32, 9u32, 1.4),
            (8, 5, 0.7),
            (17, 3, 2.0),
            (1, 6, 1.0),
            (40, 30, 5.0),
        ] {
            let gray = GrayImage::from_fn(w, h, |x, y| image::Luma([((x * 37 + y * 91) % 256) as u8]));
            let exact = reference(&gray, sigma);
            let r = gaussian_half_kernel(sigma).len() - 1;
            let fixed_bound = (r + 2) as f64 / 128.0;
            for (i, ((&f, &q), &e)) in blur_f32(&gray, sigma)
                .iter()
                .zip(&blur_fixed(&gray, sigma))
                .zip(&exact)
                .enumerate()
            {
                assert!(
                    (f as f64 - e).abs() < 1e-3,
                    "{w}x{h} sigma {sigma} px {i}: f32 {f} vs {e} (tolerance 1e-3)"
                );
                assert!(
                    (q - e).abs() <= fixed_bound,
                    "{w}x{h} sigma {sigma} px {i}: fixed {q} vs {e} (tolerance (r + 2) / 128 = {fixed_bound})"
                );
            }
        }
    }

    #[test]
    fn every_constant_grey_survives_the_fixed_point_passes_exactly() {
        for sigma in [0.4, 0.8, 1.0, 1.4, 2.0, 3.3, 7.0, 12.5, 16.0] {
            assert!(
                fixed_point_half_kernel(sigma).is_some(),
                "sigma {sigma} runs in fixed point"
            );
            for c in 0..=255u8 {
                let gray = GrayImage::from_pixel(5, 4, image::Luma([c]));
                let out = gaussian_blur(&gray, sigma);
                assert!(out.pixels().all(|p| p.0[0] == c), "sigma {sigma} grey {c}");
            }
        }
        assert!(fixed_point_half_kernel(16.4).is_none(), "radius 50 runs in f32");
        assert!(
            fixed_point_half_kernel(0.1).is_none(),
            "the rounded kernel is the identity"
        );
    }

    #[test]
    fn clamped_borders_treat_the_outside_as_the_edge_pixel() {
        // A left-half-dark step: far from the step nothing changes, even at the image border.
        let gray = GrayImage::from_fn(30, 5, |x, _| image::Luma([if x < 15 { 20 } else { 220 }]));
        let out = gaussian_blur(&gray, 1.4);
        for y in 0..5 {
            assert_eq!(out.get_pixel(0, y).0[0], 20);
            assert_eq!(out.get_pixel(29, y).0[0], 220);
            assert_eq!(out.get_pixel(14, y).0[0], out.get_pixel(14, 0).0[0], "rows agree");
        }
        let mid = out.get_pixel(14, 2).0[0];
        assert!(mid > 20 && mid < 120, "the step is smoothed: {mid}");
    }

    #[test]
    fn zero_sigma_is_the_identity() {
        let gray = GrayImage::from_fn(9, 4, |x, y| image::Luma([(x * 29 + y * 7) as u8]));
        assert_eq!(gaussian_blur(&gray, 0.0), gray);
    }

    #[test]
    fn a_kernel_wider_than_the_image_is_fine() {
        let gray = GrayImage::from_fn(3, 2, |x, _| image::Luma([if x == 0 { 0 } else { 90 }]));
        let out = gaussian_blur(&gray, 50.0);
        assert_eq!(out.dimensions(), (3, 2));
        let values: Vec<u8> = out.pixels().map(|p| p.0[0]).collect();
        assert!(values.iter().all(|&v| v > 0 && v <= 90), "{values:?}");
    }
}
