//! What stands on the support: a piece of object pixels is kept only if the support plane carries
//! it, judged by where its feet would be.
//!
//! A point X at height h above the plane n . X = c has its foot F = X - h n on the plane. Seen from
//! the camera, F's pixel q shows one of three things: the support itself (its depth z_q about F's
//! depth z_F), something nearer that hides it (z_q < z_F: the object itself, a part in front), or
//! something farther (z_q > z_F + [`SEE_THROUGH_M`]): the camera looks past the place where the
//! support would carry the point, so the plane does not reach there and the point stands on
//! something else (a desk, shelf or floor beyond the table's edge, a wall's clutter, a far room).
//! Feet outside the picture or on pixels without depth say nothing. A foot on a patch of the plane
//! (4-connected pixels within `min_height_m` of it) other than the largest counts as seen through
//! too, when that patch lies open beyond the support: pixels lower than the plane (by more than
//! `min_height_m`) join it to the largest patch or to the picture's edge. That is a second surface
//! at about the table's height across a gap (M2T2's robot on its stand behind the table, whose
//! base meets the plane while the stand around it is 3.5 cm lower, too little for the camera to
//! see past its feet); a patch that pieces or other things above the plane enclose (a bowl's
//! floor, the table between boxes or inside a cable's coil) is the support seen between objects.
//! A piece whose feet are seen through for more than [`UNSUPPORTED_SHARE`] of those that say
//! something is not on the support and is dropped. On the shared depth scenes the second-surface
//! rule drops M2T2's robot bases (every scene-level best grasp of M2T2 02 and two of M2T2 03's
//! were on them): pooled P 0.81 -> 0.85 with the same 62 of 86 matched.
//!
//! Every object standing on the table passes: the feet of its front faces are the table at its
//! base, those of its top hide under the object itself.
//!
//! A piece is also dropped when fewer than [`TALL_SHARE`] of its pixels stand [`TOP_FACTOR`] times
//! the smallest height above the plane: a piece that hovers just above the band everywhere is the
//! support's own warp or its far edge (the end of a sheet of paper, a table's rim), not an object
//! standing on it. On the shared depth scenes: pooled P 0.70 -> 0.72 with the same 61 of 86
//! matched, at any factor from 1.5 to 3 (at 4 the rendered table's flat box goes too) and any
//! share from 0.05 to 0.2 (0.71 at 0.01).

use crate::geometry::camera::Pinhole;
use crate::geometry::plane::Plane;
use crate::geometry::space::Point3;
use crate::mask::component::{Connectivity, flood_fill};

/// How much farther than a foot the camera must see at the foot's pixel for the foot to be seen
/// through, m.
pub const SEE_THROUGH_M: f64 = 0.03;

/// A piece with more than this share of its telling feet seen through is not on the support.
pub const UNSUPPORTED_SHARE: f64 = 0.5;

/// A piece stands on the support only if at least this share of its pixels ...
pub const TALL_SHARE: f64 = 0.05;

/// ... stand at least this many times the smallest height that counts above the plane.
pub const TOP_FACTOR: f64 = 2.0;

/// `labels` (0 = none, 1..=count pieces, row-major `width` x `height`) with every piece the support
/// plane does not carry, or that does not rise [`TOP_FACTOR`] `min_height_m` above it (module
/// doc), set to 0.
#[allow(clippy::too_many_arguments)]
pub fn drop_unsupported(
    labels: &mut [u32],
    count: u32,
    z_m: &[f32],
    width: usize,
    height: usize,
    camera: &Pinhole,
    plane: &Plane,
    min_height_m: f64,
) {
    let mut carried = vec![0u64; count as usize + 1];
    let mut seen_through = vec![0u64; count as usize + 1];
    let mut area = vec![0u64; count as usize + 1];
    let mut tall = vec![0u64; count as usize + 1];
    let top_m = TOP_FACTOR * min_height_m;
    let elsewhere = elsewhere_on_plane(labels, z_m, width, camera, plane, min_height_m);
    for (i, &l) in labels.iter().enumerate() {
        // Pixels without depth (a piece's joined holes) say nothing of where it stands.
        if l == 0 || z_m[i] <= 0.0 {
            continue;
        }
        let x = camera.point_at_depth(
            (i % width) as f64 + 0.5,
            (i / width) as f64 + 0.5,
            f64::from(z_m[i]),
        );
        let h = plane.height_m(&x);
        area[l as usize] += 1;
        tall[l as usize] += u64::from(h >= top_m);
        let Some((q, foot_z_m)) = foot_pixel(&x, plane, width, height, camera) else {
            continue;
        };
        let z_q = f64::from(z_m[q]);
        if z_q <= 0.0 {
            continue;
        }
        if z_q > foot_z_m + SEE_THROUGH_M || elsewhere[q] {
            seen_through[l as usize] += 1;
        } else {
            carried[l as usize] += 1;
        }
    }
    let keep: Vec<bool> = (0..=count as usize)
        .map(|l| {
            let told = carried[l] + seen_through[l];
            let stands = tall[l] as f64 >= TALL_SHARE * area[l] as f64;
            stands && (told == 0 || (seen_through[l] as f64) <= UNSUPPORTED_SHARE * told as f64)
        })
        .collect();
    for l in labels.iter_mut() {
        if !keep[*l as usize] {
            *l = 0;
        }
    }
}

/// Whether the camera sees past the foot of `x` on `plane` (module doc): `Some(true)` when the
/// depth at the foot's pixel is farther than the foot by more than [`SEE_THROUGH_M`], `Some(false)`
/// when it is the support there or something nearer hides it, `None` when the foot is outside the
/// picture, behind the camera, or on a pixel without depth.
pub fn foot_seen_through(
    x: &Point3,
    plane: &Plane,
    z_m: &[f32],
    width: usize,
    height: usize,
    camera: &Pinhole,
) -> Option<bool> {
    let (q, foot_z_m) = foot_pixel(x, plane, width, height, camera)?;
    let z_q = f64::from(z_m[q]);
    (z_q > 0.0).then_some(z_q > foot_z_m + SEE_THROUGH_M)
}

/// The pixel (row-major index) that shows the foot of `x` on `plane`, with the foot's depth, m;
/// `None` when the foot is behind the camera or outside the picture.
fn foot_pixel(
    x: &Point3,
    plane: &Plane,
    width: usize,
    height: usize,
    camera: &Pinhole,
) -> Option<(usize, f64)> {
    let foot = Point3::from(x.coords - plane.normal * plane.height_m(x));
    let (u, v) = camera.project(&foot)?;
    if u < 0.0 || v < 0.0 || u >= width as f64 || v >= height as f64 {
        return None;
    }
    Some((v as usize * width + u as usize, foot.z))
}

/// Per pixel: it shows the plane (has depth within `min_height_m` of it) but on another patch
/// than the largest, one that the largest reaches across pixels below the plane (module doc). A
/// patch that pieces or anything above the plane enclose (a bowl's floor, the table between
/// three boxes) is the support seen between objects, not a surface beyond it.
fn elsewhere_on_plane(
    labels: &[u32],
    z_m: &[f32],
    width: usize,
    camera: &Pinhole,
    plane: &Plane,
    min_height_m: f64,
) -> Vec<bool> {
    let height = z_m.len() / width;
    // h = z (n . r) - c on the pixel's ray r = ((u - cx) / fx, (v - cy) / fy, 1): per column and
    // per row parts, not a point per pixel.
    let n = plane.normal;
    let column: Vec<f64> = (0..width)
        .map(|x| n.x * (x as f64 + 0.5 - camera.cx) / camera.fx)
        .collect();
    let mut on_plane = vec![false; z_m.len()];
    let mut below = vec![false; z_m.len()];
    for y in 0..height {
        let row = n.y * (y as f64 + 0.5 - camera.cy) / camera.fy + n.z;
        for (x, along) in column.iter().enumerate() {
            let i = y * width + x;
            let z = f64::from(z_m[i]);
            let height_m = z * (along + row) - plane.offset_m;
            on_plane[i] = z > 0.0 && height_m.abs() <= min_height_m;
            below[i] = z > 0.0 && height_m < -min_height_m;
        }
    }
    // The largest patch: each patch filled in turn (ON -> SEEN), the winner's runs kept.
    const ON: u8 = 1;
    const SEEN: u8 = 2;
    let mut buf: Vec<u8> = on_plane.iter().map(|&p| if p { ON } else { 0 }).collect();
    let mut stack = Vec::new();
    let (mut largest, mut largest_px) = (Vec::new(), 0u64);
    let mut runs = Vec::new();
    for seed in 0..z_m.len() {
        if buf[seed] != ON {
            continue;
        }
        runs.clear();
        let filled = flood_fill(
            &mut buf,
            width,
            height,
            (seed % width, seed / width),
            ON,
            SEEN,
            Connectivity::Four,
            &mut stack,
            |y, x0, x1| runs.push((y, x0, x1)),
        );
        if filled > largest_px {
            largest_px = filled;
            std::mem::swap(&mut largest, &mut runs);
        }
    }
    if largest_px == 0 {
        return on_plane;
    }
    let mut main = vec![false; z_m.len()];
    for &(y, x0, x1) in &largest {
        main[y * width + x0..=y * width + x1].fill(true);
    }
    // The gaps a camera sees down into: the plane's other patches and what lies below it. Those
    // that meet the largest patch or the picture's edge, and the patches they reach, lie open
    // beyond the support; a patch reached only across what stands above the plane (a cable's
    // turns round the table inside a coil, though not all of them made a piece) is enclosed.
    const GAP: u8 = 1;
    const OPEN: u8 = 2;
    let mut gap: Vec<u8> = (0..z_m.len())
        .map(|i| u8::from(labels[i] == 0 && !main[i] && (on_plane[i] || below[i])) * GAP)
        .collect();
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            let at_edge = x == 0 || y == 0 || x + 1 == width || y + 1 == height;
            if gap[i] == GAP && (at_edge || main[i - 1] || main[i + 1] || main[i - width] || main[i + width])
            {
                flood_fill(
                    &mut gap,
                    width,
                    height,
                    (x, y),
                    GAP,
                    OPEN,
                    Connectivity::Four,
                    &mut stack,
                    |_, _, _| {},
                );
            }
        }
    }
    (0..z_m.len())
        .map(|i| on_plane[i] && !main[i] && gap[i] == OPEN)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec3;

    const CAMERA: Pinhole = Pinhole {
        fx: 500.0,
        fy: 500.0,
        cx: 160.0,
        cy: 120.0,
    };

    /// The table 20 cm below the camera (y down: Y = 0.2), its normal towards the camera.
    fn table() -> Plane {
        Plane {
            normal: Vec3::new(0.0, -1.0, 0.0),
            offset_m: -0.2,
            rms_m: 0.0,
            inliers: 1000,
        }
    }

    /// The depth of that table's plane in pixel row `v` (infinite at and above the horizon), m.
    fn table_depth_m(v: usize) -> f64 {
        let b = (v as f64 + 0.5 - CAMERA.cy) / CAMERA.fy;
        if b > 0.0 { 0.2 / b } else { f64::INFINITY }
    }

    /// A `width` x `height` frame's depths (m) and pieces, pixel by pixel from `at(u, v, the
    /// table's depth in row v)`.
    fn paint(
        width: usize,
        height: usize,
        at: impl Fn(usize, usize, f64) -> (f64, u32),
    ) -> (Vec<f32>, Vec<u32>) {
        (0..width * height)
            .map(|i| {
                let (u, v) = (i % width, i / width);
                let (z, piece) = at(u, v, table_depth_m(v));
                (z as f32, piece)
            })
            .unzip()
    }

    #[test]
    fn a_box_on_the_table_is_carried_and_a_piece_beyond_its_end_is_not() {
        // Camera 20 cm above a table (y down: the table is Y = 0.2) that ends 1.5 m away, a wall
        // at 3 m behind; a box's front face at 1 m (10 cm tall), and a piece at 2 m floating
        // beside it, 5 to 20 cm above the table's plane, beyond the table's end.
        let (w, h) = (320usize, 240usize);
        let plane = table();
        let (z_m, mut labels) = paint(w, h, |u, v, table_z| {
            if (110..210).contains(&u) && (170..220).contains(&v) {
                (1.0, 1)
            } else if (235..285).contains(&u) && (120..157).contains(&v) {
                (2.0, 2)
            } else {
                (if table_z <= 1.5 { table_z } else { 3.0 }, 0)
            }
        });
        let mut flat = labels.clone();
        drop_unsupported(&mut labels, 2, &z_m, w, h, &CAMERA, &plane, 0.01);
        assert!(labels.contains(&1), "the box stays");
        assert!(!labels.contains(&2), "the floating piece goes");
        // With a smallest height of 6 cm the box (at most 10 cm) has 1 cm in 5 above 12 cm: none.
        drop_unsupported(&mut flat, 2, &z_m, w, h, &CAMERA, &plane, 0.06);
        assert!(
            !flat.contains(&1),
            "a piece lower than twice the smallest height goes"
        );
    }

    /// Camera 20 cm above a table (Y = 0.2) that ends 1.5 m away, then the floor 50 cm lower, then
    /// a second table at the first one's height from 1.8 to 2.6 m, a wall at 3 m. Box 1 (4 cm of
    /// front face at 2 m) stands on the second table; piece 2, a ring on the first table (a bowl's
    /// wall, one stretch of it not part of the piece), encloses a patch of it. Returns depths,
    /// pieces, the frame's size and the plane.
    fn two_tables() -> (Vec<f32>, Vec<u32>, usize, usize, Plane) {
        let (w, h) = (320usize, 240usize);
        let (z_m, labels) = paint(w, h, |u, v, table_z| {
            let ring = (u as i64 - 100).abs().max((v as i64 - 215).abs());
            if (150..170).contains(&u) && (160..170).contains(&v) {
                (2.0, 1)
            } else if (6..10).contains(&ring) {
                // A stretch of the wall stands above the plane without being a piece.
                let piece = if u > 105 && (213..218).contains(&v) { 0 } else { 2 };
                (table_z - 0.3, piece)
            } else if table_z <= 1.5 || (1.8..=2.6).contains(&table_z) {
                (table_z, 0)
            } else if table_z < 1.8 {
                // The floor, 0.5 m below: 0.7 m below the camera on the same ray.
                (table_z * 0.7 / 0.2, 0)
            } else {
                (3.0, 0)
            }
        });
        (z_m, labels, w, h, table())
    }

    #[test]
    fn a_patch_of_the_plane_across_a_gap_is_elsewhere_and_one_inside_a_piece_is_not() {
        let (z_m, labels, w, _, plane) = two_tables();
        let elsewhere = elsewhere_on_plane(&labels, &z_m, w, &CAMERA, &plane, 0.01);
        let at = |u: usize, v: usize| elsewhere[v * w + u];
        assert!(at(250, 165), "the second table is elsewhere");
        assert!(!at(250, 220), "the first table is the support");
        assert!(
            !at(100, 215),
            "the table inside the ring is the support seen between"
        );
        assert!(!at(250, 180), "the floor is not on the plane");
    }

    #[test]
    fn a_box_on_a_second_table_at_the_same_height_is_not_carried() {
        let (z_m, mut labels, w, h, plane) = two_tables();
        drop_unsupported(&mut labels, 2, &z_m, w, h, &CAMERA, &plane, 0.01);
        assert!(!labels.contains(&1), "the box on the second table goes");
        assert!(labels.contains(&2), "the ring on the first table stays");
    }
}
