//! The stereo part of a grasp database: the calibration and parameters used, the disparity's box
//! and coverage, the top plane, the object's metric size, and the stereo stages' timings. The
//! planar database is flattened in front of it, unchanged.

use super::GraspDatabase;
use crate::lift::Plane;
use crate::stereo::{Calibration, StereoParams};
use serde::Serialize;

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
    pub params: StereoParams,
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
    pub database: GraspDatabase,
    pub stereo: StereoInfo,
}
