//! Creases between touching objects: where two surfaces meet in a concave fold (a box standing
//! against a box, a can on a block, a banana against a block's face), and the cut-and-regrow that
//! turns cuts into separate components without losing the pixels the cuts took.
//!
//! 1. Normals: at pixel p with depth z, the reach is s = round([`NORMAL_REACH_M`] fx / z) px
//!    (clamped to [[`MIN_REACH_PX`], [`MAX_REACH_PX`]]: the same metric baseline at every depth,
//!    long enough that a sensor's millimetre noise tilts a normal by a few degrees only). The
//!    tangents are t_u = X(p + s e_u) - X(p - s e_u) and t_v likewise (one-sided, X(p + s e) - X(p)
//!    or X(p) - X(p - s e), where one end is missing), using only samples that are object
//!    candidates whose depth is within [`super::jump::jump_m`] of p's (another surface is not a
//!    tangent); n = t_v x t_u, unit, turned to face the camera (n_z < 0).
//! 2. Creases: along each image axis, the normals n_a at p - s e and n_b at p + s e and their
//!    points X_a, X_b. The fold is concave when (n_b - n_a) . (X_b - X_a) < 0 (on a convex ridge
//!    facing the camera the normals turn the way one walks, on a valley against it), and a crease
//!    when the normals are also more than [`CREASE_ANGLE_DEG`] apart, or more than
//!    [`COLOUR_CREASE_ANGLE_DEG`] apart where the colours at p - s e and p + s e differ by at
//!    least [`COLOUR_STEP_GREY`] (a softer fold is a boundary where a colour edge agrees: a jello
//!    box on a wooden block, a banana against it). Convex edges (a box's own corners, a can's rim)
//!    are never cut; a smooth concave surface (a bowl's inside) turns by a few degrees over a
//!    reach of 2 s, far below either angle.
//!
//!    Chosen on the shared depth scenes (`cargo test --test pipeline scene_accuracy`, with the
//!    rest of [`super::depth`]; matched of 86, pooled P, R): the plain angle alone, before the
//!    depth-hole rule, at 40, 60 and 90 degrees: 55, 0.53, 0.64 / 54, 0.67, 0.63 / 51, 0.68,
//!    0.59; with the hole rule at 60: 56, 0.68, 0.65; with colour at 35 degrees and 100 grey
//!    levels: 61, 0.70, 0.71 (at 25 / 30 / 33 / 37 / 40 degrees: 57 / 58 / 61 / 60 / 59; at 60 /
//!    80 / 120 / 140 grey levels: 59 / 60 / 61 / 58). The rendered scenes' 12 parts are found at
//!    every setting from 40 degrees up.
//! 3. Cut and regrow ([`regrow`], [`grow`], [`separate`]): the pixels kept after the cuts are labelled as
//!    8-connected pieces; the cut pixels are then given back, each to the piece that reaches it
//!    first in a breadth-first growth (4-neighbours) through the cut pixels; finally, of two
//!    8-adjacent pixels of different pieces, the one of the larger label is dropped, so that no two
//!    pieces touch and the objects stage sees them as separate components. A cut band a reach wide
//!    thus costs each object one pixel of outline, not the band.

use super::jump::jump_m;
use crate::geometry::camera::Pinhole;
use crate::geometry::{Point3, Vec3};
use crate::mask::bitmap::neighbours_4;
use std::collections::VecDeque;

/// The metric reach of a normal's tangents on each side, m.
pub const NORMAL_REACH_M: f64 = 0.006;

/// The shortest reach, px.
pub const MIN_REACH_PX: usize = 2;

/// The longest reach, px.
pub const MAX_REACH_PX: usize = 16;

/// Two normals a reach apart on either side of a concave fold further apart than this make a
/// crease, degrees.
pub const CREASE_ANGLE_DEG: f64 = 60.0;

/// With the colour image, a concave fold whose normals are further apart than this is a crease
/// too where the colour changes across it ([`COLOUR_STEP_GREY`]), degrees.
pub const COLOUR_CREASE_ANGLE_DEG: f64 = 35.0;

/// The Euclidean RGB distance between the two pixels whose normals are compared (a reach either
/// side of the fold) that makes a softer fold a crease, grey levels.
pub const COLOUR_STEP_GREY: f64 = 100.0;

/// The reach at depth `z_m` for a focal length of `f_px`, px.
pub fn reach_px(f_px: f64, z_m: f64) -> usize {
    ((NORMAL_REACH_M * f_px / z_m).round() as usize).clamp(MIN_REACH_PX, MAX_REACH_PX)
}

/// The crease pixels of a `width` x `height` depth frame `z_m` (module doc, 1 and 2): only where
/// `candidate` holds (object pixels by height); `colour`, the registered colour image, lets
/// softer folds with a colour edge count.
pub fn crease_pixels(
    z_m: &[f32],
    width: usize,
    height: usize,
    camera: &Pinhole,
    candidate: &[bool],
    colour: Option<&image::RgbImage>,
) -> Vec<bool> {
    let n = width * height;
    let point = |i: usize| -> Point3 {
        camera.point_at_depth(
            (i % width) as f64 + 0.5,
            (i / width) as f64 + 0.5,
            f64::from(z_m[i]),
        )
    };
    let reach: Vec<u8> = (0..n)
        .map(|i| {
            if candidate[i] {
                reach_px(camera.fx.min(camera.fy), f64::from(z_m[i])) as u8
            } else {
                0
            }
        })
        .collect();
    let mut normals: Vec<Option<Vec3>> = vec![None; n];
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            if !candidate[i] {
                continue;
            }
            let s = reach[i] as usize;
            let z0 = z_m[i];
            let limit = jump_m(f64::from(z0)) as f32;
            let usable = |j: usize| candidate[j] && (z_m[j] - z0).abs() <= limit;
            let tangent = |lo: Option<usize>, hi: Option<usize>| -> Option<Vec3> {
                let lo = lo.filter(|&j| usable(j));
                let hi = hi.filter(|&j| usable(j));
                let (a, b) = match (lo, hi) {
                    (Some(a), Some(b)) => (a, b),
                    (Some(a), None) => (a, i),
                    (None, Some(b)) => (i, b),
                    (None, None) => return None,
                };
                Some(point(b) - point(a))
            };
            let tu = tangent((x >= s).then(|| i - s), (x + s < width).then(|| i + s));
            let tv = tangent(
                (y >= s).then(|| i - s * width),
                (y + s < height).then(|| i + s * width),
            );
            let (Some(tu), Some(tv)) = (tu, tv) else {
                continue;
            };
            let c = tv.cross(&tu);
            let len = c.norm();
            if len <= 0.0 || !len.is_finite() {
                continue;
            }
            // Towards the camera (negative z), whichever way the tangents turned.
            let sign = if c.z > 0.0 { -1.0 } else { 1.0 };
            normals[i] = Some(c * (sign / len));
        }
    }
    let cos_limit = CREASE_ANGLE_DEG.to_radians().cos();
    let cos_colour = COLOUR_CREASE_ANGLE_DEG.to_radians().cos();
    let mut crease = vec![false; n];
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            if !candidate[i] {
                continue;
            }
            let s = reach[i] as usize;
            let pairs = [
                ((x >= s).then(|| i - s), (x + s < width).then(|| i + s)),
                (
                    (y >= s).then(|| i - s * width),
                    (y + s < height).then(|| i + s * width),
                ),
            ];
            crease[i] = pairs.into_iter().any(|pair| {
                let (Some(a), Some(b)) = pair else {
                    return false;
                };
                let (Some(na), Some(nb)) = (normals[a], normals[b]) else {
                    return false;
                };
                let cos = na.dot(&nb);
                if cos >= cos_colour {
                    return false;
                }
                if cos >= cos_limit {
                    let Some(rgb) = colour else { return false };
                    let ca = rgb.get_pixel((a % width) as u32, (a / width) as u32).0;
                    let cb = rgb.get_pixel((b % width) as u32, (b / width) as u32).0;
                    let d: f64 = (0..3)
                        .map(|k| (f64::from(ca[k]) - f64::from(cb[k])).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    if d < COLOUR_STEP_GREY {
                        return false;
                    }
                }
                let turn = (nb - na).dot(&(point(b) - point(a)));
                turn < 0.0
            });
        }
    }
    crease
}

/// Module doc, 3: `kept` (pixels left after the cuts) labelled as 8-connected pieces and the pixels
/// of `cut` given back to the piece that reaches them first through `cut`. Returns each pixel's
/// piece (0 = none) and the number of pieces; [`separate`] then parts them.
pub fn regrow(kept: &[bool], cut: &[bool], width: usize, height: usize) -> (Vec<u32>, u32) {
    let n = width * height;
    let mut label = vec![0u32; n];
    let mut queue = VecDeque::new();
    let mut next = 0u32;
    for start in 0..n {
        if !kept[start] || label[start] != 0 {
            continue;
        }
        next += 1;
        label[start] = next;
        queue.push_back(start);
        while let Some(i) = queue.pop_front() {
            let (x, y) = (i % width, i / width);
            for (dx, dy) in NEIGHBOURS_8 {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                    continue;
                }
                let j = ny as usize * width + nx as usize;
                if kept[j] && label[j] == 0 {
                    label[j] = next;
                    queue.push_back(j);
                }
            }
        }
    }
    grow(&mut label, cut, width, height, usize::MAX);
    (label, next)
}

/// The pieces of `label` grown into the pixels of `domain`, every piece at once (breadth first,
/// 4-neighbours), at most `steps` pixels from where they were.
pub fn grow(label: &mut [u32], domain: &[bool], width: usize, height: usize, steps: usize) {
    let n = width * height;
    let mut queue: VecDeque<(usize, usize)> = (0..n).filter(|&i| label[i] != 0).map(|i| (i, 0)).collect();
    while let Some((i, d)) = queue.pop_front() {
        if d >= steps {
            continue;
        }
        for j in neighbours_4(i, width, height) {
            if domain[j] && label[j] == 0 {
                label[j] = label[i];
                queue.push_back((j, d + 1));
            }
        }
    }
}

/// `label` with, of every two 8-adjacent pixels of different pieces, the one of the larger label
/// dropped (0): no two pieces touch, not even at a corner.
pub fn separate(label: &[u32], width: usize, height: usize) -> Vec<u32> {
    let n = width * height;
    (0..n)
        .map(|i| {
            let l = label[i];
            if l == 0 {
                return 0;
            }
            let (x, y) = (i % width, i / width);
            let touches_smaller = NEIGHBOURS_8.iter().any(|&(dx, dy)| {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                    return false;
                }
                let m = label[ny as usize * width + nx as usize];
                m != 0 && m < l
            });
            if touches_smaller { 0 } else { l }
        })
        .collect()
}

const NEIGHBOURS_8: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

#[cfg(test)]
mod tests {
    use super::*;

    const CAMERA: Pinhole = Pinhole {
        fx: 300.0,
        fy: 300.0,
        cx: 80.0,
        cy: 60.0,
    };

    /// A 160 x 120 frame of two planes meeting along the column X = 0 at 1 m, each tilted 45
    /// degrees about the vertical: Z = 1 + sign |X|, a ridge towards the camera for sign = 1, a
    /// valley for -1 (normals 90 degrees apart either way).
    fn fold(sign: f64) -> Vec<f32> {
        (0..120u32)
            .flat_map(|_| 0..160u32)
            .map(|u| {
                let a = (f64::from(u) + 0.5 - CAMERA.cx) / CAMERA.fx;
                (1.0 / (1.0 - sign * a.abs())) as f32
            })
            .collect()
    }

    #[test]
    fn a_valley_is_a_crease_that_parts_two_pieces_and_a_ridge_is_not() {
        let all = vec![true; 160 * 120];
        let valley = crease_pixels(&fold(-1.0), 160, 120, &CAMERA, &all, None);
        let columns = |c: &[bool]| -> Vec<usize> {
            let mut cols: Vec<usize> = (0..c.len()).filter(|&i| c[i]).map(|i| i % 160).collect();
            cols.sort_unstable();
            cols.dedup();
            cols
        };
        let cut_columns = columns(&valley);
        assert!(!cut_columns.is_empty(), "the valley is cut");
        // Only near the fold: within two reaches (2 px each at 1 m) of column 80.
        assert!(
            cut_columns.iter().all(|&u| u.abs_diff(80) <= 4),
            "{cut_columns:?}"
        );
        let kept: Vec<bool> = valley.iter().map(|c| !c).collect();
        let (pieces, count) = regrow(&kept, &valley, 160, 120);
        assert_eq!(count, 2);
        let parted = separate(&pieces, 160, 120);
        // Every pixel back but one column of the boundary.
        let lost = parted.iter().filter(|&&l| l == 0).count();
        assert_eq!(lost, 120, "one pixel per row parts the pieces");
        let ridge = crease_pixels(&fold(1.0), 160, 120, &CAMERA, &all, None);
        assert!(ridge.iter().all(|c| !c), "a convex edge is not cut");
    }

    #[test]
    fn a_softer_valley_is_a_crease_only_where_the_colour_changes_across_it() {
        // Each side tilted 22 degrees: normals 44 degrees apart, between the two angles.
        let slope = 22f64.to_radians().tan();
        let z: Vec<f32> = (0..120u32)
            .flat_map(|_| 0..160u32)
            .map(|u| {
                let a = (f64::from(u) + 0.5 - CAMERA.cx) / CAMERA.fx;
                (1.0 / (1.0 + slope * a.abs())) as f32
            })
            .collect();
        let all = vec![true; 160 * 120];
        let one_colour = image::RgbImage::from_pixel(160, 120, image::Rgb([120, 100, 80]));
        let two_colours = image::RgbImage::from_fn(160, 120, |u, _| {
            image::Rgb(if u < 80 { [200, 40, 30] } else { [60, 90, 200] })
        });
        let count = |c: Vec<bool>| c.iter().filter(|&&v| v).count();
        assert_eq!(count(crease_pixels(&z, 160, 120, &CAMERA, &all, None)), 0);
        assert_eq!(
            count(crease_pixels(&z, 160, 120, &CAMERA, &all, Some(&one_colour))),
            0
        );
        assert!(count(crease_pixels(&z, 160, 120, &CAMERA, &all, Some(&two_colours))) >= 120);
    }

    #[test]
    fn pieces_that_touch_at_a_corner_are_parted_and_a_lone_piece_is_whole() {
        // 4 x 3: piece 1 at (0,0)-(1,1), piece 2 at (2,2)-(3,2): corner contact at (1,1)-(2,2).
        let label = [1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 2, 2];
        let parted = separate(&label, 4, 3);
        assert_eq!(parted, [1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 0, 2]);
        let lone = [0, 3, 3, 0];
        assert_eq!(separate(&lone, 2, 2), lone);
    }
}
