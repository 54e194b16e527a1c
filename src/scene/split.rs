//! Touching objects: a filled component cut into the compact parts it is made of, by its shape alone.
//!
//! Coins, nuts and balls in a tray touch, and touching parts are one 8-connected component. The
//! cut is found in the component's distance transform, where each round part is a hill and the
//! contact between two parts a low pass between two hills:
//!
//! 1. d(x): the Euclidean distance from pixel centre x to the nearest background pixel centre
//!    (the box's one-pixel frame is background), imageproc's `euclidean_squared_distance_transform`
//!    (exact squares, so every comparison is between whole numbers). A pixel next to the
//!    background has d = 1 and lies about half a pixel inside the outline, so a distance is read
//!    as r = d - 1/2.
//! 2. Seeds: the regional maxima of d (8-connected plateaus with no higher neighbour).
//! 3. Regions: the marker-controlled watershed of -d. A priority queue floods from the seeds,
//!    highest d first (ties first come, first served); each pixel joins the region of the
//!    neighbour that reached it. Every pixel of the component gets a region, and a region's peak
//!    p is its seed's r (the flood never climbs).
//! 4. Saddles: between adjacent regions A and B, s = max over 8-adjacent pixel pairs (a, b), a in
//!    A and b in B, of min(r(a), r(b)): the radius of the largest disc that passes from one to the
//!    other, the half-width of the neck between them.
//! 5. Merging: the boundaries from the highest saddle down (the order in which the flood met them,
//!    so the spurious maxima the pixel grid puts along a ridge, s within a pixel of p, are
//!    absorbed before any neck is judged), each merged unless it is a neck; then every boundary
//!    left is judged again between the final sides until none changes.
//!
//! A boundary between sides A and B is a neck when all of these hold:
//!
//! - s < [`NECK_RATIO`] min(p_A, p_B) and min(p_A, p_B) - s >= [`MIN_NECK_DEPTH_PX`]. Two discs
//!   r1 <= r2 whose outlines overlap by o (centres D = r1 + r2 - o apart) meet on the chord at
//!   x = (D^2 + r1^2 - r2^2) / 2D from the first centre, and the neck is the half chord
//!   s = sqrt(r1^2 - x^2): 0 when they only touch, 0.66 r1 at the worst of radii 12..30 and
//!   overlaps up to 4 px (r1 = 12, r2 = 30, o = 4). Drawn anti-aliased, low-passed (sigma 1.4) and
//!   cut at 50 %, that case measures s / p = 0.835 and p - s = 1.8 px: the low-pass fills the
//!   neck's concave corners (s + 0.6 px) and the sampled peak misses the true centre (p - 1 px).
//!   Every layout of the tests (two and three discs in a row, radii 12..30, overlaps 0..4 px, two
//!   or three angles) splits with a ratio from 0.84 and a depth up to 1.7 px; a ratio of 0.7 loses
//!   26 of the 135. Along a ridge (a bar, an arm, a handle) the grid's spurious maxima dip less
//!   than a pixel below their peak (s / p near 1 on a wide bar, down to ~0.9 on a thin one): the
//!   tools of the tests are chopped by a ratio of 0.95 without the depth test, or by a depth of
//!   0.5 px without the ratio test, and each test alone keeps them whole from 0.9 and 0.7 px; both
//!   apply. A handle of half-width h joins a head at s = h, its own peak: never a neck.
//! - Both sides are compact: the area is at most [`COMPACT_AREA`] pi p^2 (a disc 1, a hexagon 1.10,
//!   a square 1.27, a 2 : 1 bar 2.55) and at least [`COMPACT_SHARE`] of the pixels lie within
//!   [`COMPACT_REACH`] p + 1 px of the peak (a disc, hexagon or square: all of them). This is what
//!   keeps two heads on one handle whole, where the ratio cannot (a double ring spanner, rings of
//!   2.5 h on a handle of h: s / p = 0.4): each side holds half the handle, far from its peak.
//!   Without it the tests' U, open-end, double ring and combination wrenches split.
//! - Both sides have at least `min_area_px` pixels: smaller parts are not made.
//!
//! The watershed's boundary between unequal discs bows into the smaller one (its pixels near the
//! neck are as far from the outline as the larger one's): a part's IoU with its disc is 0.78 at
//! worst in the tests (12 between two 30s, 4 px overlaps), 0.9 and more for most.
//!
//! Which components pay: one smaller than two minimum objects is left whole at once; one no
//! larger than its largest inscribed disc plus a minimum object (area <= [`ONE_DISC_AREA`]
//! pi p_max^2 + `min_area_px`: a single coin) after the distance transform; one with a single
//! regional maximum after the regions.
//!
//! Cost (release, one core of a shared 2-core machine, a timed loop over the components of the
//! surface segmentation, split 200 times, before the surface model chose among morphologies): the coins on cloth with
//! `surface_scale_px=60` (23 components, 5 of them skipped as single discs, 24 parts) 1.3 ms a
//! call, of which the distance transforms are 0.7 ms; the ten-object scene (9 components, all
//! tools, none split) 2.1 ms, 1.0 ms of them the transforms; the coins at the default window
//! (the cloth among them one 126 000 px component) 6.5 ms. The rest is a few passes over each
//! pixel's eight neighbours (maxima, flood, saddles). The surface segmentation of the same
//! pictures takes 20 to 40 ms. The whole request: `cargo bench --bench scene_speed`.

use crate::mask::Mask;
use crate::mask::component::{Blob, Connectivity, flood_fill};
use image::GrayImage;
use imageproc::distance_transform::euclidean_squared_distance_transform;
use std::cmp::Reverse;
use std::collections::HashMap;

/// A neck's saddle is below this fraction of the smaller side's peak (module doc: the discs of the
/// tests need at least 0.84, the tools split from 0.95).
pub const NECK_RATIO: f64 = 0.85;

/// A neck's saddle lies at least this far below the smaller peak, px: the pixel grid puts dips of
/// less than a pixel between the spurious maxima on a ridge (the discs of the tests allow up to 1.7).
pub const MIN_NECK_DEPTH_PX: f64 = 1.5;

/// A compact side's area is at most this many times pi p^2.
pub const COMPACT_AREA: f64 = 2.2;

/// At least this share of a compact side's pixels lie within [`COMPACT_REACH`] p + 1 px of its peak.
pub const COMPACT_SHARE: f64 = 0.9;

/// See [`COMPACT_SHARE`].
pub const COMPACT_REACH: f64 = 1.25;

/// A component of at most this many times pi p_max^2 (plus `min_area_px`) is one disc: not split.
pub const ONE_DISC_AREA: f64 = 1.05;

/// The components (window coordinates, as [`crate::mask::component::components_filled`] gives
/// them) with every one made of touching compact parts replaced by its parts, in raster order of
/// their first pixels. `binary` is the segmentation the components came from (a part's
/// `component_area_px` counts its pixels of the component itself); `min_area_px` is the smallest
/// part made.
pub fn split_touching(blobs: Vec<Blob>, binary: &Mask, min_area_px: f64) -> Vec<Blob> {
    let mut out = Vec::with_capacity(blobs.len());
    let mut split_any = false;
    for blob in blobs {
        match split_blob(&blob, binary, min_area_px) {
            Some(pieces) => {
                split_any = true;
                out.extend(pieces);
            }
            None => out.push(blob),
        }
    }
    if split_any {
        out.sort_by_key(first_pixel);
    }
    out
}

/// `(y, x)` of a blob's first pixel in raster order.
fn first_pixel(blob: &Blob) -> (u32, u32) {
    let (x, y) = blob.mask.first_pixel().unwrap_or((0, 0));
    (blob.origin.1 + y, blob.origin.0 + x)
}

/// The continuous distance a pixel distance stands for: d - 1/2 (see the module doc).
fn radius(sq: u32) -> f64 {
    f64::from(sq).sqrt() - 0.5
}

/// The distance field of a blob: squared distances on its box plus a one-pixel frame (0 outside
/// the object), so every object pixel's eight neighbours are in the grid.
struct Field {
    width: usize,
    sq: Vec<u32>,
}

impl Field {
    fn of(mask: &Mask) -> Self {
        let (bw, bh) = (mask.width() as usize, mask.height() as usize);
        let (width, height) = (bw + 2, bh + 2);
        let mut raw = vec![255u8; width * height];
        for (row, src) in mask.as_bytes().chunks_exact(bw.max(1)).enumerate() {
            for (x, _) in src.iter().enumerate().filter(|(_, s)| **s != 0) {
                raw[(row + 1) * width + x + 1] = 0;
            }
        }
        let background = GrayImage::from_raw(width as u32, height as u32, raw).expect("sized to the grid");
        let squared = euclidean_squared_distance_transform(&background);
        // Sums of two squares of pixel offsets: whole numbers, exact in f64.
        let sq = squared.as_raw().iter().map(|&v| v as u32).collect();
        Self { width, sq }
    }

    /// The eight neighbours' index offsets, in raster order.
    fn neighbours(&self) -> [isize; 8] {
        let w = self.width as isize;
        [-w - 1, -w, -w + 1, -1, 1, w - 1, w, w + 1]
    }
}

/// Regions by the watershed of -d from the regional maxima: `label[i]` is 1-based (0 outside the
/// object); returns the labels and the number of regions. The priority queue is a bucket per
/// squared distance, each first in, first out: the flood only goes down (module doc), so the
/// buckets are emptied from the highest once each, O(pixels + p_max^2).
fn watershed(field: &Field) -> (Vec<u32>, u32) {
    let sq = &field.sq;
    let offsets = field.neighbours();
    let step = |i: usize, o: isize| i.wrapping_add_signed(o);
    let top = sq.iter().copied().max().unwrap_or(0) as usize;
    let mut label = vec![0u32; sq.len()];
    let mut visited = vec![false; sq.len()];
    let (mut stack, mut plateau) = (Vec::new(), Vec::new());
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); top + 1];
    let mut regions = 0u32;
    for start in 0..sq.len() {
        if sq[start] == 0 || visited[start] {
            continue;
        }
        let level = sq[start];
        let mut is_maximum = true;
        plateau.clear();
        visited[start] = true;
        stack.push(start);
        while let Some(p) = stack.pop() {
            plateau.push(p);
            for &o in &offsets {
                let q = step(p, o);
                if sq[q] > level {
                    is_maximum = false;
                } else if sq[q] == level && !visited[q] {
                    visited[q] = true;
                    stack.push(q);
                }
            }
        }
        if is_maximum {
            regions += 1;
            for &p in &plateau {
                label[p] = regions;
                buckets[level as usize].push(p as u32);
            }
        }
    }
    for level in (1..=top).rev() {
        let mut k = 0;
        while k < buckets[level].len() {
            let p = buckets[level][k] as usize;
            k += 1;
            for &o in &offsets {
                let q = step(p, o);
                if sq[q] != 0 && label[q] == 0 {
                    label[q] = label[p];
                    buckets[sq[q] as usize].push(q as u32);
                }
            }
        }
        buckets[level] = Vec::new();
    }
    (label, regions)
}

/// Regions merged into sides: a union-find whose roots hold each side's area and peak.
struct Sides {
    parent: Vec<u32>,
    area: Vec<u64>,
    /// The peak's squared distance and its first pixel (grid index).
    peak: Vec<(u32, usize)>,
}

impl Sides {
    fn root(&mut self, mut a: u32) -> u32 {
        while self.parent[a as usize] != a {
            let up = self.parent[self.parent[a as usize] as usize];
            self.parent[a as usize] = up;
            a = up;
        }
        a
    }

    /// Merge two roots; the one with the higher peak stays the root.
    fn merge(&mut self, a: u32, b: u32) {
        let (keep, gone) = if self.peak[a as usize].0 >= self.peak[b as usize].0 {
            (a, b)
        } else {
            (b, a)
        };
        self.parent[gone as usize] = keep;
        self.area[keep as usize] += self.area[gone as usize];
    }
}

/// What the neck rule reads of the blob.
struct Judge<'a> {
    field: &'a Field,
    /// Each region's pixels (grid indices), by label.
    members: &'a [Vec<u32>],
    min_area_px: f64,
}

impl Judge<'_> {
    /// Whether the boundary of saddle `saddle_sq` between roots `a` and `b` is a neck (module doc).
    fn is_neck(&self, sides: &mut Sides, saddle_sq: u32, a: u32, b: u32) -> bool {
        let (pa, pb) = (radius(sides.peak[a as usize].0), radius(sides.peak[b as usize].0));
        let (s, p) = (radius(saddle_sq), pa.min(pb));
        if s >= NECK_RATIO * p || p - s < MIN_NECK_DEPTH_PX {
            return false;
        }
        let sized = |side: u32| {
            let area = sides.area[side as usize] as f64;
            let p = radius(sides.peak[side as usize].0);
            area >= self.min_area_px && area <= COMPACT_AREA * std::f64::consts::PI * p * p
        };
        if !(sized(a) && sized(b)) {
            return false;
        }
        [a, b].into_iter().all(|side| {
            let reach = COMPACT_REACH * radius(sides.peak[side as usize].0) + 1.0;
            self.share_near_peak(sides, side, reach) >= COMPACT_SHARE
        })
    }

    /// The share of root `side`'s pixels within `reach` px of its peak.
    fn share_near_peak(&self, sides: &mut Sides, side: u32, reach: f64) -> f64 {
        let w = self.field.width;
        let at = sides.peak[side as usize].1;
        let (px, py) = ((at % w) as f64, (at / w) as f64);
        let (mut near, mut all) = (0u64, 0u64);
        for region in 1..self.members.len() as u32 {
            if sides.root(region) != side {
                continue;
            }
            for &i in &self.members[region as usize] {
                let (dx, dy) = ((i as usize % w) as f64 - px, (i as usize / w) as f64 - py);
                near += u64::from(dx * dx + dy * dy <= reach * reach);
            }
            all += self.members[region as usize].len() as u64;
        }
        near as f64 / all.max(1) as f64
    }
}

/// The parts of one component, or `None` when it stays whole.
fn split_blob(blob: &Blob, binary: &Mask, min_area_px: f64) -> Option<Vec<Blob>> {
    let area = blob.filled_area_px as f64;
    if area < 2.0 * min_area_px {
        return None;
    }
    let field = Field::of(&blob.mask);
    let p_max = radius(field.sq.iter().copied().max()?);
    if area <= ONE_DISC_AREA * std::f64::consts::PI * p_max * p_max + min_area_px {
        return None;
    }
    let (label, regions) = watershed(&field);
    if regions < 2 {
        return None;
    }
    let n = regions as usize + 1;
    let mut sides = Sides {
        parent: (0..n as u32).collect(),
        area: vec![0; n],
        peak: vec![(0, usize::MAX); n],
    };
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (i, &l) in label.iter().enumerate() {
        if l == 0 {
            continue;
        }
        sides.area[l as usize] += 1;
        members[l as usize].push(i as u32);
        let peak = &mut sides.peak[l as usize];
        if field.sq[i] > peak.0 {
            *peak = (field.sq[i], i);
        }
    }
    // Saddles: each unordered pair of adjacent regions with its highest pass.
    let mut saddles: HashMap<(u32, u32), u32> = HashMap::new();
    let w = field.width as isize;
    for (i, &l) in label.iter().enumerate() {
        if l == 0 {
            continue;
        }
        for o in [1, w - 1, w, w + 1] {
            let j = i.wrapping_add_signed(o);
            let m = label.get(j).copied().unwrap_or(0);
            if m != 0 && m != l {
                let pass = field.sq[i].min(field.sq[j]);
                let entry = saddles.entry((l.min(m), l.max(m))).or_insert(0);
                *entry = (*entry).max(pass);
            }
        }
    }
    let mut saddles: Vec<((u32, u32), u32)> = saddles.into_iter().collect();
    saddles.sort_by_key(|&(pair, pass)| (Reverse(pass), pair));
    let judge = Judge {
        field: &field,
        members: &members,
        min_area_px,
    };
    for &((a, b), pass) in &saddles {
        let (ra, rb) = (sides.root(a), sides.root(b));
        if ra != rb && !judge.is_neck(&mut sides, pass, ra, rb) {
            sides.merge(ra, rb);
        }
    }
    // Every boundary left, judged again with the final sides (their highest saddle).
    loop {
        let mut merged = false;
        let mut between: HashMap<(u32, u32), u32> = HashMap::new();
        for &((a, b), pass) in &saddles {
            let (ra, rb) = (sides.root(a), sides.root(b));
            if ra != rb {
                let entry = between.entry((ra.min(rb), ra.max(rb))).or_insert(0);
                *entry = (*entry).max(pass);
            }
        }
        let mut between: Vec<((u32, u32), u32)> = between.into_iter().collect();
        between.sort_by_key(|&(pair, pass)| (Reverse(pass), pair));
        for ((a, b), pass) in between {
            if !judge.is_neck(&mut sides, pass, a, b) {
                sides.merge(a, b);
                merged = true;
                break;
            }
        }
        if !merged {
            break;
        }
    }
    let roots: Vec<u32> = (0..n as u32).map(|r| sides.root(r)).collect();
    let mut parts: Vec<u32> = roots[1..].to_vec();
    parts.sort_unstable();
    parts.dedup();
    if parts.len() < 2 {
        return None;
    }
    Some(pieces(blob, binary, &field, &label, &roots, &parts))
}

/// The blobs of the final sides, in raster order of their first pixels.
fn pieces(
    blob: &Blob,
    binary: &Mask,
    field: &Field,
    label: &[u32],
    roots: &[u32],
    parts: &[u32],
) -> Vec<Blob> {
    let bw = blob.mask.width() as usize;
    let own = own_pixels(blob, binary);
    let gw = field.width;
    // Box of each part in blob coordinates: [x0, y0, x1, y1] inclusive.
    let mut boxes: HashMap<u32, [usize; 4]> = HashMap::new();
    for (i, &l) in label.iter().enumerate() {
        if l == 0 {
            continue;
        }
        let (x, y) = (i % gw - 1, i / gw - 1);
        boxes
            .entry(roots[l as usize])
            .and_modify(|b| *b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)])
            .or_insert([x, y, x, y]);
    }
    let (ww, wh) = (binary.width(), binary.height());
    let mut out: Vec<Blob> = parts
        .iter()
        .map(|part| {
            let [x0, y0, x1, y1] = boxes[part];
            let mut mask = Mask::new((x1 - x0 + 1) as u32, (y1 - y0 + 1) as u32);
            let (mut filled, mut component) = (0u64, 0u64);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let l = label[(y + 1) * gw + x + 1];
                    if l != 0 && roots[l as usize] == *part {
                        mask.set((x - x0) as u32, (y - y0) as u32, true);
                        filled += 1;
                        component += u64::from(own[y * bw + x]);
                    }
                }
            }
            let origin = (blob.origin.0 + x0 as u32, blob.origin.1 + y0 as u32);
            Blob {
                origin,
                touches_border: origin.0 == 0
                    || origin.1 == 0
                    || origin.0 + mask.width() == ww
                    || origin.1 + mask.height() == wh,
                mask,
                component_area_px: component,
                filled_area_px: filled,
            }
        })
        .collect();
    debug_assert_eq!(
        out.iter().map(|b| b.filled_area_px).sum::<u64>(),
        blob.filled_area_px
    );
    debug_assert_eq!(
        out.iter().map(|b| b.component_area_px).sum::<u64>(),
        blob.component_area_px
    );
    out.sort_by_key(first_pixel);
    out
}

/// Which pixels of the blob's box are the component itself (not its holes, nor another
/// component lying in a hole): the 8-connected object pixels of `binary` inside the filled mask
/// reached from the blob's first pixel, which is always the component's own (nothing of the
/// filled mask lies above it, so it is no hole).
fn own_pixels(blob: &Blob, binary: &Mask) -> Vec<bool> {
    let (bw, bh) = (blob.mask.width() as usize, blob.mask.height() as usize);
    let (ox, oy) = (blob.origin.0 as i64, blob.origin.1 as i64);
    let mut buf: Vec<u8> = (0..bw * bh)
        .map(|i| {
            let (x, y) = ((i % bw) as i64, (i / bw) as i64);
            u8::from(blob.mask.get(x, y) && binary.get(ox + x, oy + y))
        })
        .collect();
    if let Some((x, y)) = blob.mask.first_pixel() {
        flood_fill(
            &mut buf,
            bw,
            bh,
            (x as usize, y as usize),
            1,
            2,
            Connectivity::Eight,
            &mut Vec::new(),
            |_, _, _| {},
        );
    }
    buf.into_iter().map(|v| v == 2).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mask::blur::gaussian_blur;
    use crate::mask::component::components_filled;
    use image::Luma;

    const MIN_AREA_PX: f64 = 64.0;

    /// A shape as the segmentation sees it: drawn anti-aliased (4 x 4 samples per pixel), the
    /// pipeline's low-pass (sigma 1.4), the 50 % threshold.
    fn segmented(w: u32, h: u32, inside: impl Fn(f64, f64) -> bool) -> Mask {
        let grey = GrayImage::from_fn(w, h, |x, y| {
            let hits = (0..16)
                .filter(|k| {
                    let (sx, sy) = (f64::from(k % 4) + 0.5, f64::from(k / 4) + 0.5);
                    inside(f64::from(x) + sx / 4.0, f64::from(y) + sy / 4.0)
                })
                .count();
            Luma([(hits * 255 / 16) as u8])
        });
        let blurred = gaussian_blur(&grey, 1.4);
        Mask::from_fn(w, h, |x, y| blurred.get_pixel(x, y)[0] >= 128)
    }

    /// The parts the split makes of the one component of `mask`.
    fn parts_of(mask: &Mask) -> Vec<Blob> {
        let blobs = components_filled(mask, MIN_AREA_PX);
        assert_eq!(blobs.len(), 1, "the drawing is one component");
        split_touching(blobs, mask, MIN_AREA_PX)
    }

    fn disc(cx: f64, cy: f64, r: f64) -> impl Fn(f64, f64) -> bool {
        move |x, y| (x - cx).powi(2) + (y - cy).powi(2) <= r * r
    }

    /// A point in a frame rotated by `deg` about (cx, cy).
    fn local(x: f64, y: f64, cx: f64, cy: f64, deg: f64) -> (f64, f64) {
        let (s, c) = deg.to_radians().sin_cos();
        let (dx, dy) = (x - cx, y - cy);
        (c * dx + s * dy, -s * dx + c * dy)
    }

    fn in_box(u: f64, v: f64, u0: f64, v0: f64, u1: f64, v1: f64) -> bool {
        (u0..=u1).contains(&u) && (v0..=v1).contains(&v)
    }

    /// Discs in a row along the angle `deg`, each overlapping the one before by `overlap` px; the
    /// image is sized around them. Returns the mask and each disc's own pixels.
    fn discs_in_a_row(radii: &[f64], overlap: f64, deg: f64) -> (Mask, Vec<Mask>) {
        let (s, c) = deg.to_radians().sin_cos();
        let mut centres = Vec::new();
        let mut along = 0.0;
        for (k, &r) in radii.iter().enumerate() {
            if k > 0 {
                along += radii[k - 1] + r - overlap;
            }
            centres.push((along * c, along * s));
        }
        let margin = 40.0;
        let (xs, ys): (Vec<f64>, Vec<f64>) = centres.iter().copied().unzip();
        let x0 = xs.iter().copied().fold(f64::INFINITY, f64::min) - margin;
        let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min) - margin;
        let w = (xs.iter().copied().fold(f64::NEG_INFINITY, f64::max) - x0 + margin) as u32;
        let h = (ys.iter().copied().fold(f64::NEG_INFINITY, f64::max) - y0 + margin) as u32;
        let placed: Vec<(f64, f64, f64)> = centres
            .iter()
            .zip(radii)
            .map(|(&(x, y), &r)| (x - x0, y - y0, r))
            .collect();
        let mask = segmented(w, h, |x, y| {
            placed.iter().any(|&(cx, cy, r)| disc(cx, cy, r)(x, y))
        });
        let own = placed
            .iter()
            .map(|&(cx, cy, r)| {
                Mask::from_fn(w, h, |x, y| {
                    disc(cx, cy, r)(f64::from(x) + 0.5, f64::from(y) + 0.5)
                })
            })
            .collect();
        (mask, own)
    }

    fn iou(blob: &Blob, truth: &Mask) -> f64 {
        let full = blob.to_full(truth.width(), truth.height());
        let (a, b) = (full.as_bytes(), truth.as_bytes());
        let inter = a.iter().zip(b).filter(|(p, q)| **p != 0 && **q != 0).count();
        let union = a.iter().zip(b).filter(|(p, q)| **p != 0 || **q != 0).count();
        inter as f64 / union.max(1) as f64
    }

    fn assert_split_into_the_discs(radii: &[f64], overlap: f64, deg: f64) {
        let (mask, own) = discs_in_a_row(radii, overlap, deg);
        let parts = parts_of(&mask);
        let what = format!("discs {radii:?}, overlap {overlap} px, at {deg} deg");
        assert_eq!(parts.len(), radii.len(), "{what}: {} parts", parts.len());
        for truth in &own {
            let best = parts.iter().map(|p| iou(p, truth)).fold(0.0, f64::max);
            assert!(best >= 0.75, "{what}: a disc's best part has IoU {best:.2}");
        }
        let total: u64 = parts.iter().map(|p| p.filled_area_px).sum();
        assert_eq!(total, mask.count(), "{what}: the parts tile the component");
        for p in &parts {
            assert_eq!(p.filled_area_px, p.mask.count());
            assert_eq!(p.component_area_px, p.filled_area_px, "no holes");
            assert!(!p.touches_border);
        }
    }

    #[test]
    fn two_touching_discs_of_any_radii_from_12_to_30_are_two_parts() {
        for (r1, r2) in [
            (12.0, 12.0),
            (12.0, 30.0),
            (30.0, 12.0),
            (16.0, 23.0),
            (20.0, 20.0),
            (30.0, 30.0),
            (14.0, 25.0),
        ] {
            for overlap in [0.0, 1.0, 2.0, 3.0, 4.0] {
                for deg in [0.0, 27.0, 45.0] {
                    assert_split_into_the_discs(&[r1, r2], overlap, deg);
                }
            }
        }
    }

    #[test]
    fn three_touching_discs_in_a_row_are_three_parts() {
        for radii in [
            [12.0, 30.0, 12.0],
            [30.0, 12.0, 30.0],
            [20.0, 20.0, 20.0],
            [12.0, 20.0, 30.0],
            [25.0, 14.0, 18.0],
        ] {
            for overlap in [0.0, 2.0, 4.0] {
                for deg in [0.0, 33.0] {
                    assert_split_into_the_discs(&radii, overlap, deg);
                }
            }
        }
    }

    /// A tool drawn about the centre of a 360 x 300 image, rotated by `deg`: `inside(u, v)` in
    /// the tool's own frame.
    fn tool(deg: f64, inside: impl Fn(f64, f64) -> bool) -> Mask {
        segmented(360, 300, |x, y| {
            let (u, v) = local(x, y, 180.0, 150.0, deg);
            inside(u, v)
        })
    }

    fn hexagon(u: f64, v: f64, apothem: f64) -> bool {
        (0..3).all(|k| {
            let (s, c) = (f64::from(k) * 60.0f64).to_radians().sin_cos();
            (c * u + s * v).abs() <= apothem
        })
    }

    /// A shape's inside, in its own frame (px).
    type Inside = Box<dyn Fn(f64, f64) -> bool>;

    /// Every tool of issue 14's list (and a few more compact parts and thin ones), each over its
    /// own frame.
    fn tools() -> Vec<(&'static str, Inside)> {
        vec![
            (
                "L",
                Box::new(|u, v| {
                    in_box(u, v, -50.0, -40.0, -22.0, 40.0) || in_box(u, v, -50.0, 12.0, 50.0, 40.0)
                }),
            ),
            (
                "T",
                Box::new(|u, v| {
                    in_box(u, v, -60.0, -40.0, 60.0, -14.0) || in_box(u, v, -13.0, -40.0, 13.0, 60.0)
                }),
            ),
            (
                "U",
                Box::new(|u, v| {
                    in_box(u, v, -55.0, -45.0, -30.0, 45.0)
                        || in_box(u, v, 30.0, -45.0, 55.0, 45.0)
                        || in_box(u, v, -55.0, 20.0, 55.0, 45.0)
                }),
            ),
            (
                "rectangle",
                Box::new(|u, v| in_box(u, v, -70.0, -25.0, 70.0, 25.0)),
            ),
            (
                "square-ish rectangle",
                Box::new(|u, v| in_box(u, v, -35.0, -28.0, 35.0, 28.0)),
            ),
            (
                "hammer",
                Box::new(|u, v| {
                    in_box(u, v, -90.0, -7.0, 60.0, 7.0) || in_box(u, v, 60.0, -38.0, 88.0, 38.0)
                }),
            ),
            (
                "short hammer",
                Box::new(|u, v| {
                    in_box(u, v, -50.0, -6.0, 40.0, 6.0) || in_box(u, v, 40.0, -22.0, 70.0, 22.0)
                }),
            ),
            (
                "open-end wrench",
                Box::new(|u, v| {
                    let handle = in_box(u, v, -95.0, -8.0, 95.0, 8.0);
                    let head = |cu: f64, sign: f64| {
                        disc(cu, 0.0, 24.0)(u, v) && !in_box(sign * (u - cu), v, 4.0, -8.0, 40.0, 8.0)
                    };
                    handle || head(-100.0, -1.0) || head(100.0, 1.0)
                }),
            ),
            (
                "ring spanner",
                Box::new(|u, v| in_box(u, v, -100.0, -7.0, 80.0, 7.0) || disc(90.0, 0.0, 17.5)(u, v)),
            ),
            (
                "double ring spanner",
                Box::new(|u, v| {
                    in_box(u, v, -60.0, -7.0, 60.0, 7.0)
                        || disc(-70.0, 0.0, 17.5)(u, v)
                        || disc(70.0, 0.0, 17.5)(u, v)
                }),
            ),
            (
                "combination wrench",
                Box::new(|u, v| {
                    let open =
                        disc(-100.0, 0.0, 22.0)(u, v) && !in_box(-(u + 100.0), v, 4.0, -8.0, 40.0, 8.0);
                    in_box(u, v, -95.0, -7.0, 85.0, 7.0) || disc(95.0, 0.0, 17.5)(u, v) || open
                }),
            ),
            ("nut", Box::new(|u, v| hexagon(u, v, 24.0))),
            ("large nut", Box::new(|u, v| hexagon(u, v, 34.0))),
            ("small nut", Box::new(|u, v| hexagon(u, v, 9.0))),
            ("square", Box::new(|u, v| in_box(u, v, -30.0, -30.0, 30.0, 30.0))),
            (
                "small square",
                Box::new(|u, v| in_box(u, v, -8.0, -8.0, 8.0, 8.0)),
            ),
            ("wire", Box::new(|u, v| in_box(u, v, -110.0, -3.5, 110.0, 3.5))),
            (
                "thin pencil",
                Box::new(|u, v| in_box(u, v, -100.0, -4.0, 100.0, 4.0)),
            ),
            (
                "small rectangle",
                Box::new(|u, v| in_box(u, v, -14.0, -7.0, 14.0, 7.0)),
            ),
            (
                "pencil",
                Box::new(|u, v| {
                    in_box(u, v, -110.0, -6.0, 80.0, 6.0)
                        || (u > 80.0 && u < 110.0 && v.abs() <= 6.0 * (110.0 - u) / 30.0)
                }),
            ),
            (
                "ellipse",
                Box::new(|u, v| (u / 60.0).powi(2) + (v / 25.0).powi(2) <= 1.0),
            ),
            (
                "round ellipse",
                Box::new(|u, v| (u / 36.0).powi(2) + (v / 28.0).powi(2) <= 1.0),
            ),
            (
                "notched disc",
                Box::new(|u, v| disc(0.0, 0.0, 34.0)(u, v) && !in_box(u, v, -8.0, 16.0, 8.0, 40.0)),
            ),
            (
                "spoon",
                Box::new(|u, v| {
                    in_box(u, v, -100.0, -5.0, 40.0, 5.0) || (u - 70.0).powi(2) / 900.0 + v * v / 400.0 <= 1.0
                }),
            ),
        ]
    }

    #[test]
    fn no_tool_is_split() {
        for (name, inside) in tools() {
            for deg in [0.0, 17.0, 45.0, 90.0, 128.0] {
                let mask = tool(deg, &inside);
                let parts = parts_of(&mask);
                assert_eq!(parts.len(), 1, "{name} at {deg} deg: {} parts", parts.len());
            }
        }
    }

    #[test]
    fn a_part_touches_the_border_only_when_its_own_pixels_do_and_keeps_its_own_pixels() {
        // Two coins, the left one cut by the image's left edge; a pin-hole in the right one.
        let mut mask = segmented(120, 80, |x, y| {
            disc(16.0, 40.0, 22.0)(x, y) || disc(58.0, 40.0, 22.0)(x, y)
        });
        mask.set(58, 40, false);
        let blobs = components_filled(&mask, MIN_AREA_PX);
        assert_eq!(blobs.len(), 1);
        assert!(blobs[0].touches_border);
        let parts = split_touching(blobs, &mask, MIN_AREA_PX);
        assert_eq!(parts.len(), 2);
        let (left, right) = (&parts[0], &parts[1]);
        assert!(left.origin.0 == 0 && left.touches_border);
        assert!(!right.touches_border);
        assert!(right.contains(58, 40), "the hole stays filled");
        assert_eq!(right.component_area_px + 1, right.filled_area_px);
        assert_eq!(left.component_area_px, left.filled_area_px);
    }

    #[test]
    fn parts_below_the_minimum_area_are_not_made() {
        let (mask, _) = discs_in_a_row(&[10.0, 30.0], 0.0, 0.0);
        let blobs = components_filled(&mask, MIN_AREA_PX);
        assert_eq!(
            split_touching(blobs.clone(), &mask, MIN_AREA_PX).len(),
            2,
            "a 10 px coin: ~314 px"
        );
        assert_eq!(split_touching(blobs, &mask, 400.0).len(), 1);
    }

    #[test]
    fn components_stay_in_raster_order_of_their_first_pixels() {
        // A lone coin whose first pixel lies between the two touching ones' first pixels.
        let mask = segmented(200, 100, |x, y| {
            disc(40.0, 50.0, 20.0)(x, y) || disc(79.0, 56.0, 20.0)(x, y) || disc(150.0, 53.0, 18.0)(x, y)
        });
        let blobs = components_filled(&mask, MIN_AREA_PX);
        assert_eq!(blobs.len(), 2);
        let parts = split_touching(blobs, &mask, MIN_AREA_PX);
        assert_eq!(parts.len(), 3);
        let firsts: Vec<(u32, u32)> = parts.iter().map(first_pixel).collect();
        assert!(firsts.windows(2).all(|w| w[0] < w[1]), "{firsts:?}");
    }
}
