//! Stereo (PAPER.md section 6): dense disparity of a rectified pair, the camera calibration, and the
//! lifting of planar grasps into the rectified left camera's optical frame (metres, x right, y down,
//! z forward): Z = f B / (d + doffs), X = (u - cx) Z / fx, Y = (v - cy) Z / fy.

mod simd;
pub mod census;
pub mod sgm;
pub mod disparity;
pub mod fill;
pub mod calibration;
pub mod params;
pub mod lift;

pub use calibration::Calibration;
pub use disparity::{DisparityMap, DisparityParams, disparity_map, disparity_map_roi};
pub use lift::Plane;
pub use params::{STEREO_PARAMETERS, StereoParams, is_stereo_parameter};
pub use sgm::Paths;

use serde::Serialize;
use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Schema, Type};
use utoipa::openapi::{KnownFormat, RefOr, SchemaFormat};
use utoipa::{PartialSchema, ToSchema};

/// A 3-vector `[x, y, z]` in the rectified left camera's optical frame (x right, y down, z forward):
/// metres for points, unit length for directions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Vec3(pub [f64; 3]);

impl Vec3 {
    pub fn dot(self, o: Self) -> f64 {
        self.0.iter().zip(o.0).map(|(a, b)| a * b).sum()
    }
    pub fn scale(self, k: f64) -> Self {
        Self(self.0.map(|a| a * k))
    }
    pub fn minus(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
    pub fn cross(self, o: Self) -> Self {
        let (a, b) = (self.0, o.0);
        Self([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }
    /// The unit vector along `self`, `None` for a (near) zero or non-finite vector.
    pub fn normalized(self) -> Option<Self> {
        let n = self.norm();
        (n.is_finite() && n > 1e-300).then(|| self.scale(1.0 / n))
    }
}

impl PartialSchema for Vec3 {
    fn schema() -> RefOr<Schema> {
        ArrayBuilder::new()
            .items(
                ObjectBuilder::new()
                    .schema_type(Type::Number)
                    .format(Some(SchemaFormat::KnownFormat(KnownFormat::Double))),
            )
            .min_items(Some(3))
            .max_items(Some(3))
            .description(Some(
                "[x, y, z] in the rectified left camera's optical frame (x right, y down, z forward), \
                 m for points; unit length for directions",
            ))
            .into()
    }
}

impl ToSchema for Vec3 {
    fn name() -> std::borrow::Cow<'static, str> {
        "Vec3".into()
    }
}
