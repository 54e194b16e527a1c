//! Planes in the camera frame: n . X = offset with |n| = 1 and n facing the camera (n_z < 0), fitted
//! to 3-D points by RANSAC with a fixed seed and then least squares on the inliers (the
//! smallest-eigenvalue eigenvector of their scatter matrix, nalgebra's symmetric eigen-decomposition).
//! The stereo lift fits an object's top surface with it and the depth scene the support surface.

use super::space::{Point3, Vec3, Vec3Schema, unit};
use nalgebra::{Matrix3, SymmetricEigen};
use serde::Serialize;

/// The fitted top plane: n . X = offset_m, n unit, facing the camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Plane {
    #[schema(value_type = Vec3Schema)]
    pub normal: Vec3,
    pub offset_m: f64,
    /// RMS distance of the inliers from the plane, m.
    pub rms_m: f64,
    pub inliers: usize,
}

impl Plane {
    /// Where the viewing ray `ray` (from the camera centre, any length) meets the plane (`None` if
    /// parallel or behind the camera).
    pub fn intersect_ray(&self, ray: Vec3) -> Option<Point3> {
        let denom = self.normal.dot(&ray);
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = self.offset_m / denom;
        (t > 0.0 && t.is_finite()).then(|| Point3::from(ray * t))
    }

    /// Signed distance of `p` from the plane towards the camera, m: positive on the camera's side.
    pub fn height_m(&self, p: &Point3) -> f64 {
        self.normal.dot(&p.coords) - self.offset_m
    }
}

/// Fewest points for a plane fit.
pub const MIN_PLANE_POINTS: usize = 30;

/// RANSAC (fixed seed, `iterations` samples) then least squares on the inliers within `tolerance_m`.
pub fn fit_plane(points: &[Point3], tolerance_m: f64, iterations: usize) -> Option<Plane> {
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
    let distance_m = |n: &Vec3, offset_m: f64, p: &Point3| (n.dot(&p.coords) - offset_m).abs();
    // Score on at most ~4000 evenly spaced points; refit on all.
    let stride = points.len().div_ceil(4000).max(1);
    let mut best: Option<(usize, Vec3, f64)> = None;
    for _ in 0..iterations {
        let (a, b, c) = (
            points[next(points.len())],
            points[next(points.len())],
            points[next(points.len())],
        );
        let Some(n) = unit((b - a).cross(&(c - a))) else {
            continue;
        };
        let offset_m = n.dot(&a.coords);
        let score = points
            .iter()
            .step_by(stride)
            .filter(|p| distance_m(&n, offset_m, p) <= tolerance_m)
            .count();
        if best.is_none_or(|(s, _, _)| score > s) {
            best = Some((score, n, offset_m));
        }
    }
    let (_, n, offset_m) = best?;
    let inliers: Vec<Point3> = points
        .iter()
        .copied()
        .filter(|p| distance_m(&n, offset_m, p) <= tolerance_m)
        .collect();
    if inliers.len() < MIN_PLANE_POINTS {
        return None;
    }
    let count = inliers.len() as f64;
    let mean = inliers.iter().fold(Vec3::zeros(), |s, p| s + p.coords) * (1.0 / count);
    let scatter = inliers.iter().fold(Matrix3::zeros(), |s, p| {
        let q = p.coords - mean;
        s + q * q.transpose()
    });
    let mut normal = smallest_eigenvector(scatter)?;
    if normal.z > 0.0 {
        normal = -normal;
    }
    let offset_m = normal.dot(&mean);
    let rms_m = (inliers
        .iter()
        .map(|p| (normal.dot(&p.coords) - offset_m).powi(2))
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

/// The unit eigenvector of the smallest eigenvalue of a symmetric 3x3 matrix (`None` if the
/// decomposition does not converge, as with non-finite entries).
fn smallest_eigenvector(scatter: Matrix3<f64>) -> Option<Vec3> {
    // 0 iterations means "until converged"; a finite matrix converges in a handful.
    let eigen = SymmetricEigen::try_new(scatter, f64::EPSILON, 100)?;
    let k = eigen.eigenvalues.imin();
    unit(eigen.eigenvectors.column(k).into_owned())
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
            let n = unit(Vec3::new(nx, ny, -1.0)).unwrap();
            let offset = n.z * depth;
            let mut points = Vec::new();
            for i in 0..20 {
                for j in 0..20 {
                    let (x, y) = (f64::from(i) * 0.01 - 0.1, f64::from(j) * 0.01 - 0.1);
                    // Solve n . (x, y, z) = offset for z.
                    let z = (offset - n.x * x - n.y * y) / n.z;
                    points.push(Point3::new(x, y, z));
                }
            }
            let plane = fit_plane(&points, 1e-4, 50).unwrap();
            prop_assert!(plane.normal.dot(&n) > 1.0 - 1e-9, "{:?} vs {:?} (tolerance 1e-9)", plane.normal, n);
            prop_assert!((plane.offset_m - offset).abs() < 1e-9);
            prop_assert_eq!(plane.inliers, 400);
        }
    }

    #[test]
    fn too_few_points_give_no_plane() {
        assert!(fit_plane(&[Point3::new(0.0, 0.0, 1.0); 5], 0.01, 10).is_none());
    }

    #[test]
    fn the_smallest_eigenvector_of_a_scatter_matrix_is_the_plane_normal() {
        // Points spread along x and y only: the scatter's null direction is z.
        let scatter = Matrix3::new(4.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0);
        let n = smallest_eigenvector(scatter).unwrap();
        assert!(n.z.abs() > 1.0 - 1e-12, "{n:?}");
    }
}
