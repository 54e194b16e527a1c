//! Connected components: the 8-connected components of a binary image (every one, or the largest), with their holes filled.
//!
//! Components are found with a scanline (span) flood fill driven by an explicit stack, never by
//! recursion, so an 8192 x 8192 spiral costs heap, not stack. Each pixel is filled once and each
//! span scans the rows above and below it once (16 bytes per step), so a fill is linear in the
//! pixels it covers. Finding the largest component fills every object pixel once and keeps the
//! winner's spans, so it is written back without a second search. The object is 8-connected and
//! the background 4-connected (the usual dual pair, which is also what the contour follower
//! assumes), so holes are the background pixels a 4-connected fill started outside the image does
//! not reach; that fill is confined to the winner's bounding box plus a one-pixel frame.
//!
//! Kept over imageproc 0.27's `connected_components` + `drawing::flood_fill_mut`: the same mask,
//! 27x slower at 640x480 and 59x at 1280x960 (they label every component and fill the whole image).

use super::Mask;

/// Which neighbours of a pixel are connected to it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connectivity {
    /// Left, right, up, down.
    Four,
    /// The four edge neighbours and the four diagonal ones.
    Eight,
}

/// The object chosen from a binary image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Component {
    /// The component with its holes filled (1 = object).
    pub mask: Mask,
    /// Pixels of the component itself, before filling holes; this is what "largest" compares.
    pub component_area_px: u64,
    /// Pixels of `mask`: the component plus its holes.
    pub filled_area_px: u64,
}

/// Fill, in `buf` (row-major, `width` x `height`), every pixel of value `from` connected to the
/// seed `(x, y)` with value `to`, and return how many were filled. `on_span(y, x0, x1)` is called
/// once per filled horizontal run `x0..=x1`. `stack` is scratch space, reused between calls.
#[allow(clippy::too_many_arguments)]
pub(crate) fn flood_fill(
    buf: &mut [u8],
    width: usize,
    height: usize,
    (seed_x, seed_y): (usize, usize),
    from: u8,
    to: u8,
    connectivity: Connectivity,
    stack: &mut Vec<(u32, u32)>,
    mut on_span: impl FnMut(usize, usize, usize),
) -> u64 {
    if from == to || seed_x >= width || seed_y >= height || buf.len() < width * height {
        return 0;
    }
    // Diagonal neighbours of a run reach one pixel further on each side.
    let reach = usize::from(connectivity == Connectivity::Eight);
    let mut filled = 0u64;
    stack.clear();
    stack.push((seed_x as u32, seed_y as u32));
    while let Some((x, y)) = stack.pop() {
        let (x, y) = (x as usize, y as usize);
        let row = &mut buf[y * width..(y + 1) * width];
        if row[x] != from {
            continue;
        }
        let x0 = x - run_length_back(&row[..x], from);
        let x1 = x + run_length(&row[x..], from) - 1;
        row[x0..=x1].fill(to);
        filled += (x1 - x0 + 1) as u64;
        on_span(y, x0, x1);
        let lo = x0.saturating_sub(reach);
        let hi = (x1 + reach).min(width - 1);
        for ny in [y.wrapping_sub(1), y + 1] {
            if ny >= height {
                continue;
            }
            let segment = &buf[ny * width + lo..=ny * width + hi];
            let mut i = 0;
            // One seed per run: popping it expands the whole run.
            while let Some(p) = find_byte(&segment[i..], from) {
                let run_start = i + p;
                stack.push(((lo + run_start) as u32, ny as u32));
                i = run_start + run_length(&segment[run_start..], from);
            }
        }
    }
    filled
}

/// Bytes compared at once when scanning runs; the block test has no branch, so it vectorises.
const BLOCK: usize = 16;

/// Length of the run of `value` at the start of `s`.
fn run_length(s: &[u8], value: u8) -> usize {
    let mut n = 0;
    for block in s.chunks_exact(BLOCK) {
        if block.iter().fold(0u8, |acc, &b| acc | (b ^ value)) != 0 {
            break;
        }
        n += BLOCK;
    }
    n + s[n..].iter().position(|&b| b != value).unwrap_or(s.len() - n)
}

/// Length of the run of `value` at the end of `s`.
fn run_length_back(s: &[u8], value: u8) -> usize {
    let mut n = 0;
    for block in s.rchunks_exact(BLOCK) {
        if block.iter().fold(0u8, |acc, &b| acc | (b ^ value)) != 0 {
            break;
        }
        n += BLOCK;
    }
    let rest = &s[..s.len() - n];
    n + rest.iter().rev().position(|&b| b != value).unwrap_or(rest.len())
}

/// Index of the first `value` in `s`.
pub(crate) fn find_byte(s: &[u8], value: u8) -> Option<usize> {
    let mut n = 0;
    for block in s.chunks_exact(BLOCK) {
        if block.iter().fold(false, |acc, &b| acc | (b == value)) {
            break;
        }
        n += BLOCK;
    }
    s[n..].iter().position(|&b| b == value).map(|p| p + n)
}

/// Call `f(x, y)` once for every pixel on the image's outer ring, in raster order.
pub(crate) fn for_each_border_pixel(width: usize, height: usize, mut f: impl FnMut(usize, usize)) {
    if width == 0 || height == 0 {
        return;
    }
    for y in 0..height {
        if y == 0 || y == height - 1 {
            (0..width).for_each(|x| f(x, y));
        } else {
            f(0, y);
            if width > 1 {
                f(width - 1, y);
            }
        }
    }
}

/// Whether any object pixel lies on the image's outer ring.
pub fn touches_border(mask: &Mask) -> bool {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let bytes = mask.as_bytes();
    let mut touches = false;
    for_each_border_pixel(w, h, |x, y| touches |= bytes[y * w + x] != 0);
    touches
}

/// One 8-connected component with its holes filled, cut to its bounding box.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Blob {
    /// The image position of `mask`'s pixel (0, 0): the bounding box's top-left corner.
    pub origin: (u32, u32),
    /// The component with its holes filled (1 = object), the size of its bounding box.
    pub mask: Mask,
    /// Pixels of the component itself, before filling holes.
    pub component_area_px: u64,
    /// Pixels of `mask`: the component plus its holes.
    pub filled_area_px: u64,
    /// Whether the component reaches the image's outer ring.
    pub touches_border: bool,
}

impl Blob {
    /// Whether image pixel (x, y) is inside the filled component.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        let (ox, oy) = self.origin;
        x >= ox && y >= oy && self.mask.get(i64::from(x - ox), i64::from(y - oy))
    }

    /// The component as a mask of the whole `width` x `height` image.
    pub fn to_full(&self, width: u32, height: u32) -> Mask {
        let mut full = Mask::new(width, height);
        let (ox, oy) = (self.origin.0 as usize, self.origin.1 as usize);
        let (bw, iw) = (self.mask.width() as usize, width as usize);
        let dst = full.as_bytes_mut();
        for (row, src) in self.mask.as_bytes().chunks_exact(bw.max(1)).enumerate() {
            let start = (oy + row) * iw + ox;
            dst[start..start + bw].copy_from_slice(src);
        }
        full
    }
}

/// Every 8-connected component of `binary` whose bounding box could hold `min_filled_area_px`
/// pixels, holes filled, in raster order of their first pixels. A component lying in another's hole
/// is part of that one (holes stay the object's) and is not listed; nor is one whose filled area is
/// below `min_filled_area_px`.
pub fn components_filled(binary: &Mask, min_filled_area_px: f64) -> Vec<Blob> {
    let (w, h) = (binary.width() as usize, binary.height() as usize);
    let mut buf = binary.as_bytes().to_vec();
    let mut stack = Vec::new();
    let mut spans: Vec<(usize, usize, usize)> = Vec::new();
    let mut blobs: Vec<Blob> = Vec::new();
    let mut start = 0usize;
    while let Some(offset) = find_byte(&buf[start..], 1) {
        let i = start + offset;
        spans.clear();
        let area = flood_fill(
            &mut buf,
            w,
            h,
            (i % w, i / w),
            1,
            2,
            Connectivity::Eight,
            &mut stack,
            |y, x0, x1| spans.push((y, x0, x1)),
        );
        start = i + 1;
        let (x_min, x_max, y_min, y_max) = span_box(&spans);
        // Cheap reject: noise specks cannot reach the minimum even with every hole filled.
        if (((x_max - x_min + 1) * (y_max - y_min + 1)) as f64) < min_filled_area_px {
            continue;
        }
        let blob = fill_holes(&spans, area, w, h, &mut stack);
        if (blob.filled_area_px as f64) >= min_filled_area_px {
            blobs.push(blob);
        }
    }
    // A blob inside a larger one's filled area started after that one's first pixel and lies in its box.
    let mut inside = vec![false; blobs.len()];
    for (i, b) in blobs.iter().enumerate() {
        let first = first_pixel_of(b);
        inside[i] = blobs.iter().enumerate().any(|(j, other)| {
            j != i && other.filled_area_px > b.filled_area_px && other.contains(first.0, first.1)
        });
    }
    let mut keep = inside.iter().map(|&v| !v);
    blobs.retain(|_| keep.next().unwrap_or(true));
    blobs
}

/// The largest 8-connected component of `binary`'s object pixels, holes filled, at the image's size;
/// `None` when the image has no object pixel. Ties go to the component whose first pixel comes
/// first in raster order.
pub fn largest_component_filled(mut binary: Mask) -> Option<Component> {
    const SEEN: u8 = 2;
    let (w, h) = (binary.width() as usize, binary.height() as usize);
    let buf = binary.as_bytes_mut();
    let mut stack = Vec::new();
    // The winner's runs (y, x0, x1), kept so that it need not be found a second time.
    let mut spans: Vec<(usize, usize, usize)> = Vec::new();
    let mut best_spans: Vec<(usize, usize, usize)> = Vec::new();
    let mut best_area: Option<u64> = None;
    let mut start = 0usize;
    while let Some(offset) = find_byte(&buf[start..], 1) {
        let i = start + offset;
        spans.clear();
        let area = flood_fill(
            buf,
            w,
            h,
            (i % w, i / w),
            1,
            SEEN,
            Connectivity::Eight,
            &mut stack,
            |y, x0, x1| spans.push((y, x0, x1)),
        );
        if best_area.is_none_or(|a| area > a) {
            std::mem::swap(&mut spans, &mut best_spans);
            best_area = Some(area);
        }
        start = i + 1;
    }
    let component_area_px = best_area?;
    let blob = fill_holes(&best_spans, component_area_px, w, h, &mut stack);
    Some(Component {
        mask: blob.to_full(w as u32, h as u32),
        component_area_px,
        filled_area_px: blob.filled_area_px,
    })
}

fn first_pixel_of(blob: &Blob) -> (u32, u32) {
    let (x, y) = blob.mask.first_pixel().unwrap_or((0, 0));
    (x + blob.origin.0, y + blob.origin.1)
}

/// `(x_min, x_max, y_min, y_max)` of a component's runs (inclusive).
fn span_box(spans: &[(usize, usize, usize)]) -> (usize, usize, usize, usize) {
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (usize::MAX, 0, usize::MAX, 0);
    for &(y, x0, x1) in spans {
        (x_min, x_max, y_min, y_max) = (x_min.min(x0), x_max.max(x1), y_min.min(y), y_max.max(y));
    }
    (x_min, x_max, y_min, y_max)
}

/// The component made of `spans` (in an image of `w` x `h`) with its holes filled, cut to its box.
/// Holes: the background is filled from a one-pixel frame around the bounding box. Every pixel
/// outside the box reaches the outside of the image in a straight line, so the frame stands for
/// all of them and the fill costs the box's area, not the image's.
fn fill_holes(
    spans: &[(usize, usize, usize)],
    component_area_px: u64,
    w: usize,
    h: usize,
    stack: &mut Vec<(u32, u32)>,
) -> Blob {
    const OUTSIDE: u8 = 2;
    let (x_min, x_max, y_min, y_max) = span_box(spans);
    let (box_w, box_h) = (x_max - x_min + 1, y_max - y_min + 1);
    let (framed_w, framed_h) = (box_w + 2, box_h + 2);
    let mut framed = vec![0u8; framed_w * framed_h];
    for &(y, x0, x1) in spans {
        let row = (y - y_min + 1) * framed_w;
        framed[row + x0 - x_min + 1..=row + x1 - x_min + 1].fill(1);
    }
    flood_fill(
        &mut framed,
        framed_w,
        framed_h,
        (0, 0),
        0,
        OUTSIDE,
        Connectivity::Four,
        stack,
        |_, _, _| {},
    );
    let mut mask = Mask::new(box_w as u32, box_h as u32);
    let mut filled_area_px = 0u64;
    for (row, dst) in mask.as_bytes_mut().chunks_exact_mut(box_w).enumerate() {
        let src = &framed[(row + 1) * framed_w + 1..][..box_w];
        for (d, &s) in dst.iter_mut().zip(src) {
            *d = u8::from(s != OUTSIDE);
            filled_area_px += u64::from(s != OUTSIDE);
        }
    }
    Blob {
        origin: (x_min as u32, y_min as u32),
        mask,
        component_area_px,
        filled_area_px,
        touches_border: x_min == 0 || y_min == 0 || x_max + 1 == w || y_max + 1 == h,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::VecDeque;

    fn mask_from_rows(rows: &[&str]) -> Mask {
        let h = rows.len() as u32;
        let w = rows.first().map_or(0, |r| r.len()) as u32;
        Mask::from_fn(w, h, |x, y| rows[y as usize].as_bytes()[x as usize] == b'#')
    }

    /// Plain breadth-first labelling, written independently of the scanline fill.
    fn oracle_labels(inside: &[bool], w: usize, h: usize, connectivity: Connectivity) -> Vec<usize> {
        let mut label = vec![usize::MAX; w * h];
        let mut next = 0;
        for start in 0..w * h {
            if !inside[start] || label[start] != usize::MAX {
                continue;
            }
            label[start] = next;
            let mut queue = VecDeque::from([start]);
            while let Some(i) = queue.pop_front() {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                for dy in -1..=1i64 {
                    for dx in -1..=1i64 {
                        let diagonal = dx != 0 && dy != 0;
                        if (dx, dy) == (0, 0) || (diagonal && connectivity == Connectivity::Four) {
                            continue;
                        }
                        let (nx, ny) = (x + dx, y + dy);
                        if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                            continue;
                        }
                        let j = ny as usize * w + nx as usize;
                        if inside[j] && label[j] == usize::MAX {
                            label[j] = next;
                            queue.push_back(j);
                        }
                    }
                }
            }
            next += 1;
        }
        label
    }

    fn oracle_largest_filled(mask: &Mask) -> Option<Mask> {
        let (w, h) = (mask.width() as usize, mask.height() as usize);
        let object: Vec<bool> = mask.as_bytes().iter().map(|&v| v != 0).collect();
        let labels = oracle_labels(&object, w, h, Connectivity::Eight);
        let count = labels.iter().filter(|&&l| l != usize::MAX).max()? + 1;
        let mut areas = vec![0usize; count];
        labels
            .iter()
            .filter(|&&l| l != usize::MAX)
            .for_each(|&l| areas[l] += 1);
        // Labels are numbered in raster order of first pixels, so the first maximum is the winner.
        let winner = (0..count).fold(0, |b, l| if areas[l] > areas[b] { l } else { b });
        // Background: 4-connected components of the rest; those touching the ring are outside.
        let rest: Vec<bool> = labels.iter().map(|&l| l != winner).collect();
        let rest_labels = oracle_labels(&rest, w, h, Connectivity::Four);
        let mut outside = std::collections::HashSet::new();
        for_each_border_pixel(w, h, |x, y| {
            if rest[y * w + x] {
                outside.insert(rest_labels[y * w + x]);
            }
        });
        Some(Mask::from_fn(w as u32, h as u32, |x, y| {
            let i = y as usize * w + x as usize;
            !rest[i] || !outside.contains(&rest_labels[i])
        }))
    }

    #[test]
    fn the_largest_component_wins_over_a_smaller_one() {
        let mask = mask_from_rows(&["##......", "##..###.", "....###.", "....###."]);
        let c = largest_component_filled(mask).unwrap();
        assert_eq!(c.component_area_px, 9);
        assert_eq!(
            c.mask,
            mask_from_rows(&["........", "....###.", "....###.", "....###."])
        );
    }

    #[test]
    fn diagonal_pixels_connect_under_eight_connectivity() {
        let mask = mask_from_rows(&["#...", ".#..", "..#.", "...#", "##.."]);
        let c = largest_component_filled(mask).unwrap();
        assert_eq!(c.component_area_px, 4, "the diagonal line is one component of 4");
        assert!(!c.mask.get(0, 4));
    }

    #[test]
    fn a_pin_hole_is_filled_but_a_notch_open_to_the_outside_is_not() {
        let mask = mask_from_rows(&["#####", "#.#.#", "###..", "#####"]);
        let c = largest_component_filled(mask).unwrap();
        assert_eq!((c.component_area_px, c.filled_area_px), (16, 17));
        assert!(c.mask.get(1, 1), "the enclosed pin-hole is filled");
        assert!(
            !c.mask.get(3, 1) && !c.mask.get(3, 2),
            "the notch reaches the border"
        );
    }

    #[test]
    fn a_hole_touching_only_diagonally_is_still_a_hole() {
        // The background is 4-connected: (1, 1) meets the outside only through a corner.
        let mask = mask_from_rows(&["###.", "#.#.", "###.", "...."]);
        let mut with_corner_gap = mask.clone();
        with_corner_gap.set(2, 2, false);
        let c = largest_component_filled(mask).unwrap();
        assert!(c.mask.get(1, 1));
        let c = largest_component_filled(with_corner_gap).unwrap();
        assert!(c.mask.get(1, 1), "a diagonal gap does not connect the background");
    }

    #[test]
    fn equal_components_go_to_the_first_in_raster_order() {
        let mask = mask_from_rows(&["...##", "#....", "#...."]);
        let c = largest_component_filled(mask).unwrap();
        assert!(c.mask.get(3, 0) && !c.mask.get(0, 1));
    }

    #[test]
    fn an_empty_or_zero_sized_mask_has_no_component() {
        assert!(largest_component_filled(Mask::new(5, 3)).is_none());
        assert!(largest_component_filled(Mask::new(0, 0)).is_none());
        assert!(largest_component_filled(Mask::new(0, 7)).is_none());
    }

    #[test]
    fn a_long_serpentine_fills_without_recursion() {
        // Rows 0, 4, 8, ... are full; the connecting pixel alternates between the two ends, so
        // the single component is a path of about n^2 / 2 pixels with n / 2 turns.
        let n = 2048u32;
        let mask = Mask::from_fn(n, n, |x, y| {
            y % 2 == 0 || (y % 4 == 1 && x == n - 1) || (y % 4 == 3 && x == 0)
        });
        let total = mask.count();
        let c = largest_component_filled(mask).unwrap();
        assert_eq!(c.component_area_px, total);
        assert_eq!(c.filled_area_px, total, "the serpentine's gaps reach the border");
    }

    #[test]
    fn the_border_ring_is_visited_once_per_pixel_in_raster_order() {
        for (w, h) in [(1, 1), (1, 4), (4, 1), (2, 2), (5, 4)] {
            let mut seen = Vec::new();
            for_each_border_pixel(w, h, |x, y| seen.push(y * w + x));
            let expected: Vec<usize> = (0..w * h)
                .filter(|i| i % w == 0 || i % w == w - 1 || i / w == 0 || i / w == h - 1)
                .collect();
            assert_eq!(seen, expected, "{w}x{h}");
        }
    }

    #[test]
    fn run_scans_agree_with_a_byte_by_byte_count_around_the_block_size() {
        for len in 0..40 {
            for cut in 0..=len {
                // `cut` bytes of 5, then the rest 9.
                let s: Vec<u8> = (0..len).map(|i| if i < cut { 5 } else { 9 }).collect();
                assert_eq!(run_length(&s, 5), cut, "len {len} cut {cut}");
                assert_eq!(run_length_back(&s, 9), len - cut, "len {len} cut {cut}");
                assert_eq!(
                    find_byte(&s, 9),
                    (cut < len).then_some(cut),
                    "len {len} cut {cut}"
                );
            }
        }
    }

    fn arbitrary_mask() -> impl Strategy<Value = Mask> {
        // Densities from sparse dust to nearly full, so long runs and many holes both occur.
        (1u32..48, 1u32..24, 0.1f64..0.95).prop_flat_map(|(w, h, density)| {
            proptest::collection::vec(proptest::bool::weighted(density), (w * h) as usize)
                .prop_map(move |bits| Mask::from_fn(w, h, |x, y| bits[(y * w + x) as usize]))
        })
    }

    proptest! {
        #[test]
        fn the_scanline_result_matches_a_breadth_first_oracle(mask in arbitrary_mask()) {
            let expected = oracle_largest_filled(&mask);
            let got = largest_component_filled(mask);
            prop_assert_eq!(got.as_ref().map(|c| &c.mask), expected.as_ref());
            if let Some(c) = got {
                prop_assert_eq!(c.filled_area_px, c.mask.count());
            }
        }

        #[test]
        fn a_four_connected_fill_covers_exactly_the_oracle_component(mask in arbitrary_mask()) {
            let (w, h) = (mask.width() as usize, mask.height() as usize);
            let inside: Vec<bool> = mask.as_bytes().iter().map(|&v| v != 0).collect();
            let labels = oracle_labels(&inside, w, h, Connectivity::Four);
            if let Some(seed) = mask.as_bytes().iter().position(|&v| v != 0) {
                let mut buf = mask.as_bytes().to_vec();
                let mut spans = 0u64;
                let filled = flood_fill(&mut buf, w, h, (seed % w, seed / w), 1, 7,
                    Connectivity::Four, &mut Vec::new(), |_, x0, x1| spans += (x1 - x0 + 1) as u64);
                prop_assert_eq!(filled, spans);
                for i in 0..w * h {
                    prop_assert_eq!(buf[i] == 7, labels[i] == labels[seed] && inside[i]);
                }
            }
        }
    }
}
