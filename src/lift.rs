//! Lifting a planar grasp plan into 3-D: the object's top-surface plane from its stereo points
//! (RANSAC with a fixed seed, then least squares on the inliers), and every contact's viewing ray
//! intersected with it (docs/method.md section 6).
//!
//! Points: X = (u - cx) Z / fx, Y = (v - cy) Z / fy, Z = fx B / (d + doffs) at the pixel centres of
//! the object, in the rectified left camera's optical frame (m). The plane is n . X = c with |n| = 1
//! and n facing the camera (n_z < 0); the least squares fit is the smallest-eigenvalue eigenvector
//! of the inliers' scatter matrix (nalgebra's symmetric eigen-decomposition). A contact's inward
//! normal is lifted by intersecting the ray of contact + normal (1 px) with the plane and
//! projecting the difference into it; the approach is -n.
//!
//! It sits above [`crate::stereo`] (disparity, calibration) and [`crate::grasps`] (the planar plan
//! it gives 3-D fields); [`crate::pipeline`] composes them.

pub use crate::geometry::plane::{MIN_PLANE_POINTS, Plane, fit_plane};
use crate::geometry::{Point2, Point3, Vec2, Vec3, row_crossings, unit};
use crate::grasps::{Grasp, GraspLists};
use crate::stereo::{Calibration, DisparityMap};

/// Where the viewing ray of image position `p` meets the plane (`None` if parallel or behind).
pub fn intersect(plane: &Plane, calibration: &Calibration, p: Point2) -> Option<Point3> {
    plane.intersect_ray(calibration.ray(p.x, p.y))
}

/// The object's 3-D points (camera frame, m): valid disparities at pixel centres inside `outline`.
pub fn object_points(
    map: &DisparityMap,
    calibration: &Calibration,
    outline: &[Point2],
    bbox: [u32; 4],
) -> (Vec<Point3>, usize) {
    let mut points = Vec::new();
    let mut inside = 0usize;
    let [x0, y0, x1, y1] = bbox;
    let rows = y0..y1.min(map.height).max(y0);
    // The outline is the pixel contour (thousands of vertices): one pass per row, not per pixel.
    let crossings = row_crossings(outline, rows.clone());
    for (y, row) in rows.zip(&crossings) {
        // Crossings at or left of the pixel centre so far; inside iff an odd number lie right of it.
        let mut passed = 0;
        for x in x0..x1.min(map.width) {
            let (u, v) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            while passed < row.len() && row[passed] <= u {
                passed += 1;
            }
            if (row.len() - passed) % 2 == 0 {
                continue;
            }
            inside += 1;
            if let Some(z) = map.get(x, y).and_then(|d| calibration.depth_m(f64::from(d))) {
                points.push(calibration.point_at_depth(u, v, z));
            }
        }
    }
    (points, inside)
}

/// The contact's inward normal lifted into the plane (unit).
pub fn lift_direction(
    plane: &Plane,
    calibration: &Calibration,
    point: Point2,
    direction: Vec2,
) -> Option<Vec3> {
    let a = intersect(plane, calibration, point)?;
    let b = intersect(
        plane,
        calibration,
        Point2::new(point.x + direction.x, point.y + direction.y),
    )?;
    let d = b - a;
    unit(d - plane.normal * d.dot(&plane.normal))
}

pub fn lift_grasp(grasp: &mut Grasp, plane: &Plane, calibration: &Calibration) {
    for c in grasp.contacts.iter_mut() {
        c.point_m = intersect(plane, calibration, c.point);
        c.normal = lift_direction(plane, calibration, c.point, c.inward_normal);
    }
    grasp.approach = Some(-plane.normal);
}

/// Give every valid and best grasp its 3-D contacts, normals and approach.
pub fn lift_grasps(grasps: &mut GraspLists, plane: &Plane, calibration: &Calibration) {
    for g in grasps.valid.iter_mut().chain(grasps.best.iter_mut()) {
        lift_grasp(g, plane, calibration);
    }
}
