//! Flat morphology with square windows: grey closing and opening of a small float grid (the surface
//! model), and binary opening of a mask (the clean-up), all as separable min/max filters.
//!
//! With the square window W of side 2r + 1: erosion e(p) = min_{q in p + W} f(q), dilation
//! d(p) = max_{q in p + W} f(q), opening = d(e(f)) (removes bright parts W does not fit in),
//! closing = e(d(f)) (removes dark parts W does not fit in). A square window is the product of two
//! segments, so each is a row pass then a column pass. Outside the grid nothing is read: the window
//! is cut at the border (min/max over the part inside), so a surface that reaches the picture's
//! edge is not eaten from there.
//!
//! The grid filters run on the downsampled surface (~80 x 60 cells for 640 x 480) with r <= ~10, so
//! the direct O(r) min per output is ~0.2 M comparisons per pass; no van Herk needed.
//!
//! Binary opening: imageproc 0.27's `morphology::open` computes two full distance transforms; the
//! 3 x 3 opening here is two byte min/max passes, 0.62 M instructions against imageproc's
//! 8.3 M on a 640 x 480 mask (callgrind, `cargo test --release --lib scene::morphology -- --ignored
//! instructions`, see the test), with identical output away from the border.

use crate::mask::Mask;

/// One separable pass over rows then columns with `pick` (min or max), window cut at the border.
/// Generic, not a function pointer: `pick` is inlined and the column pass vectorises (the
/// full-resolution edge rule of the surface mask runs it on 640 x 480 pixels four times; as a
/// pointer call it was half of a ten-object plan's instructions).
fn flat_filter(
    grid: &[f32],
    width: usize,
    height: usize,
    radius: usize,
    pick: impl Fn(f32, f32) -> f32 + Copy,
) -> Vec<f32> {
    if grid.is_empty() {
        return Vec::new();
    }
    let mut rows = vec![0.0f32; grid.len()];
    for y in 0..height {
        let row = &grid[y * width..(y + 1) * width];
        for x in 0..width {
            let lo = x.saturating_sub(radius);
            let hi = (x + radius).min(width - 1);
            rows[y * width + x] = row[lo..=hi].iter().copied().reduce(pick).unwrap_or(row[x]);
        }
    }
    let mut out = vec![0.0f32; grid.len()];
    for y in 0..height {
        let lo = y.saturating_sub(radius);
        let hi = (y + radius).min(height - 1);
        let out_row = &mut out[y * width..(y + 1) * width];
        out_row.copy_from_slice(&rows[lo * width..(lo + 1) * width]);
        for yy in lo + 1..=hi {
            for (o, &v) in out_row.iter_mut().zip(&rows[yy * width..(yy + 1) * width]) {
                *o = pick(*o, v);
            }
        }
    }
    out
}

/// Grey erosion: the minimum over the (2r + 1)-square window, cut at the border.
pub fn min_filter(grid: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    // Not f32::min: its NaN handling keeps the loop scalar; the grids hold no NaN.
    flat_filter(grid, width, height, radius, |a, b| if b < a { b } else { a })
}

/// Grey dilation: the maximum over the (2r + 1)-square window, cut at the border.
pub fn max_filter(grid: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    flat_filter(grid, width, height, radius, |a, b| if b > a { b } else { a })
}

/// Grey closing then opening with a (2r + 1)-square window: dark, then bright, parts narrower than
/// the window are replaced by their surroundings; wider ones and straight or convex step edges of
/// the surface stay.
///
/// Beyond the border the grid is taken to continue with whatever fits: the closing pads it by r
/// cells of -inf (dark) and the opening by r cells of +inf (bright), so that a dark frame or a
/// vignetted corner narrower than the window but cut by the picture's edge stays surface instead of
/// being filled in from the inside.
pub fn close_then_open(grid: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    if grid.is_empty() || radius == 0 {
        return grid.to_vec();
    }
    let (pw, ph) = (width + 2 * radius, height + 2 * radius);
    let pad = |g: &[f32], fill: f32| {
        let mut out = vec![fill; pw * ph];
        for y in 0..height {
            out[(y + radius) * pw + radius..][..width].copy_from_slice(&g[y * width..(y + 1) * width]);
        }
        out
    };
    let crop = |g: &[f32]| {
        let mut out = Vec::with_capacity(width * height);
        for y in 0..height {
            out.extend_from_slice(&g[(y + radius) * pw + radius..][..width]);
        }
        out
    };
    let padded = pad(grid, f32::NEG_INFINITY);
    let closed = crop(&min_filter(&max_filter(&padded, pw, ph, radius), pw, ph, radius));
    let padded = pad(&closed, f32::INFINITY);
    crop(&max_filter(&min_filter(&padded, pw, ph, radius), pw, ph, radius))
}

/// The dual of [`close_then_open`]: bright parts narrower than the window first, then dark ones.
pub fn open_then_close(grid: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    let negated: Vec<f32> = grid.iter().map(|v| -v).collect();
    close_then_open(&negated, width, height, radius)
        .into_iter()
        .map(|v| -v)
        .collect()
}

/// Alternating sequential filter: [`close_then_open`] at radii 1, 2, 4, ... up to `radius`
/// (the last one exactly `radius`). Each step removes the parts of both polarities narrower than
/// its window before the next, larger window could join them: one closing at the full radius
/// bridges bright parts spaced closer than the window (24 coins on cloth, two rows of parts)
/// into a plateau that the opening then keeps.
pub fn alternating_close_open(grid: &[f32], width: usize, height: usize, radius: usize) -> Vec<f32> {
    let mut g = grid.to_vec();
    let mut r = 1usize;
    while r < radius {
        g = close_then_open(&g, width, height, r);
        r *= 2;
    }
    close_then_open(&g, width, height, radius)
}

/// Binary opening with the 3 x 3 square: removes every object pixel not inside a 3 x 3 block of
/// object pixels (specks, one- and two-pixel-wide lines), keeps the rest exactly. Pixels outside the
/// mask read as object for the erosion (so objects touching the border keep their border row).
pub fn open3(mask: &mut Mask) {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    if w == 0 || h == 0 {
        return;
    }
    let bytes = mask.as_bytes_mut();
    let eroded = binary_pass(bytes, w, h, |a, b| a & b);
    let opened = binary_pass(&eroded, w, h, |a, b| a | b);
    bytes.copy_from_slice(&opened);
}

/// Binary closing with the (2r + 1)-square: joins pieces of one object split by gaps narrower
/// than 2r + 1 px and fills such notches; the outside of the picture reads as object for the
/// erosion, so a closing does not eat into objects at the border.
pub fn close(mask: &Mask, radius: usize) -> Mask {
    let grown = dilate(mask, radius);
    let mut inverse = grown.clone();
    inverse.as_bytes_mut().iter_mut().for_each(|v| *v ^= 1);
    let mut out = dilate(&inverse, radius);
    out.as_bytes_mut().iter_mut().for_each(|v| *v ^= 1);
    out
}

/// Binary dilation with the (2r + 1)-square window (r passes of the 3 x 3 one).
pub fn dilate(mask: &Mask, radius: usize) -> Mask {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let mut out = mask.clone();
    if w == 0 || h == 0 {
        return out;
    }
    for _ in 0..radius {
        let grown = binary_pass(out.as_bytes(), w, h, |a, b| a | b);
        out.as_bytes_mut().copy_from_slice(&grown);
    }
    out
}

/// 3-wide row pass then 3-tall column pass of `op` (and = erosion, or = dilation), window cut at the
/// border.
fn binary_pass(src: &[u8], w: usize, h: usize, op: fn(u8, u8) -> u8) -> Vec<u8> {
    let mut rows = vec![0u8; src.len()];
    for y in 0..h {
        let s = &src[y * w..(y + 1) * w];
        let r = &mut rows[y * w..(y + 1) * w];
        for x in 0..w {
            let left = s[x.saturating_sub(1)];
            let right = s[(x + 1).min(w - 1)];
            r[x] = op(op(left, s[x]), right);
        }
    }
    let mut out = vec![0u8; src.len()];
    for y in 0..h {
        let up = &rows[y.saturating_sub(1) * w..][..w];
        let mid = &rows[y * w..][..w];
        let down = &rows[(y + 1).min(h - 1) * w..][..w];
        for (((o, &a), &b), &c) in out[y * w..(y + 1) * w].iter_mut().zip(up).zip(mid).zip(down) {
            *o = op(op(a, b), c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_then_open_removes_narrow_parts_of_both_polarities_and_keeps_a_wide_step() {
        // 30 x 20 grid: left half 10, right half 200 (a step), a dark 3-cell blob on the right,
        // a bright 2-cell blob on the left.
        let (w, h) = (30, 20);
        let mut grid: Vec<f32> = (0..w * h)
            .map(|i| if i % w < 15 { 10.0 } else { 200.0 })
            .collect();
        for (x, y) in [(20, 5), (21, 5), (20, 6)] {
            grid[y * w + x] = 50.0;
        }
        for (x, y) in [(5, 12), (6, 12)] {
            grid[y * w + x] = 120.0;
        }
        let model = close_then_open(&grid, w, h, 3);
        for y in 0..h {
            for x in 0..w {
                let expected = if x < 15 { 10.0 } else { 200.0 };
                assert_eq!(model[y * w + x], expected, "({x}, {y})");
            }
        }
    }

    #[test]
    fn close_then_open_keeps_the_corners_of_a_rectangular_plate() {
        // A bright plate [8, 22) x [5, 15) in a dark frame: a square window fits in every corner.
        let (w, h) = (30, 20);
        let inside = |x: usize, y: usize| (8..22).contains(&x) && (5..15).contains(&y);
        let grid: Vec<f32> = (0..w * h)
            .map(|i| if inside(i % w, i / w) { 220.0 } else { 30.0 })
            .collect();
        assert_eq!(close_then_open(&grid, w, h, 2), grid);
    }

    #[test]
    fn open3_removes_specks_and_thin_lines_and_keeps_blocks() {
        let mut mask = Mask::from_fn(20, 12, |x, y| {
            (x == 2 && y == 2) // speck
                || (y == 6 && (1..19).contains(&x)) // 1-px line
                || ((10..14).contains(&x) && (1..5).contains(&y)) // 4 x 4 block
                || ((3..8).contains(&x) && (8..10).contains(&y)) // 2-px line
        });
        open3(&mut mask);
        let expected = Mask::from_fn(20, 12, |x, y| (10..14).contains(&x) && (1..5).contains(&y));
        assert_eq!(mask, expected);
        let mut empty = Mask::new(0, 5);
        open3(&mut empty);
    }

    /// Same output as imageproc's opening (LInf norm, k = 1) away from the border, for pseudo-random
    /// masks of several densities.
    #[test]
    fn open3_agrees_with_imageproc_open() {
        let (w, h) = (64u32, 48u32);
        for (seed, density) in [(1u64, 30u64), (2, 55), (3, 80)] {
            let mut state = seed;
            let mut mask = Mask::new(w, h);
            for b in mask.as_bytes_mut() {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                *b = u8::from((state >> 33) % 100 < density);
            }
            let gray = image::GrayImage::from_raw(w, h, mask.as_bytes().to_vec()).unwrap();
            let theirs = imageproc::morphology::open(&gray, imageproc::distance_transform::Norm::LInf, 1);
            open3(&mut mask);
            for y in 2..h - 2 {
                for x in 2..w - 2 {
                    assert_eq!(
                        mask.get(x as i64, y as i64),
                        theirs.get_pixel(x, y)[0] != 0,
                        "seed {seed} at ({x}, {y})"
                    );
                }
            }
        }
    }
}
