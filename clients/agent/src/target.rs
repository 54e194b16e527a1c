//! Which object the agent grasps when a target point is configured: the object nearest the point by
//! the distance from the point to its outline (0 inside), and a pixel deep inside that object to ask
//! the service for with `at=x,y`.
//!
//! Outline distance, not centroid distance: a target inside an object is nearest that object (0)
//! whatever the centroids of its neighbours, so the `at=target` request and the fallback agree, and
//! a long part whose end lies next to the target wins over a small one whose centre is a little
//! closer. The outline is the polygon of `contour.vertices` (within `fit_tolerance_px` of the pixel
//! boundary); an object without a polygon is measured by its bounding box. Ties go to the lower id
//! (the larger object).
//!
//! The pixel for `at`: among the pixel centres (i + 0.5, j + 0.5) of the object's box, strided so
//! that at most 64 x 64 are tried, the one inside the polygon farthest from its outline. Deep
//! inside, it is an object pixel although the polygon only approximates the pixels; without a
//! polygon, the box's centre pixel.
//!
//! A target in 3-D (`target_m`, a point of the robot base frame): the object of the answer's scene
//! part whose centroid, mapped into the base frame (p_base = base_from_camera * centroid_m), lies
//! nearest the point by Euclidean distance; objects without a centroid are skipped, ties go to the
//! lower id. Its pixel for `at` is the interior pixel of its outline when the answer planned it,
//! else the projection of its centroid through the scene's intrinsics.

use crate::wire::{Intrinsics, SceneObject, SceneObject3d};
use nalgebra::{Isometry3, Point3};

/// Most pixel centres tried per axis by [`interior_pixel`].
const SAMPLES_PER_AXIS: u32 = 64;

/// Distance from `p` to the segment a-b.
fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length2 = dx * dx + dy * dy;
    let t = if length2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - (a[0] + t * dx)).hypot(p[1] - (a[1] + t * dy))
}

/// Even-odd rule: whether `p` is inside the closed polygon.
fn inside_polygon(p: [f64; 2], vertices: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let mut j = vertices.len() - 1;
    for (i, &a) in vertices.iter().enumerate() {
        let b = vertices[j];
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Distance from `p` to the polygon's outline (not signed).
fn outline_gap(p: [f64; 2], vertices: &[[f64; 2]]) -> f64 {
    let n = vertices.len();
    (0..n)
        .map(|i| segment_distance(p, vertices[i], vertices[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// Distance from `target` (px) to the object's outline, 0 when inside; None when the object has
/// neither a polygon nor a box.
pub fn outline_distance_px(object: &SceneObject, target: [f64; 2]) -> Option<f64> {
    let vertices = &object.contour.vertices;
    if vertices.len() >= 3 {
        if inside_polygon(target, vertices) {
            return Some(0.0);
        }
        return Some(outline_gap(target, vertices));
    }
    let [x0, y0, x1, y1] = object.bbox?.map(f64::from);
    let dx = (x0 - target[0]).max(target[0] - x1).max(0.0);
    let dy = (y0 - target[1]).max(target[1] - y1).max(0.0);
    Some(dx.hypot(dy))
}

/// The object nearest `target` (px) and its distance, ties to the lower id.
pub fn nearest_object(objects: &[SceneObject], target: [f64; 2]) -> Option<(&SceneObject, f64)> {
    objects
        .iter()
        .filter_map(|o| outline_distance_px(o, target).map(|d| (o, d)))
        .min_by(|(a, da), (b, db)| da.total_cmp(db).then(a.id.cmp(&b.id)))
}

/// A pixel deep inside the object (see the module doc); None when it has no box.
pub fn interior_pixel(object: &SceneObject) -> Option<[u32; 2]> {
    let [x0, y0, x1, y1] = object.bbox?;
    if x1 <= x0 || y1 <= y0 {
        return None;
    }
    let centre = [(x0 + x1 - 1) / 2, (y0 + y1 - 1) / 2];
    let vertices = &object.contour.vertices;
    if vertices.len() < 3 {
        return Some(centre);
    }
    let stride_x = (x1 - x0).div_ceil(SAMPLES_PER_AXIS).max(1);
    let stride_y = (y1 - y0).div_ceil(SAMPLES_PER_AXIS).max(1);
    let mut deepest: Option<([u32; 2], f64)> = None;
    for y in (y0..y1).step_by(stride_y as usize) {
        for x in (x0..x1).step_by(stride_x as usize) {
            let p = [f64::from(x) + 0.5, f64::from(y) + 0.5];
            if !inside_polygon(p, vertices) {
                continue;
            }
            let depth = outline_gap(p, vertices);
            if deepest.is_none_or(|(_, d)| depth > d) {
                deepest = Some(([x, y], depth));
            }
        }
    }
    Some(deepest.map_or(centre, |(pixel, _)| pixel))
}

/// The scene object whose base-frame centroid is nearest `target_base_m`, and that distance (m).
pub fn nearest_in_base<'a>(
    objects: &'a [SceneObject3d],
    target_base_m: &Point3<f64>,
    base_from_camera: &Isometry3<f64>,
) -> Option<(&'a SceneObject3d, f64)> {
    objects
        .iter()
        .filter_map(|o| {
            let c = o.centroid_m?;
            if !c.iter().all(|v| v.is_finite()) {
                return None;
            }
            let in_base = base_from_camera * Point3::from(c);
            Some((o, (in_base - target_base_m).norm()))
        })
        .min_by(|(a, da), (b, db)| da.total_cmp(db).then(a.id.cmp(&b.id)))
}

/// The pixel a camera-frame point projects to (u = fx x / z + cx), when it lies in front of the
/// camera and inside a `width` x `height` image.
pub fn project_to_pixel(camera: &Intrinsics, point_m: [f64; 3], width: u32, height: u32) -> Option<[u32; 2]> {
    let [x, y, z] = point_m;
    if !(z.is_finite() && z > 0.0) {
        return None;
    }
    let u = (camera.fx * x / z + camera.cx).floor();
    let v = (camera.fy * y / z + camera.cy).floor();
    (u >= 0.0 && v >= 0.0 && u < f64::from(width) && v < f64::from(height)).then_some([u as u32, v as u32])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::Contour;
    use proptest::prelude::*;

    /// A rectangle object `[x0, y0, x1, y1]` px with its polygon.
    fn rectangle(id: u64, [x0, y0, x1, y1]: [u32; 4]) -> SceneObject {
        let [a, b, c, d] = [x0, y0, x1, y1].map(f64::from);
        SceneObject {
            id,
            centroid: Some([(a + c) / 2.0, (b + d) / 2.0]),
            bbox: Some([x0, y0, x1, y1]),
            contour: Contour {
                vertices: vec![[a, b], [a, d], [c, d], [c, b]],
            },
        }
    }

    #[test]
    fn a_target_inside_an_object_is_at_distance_zero_from_it() {
        let o = rectangle(0, [10, 10, 50, 30]);
        assert_eq!(outline_distance_px(&o, [20.0, 20.0]), Some(0.0));
        // Below the box: the gap to its lower edge, to 1e-12 px.
        let d = outline_distance_px(&o, [20.0, 40.0]).expect("distance");
        assert!((d - 10.0).abs() < 1e-12, "{d}");
        // Off a corner: the diagonal gap.
        let d = outline_distance_px(&o, [53.0, 34.0]).expect("distance");
        assert!((d - 5.0).abs() < 1e-12, "{d}");
    }

    #[test]
    fn the_nearest_outline_wins_over_the_nearest_centroid() {
        // A long bar whose end is 4 px from the target, and a small square whose centre is nearer
        // the target than the bar's centre but whose outline is 6 px away.
        let bar = rectangle(0, [0, 0, 200, 10]);
        let square = rectangle(1, [190, 20, 200, 30]);
        let objects = [bar, square];
        let (o, d) = nearest_object(&objects, [195.0, 14.0]).expect("nearest");
        assert_eq!(o.id, 0);
        assert!((d - 4.0).abs() < 1e-12, "{d}");
    }

    #[test]
    fn ties_go_to_the_lower_id_and_objects_without_geometry_are_skipped() {
        let left = rectangle(1, [0, 0, 10, 10]);
        let right = rectangle(0, [20, 0, 30, 10]);
        let nothing = SceneObject {
            id: 5,
            ..SceneObject::default()
        };
        let objects = [left, nothing, right];
        let (o, _) = nearest_object(&objects, [15.0, 5.0]).expect("nearest");
        assert_eq!(o.id, 0);
        assert!(nearest_object(&[], [0.0, 0.0]).is_none());
    }

    #[test]
    fn an_object_without_a_polygon_is_measured_by_its_box() {
        let o = SceneObject {
            id: 0,
            bbox: Some([10, 10, 20, 20]),
            ..SceneObject::default()
        };
        assert_eq!(outline_distance_px(&o, [15.0, 12.0]), Some(0.0));
        let d = outline_distance_px(&o, [25.0, 15.0]).expect("distance");
        assert!((d - 5.0).abs() < 1e-12, "{d}");
        assert_eq!(interior_pixel(&o), Some([14, 14]));
    }

    #[test]
    fn the_interior_pixel_of_an_l_shape_lies_in_its_thick_part_not_in_its_box_centre() {
        // An L: a 60 x 12 foot along the bottom and a 12 x 60 post on the left. The box's centre
        // (30, 30) is outside the L.
        let l = SceneObject {
            id: 0,
            centroid: None,
            bbox: Some([0, 0, 60, 60]),
            contour: Contour {
                vertices: vec![
                    [0.0, 0.0],
                    [0.0, 60.0],
                    [60.0, 60.0],
                    [60.0, 48.0],
                    [12.0, 48.0],
                    [12.0, 0.0],
                ],
            },
        };
        let [x, y] = interior_pixel(&l).expect("pixel");
        let p = [f64::from(x) + 0.5, f64::from(y) + 0.5];
        assert!(inside_polygon(p, &l.contour.vertices), "{p:?}");
        // At least 5.5 px from the outline: as deep as a 12 px thick limb allows, to a pixel.
        assert!(outline_gap(p, &l.contour.vertices) >= 5.0, "{p:?}");
    }

    fn solid(id: u64, centroid_m: Option<[f64; 3]>) -> SceneObject3d {
        SceneObject3d {
            id,
            centroid_m,
            ..SceneObject3d::default()
        }
    }

    #[test]
    fn the_nearest_object_in_the_base_frame_is_measured_after_the_hand_eye_transform() {
        use nalgebra::{Translation3, UnitQuaternion};
        // Camera 0.6 m above the base looking down (roll pi): camera (x, y, z) -> base (x + 0.4, -y, 0.6 - z).
        let base_from_camera = Isometry3::from_parts(
            Translation3::new(0.4, 0.0, 0.6),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
        );
        let objects = [
            solid(0, Some([0.1, 0.1, 0.55])),  // base (0.50, -0.10, 0.05)
            solid(1, None),                    // no depth on it: skipped
            solid(2, Some([0.1, -0.1, 0.55])), // base (0.50, 0.10, 0.05)
        ];
        let target = Point3::new(0.5, 0.08, 0.0);
        let (o, d) = nearest_in_base(&objects, &target, &base_from_camera).expect("nearest");
        assert_eq!(o.id, 2);
        // sqrt(0.02^2 + 0.05^2), to 1e-12 m.
        assert!(
            (d - (0.02f64.powi(2) + 0.05f64.powi(2)).sqrt()).abs() < 1e-12,
            "{d}"
        );
        // Read as camera coordinates (no transform), object 0 would be nearer (y 0.1 against -0.1):
        // the pick is made in the base frame.
        let (o, _) = nearest_in_base(&objects, &target, &Isometry3::identity()).expect("nearest");
        assert_eq!(o.id, 0);
    }

    #[test]
    fn equally_near_objects_go_to_the_lower_id_and_no_centroid_means_no_choice() {
        let objects = [solid(3, Some([1.0, 0.0, 0.0])), solid(1, Some([-1.0, 0.0, 0.0]))];
        let (o, _) = nearest_in_base(&objects, &Point3::origin(), &Isometry3::identity()).expect("nearest");
        assert_eq!(o.id, 1);
        assert!(nearest_in_base(&[solid(0, None)], &Point3::origin(), &Isometry3::identity()).is_none());
        let nan = [solid(0, Some([f64::NAN, 0.0, 1.0]))];
        assert!(nearest_in_base(&nan, &Point3::origin(), &Isometry3::identity()).is_none());
    }

    #[test]
    fn a_centroid_projects_to_its_pixel_only_in_front_of_the_camera_and_inside_the_image() {
        let camera = Intrinsics {
            fx: 500.0,
            fy: 500.0,
            cx: 320.0,
            cy: 240.0,
        };
        assert_eq!(
            project_to_pixel(&camera, [0.1, -0.05, 1.0], 640, 480),
            Some([370, 215])
        );
        assert_eq!(project_to_pixel(&camera, [0.1, 0.0, -1.0], 640, 480), None);
        assert_eq!(project_to_pixel(&camera, [1.0, 0.0, 1.0], 640, 480), None);
    }

    proptest! {
        #[test]
        fn the_interior_pixel_of_a_rectangle_is_inside_it_near_its_centre(
            x0 in 0u32..500, y0 in 0u32..500, w in 1u32..400, h in 1u32..400,
        ) {
            let o = rectangle(0, [x0, y0, x0 + w, y0 + h]);
            let [x, y] = interior_pixel(&o).expect("pixel");
            prop_assert!((x0..x0 + w).contains(&x) && (y0..y0 + h).contains(&y));
            // The deepest sampled centre: within one stride (and half a pixel) of the box's centre
            // along the shorter side, which decides the depth.
            let (cx, cy) = (f64::from(x0) + f64::from(w) / 2.0, f64::from(y0) + f64::from(h) / 2.0);
            let stride = f64::from(w.min(h).div_ceil(SAMPLES_PER_AXIS).max(1));
            let off = if w <= h { (f64::from(x) + 0.5 - cx).abs() } else { (f64::from(y) + 0.5 - cy).abs() };
            prop_assert!(off <= stride + 0.5, "pixel ({x}, {y}) is {off} px off the centre line");
        }
    }
}
