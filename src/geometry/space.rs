//! Space geometry: points and vectors in the rectified left camera's optical frame (x right, y
//! down, z forward; metres), as nalgebra's types. Both serialise as `[x, y, z]` (nalgebra's serde
//! form of a fixed-size vector is a tuple).

/// A direction or a displacement in the camera frame (unit length for normals and approaches).
pub type Vec3 = nalgebra::Vector3<f64>;

/// A position in the camera frame, m.
pub type Point3 = nalgebra::Point3<f64>;

/// The unit vector along `v`, `None` for a (near) zero or non-finite vector.
pub fn unit(v: Vec3) -> Option<Vec3> {
    let n = v.norm();
    (n.is_finite() && n > 1e-300).then(|| v * (1.0 / n))
}

/// The OpenAPI schema of a [`Vec3`] or [`Point3`] field, named `Vec3`: nalgebra's types are foreign
/// to this crate, so such a field says `#[schema(value_type = Vec3Schema)]` and the schema is
/// implemented on this marker (in `service::schema`, beside the other wire shapes).
pub enum Vec3Schema {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_vectors_serialise_as_three_element_arrays() {
        let text =
            serde_json::to_string(&(Point3::new(0.5, -1.0, 2.0), Vec3::new(0.0, f64::NAN, 1e-7))).unwrap();
        assert_eq!(text, "[[0.5,-1.0,2.0],[0.0,null,1e-7]]");
    }

    #[test]
    fn unit_refuses_zero_and_non_finite_vectors() {
        let u = unit(Vec3::new(3.0, 0.0, 4.0)).unwrap();
        assert!((u - Vec3::new(0.6, 0.0, 0.8)).norm() < 1e-15, "{u:?}");
        assert_eq!(unit(Vec3::zeros()), None);
        assert_eq!(unit(Vec3::new(f64::INFINITY, 0.0, 0.0)), None);
        assert_eq!(unit(Vec3::new(f64::NAN, 0.0, 0.0)), None);
    }
}
