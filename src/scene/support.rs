//! What stands on the support: a piece of object pixels is kept only if the support plane carries
//! it, judged by where its feet would be.
//!
//! A point X at height h above the plane n . X = c has its foot F = X - h n on the plane. Seen from
//! the camera, F's pixel q shows one of three things: the support itself (its depth z_q about F's
//! depth z_F), something nearer that hides it (z_q < z_F: the object itself, a part in front), or
//! something farther (z_q > z_F + [`SEE_THROUGH_M`]): the camera looks past the place where the
//! support would carry the point, so the plane does not reach there and the point stands on
//! something else (a desk, shelf or floor beyond the table's edge, a wall's clutter, a far room).
//! Feet outside the picture or on pixels without depth say nothing. A piece whose feet are seen
//! through for more than [`UNSUPPORTED_SHARE`] of those that say something is not on the support
//! and is dropped.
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
        match foot_seen_through(&x, plane, z_m, width, height, camera) {
            Some(true) => seen_through[l as usize] += 1,
            Some(false) => carried[l as usize] += 1,
            None => {}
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
    let foot = Point3::from(x.coords - plane.normal * plane.height_m(x));
    let (u, v) = camera.project(&foot)?;
    if u < 0.0 || v < 0.0 || u >= width as f64 || v >= height as f64 {
        return None;
    }
    let z_q = f64::from(z_m[v as usize * width + u as usize]);
    (z_q > 0.0).then_some(z_q > foot.z + SEE_THROUGH_M)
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

    #[test]
    fn a_box_on_the_table_is_carried_and_a_piece_beyond_its_end_is_not() {
        // Camera 20 cm above a table (y down: the table is Y = 0.2) that ends 1.5 m away, a wall
        // at 3 m behind; a box's front face at 1 m (10 cm tall), and a piece at 2 m floating
        // beside it, 5 to 20 cm above the table's plane, beyond the table's end.
        let (w, h) = (320usize, 240usize);
        let plane = Plane {
            normal: Vec3::new(0.0, -1.0, 0.0),
            offset_m: -0.2,
            rms_m: 0.0,
            inliers: 1000,
        };
        let mut z_m = vec![0f32; w * h];
        let mut labels = vec![0u32; w * h];
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let b = (v as f64 + 0.5 - CAMERA.cy) / CAMERA.fy;
                let table_z = if b > 0.0 { 0.2 / b } else { f64::INFINITY };
                z_m[i] = if table_z <= 1.5 { table_z as f32 } else { 3.0 };
                if (110..210).contains(&u) && (170..220).contains(&v) {
                    z_m[i] = 1.0;
                    labels[i] = 1;
                }
                if (235..285).contains(&u) && (120..157).contains(&v) {
                    z_m[i] = 2.0;
                    labels[i] = 2;
                }
            }
        }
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
}
