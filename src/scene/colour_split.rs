//! Touching objects of different colours: a filled component cut into its colour regions, by
//! Felzenszwalb and Huttenlocher's graph segmentation ("Efficient graph-based image segmentation",
//! IJCV 2004) restricted to the component, then regrouped so that a part's print stays the part's.
//!
//! 1. The graph: one node per pixel of the filled component, an edge between 8-neighbours both in
//!    it, weighted by the Euclidean RGB distance of the low-passed colours (grey levels).
//! 2. The segmentation: edges in increasing weight; two regions C1, C2 joined by an edge of
//!    weight w merge when w <= min(Int(C1) + k / |C1|, Int(C2) + k / |C2|), where Int(C) is the
//!    largest weight of C's minimum spanning tree (the region's own variation) and k =
//!    [`SCALE_GREY_PX`] sets how much larger than that a boundary must be while regions are small.
//!    A gradual change of light across a part keeps every step small, so a part stays one region;
//!    a boundary between a red box and a blue can is a step far above either side's variation.
//! 3. Small regions: then, again in increasing weight, any edge whose regions are smaller than
//!    the smallest part ([`min_part_px`]) merges them (FH's own post-processing).
//! 4. Print: a region that does not reach the component's outline (text, a logo, a window in a
//!    box) is enclosed by the part it is printed on and merges into the neighbour it shares the
//!    longest boundary with, until none is left; so does a region whose boundary with one
//!    neighbour is at least [`ENCLOSED_SHARE`] of its whole boundary (print reaching the outline
//!    at a corner; two touching parts share a small part of their boundaries).
//! 5. With a depth frame (the RGB-D route), two neighbouring regions stay apart only where their
//!    boundary is a change of depth too: fewer than [`DEPTH_AGREE_SHARE`] of its pixel pairs with
//!    depth on both sides differing by more than [`DEPTH_STEP_M`] make it print on one part, and
//!    the flattest such pair merges first. On the shared RGB-D scenes, without the colour split:
//!    P 0.66, R 0.56; with it and no depth rule: 0.48 / 0.70 (print cut off its parts); with the
//!    rule at 1 cm and 0.1: 0.68 / 0.59 (at 0.3: 0.67 / 0.57; at 0.05: 0.63 / 0.63).
//! 6. The component is replaced by its regions only when it has two or more; each region is a
//!    blob (holes filled) of at least the smallest part.
//!
//! The regions' union is the component: counts add up, nothing is lost or made. Applies on the
//! colour routes (a grey picture has no colour to tell parts apart) under `split_touching=on`.
//!
//! k was chosen on the scene benchmark (`cargo test --test pipeline scene_accuracy`): at 2500 the
//! real scenes of `../shared/data/scenes` match 13 of 90 objects (6 without the split), at 1200
//! 11, at 6000 10, at 15 000 6; the drawn scenes are unchanged from 1200 to 6000, and lose
//! precision from extra parts below (500) and above (15 000).
//!
//! Cost: the edges are sorted by a counting sort of their weights in quarter grey levels, so the
//! segmentation is linear in the component's pixels (union-find with path halving and union by
//! size); the print rule recounts the boundaries after each merge, over the few regions the
//! smallest part leaves (at most 20). Measured (release, best of 30 on the shared 2-core machine):
//! the ten-object scene's 12 components (32 000 px) 3.7 ms, beside 24 ms for the surface mask and
//! 2.0 ms for the neck split; the coins 3.1 ms; a 1280 x 720 photo's 109 components (56 000 px)
//! 8.1 ms.

use super::reference::SHADOW_MIN_RATIO;
use crate::mask::Mask;
use crate::mask::blur::gaussian_blur;
use crate::mask::component::{Blob, components_filled};
use image::{GrayImage, RgbImage};
use std::collections::HashMap;

/// FH's k, in grey levels times pixels: a region of n pixels takes in a neighbour across an edge up
/// to k / n above its own variation.
pub const SCALE_GREY_PX: f32 = 2500.0;

/// A region whose boundary with one neighbour is at least this share of its whole boundary merges
/// into it (print reaching the outline at one corner).
pub const ENCLOSED_SHARE: f64 = 0.8;

/// Boundary pixel pairs with depth on both sides, and those that are a change of depth.
type Steps = (u32, u32);

/// A boundary pixel pair whose depths differ by more than this is a change of depth, m.
pub const DEPTH_STEP_M: f32 = 0.01;

/// Two colour regions stay parts on the depth route only if at least this share of their boundary
/// pairs with depth is a change of depth.
pub const DEPTH_AGREE_SHARE: f64 = 0.1;

/// A region's mean within this of the darkened surface colour is shadow (grey levels).
pub const SHADOW_TOLERANCE_GREY: f64 = 12.0;

/// The smallest region made a part of its own, px: `min_area_px`, and at least this share of the
/// component (a colour change over a sliver of a large part is print, not a part).
pub const MIN_PART_SHARE: f64 = 0.05;

/// The smallest part of a component of `area_px` pixels.
pub fn min_part_px(area_px: u64, min_area_px: f64) -> u64 {
    (min_area_px.max(MIN_PART_SHARE * area_px as f64)).ceil() as u64
}

/// Union-find over the pixels of one component.
struct Forest {
    parent: Vec<u32>,
    size: Vec<u32>,
    /// Int(C): the largest edge weight joined into the region so far (its MST's largest).
    internal: Vec<f32>,
}

impl Forest {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
            internal: vec![0.0; n],
        }
    }

    fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let grand = self.parent[self.parent[i as usize] as usize];
            self.parent[i as usize] = grand;
            i = grand;
        }
        i
    }

    /// Joins the roots `a` and `b` through an edge of weight `w`; returns the new root.
    fn union(&mut self, a: u32, b: u32, w: f32) -> u32 {
        let (big, small) = if self.size[a as usize] >= self.size[b as usize] {
            (a, b)
        } else {
            (b, a)
        };
        self.parent[small as usize] = big;
        self.size[big as usize] += self.size[small as usize];
        let internal = self.internal[a as usize].max(self.internal[b as usize]).max(w);
        self.internal[big as usize] = internal;
        big
    }
}

/// The blobs of `blobs` (window coordinates of `rgb`, the picture the segmentation saw), each made
/// of touching parts of different colours replaced by its parts; `binary` is the segmentation the
/// blobs came from; `blur_sigma_px` the low-pass of the colours compared. With `depth_m` (one
/// depth per pixel of `rgb`, m, 0 = none), two regions stay parts only where their boundary is
/// also a change of depth ([`DEPTH_STEP_M`], [`DEPTH_AGREE_SHARE`]).
pub fn split_by_colour(
    blobs: Vec<Blob>,
    binary: &Mask,
    rgb: &RgbImage,
    blur_sigma_px: f64,
    min_area_px: f64,
    depth_m: Option<&[f32]>,
) -> Vec<Blob> {
    let mut out = Vec::with_capacity(blobs.len());
    for blob in blobs {
        match split_blob(&blob, binary, rgb, blur_sigma_px, min_area_px, depth_m) {
            Some(parts) => out.extend(parts),
            None => out.push(blob),
        }
    }
    out
}

/// The low-passed planes of the blob's box, with a margin so the low-pass sees real neighbours.
fn box_planes(blob: &Blob, rgb: &RgbImage, blur_sigma_px: f64) -> ([GrayImage; 3], usize, usize) {
    let margin = (3.0 * blur_sigma_px).ceil() as u32;
    let (ox, oy) = blob.origin;
    let x0 = ox.saturating_sub(margin);
    let y0 = oy.saturating_sub(margin);
    let x1 = (ox + blob.mask.width() + margin).min(rgb.width());
    let y1 = (oy + blob.mask.height() + margin).min(rgb.height());
    let planes = std::array::from_fn(|c| {
        let plane = GrayImage::from_fn(x1 - x0, y1 - y0, |x, y| {
            image::Luma([rgb.get_pixel(x0 + x, y0 + y)[c]])
        });
        gaussian_blur(&plane, blur_sigma_px)
    });
    (planes, (ox - x0) as usize, (oy - y0) as usize)
}

/// The regions of one blob, or `None` when it is one colour region.
fn split_blob(
    blob: &Blob,
    binary: &Mask,
    rgb: &RgbImage,
    blur_sigma_px: f64,
    min_area_px: f64,
    depth_m: Option<&[f32]>,
) -> Option<Vec<Blob>> {
    let min_part = min_part_px(blob.filled_area_px, min_area_px);
    if blob.filled_area_px < 2 * min_part {
        return None;
    }
    let (bw, bh) = (blob.mask.width() as usize, blob.mask.height() as usize);
    let inside = blob.mask.as_bytes();
    let (planes, dx, dy) = box_planes(blob, rgb, blur_sigma_px);
    let pw = planes[0].width() as usize;
    let colour = |i: usize| -> [f32; 3] {
        let (x, y) = (i % bw + dx, i / bw + dy);
        std::array::from_fn(|c| f32::from(planes[c].as_raw()[y * pw + x]))
    };
    let colours: Vec<[f32; 3]> = (0..bw * bh).map(colour).collect();
    // Edges (a, b, weight in quarter grey levels), bucketed by weight: a counting sort.
    const STEPS: f32 = 4.0;
    let buckets = (442.0 * STEPS) as usize + 1;
    let mut counts = vec![0u32; buckets + 1];
    let mut edges: Vec<(u32, u32, u16)> = Vec::with_capacity(4 * blob.filled_area_px as usize);
    for y in 0..bh {
        for x in 0..bw {
            let a = y * bw + x;
            if inside[a] == 0 {
                continue;
            }
            let neighbours = [
                (x + 1 < bw).then(|| a + 1),
                (y + 1 < bh).then(|| a + bw),
                (x + 1 < bw && y + 1 < bh).then(|| a + bw + 1),
                (x > 0 && y + 1 < bh).then(|| a + bw - 1),
            ];
            for b in neighbours.into_iter().flatten() {
                if inside[b] == 0 {
                    continue;
                }
                let d2: f32 = (0..3).map(|c| (colours[a][c] - colours[b][c]).powi(2)).sum();
                let q = ((d2.sqrt() * STEPS) as usize).min(buckets - 1) as u16;
                counts[q as usize + 1] += 1;
                edges.push((a as u32, b as u32, q));
            }
        }
    }
    for i in 1..counts.len() {
        counts[i] += counts[i - 1];
    }
    let mut sorted = vec![(0u32, 0u32, 0u16); edges.len()];
    for e in edges {
        let slot = &mut counts[e.2 as usize];
        sorted[*slot as usize] = e;
        *slot += 1;
    }
    let mut forest = Forest::new(bw * bh);
    for &(a, b, q) in &sorted {
        let (ra, rb) = (forest.find(a), forest.find(b));
        if ra == rb {
            continue;
        }
        let w = f32::from(q) / STEPS;
        let tau = |r: u32| forest.internal[r as usize] + SCALE_GREY_PX / forest.size[r as usize] as f32;
        if w <= tau(ra).min(tau(rb)) {
            forest.union(ra, rb, w);
        }
    }
    for &(a, b, q) in &sorted {
        let (ra, rb) = (forest.find(a), forest.find(b));
        if ra != rb
            && (u64::from(forest.size[ra as usize]) < min_part
                || u64::from(forest.size[rb as usize]) < min_part)
        {
            forest.union(ra, rb, f32::from(q) / STEPS);
        }
    }
    let mut region: Vec<u32> = (0..bw * bh)
        .map(|i| {
            if inside[i] == 0 {
                u32::MAX
            } else {
                forest.find(i as u32)
            }
        })
        .collect();
    let surface = surface_colour(blob, binary, &planes, dx, dy);
    let box_depth: Option<Vec<f32>> = depth_m.map(|z| {
        let (ox, oy, w) = (
            blob.origin.0 as usize,
            blob.origin.1 as usize,
            rgb.width() as usize,
        );
        (0..bw * bh).map(|i| z[(oy + i / bw) * w + ox + i % bw]).collect()
    });
    merge_print(&mut region, bw, bh, &colours, surface, box_depth.as_deref());
    let mut roots: Vec<u32> = region.iter().copied().filter(|&r| r != u32::MAX).collect();
    roots.sort_unstable();
    roots.dedup();
    if roots.len() < 2 {
        return None;
    }
    let (ww, wh) = (binary.width(), binary.height());
    let mut parts = Vec::with_capacity(roots.len());
    for root in roots {
        let part = Mask::from_fn(bw as u32, bh as u32, |x, y| {
            region[y as usize * bw + x as usize] == root
        });
        for mut piece in components_filled(&part, 1.0) {
            piece.origin = (blob.origin.0 + piece.origin.0, blob.origin.1 + piece.origin.1);
            piece.component_area_px = own_area(&piece, binary);
            piece.touches_border = piece.origin.0 == 0
                || piece.origin.1 == 0
                || piece.origin.0 + piece.mask.width() == ww
                || piece.origin.1 + piece.mask.height() == wh;
            parts.push(piece);
        }
    }
    Some(parts)
}

/// Pixels of the piece that the segmentation marked (not holes it filled).
fn own_area(piece: &Blob, binary: &Mask) -> u64 {
    let (ox, oy) = (i64::from(piece.origin.0), i64::from(piece.origin.1));
    let (pw, ph) = (piece.mask.width(), piece.mask.height());
    let mut n = 0;
    for y in 0..ph {
        for x in 0..pw {
            let (x, y) = (i64::from(x), i64::from(y));
            n += u64::from(piece.mask.get(x, y) && binary.get(ox + x, oy + y));
        }
    }
    n
}

/// Step 4 of the module doc: print merges into the part it lies on.
fn merge_print(
    region: &mut [u32],
    bw: usize,
    bh: usize,
    colours: &[[f32; 3]],
    surface: Option<[f64; 3]>,
    depth_m: Option<&[f32]>,
) {
    loop {
        // Per pair of neighbouring regions (lower root first): boundary pixel pairs with depth on
        // both sides, and those of them that differ by more than DEPTH_STEP_M.
        let mut steps: HashMap<(u32, u32), Steps> = HashMap::new();
        // Per region: boundary lengths to each neighbouring region, and whether it reaches the
        // outline (a 4-neighbour outside the component or the box).
        let mut shared: HashMap<u32, HashMap<u32, u32>> = HashMap::new();
        let mut outline: HashMap<u32, u32> = HashMap::new();
        for y in 0..bh {
            for x in 0..bw {
                let r = region[y * bw + x];
                if r == u32::MAX {
                    continue;
                }
                let neighbours = [
                    (x > 0).then(|| y * bw + x - 1),
                    (x + 1 < bw).then(|| y * bw + x + 1),
                    (y > 0).then(|| (y - 1) * bw + x),
                    (y + 1 < bh).then(|| (y + 1) * bw + x),
                ];
                for n in neighbours {
                    match n.map(|n| region[n]) {
                        None | Some(u32::MAX) => {
                            *outline.entry(r).or_default() += 1;
                        }
                        Some(other) if other != r => {
                            *shared.entry(r).or_default().entry(other).or_default() += 1;
                            if let (Some(z), Some(n)) = (depth_m, n)
                                && r < other
                                && z[y * bw + x] > 0.0
                                && z[n] > 0.0
                            {
                                let e = steps.entry((r, other)).or_default();
                                e.0 += 1;
                                e.1 += u32::from((z[y * bw + x] - z[n]).abs() > DEPTH_STEP_M);
                            }
                        }
                        Some(_) => {}
                    }
                }
            }
        }
        // The first region (by root) to merge, into its longest-shared neighbour.
        let mut merge: Option<(u32, u32)> = None;
        let mut keys: Vec<u32> = shared.keys().copied().collect();
        keys.sort_unstable();
        for r in keys {
            let neighbours = &shared[&r];
            let on_outline = outline.get(&r).copied().unwrap_or(0);
            let total: u32 = neighbours.values().sum::<u32>() + on_outline;
            let Some((&into, &longest)) = neighbours
                .iter()
                .max_by_key(|&(&n, &len)| (len, std::cmp::Reverse(n)))
            else {
                continue;
            };
            if on_outline == 0 || f64::from(longest) >= ENCLOSED_SHARE * f64::from(total) {
                merge = Some((r, into));
                break;
            }
        }
        if merge.is_none()
            && let Some(lit) = surface
        {
            // A region of the surface's colour, darker, is the shadow of the part beside it.
            let means = region_means(region, colours);
            let mut keys: Vec<u32> = shared.keys().copied().collect();
            keys.sort_unstable();
            for r in keys {
                if is_shadow(means[&r], lit)
                    && let Some((&into, _)) = shared[&r]
                        .iter()
                        .max_by_key(|&(&n, &len)| (len, std::cmp::Reverse(n)))
                {
                    merge = Some((r, into));
                    break;
                }
            }
        }
        if merge.is_none() && depth_m.is_some() {
            // Colour boundaries with no change of depth across them are print on one part: the
            // flattest pair first.
            let mut pairs: Vec<(&(u32, u32), &Steps)> = steps.iter().collect();
            pairs.sort_unstable();
            merge = pairs
                .into_iter()
                .filter(|&(_, &(n, jumps))| n > 0 && f64::from(jumps) < DEPTH_AGREE_SHARE * f64::from(n))
                .min_by(|a, b| {
                    let share = |&(n, j): &(u32, u32)| f64::from(j) / f64::from(n);
                    share(a.1).total_cmp(&share(b.1))
                })
                .map(|(&(a, b), _)| (b, a));
        }
        let Some((from, into)) = merge else {
            return;
        };
        region.iter_mut().filter(|r| **r == from).for_each(|r| *r = into);
    }
}

/// The mean colour of each region.
fn region_means(region: &[u32], colours: &[[f32; 3]]) -> HashMap<u32, [f64; 3]> {
    let mut sums: HashMap<u32, ([f64; 3], f64)> = HashMap::new();
    for (&r, colour) in region.iter().zip(colours) {
        if r != u32::MAX {
            let (sum, n) = sums.entry(r).or_insert(([0.0; 3], 0.0));
            for (s, &v) in sum.iter_mut().zip(colour) {
                *s += f64::from(v);
            }
            *n += 1.0;
        }
    }
    sums.into_iter()
        .map(|(r, (sum, n))| (r, sum.map(|s| s / n)))
        .collect()
}

/// Whether a region of mean colour `m` is the surface of colour `lit` in shadow: within
/// [`SHADOW_TOLERANCE_GREY`] of r lit for some r in [`SHADOW_MIN_RATIO`, 1] (the reference path's
/// rule, on a region's mean).
fn is_shadow(m: [f64; 3], lit: [f64; 3]) -> bool {
    let ll: f64 = lit.iter().map(|v| v * v).sum();
    if ll <= 0.0 {
        return false;
    }
    let r = (m.iter().zip(&lit).map(|(a, b)| a * b).sum::<f64>() / ll).clamp(SHADOW_MIN_RATIO, 1.0);
    let d2: f64 = m.iter().zip(&lit).map(|(a, b)| (a - r * b).powi(2)).sum();
    d2.sqrt() <= SHADOW_TOLERANCE_GREY
}

/// The mean colour of the surface around a blob: the pixels of the low-passed box (the blob's box
/// and margin) that the segmentation did not mark; `None` when there are none.
fn surface_colour(
    blob: &Blob,
    binary: &Mask,
    planes: &[GrayImage; 3],
    dx: usize,
    dy: usize,
) -> Option<[f64; 3]> {
    let (pw, ph) = (planes[0].width() as usize, planes[0].height() as usize);
    let (x0, y0) = (
        i64::from(blob.origin.0) - dx as i64,
        i64::from(blob.origin.1) - dy as i64,
    );
    let (mut sum, mut n) = ([0.0f64; 3], 0.0f64);
    for y in 0..ph {
        for x in 0..pw {
            if binary.get(x0 + x as i64, y0 + y as i64) {
                continue;
            }
            for (c, s) in sum.iter_mut().enumerate() {
                *s += f64::from(planes[c].as_raw()[y * pw + x]);
            }
            n += 1.0;
        }
    }
    (n > 0.0).then(|| sum.map(|s| s / n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::surface::{SurfaceSettings, surface_mask};
    use crate::scene::test_scenes::Noise;

    const MIN_AREA_PX: f64 = 64.0;
    const TABLE: [f64; 3] = [150.0, 140.0, 125.0];

    /// A 200 x 160 picture: the table, then each painter in turn (the last one wins), with
    /// Gaussian noise of 2 grey levels per channel.
    fn picture(painters: &[&dyn Fn(f64, f64) -> Option<[f64; 3]>]) -> RgbImage {
        let mut noise = Noise::new(7);
        RgbImage::from_fn(200, 160, |x, y| {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let colour = painters.iter().fold(TABLE, |c, p| p(px, py).unwrap_or(c));
            image::Rgb(colour.map(|v| (v + 2.0 * noise.normal()).round().clamp(0.0, 255.0) as u8))
        })
    }

    fn disc(cx: f64, cy: f64, r: f64, colour: [f64; 3]) -> impl Fn(f64, f64) -> Option<[f64; 3]> {
        move |x, y| ((x - cx).powi(2) + (y - cy).powi(2) <= r * r).then_some(colour)
    }

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64, colour: [f64; 3]) -> impl Fn(f64, f64) -> Option<[f64; 3]> {
        move |x, y| ((x0..x1).contains(&x) && (y0..y1).contains(&y)).then_some(colour)
    }

    /// The surface segmentation's components, then the colour split.
    fn parts(rgb: &RgbImage) -> (Vec<Blob>, Vec<Blob>) {
        let mask = surface_mask(rgb, &SurfaceSettings::default()).mask;
        let blobs = components_filled(&mask, MIN_AREA_PX);
        let parts = split_by_colour(blobs.clone(), &mask, rgb, 1.4, MIN_AREA_PX, None);
        (blobs, parts)
    }

    /// IoU of a blob with the pixels whose centres `inside` holds.
    fn iou(blob: &Blob, inside: impl Fn(f64, f64) -> bool) -> f64 {
        let (mut both, mut either) = (0u32, 0u32);
        for y in 0..160u32 {
            for x in 0..200u32 {
                let a = blob.contains(x, y);
                let b = inside(f64::from(x) + 0.5, f64::from(y) + 0.5);
                both += u32::from(a && b);
                either += u32::from(a || b);
            }
        }
        f64::from(both) / f64::from(either.max(1))
    }

    #[test]
    fn a_red_box_and_a_blue_can_touching_are_two_parts_that_add_up_to_their_component() {
        let red = rect(30.0, 40.0, 100.0, 120.0, [200.0, 40.0, 35.0]);
        let blue = disc(130.0, 80.0, 30.0, [40.0, 60.0, 190.0]);
        let rgb = picture(&[&red, &blue]);
        let (blobs, parts) = parts(&rgb);
        assert_eq!(blobs.len(), 1, "the two parts touch");
        assert_eq!(parts.len(), 2);
        let sum = |b: &[Blob], f: fn(&Blob) -> u64| b.iter().map(f).sum::<u64>();
        assert_eq!(
            sum(&parts, |b| b.filled_area_px),
            sum(&blobs, |b| b.filled_area_px)
        );
        assert_eq!(
            sum(&parts, |b| b.component_area_px),
            sum(&blobs, |b| b.component_area_px)
        );
        let box_iou = parts
            .iter()
            .map(|p| iou(p, |x, y| red(x, y).is_some()))
            .fold(0.0, f64::max);
        let can_iou = parts
            .iter()
            .map(|p| iou(p, |x, y| blue(x, y).is_some()))
            .fold(0.0, f64::max);
        // The boundary between them is one or two pixels off where the low-pass blends them.
        assert!(
            box_iou >= 0.93 && can_iou >= 0.93,
            "IoU {box_iou:.3}, {can_iou:.3}"
        );
    }

    #[test]
    fn print_shading_and_a_shadow_stay_with_their_part() {
        let box_ = rect(40.0, 40.0, 140.0, 120.0, [200.0, 40.0, 35.0]);
        let box_ = &box_;
        // A white label inside, and a yellow band across one corner, reaching the outline.
        let label = rect(60.0, 60.0, 100.0, 90.0, [235.0, 235.0, 230.0]);
        let band =
            move |x: f64, y: f64| (box_(x, y).is_some() && x + y < 100.0).then_some([230.0, 200.0, 40.0]);
        // The table darker (same chromaticity) below and right of the box: its shadow.
        let shadow = move |x: f64, y: f64| {
            ((45.0..152.0).contains(&x) && (45.0..132.0).contains(&y)).then_some(TABLE.map(|v| 0.6 * v))
        };
        let rgb = picture(&[&shadow, &box_, &label, &band]);
        let (blobs, parts) = parts(&rgb);
        assert_eq!(blobs.len(), 1);
        assert_eq!(parts.len(), 1, "print and shadow are not parts");
        // A part lit from one side: 80 grey levels of shading across its 100 px.
        let shaded = move |x: f64, y: f64| {
            box_(x, y).map(|_| {
                let t = (x - 40.0) / 100.0;
                [230.0 - 80.0 * t, 60.0 - 20.0 * t, 50.0 - 15.0 * t]
            })
        };
        let (_, parts) = self::parts(&picture(&[&shaded]));
        assert_eq!(parts.len(), 1, "shading is not a boundary");
    }

    #[test]
    fn with_depth_a_colour_boundary_cuts_only_where_the_depth_changes_across_it() {
        let red = rect(30.0, 40.0, 100.0, 120.0, [200.0, 40.0, 35.0]);
        let blue = disc(130.0, 80.0, 30.0, [40.0, 60.0, 190.0]);
        let rgb = picture(&[&red, &blue]);
        let mask = surface_mask(&rgb, &SurfaceSettings::default()).mask;
        let blobs = components_filled(&mask, MIN_AREA_PX);
        let depth = |can_m: f32| -> Vec<f32> {
            (0..160u32)
                .flat_map(|y| (0..200u32).map(move |x| (x, y)))
                .map(|(x, y)| {
                    if blue(f64::from(x) + 0.5, f64::from(y) + 0.5).is_some() {
                        can_m
                    } else {
                        1.0
                    }
                })
                .collect()
        };
        // The can 5 cm nearer than the box: two parts; at the box's depth (one face printed red and
        // blue): one.
        let nearer = depth(0.95);
        let flat = depth(1.0);
        let split = |z: &[f32]| split_by_colour(blobs.clone(), &mask, &rgb, 1.4, MIN_AREA_PX, Some(z)).len();
        assert_eq!((split(&nearer), split(&flat)), (2, 1));
    }

    #[test]
    fn the_smallest_part_is_the_minimum_area_or_a_twentieth_of_the_component() {
        assert_eq!(min_part_px(1000, 64.0), 64);
        assert_eq!(min_part_px(100_000, 64.0), 5000);
        assert_eq!(min_part_px(0, 64.0), 64);
    }
}
