//! Canny edges and the region they enclose (paper, visual information phase: Sobel high-pass, Canny).
//!
//! Edges: Sobel gradients gx = [-1 0 1; -2 0 2; -1 0 1] * I and gy = its transpose on the blurred
//! image (clamp-to-edge), magnitude |g| = sqrt(gx^2 + gy^2); non-maximum suppression keeps a pixel
//! whose magnitude is >= its forward and > its backward neighbour along the gradient direction
//! quantised to 0, 45, 90 or 135 degrees (the asymmetry keeps one pixel of a two-pixel ridge);
//! hysteresis keeps the weak maxima 8-connected to a strong one.
//!
//! Automatic thresholds: the high threshold is Otsu's split of the histogram of the surviving
//! maxima's magnitudes (strong = above the split), which separates an object's outline from texture
//! and noise maxima without a tuned constant; it is never below `min_high_magnitude`, the response
//! a step of the minimum contrast produces after the blur ([`step_edge_magnitude`]), so noise on a
//! flat image makes no edges. The low threshold is half the high one.
//!
//! Region: the edges are dilated by one pixel (a 3 x 3 square), closing gaps of up to two pixels,
//! into a band. The 4-connected regions of the rest are labelled by flood fill from the image
//! border: regions never reached from the border are enclosed by edges and are object. Of the
//! regions that touch the border, the one holding the most border pixels is background, and each
//! other one is object only if `border_region_is_object(mean grey)` says so (the caller passes the
//! Otsu level and polarity), so an object cut by the image or ROI edge still forms a region.
//! The dilation is then undone without growing the object: a band pixel within two pixels
//! (Chebyshev) of background is object only if its grey is on the object side of the midpoint
//! between the object's and the background's mean grey; deeper band pixels (edges inside the
//! object) are object. On a blurred step that midpoint crosses at the true edge, so the outline
//! is not biased by the pixel non-maximum suppression happened to keep.
//!
//! Kept over imageproc 0.27's `edges::canny` (13x slower at 640x480, 20x at 1280x960; its blur is
//! fixed at sigma 1.4, its thresholds are fixed numbers, the image's outer ring is never an edge and
//! its hysteresis follows six of the eight neighbours) and `morphology::dilate` (the same band,
//! 22x slower at 640x480, 37x at 1280x960).

use super::Mask;
use super::component::{Connectivity, find_byte, flood_fill, for_each_border_pixel};
use image::GrayImage;

/// Thin edges from Canny's method, with the thresholds that were chosen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EdgeMap {
    pub width: usize,
    pub height: usize,
    /// Row-major, 1 = edge pixel.
    pub edges: Vec<u8>,
    /// Weak maxima have a magnitude >= this (Sobel units, rounded).
    pub low_threshold: u16,
    /// Strong maxima have a magnitude >= this.
    pub high_threshold: u16,
    pub edge_px: u64,
}

/// Largest Sobel magnitude: sqrt(2) * 4 * 255, rounded up.
const MAX_MAGNITUDE: usize = 1443;

/// Peak Sobel magnitude of a straight step of `contrast_grey` after the blur whose half kernel is
/// `half_kernel` (empty: no blur): 4 C (G(0) + G(1)), the [1 2 1] smoothing times the central
/// difference across the two middle taps.
pub fn step_edge_magnitude(half_kernel: &[f32], contrast_grey: f64) -> f64 {
    let centre = half_kernel.first().map_or(1.0, |&v| v as f64);
    let next = half_kernel.get(1).map_or(0.0, |&v| v as f64);
    4.0 * contrast_grey * (centre + next)
}

/// Canny edges of an (already blurred) grey image.
pub fn canny_edges(blurred: &GrayImage, min_high_magnitude: f64) -> EdgeMap {
    let (w, h) = (blurred.width() as usize, blurred.height() as usize);
    let mut out = EdgeMap {
        width: w,
        height: h,
        edges: Vec::new(),
        low_threshold: 0,
        high_threshold: 0,
        edge_px: 0,
    };
    if w == 0 || h == 0 {
        return out;
    }
    let maxima = suppressed_magnitudes(blurred);
    let mut histogram = vec![0u64; MAX_MAGNITUDE + 1];
    add_nonzero_to_histogram(&maxima, &mut histogram);
    let floor = min_high_magnitude.max(1.0).ceil().min(u16::MAX as f64) as u16;
    let from_histogram = match super::otsu::otsu_split(&histogram) {
        Some(split) => split.level as u16 + 1,
        // Zero or one occupied magnitude: every maximum is as strong as any.
        None => histogram.iter().position(|&c| c > 0).unwrap_or(0) as u16,
    };
    let high = from_histogram.max(floor);
    let low = high.div_ceil(2).max(1);
    out.high_threshold = high;
    out.low_threshold = low;
    // Classes: 0 none, 1 weak, 2 strong and not yet grown, 3 kept.
    let mut class: Vec<u8> = maxima
        .iter()
        .map(|&m| u8::from(m >= low) + u8::from(m >= high))
        .collect();
    drop(maxima);
    let mut stack: Vec<u32> = Vec::new();
    let mut from = 0usize;
    while let Some(offset) = find_byte(&class[from..], 2) {
        let start = from + offset;
        from = start + 1;
        class[start] = 3;
        stack.push(start as u32);
        while let Some(i) = stack.pop() {
            let (x, y) = (i as usize % w, i as usize / w);
            for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let j = ny * w + nx;
                    if class[j] == 1 || class[j] == 2 {
                        class[j] = 3;
                        stack.push(j as u32);
                    }
                }
            }
        }
    }
    let mut count = 0u64;
    for block in class.chunks_mut(4096) {
        let mut block_count = 0u32;
        for c in block.iter_mut() {
            *c = u8::from(*c == 3);
            block_count += u32::from(*c);
        }
        count += block_count as u64;
    }
    out.edges = class;
    out.edge_px = count;
    out
}

/// Rounded Sobel magnitudes of the gradient maxima (0 where suppressed), row-major.
fn suppressed_magnitudes(blurred: &GrayImage) -> Vec<u16> {
    let (w, h) = (blurred.width() as usize, blurred.height() as usize);
    let src = blurred.as_raw();
    // Clamp-to-edge rows with a one-pixel frame, so every 3 x 3 window is in bounds: padded row
    // py is image row py - 1, clamped.
    let pw = w + 2;
    let padded_row = |py: usize, dst: &mut [u8]| {
        let sy = py.saturating_sub(1).min(h - 1);
        let row = &src[sy * w..(sy + 1) * w];
        dst[1..=w].copy_from_slice(row);
        dst[0] = row[0];
        dst[w + 1] = row[w - 1];
    };
    let mut window = vec![0u8; 3 * pw];
    // Sobel of image row y from the padded rows y, y + 1 and y + 2 (rebuilt per row: three row
    // copies cost less than a padded copy of the whole image).
    let mut sobel_of = |y: usize, magnitude: &mut [i16], sector: &mut [u8]| {
        for (i, dst) in window.chunks_exact_mut(pw).enumerate() {
            padded_row(y + i, dst);
        }
        let (r0, rest) = window.split_at(pw);
        let (r1, r2) = rest.split_at(pw);
        sobel_row(r0, r1, r2, magnitude, sector);
    };
    // Ring of three rounded-magnitude rows, each with a zero column either side (rows outside
    // the image have magnitude 0), and their gradient directions. Row r lives in slot r % 3;
    // slot 2 stands for row -1 while y = 0 and is still all zeros then. Magnitudes are at most
    // 1443, so i16 holds them and the suppression runs 8 pixels per SSE2 instruction.
    let mut magnitude = vec![0i16; 3 * pw];
    let mut sector = vec![0u8; 3 * w];
    let mut out = vec![0u16; w * h];
    sobel_of(0, &mut magnitude[1..=w], &mut sector[..w]);
    for y in 0..h {
        let next = (y + 1) % 3;
        if y + 1 < h {
            sobel_of(
                y + 1,
                &mut magnitude[next * pw + 1..next * pw + 1 + w],
                &mut sector[next * w..(next + 1) * w],
            );
        } else {
            magnitude[next * pw..(next + 1) * pw].fill(0);
        }
        let ring_row = |slot: usize| &magnitude[slot * pw..(slot + 1) * pw];
        nms_row(
            ring_row((y + 2) % 3),
            ring_row(y % 3),
            ring_row(next),
            &sector[(y % 3) * w..(y % 3 + 1) * w],
            &mut out[y * w..(y + 1) * w],
        );
    }
    out
}

/// Sobel gradient magnitude (rounded) and quantised direction of one row, from the three padded
/// rows around it (each `magnitude.len() + 2` long).
fn sobel_row(r0: &[u8], r1: &[u8], r2: &[u8], magnitude: &mut [i16], sector: &mut [u8]) {
    let w = magnitude.len();
    let (a0, b0, c0) = (&r0[..w], &r0[1..w + 1], &r0[2..w + 2]);
    let (a1, c1) = (&r1[..w], &r1[2..w + 2]);
    let (a2, b2, c2) = (&r2[..w], &r2[1..w + 1], &r2[2..w + 2]);
    let sector = &mut sector[..w];
    for x in 0..w {
        let v = |r: &[u8]| r[x] as f32;
        let gx = (v(c0) - v(a0)) + 2.0 * (v(c1) - v(a1)) + (v(c2) - v(a2));
        let gy = (v(a2) + 2.0 * v(b2) + v(c2)) - (v(a0) + 2.0 * v(b0) + v(c0));
        magnitude[x] = round_small((gx * gx + gy * gy).sqrt()) as i16;
        let (ax, ay) = (gx.abs(), gy.abs());
        // Sectors 0 (horizontal gradient), 1 (down-right), 2 (vertical), 3 (up-right):
        // tan(22.5 deg) ~ 29 / 70 and tan(67.5 deg) ~ 70 / 29; the values are exact in f32.
        sector[x] = if 70.0 * ay <= 29.0 * ax {
            0
        } else if 29.0 * ay >= 70.0 * ax {
            2
        } else if (gx > 0.0) == (gy > 0.0) {
            1
        } else {
            3
        };
    }
}

/// `v` rounded to the nearest integer (ties to even), for 0 <= v < 2^22. Adding 1.5 * 2^23 puts
/// the integer part in the low mantissa bits; unlike `as`, whose saturating conversion the
/// compiler does one pixel at a time, this vectorises.
#[inline(always)]
fn round_small(v: f32) -> i32 {
    const MAGIC: f32 = 12_582_912.0;
    (v + MAGIC).to_bits() as i32 - MAGIC.to_bits() as i32
}

/// Non-maximum suppression of one row: `up`, `mid` and `down` are the magnitude rows y - 1, y and
/// y + 1 with a zero column either side; `dirs` is row y's sectors.
fn nms_row(up: &[i16], mid: &[i16], down: &[i16], dirs: &[u8], out: &mut [u16]) {
    let w = out.len();
    let (ul, uc, ur) = (&up[..w], &up[1..w + 1], &up[2..w + 2]);
    let (ml, mc, mr) = (&mid[..w], &mid[1..w + 1], &mid[2..w + 2]);
    let (dl, dc, dr) = (&down[..w], &down[1..w + 1], &down[2..w + 2]);
    let dirs = &dirs[..w];
    for x in 0..w {
        // All eight neighbours are loaded and blended with all-ones / all-zeros masks: selecting
        // between loads would make the compiler pick an address per pixel, which does not vectorise.
        let s = dirs[x] as i16;
        let is = |k: i16| -i16::from(s == k);
        let (m0, m1, m2, m3) = (is(0), is(1), is(2), is(3));
        let forward = (mr[x] & m0) | (dr[x] & m1) | (dc[x] & m2) | (ur[x] & m3);
        let backward = (ml[x] & m0) | (ul[x] & m1) | (uc[x] & m2) | (dl[x] & m3);
        let m = mc[x];
        // Non-short-circuit `&`: no branch per pixel.
        let keep = (m > 0) & (m >= forward) & (m > backward);
        out[x] = (m & -i16::from(keep)) as u16;
    }
}

/// Add the non-zero entries of `values` to `histogram` (clamped to its last bin), skipping zero
/// blocks quickly: maxima are sparse.
fn add_nonzero_to_histogram(values: &[u16], histogram: &mut [u64]) {
    let last = histogram.len() - 1;
    // Four partial histograms, so that equal neighbours do not wait on each other's increment;
    // zeros are counted too (no branch) and dropped at the end.
    let mut partial = vec![[0u64; 4]; histogram.len()];
    for block in values.chunks(16) {
        if block.iter().fold(0u16, |acc, &v| acc | v) == 0 {
            continue;
        }
        for (i, &v) in block.iter().enumerate() {
            partial[(v as usize).min(last)][i % 4] += 1;
        }
    }
    for (h, p) in histogram.iter_mut().zip(&partial).skip(1) {
        *h += p.iter().sum::<u64>();
    }
}

/// Binary dilation by a (2 radius + 1) square of the pixels where `is_set(src[i])`: the result is
/// 1 where any pixel within Chebyshev distance `radius` is set. Separable (a running OR along
/// rows, then across a ring of 2 radius + 1 of those rows), linear in the pixels.
pub fn dilate_square(src: &[u8], w: usize, h: usize, radius: usize, is_set: impl Fn(u8) -> bool) -> Vec<u8> {
    let mut out = vec![0u8; w * h];
    if w == 0 || h == 0 {
        return out;
    }
    let ring_rows = (2 * radius + 1).min(h);
    let mut ring = vec![0u8; ring_rows * w];
    let mut padded = vec![0u8; w + 2 * radius];
    let mut next_source_row = 0usize;
    for y in 0..h {
        while next_source_row <= (y + radius).min(h - 1) {
            let s = next_source_row;
            for (p, &v) in padded[radius..radius + w]
                .iter_mut()
                .zip(&src[s * w..(s + 1) * w])
            {
                *p = u8::from(is_set(v));
            }
            let dst = &mut ring[(s % ring_rows) * w..(s % ring_rows + 1) * w];
            dst.fill(0);
            for k in 0..=2 * radius {
                for (d, &p) in dst.iter_mut().zip(&padded[k..k + w]) {
                    *d |= p;
                }
            }
            next_source_row += 1;
        }
        let dst = &mut out[y * w..(y + 1) * w];
        for s in y.saturating_sub(radius)..=(y + radius).min(h - 1) {
            for (d, &p) in dst
                .iter_mut()
                .zip(&ring[(s % ring_rows) * w..(s % ring_rows + 1) * w])
            {
                *d |= p;
            }
        }
    }
    out
}

/// The region enclosed by `edges` (see the module doc), as a mask of `blurred`'s size; empty when
/// the edges enclose nothing and no border region is judged object.
pub fn enclosed_region(
    edges: &EdgeMap,
    blurred: &GrayImage,
    border_region_is_object: impl Fn(f64) -> bool,
) -> Mask {
    const FREE: u8 = 0;
    const BAND: u8 = 1;
    const BACKGROUND: u8 = 2;
    const BORDER_OBJECT: u8 = 3;
    let (w, h) = (edges.width, edges.height);
    let mut mask = Mask::new(w as u32, h as u32);
    if w == 0 || h == 0 || blurred.width() as usize != w || blurred.height() as usize != h {
        return mask;
    }
    let grey = blurred.as_raw();
    let mut buf = dilate_square(&edges.edges, w, h, 1, |v| v != 0);

    struct BorderRegion {
        seed: (usize, usize),
        border_px: u64,
        pixels: u64,
        grey_sum: u64,
    }
    let mut seeds = Vec::new();
    for_each_border_pixel(w, h, |x, y| seeds.push((x, y)));
    let mut regions: Vec<BorderRegion> = Vec::new();
    let mut stack = Vec::new();
    for seed in seeds {
        if buf[seed.1 * w + seed.0] != FREE {
            continue;
        }
        let (mut border_px, mut grey_sum) = (0u64, 0u64);
        let pixels = flood_fill(
            &mut buf,
            w,
            h,
            seed,
            FREE,
            BACKGROUND,
            Connectivity::Four,
            &mut stack,
            |y, x0, x1| {
                grey_sum += grey[y * w + x0..=y * w + x1]
                    .iter()
                    .map(|&v| v as u64)
                    .sum::<u64>();
                border_px += if y == 0 || y == h - 1 {
                    (x1 - x0 + 1) as u64
                } else {
                    u64::from(x0 == 0) + u64::from(x1 == w - 1 && w > 1)
                };
            },
        );
        regions.push(BorderRegion {
            seed,
            border_px,
            pixels,
            grey_sum,
        });
    }
    let majority = regions
        .iter()
        .enumerate()
        .fold(None, |best: Option<(usize, u64)>, (i, r)| match best {
            Some((_, b)) if b >= r.border_px => best,
            _ => Some((i, r.border_px)),
        })
        .map(|(i, _)| i);
    for (i, r) in regions.iter().enumerate() {
        if Some(i) != majority && border_region_is_object(r.grey_sum as f64 / r.pixels as f64) {
            flood_fill(
                &mut buf,
                w,
                h,
                r.seed,
                BACKGROUND,
                BORDER_OBJECT,
                Connectivity::Four,
                &mut stack,
                |_, _, _| {},
            );
        }
    }

    let (mut object_px, mut object_sum, mut background_px, mut background_sum) = (0u64, 0u64, 0u64, 0u64);
    // Sums per block of 4096 pixels fit in u32 (4096 * 255), which vectorises twice as wide as u64.
    for (block, grey_block) in buf.chunks(4096).zip(grey.chunks(4096)) {
        let (mut op, mut os, mut bp, mut bs) = (0u32, 0u32, 0u32, 0u32);
        for (&v, &g) in block.iter().zip(grey_block) {
            let is_object = u32::from(v == FREE || v == BORDER_OBJECT);
            let is_background = u32::from(v == BACKGROUND);
            op += is_object;
            os += is_object * g as u32;
            bp += is_background;
            bs += is_background * g as u32;
        }
        object_px += op as u64;
        object_sum += os as u64;
        background_px += bp as u64;
        background_sum += bs as u64;
    }
    if object_px == 0 {
        return mask;
    }
    let near_background = dilate_square(&buf, w, h, 2, |v| v == BACKGROUND);
    let object_mean = object_sum as f64 / object_px as f64;
    let background_mean = background_sum as f64 / background_px.max(1) as f64;
    // Greys are integers, so comparing with the midpoint in f32 is exact enough.
    let midpoint = (0.5 * (object_mean + background_mean)) as f32;
    let light_object = object_mean >= background_mean;
    let no_background = background_px == 0;
    let out = mask.as_bytes_mut();
    for (((o, &v), &near), &g) in out.iter_mut().zip(&buf).zip(&near_background).zip(grey) {
        let g = g as f32;
        let grey_says_object = if light_object {
            g >= midpoint
        } else {
            g <= midpoint
        };
        let band_object = near == 0 || no_background || grey_says_object;
        *o = u8::from(v == FREE || v == BORDER_OBJECT || (v == BAND && band_object));
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mask::blur::{gaussian_blur, gaussian_half_kernel};
    use proptest::prelude::{Just, Strategy};

    fn step_image(w: u32, h: u32, step_x: u32, dark: u8, light: u8) -> GrayImage {
        GrayImage::from_fn(w, h, |x, _| image::Luma([if x < step_x { dark } else { light }]))
    }

    #[test]
    fn a_vertical_step_gives_one_edge_column_with_the_predicted_magnitude() {
        let sigma = 1.4;
        let gray = gaussian_blur(&step_image(40, 30, 20, 50, 200), sigma);
        let half = gaussian_half_kernel(sigma);
        let predicted = step_edge_magnitude(&half, 150.0);
        let maxima = suppressed_magnitudes(&gray);
        let peak = *maxima.iter().max().unwrap() as f64;
        assert!(
            (peak - predicted).abs() <= 0.02 * predicted,
            "peak {peak}, predicted {predicted} (tolerance 2 %, u8 rounding of the blur)"
        );
        let edges = canny_edges(&gray, 1.0);
        for y in 0..30 {
            let row: Vec<usize> = (0..40).filter(|&x| edges.edges[y * 40 + x] == 1).collect();
            assert!(row == vec![19] || row == vec![20], "row {y}: {row:?}");
        }
        assert_eq!(edges.edge_px, 30);
    }

    #[test]
    fn a_flat_image_with_low_amplitude_noise_has_no_edges() {
        // A +-2 grey checker pattern is far below the 8-grey-level step the floor stands for.
        let gray = GrayImage::from_fn(50, 50, |x, y| {
            image::Luma([if (x * 7 + y * 13) % 5 < 2 { 118 } else { 122 }])
        });
        let sigma = 1.4;
        let blurred = gaussian_blur(&gray, sigma);
        let floor = step_edge_magnitude(&gaussian_half_kernel(sigma), 8.0);
        let edges = canny_edges(&blurred, floor);
        assert_eq!(edges.edge_px, 0, "high threshold {}", edges.high_threshold);
        assert!(edges.high_threshold as f64 >= floor);
    }

    #[test]
    fn the_step_response_without_blur_is_four_times_the_contrast() {
        assert_eq!(step_edge_magnitude(&[], 8.0), 32.0);
        let half = gaussian_half_kernel(1.4);
        let m = step_edge_magnitude(&half, 8.0);
        assert!((m - 16.2).abs() < 0.1, "{m} (tolerance 0.1)");
    }

    #[test]
    fn the_vectorisable_rounding_is_round_half_to_even() {
        for i in 0..8000 {
            let v = i as f32 * 0.25;
            assert_eq!(round_small(v), v.round_ties_even() as i32, "{v}");
        }
        assert_eq!(round_small(1442.6), 1443);
    }

    #[test]
    fn dilation_grows_a_point_into_a_square_clipped_at_the_border() {
        let mut src = vec![0u8; 6 * 5];
        src[6 + 1] = 1; // (1, 1)
        let out = dilate_square(&src, 6, 5, 2, |v| v == 1);
        for y in 0..5 {
            for x in 0..6 {
                assert_eq!(out[y * 6 + x] == 1, x <= 3 && y <= 3, "({x}, {y})");
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn dilation_marks_exactly_the_pixels_within_the_chebyshev_radius(
            (w, h, bits) in (1usize..20, 1usize..12).prop_flat_map(|(w, h)| {
                (Just(w), Just(h), proptest::collection::vec(proptest::bool::weighted(0.1), w * h))
            }),
            radius in 0usize..4,
        ) {
            let src: Vec<u8> = bits.iter().map(|&b| u8::from(b)).collect();
            let out = dilate_square(&src, w, h, radius, |v| v == 1);
            for y in 0..h {
                for x in 0..w {
                    let near = (y.saturating_sub(radius)..=(y + radius).min(h - 1)).any(|sy| {
                        (x.saturating_sub(radius)..=(x + radius).min(w - 1)).any(|sx| bits[sy * w + sx])
                    });
                    proptest::prop_assert_eq!(out[y * w + x] == 1, near, "({}, {})", x, y);
                }
            }
        }
    }

    #[test]
    fn an_edge_ring_encloses_its_inside_and_the_band_is_decided_by_grey() {
        // A light 10 x 10 square on a dark ground, unblurred: its edges close around it.
        let gray = GrayImage::from_fn(30, 30, |x, y| {
            image::Luma([if (10..20).contains(&x) && (10..20).contains(&y) {
                210
            } else {
                40
            }])
        });
        let edges = canny_edges(&gray, 32.0);
        let region = enclosed_region(&edges, &gray, |_| false);
        let expected = Mask::from_fn(30, 30, |x, y| (10..20).contains(&x) && (10..20).contains(&y));
        assert_eq!(region, expected);
    }

    #[test]
    fn a_region_cut_by_the_border_is_object_only_when_the_rule_says_so() {
        let gray = step_image(30, 20, 10, 30, 220);
        let edges = canny_edges(&gray, 32.0);
        assert!(edges.edge_px > 0);
        let none = enclosed_region(&edges, &gray, |_| false);
        assert_eq!(none.count(), 0, "without the rule nothing is enclosed");
        // The light side holds more border pixels, so it is background; the dark side is object.
        let dark = enclosed_region(&edges, &gray, |mean| mean < 100.0);
        assert_eq!(dark, Mask::from_fn(30, 20, |x, _| x < 10));
    }
}
