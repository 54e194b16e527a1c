//! Objects against a depth frame of the empty scene: a pixel stands in front of the empty scene
//! when its depth is nearer than the empty scene's by more than `min_height_m` along its viewing
//! ray, (z_empty - z) |r| > min_height_m with r = ((u - cx) / fx, (v - cy) / fy, 1). Fixtures that
//! stand on the support (a tote's walls, clamps, a robot's base) are in both frames and drop out.
//!
//! An object of height h seen along a ray at any angle to the support's normal has at least h of
//! ray between its top and what lies behind it, so `min_height_m` keeps every part the height
//! rule keeps. Where the empty scene has no depth (its own shadows), the height rule alone decides.

use crate::decode::DepthFrame;
use crate::geometry::camera::Pinhole;
use crate::mask::Mask;

/// Clears the pixels of `mask` (the frame's object pixels by height) that do not stand in front of
/// `empty` (module doc).
pub fn keep_in_front(
    mask: &mut Mask,
    frame: &DepthFrame,
    empty: &DepthFrame,
    camera: &Pinhole,
    min_height_m: f64,
) {
    let w = frame.width as usize;
    let out = mask.as_bytes_mut();
    for (i, (&z, &z_empty)) in frame.z_m.iter().zip(&empty.z_m).enumerate() {
        if out[i] == 0 || z_empty <= 0.0 {
            continue;
        }
        let (u, v) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
        let ray_length = camera.ray(u, v).norm();
        if (f64::from(z_empty) - f64::from(z)) * ray_length <= min_height_m {
            out[i] = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_the_empty_scene_holds_drops_out_and_what_it_lacks_stays() {
        let camera = Pinhole {
            fx: 100.0,
            fy: 100.0,
            cx: 2.0,
            cy: 0.5,
        };
        // One row: a fixture (0.9 m in both), a part (0.9 m before a 1 m table), a part over the
        // empty scene's hole, a part 5 mm proud of its surface.
        let frame = DepthFrame {
            width: 4,
            height: 1,
            z_m: vec![0.9, 0.9, 0.9, 0.995],
        };
        let empty = DepthFrame {
            width: 4,
            height: 1,
            z_m: vec![0.9, 1.0, 0.0, 1.0],
        };
        let mut mask = Mask::from_fn(4, 1, |_, _| true);
        keep_in_front(&mut mask, &frame, &empty, &camera, 0.01);
        let kept: Vec<bool> = (0..4).map(|x| mask.get(x, 0)).collect();
        assert_eq!(kept, [false, true, true, false]);
    }
}
