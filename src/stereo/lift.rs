//! Lifting a planar grasp plan into 3-D: the object's top-surface plane from its stereo points
//! (RANSAC with a fixed seed, then least squares on the inliers), and every contact's viewing ray
//! intersected with it (PAPER.md section 6).
//!
//! Points: X = (u - cx) Z / fx, Y = (v - cy) Z / fy, Z = fx B / (d + doffs) at the pixel centres of
//! the object. The plane is n . X = c with |n| = 1 and n facing the camera (n_z < 0); the least
//! squares fit is the smallest-eigenvalue eigenvector of the inliers' scatter matrix. A contact's
//! inward normal is lifted by intersecting the ray of contact + normal (1 px) with the plane and
//! projecting the difference into it; the approach is -n.

use super::Vec3;
use super::calibration::Calibration;
use super::disparity::DisparityMap;
use crate::geometry::{Point2, Vec2, row_crossings};
use crate::grasps::{Grasp, GraspLists};
use serde::Serialize;

/// The fitted top plane: n . X = offset_m, n unit, facing the camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Plane {
    pub normal: Vec3,
    pub offset_m: f64,
    /// RMS distance of the inliers from the plane, m.
    pub rms_m: f64,
    pub inliers: usize,
}

impl Plane {
    /// Where the viewing ray of image position `p` meets the plane (`None` if parallel or behind).
    pub fn intersect(&self, calibration: &Calibration, p: Point2) -> Option<Vec3> {
        let ray = Vec3(calibration.ray(p.x, p.y));
        let denom = self.normal.dot(ray);
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = self.offset_m / denom;
        (t > 0.0 && t.is_finite()).then(|| ray.scale(t))
    }
}

/// The object's 3-D points (camera frame, m): valid disparities at pixel centres inside `outline`.
pub fn object_points(
    map: &DisparityMap,
    calibration: &Calibration,
    outline: &[Point2],
    bbox: [u32; 4],
) -> (Vec<Vec3>, usize) {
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
                points.push(Vec3(calibration.point_at_depth(u, v, z)));
            }
        }
    }
    (points, inside)
}

/// Fewest points for a plane fit.
pub const MIN_PLANE_POINTS: usize = 30;

/// RANSAC (fixed seed, `iterations` samples) then least squares on the inliers within `tolerance_m`.
pub fn fit_plane(points: &[Vec3], tolerance_m: f64, iterations: usize) -> Option<Plane> {
    if points.len() < MIN_PLANE_POINTS {
        return None;
    }
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    // Score on at most ~4000 evenly spaced points; refit on all.
    let stride = points.len().div_ceil(4000).max(1);
    let mut best: Option<(usize, Vec3, f64)> = None;
    for _ in 0..iterations {
        let (a, b, c) = (
            points[next(points.len())],
            points[next(points.len())],
            points[next(points.len())],
        );
        let Some(n) = b.minus(a).cross(c.minus(a)).normalized() else {
            continue;
        };
        let offset = n.dot(a);
        let score = points
            .iter()
            .step_by(stride)
            .filter(|p| (n.dot(**p) - offset).abs() <= tolerance_m)
            .count();
        if best.is_none_or(|(s, _, _)| score > s) {
            best = Some((score, n, offset));
        }
    }
    let (_, n, offset) = best?;
    let inliers: Vec<Vec3> = points
        .iter()
        .copied()
        .filter(|p| (n.dot(*p) - offset).abs() <= tolerance_m)
        .collect();
    if inliers.len() < MIN_PLANE_POINTS {
        return None;
    }
    let count = inliers.len() as f64;
    let mean = inliers
        .iter()
        .fold(Vec3([0.0; 3]), |s, p| {
            Vec3([s.0[0] + p.0[0], s.0[1] + p.0[1], s.0[2] + p.0[2]])
        })
        .scale(1.0 / count);
    let mut scatter = [[0.0f64; 3]; 3];
    for p in &inliers {
        let q = p.minus(mean).0;
        for i in 0..3 {
            for j in 0..3 {
                scatter[i][j] += q[i] * q[j];
            }
        }
    }
    let mut normal = smallest_eigenvector(scatter)?;
    if normal.0[2] > 0.0 {
        normal = normal.scale(-1.0);
    }
    let offset_m = normal.dot(mean);
    let rms_m = (inliers
        .iter()
        .map(|p| (normal.dot(*p) - offset_m).powi(2))
        .sum::<f64>()
        / count)
        .sqrt();
    Some(Plane {
        normal,
        offset_m,
        rms_m,
        inliers: inliers.len(),
    })
}

/// Jacobi eigenvalue iteration on a symmetric 3x3 matrix; the eigenvector of the smallest value.
#[allow(clippy::needless_range_loop)] // the rotation indices p, q, k are the textbook ones
fn smallest_eigenvector(mut a: [[f64; 3]; 3]) -> Option<Vec3> {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off < 1e-300 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let k = (0..3).min_by(|&i, &j| a[i][i].total_cmp(&a[j][j]))?;
    Vec3([v[0][k], v[1][k], v[2][k]]).normalized()
}

/// The contact's inward normal lifted into the plane (unit).
pub fn lift_direction(
    plane: &Plane,
    calibration: &Calibration,
    point: Point2,
    direction: Vec2,
) -> Option<Vec3> {
    let a = plane.intersect(calibration, point)?;
    let b = plane.intersect(
        calibration,
        Point2::new(point.x + direction.x, point.y + direction.y),
    )?;
    let d = b.minus(a);
    d.minus(plane.normal.scale(d.dot(plane.normal))).normalized()
}

fn lift_grasp(grasp: &mut Grasp, plane: &Plane, calibration: &Calibration) {
    for c in &mut grasp.contacts {
        c.point_m = plane.intersect(calibration, c.point);
        c.normal = lift_direction(plane, calibration, c.point, c.inward_normal);
    }
    grasp.approach = Some(plane.normal.scale(-1.0));
}

/// Give every valid and best grasp its 3-D contacts, normals and approach.
pub fn lift_grasps(grasps: &mut GraspLists, plane: &Plane, calibration: &Calibration) {
    for g in grasps.valid.iter_mut().chain(grasps.best.iter_mut()) {
        lift_grasp(g, plane, calibration);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn a_plane_through_exact_points_is_recovered(
            nx in -0.5f64..0.5, ny in -0.5f64..0.5, depth in 0.3f64..3.0,
        ) {
            let n = Vec3([nx, ny, -1.0]).normalized().unwrap();
            let offset = n.dot(Vec3([0.0, 0.0, depth]));
            let mut points = Vec::new();
            for i in 0..20 {
                for j in 0..20 {
                    let (x, y) = (f64::from(i) * 0.01 - 0.1, f64::from(j) * 0.01 - 0.1);
                    // Solve n . (x, y, z) = offset for z.
                    let z = (offset - n.0[0] * x - n.0[1] * y) / n.0[2];
                    points.push(Vec3([x, y, z]));
                }
            }
            let plane = fit_plane(&points, 1e-4, 50).unwrap();
            prop_assert!(plane.normal.dot(n) > 1.0 - 1e-9, "{:?} vs {:?} (tolerance 1e-9)", plane.normal, n);
            prop_assert!((plane.offset_m - offset).abs() < 1e-9);
            prop_assert_eq!(plane.inliers, 400);
        }
    }

    #[test]
    fn too_few_points_give_no_plane() {
        assert!(fit_plane(&[Vec3([0.0, 0.0, 1.0]); 5], 0.01, 10).is_none());
    }
}

/// Milliseconds of the stereo stages.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema, Default)]
pub struct StereoTimings {
    pub decode: f64,
    /// The planar vision stages run first to find the object's box.
    pub segmentation: f64,
    pub disparity: f64,
    /// Points, plane fit and contact lifting.
    pub lift: f64,
    /// The planar plan (at the metric finger radius when one was given).
    pub planning: f64,
    pub total: f64,
}

/// What stereo added to a plan.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct StereoInfo {
    pub calibration: Calibration,
    pub params: super::StereoParams,
    /// The left-image rectangle the disparity was computed on `[x0, y0, x1, y1]`.
    pub disparity_roi: Option<[u32; 4]>,
    /// Fraction of the object's pixels with a valid disparity.
    pub coverage: f64,
    pub object_pixels: usize,
    pub plane: Option<Plane>,
    /// Depth of the object's centroid ray on the plane, m.
    pub depth_m: Option<f64>,
    /// Size of one pixel at the object, m.
    pub metres_per_px: Option<f64>,
    pub major_axis_m: Option<f64>,
    pub minor_axis_m: Option<f64>,
    /// The finger radius planned with, px (converted from `finger_radius_m` when given).
    pub finger_radius_px: f64,
    pub timings_ms: StereoTimings,
}

/// A grasp database with its stereo part: the planar fields unchanged (flattened), then `stereo`.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct StereoDatabase {
    #[serde(flatten)]
    pub database: crate::database::GraspDatabase,
    pub stereo: StereoInfo,
}
