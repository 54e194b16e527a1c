//! Dropouts the support encloses: a region without depth that lies on the support beside one
//! object is that object's (glass below its rim, a black marker, a shiny part's flank).
//!
//! A table's own surface returns depth; a sensor loses it on what it cannot see (transparent or
//! very dark parts) and in the shadow its projector casts beside a part. Take a 4-connected region
//! of pixels without depth that belongs to no piece yet. Its rim is the set of pixels 4-adjacent to
//! it: piece pixels, and pixels with depth that no piece holds. The region joins piece p when
//! 1. it does not reach the picture's edge (what lies beyond the edge is unknown),
//! 2. at most [`BEYOND_SHARE`] of its rim pixels with depth and no piece lie more than
//!    [`SEE_THROUGH_M`] below the support plane: the camera does not look past the table's edge
//!    there (the far room's dropout, the floor's), so the support carries the region,
//! 3. p holds at least [`ONE_OBJECT_SHARE`] of its rim pixels that are pieces': the region is one
//!    object's, not the gap between two.
//!
//! A region that touches no piece stays out: with no depth anywhere it could not be lifted to 3-D.
//! Small holes at an outline ([`super::depth::HOLE_REACH_PX`]) are taken before this, so what
//! this adds are the regions too large for that reach.
//!
//! Only a depth sensor's dropouts are joined ([`Dropouts::Sensor`]). A stereo matcher's missing
//! pixels ([`Dropouts::Unmatched`]) are mostly the band beside each object that one camera sees and
//! the other does not, the background's: joined, they moved the rendered stereo scenes' contacts
//! off the parts (the touching pair's median 2.2 mm, the tote's 90th percentile 11.5 mm, against
//! 2 mm and 7.8 mm allowed).
//!
//! On the 16 shared depth scenes (`cargo test --test pipeline scene_accuracy -- --nocapture`):
//! matched 61 -> 62 of 86, pooled P 0.79 -> 0.81, mean IoU 0.77 -> 0.78. YCB 0002's black marker
//! is found (IoU 0.57 and 0.69 in its two frames, from 0.00 and 0.57); ClearGrasp's first
//! upright bottle grows from its rim (IoU 0.17) to IoU 0.48 with its body, under the 0.5 that
//! matches; one glass flower of the second ClearGrasp frame falls from IoU 0.59 to 0.39 (its
//! crescent of dropout lies mostly outside the glass); and YCB 0002 frame 20's merged gelatin box
//! and wooden block grows to IoU 0.53 with the block, a match that is not a split. The share
//! thresholds change nothing from 0.02 to 0.2 (rule 2) and from 0.6 to 0.8 (rule 3) but the
//! flower; a rim 1 cm below the plane instead of [`SEE_THROUGH_M`] needs a share of 0.1.

use super::support::SEE_THROUGH_M;
use crate::geometry::camera::Pinhole;
use crate::geometry::plane::Plane;
use crate::mask::bitmap::neighbours_4;

/// What a depth frame's pixels without depth are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dropouts {
    /// A depth sensor's: what it cannot see (glass, black, shiny) and its projector's shadow.
    Sensor,
    /// A stereo matcher's: no match found (occluded bands beside objects, textureless patches).
    Unmatched,
}

/// A dropout whose rim lies beyond the support (rule 2) for more than this share is not carried.
pub const BEYOND_SHARE: f64 = 0.05;

/// Of a dropout's rim pixels on pieces, one piece must hold at least this share (rule 3).
pub const ONE_OBJECT_SHARE: f64 = 0.8;

/// `labels` (0 = none, pieces > 0, row-major `width` x `height`) with every enclosed dropout
/// joined to its piece (module doc).
pub fn join_enclosed(
    labels: &mut [u32],
    z_m: &[f32],
    width: usize,
    height: usize,
    camera: &Pinhole,
    plane: &Plane,
) {
    let n = width * height;
    let mut seen = vec![false; n];
    let mut region = Vec::new();
    let mut stack = Vec::new();
    for start in 0..n {
        if seen[start] || z_m[start] > 0.0 || labels[start] != 0 {
            continue;
        }
        region.clear();
        stack.push(start);
        seen[start] = true;
        let mut at_edge = false;
        let (mut rim_free, mut rim_beyond) = (0usize, 0usize);
        let mut touched: Vec<(u32, usize)> = Vec::new();
        while let Some(i) = stack.pop() {
            region.push(i);
            let (x, y) = (i % width, i / width);
            at_edge |= x == 0 || y == 0 || x + 1 == width || y + 1 == height;
            for j in neighbours_4(i, width, height) {
                if labels[j] != 0 {
                    match touched.iter_mut().find(|(l, _)| *l == labels[j]) {
                        Some((_, count)) => *count += 1,
                        None => touched.push((labels[j], 1)),
                    }
                } else if z_m[j] > 0.0 {
                    let p = camera.point_at_depth(
                        (j % width) as f64 + 0.5,
                        (j / width) as f64 + 0.5,
                        f64::from(z_m[j]),
                    );
                    rim_free += 1;
                    rim_beyond += usize::from(plane.height_m(&p) < -SEE_THROUGH_M);
                } else if !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        if at_edge || rim_beyond as f64 > BEYOND_SHARE * rim_free as f64 {
            continue;
        }
        let on_pieces: usize = touched.iter().map(|&(_, count)| count).sum();
        let Some(&(label, count)) = touched.iter().max_by_key(|&&(_, count)| count) else {
            continue;
        };
        if (count as f64) < ONE_OBJECT_SHARE * on_pieces as f64 {
            continue;
        }
        for &i in &region {
            labels[i] = label;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec3;

    const CAMERA: Pinhole = Pinhole {
        fx: 500.0,
        fy: 500.0,
        cx: 80.0,
        cy: 60.0,
    };
    const W: usize = 160;
    const H: usize = 120;

    /// A table facing the camera 1 m away (the plane z = 1), and `labels` all 0.
    fn table() -> (Vec<f32>, Vec<u32>, Plane) {
        let plane = Plane {
            normal: Vec3::new(0.0, 0.0, -1.0),
            offset_m: -1.0,
            rms_m: 0.0,
            inliers: 1000,
        };
        (vec![1.0; W * H], vec![0; W * H], plane)
    }

    fn rect<T: Copy>(values: &mut [T], (u0, u1, v0, v1): (usize, usize, usize, usize), value: T) {
        for v in v0..v1 {
            for u in u0..u1 {
                values[v * W + u] = value;
            }
        }
    }

    fn count(labels: &[u32], (u0, u1, v0, v1): (usize, usize, usize, usize), label: u32) -> usize {
        (v0..v1)
            .flat_map(|v| (u0..u1).map(move |u| v * W + u))
            .filter(|&i| labels[i] == label)
            .count()
    }

    #[test]
    fn a_dropout_on_the_table_beside_one_object_is_that_object_s() {
        let (mut z, mut labels, plane) = table();
        // A box's top at 0.9 m (piece 1) and, below it, its body without depth (glass).
        rect(&mut z, (40, 80, 20, 40), 0.9);
        rect(&mut labels, (40, 80, 20, 40), 1);
        rect(&mut z, (40, 80, 40, 90), 0.0);
        join_enclosed(&mut labels, &z, W, H, &CAMERA, &plane);
        assert_eq!(count(&labels, (40, 80, 40, 90), 1), 40 * 50);
        assert_eq!(count(&labels, (0, W, 0, H), 1), 40 * 70, "nothing of the table");
    }

    #[test]
    fn a_dropout_between_two_objects_at_the_edge_beyond_the_table_or_alone_stays_out() {
        let (mut z, mut labels, plane) = table();
        // Between two pieces, each holding half its piece rim.
        rect(&mut labels, (20, 40, 20, 40), 1);
        rect(&mut labels, (50, 70, 20, 40), 2);
        rect(&mut z, (40, 50, 20, 40), 0.0);
        // At the picture's edge beside piece 3.
        rect(&mut labels, (100, 120, 0, 20), 3);
        rect(&mut z, (120, W, 0, 20), 0.0);
        // Beside piece 4 with the camera seeing 10 cm past the table round it (its far edge).
        rect(&mut labels, (100, 120, 60, 80), 4);
        rect(&mut z, (119, 150, 58, 82), 1.1);
        rect(&mut z, (120, 140, 60, 80), 0.0);
        // Alone on the table.
        rect(&mut z, (20, 40, 80, 100), 0.0);
        let before = labels.clone();
        join_enclosed(&mut labels, &z, W, H, &CAMERA, &plane);
        assert_eq!(labels, before);
        // The same dropout beside piece 4 with the table round it is joined.
        rect(&mut z, (119, 150, 58, 82), 1.0);
        rect(&mut z, (120, 140, 60, 80), 0.0);
        join_enclosed(&mut labels, &z, W, H, &CAMERA, &plane);
        assert_eq!(count(&labels, (120, 140, 60, 80), 4), 20 * 20);
    }
}
