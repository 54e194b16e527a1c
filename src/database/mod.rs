//! The grasp database (docs/api.md): everything a plan found, as one serialisable value.
//!
//! Output order is deterministic: segments in contour order from the fixed start point, regions in
//! segment order, excluded segments by segment id. The same image and parameters give the same
//! bytes, apart from `request_id` and `timings_ms`.

pub mod json;
pub mod stereo;
pub mod wire;

/// The warnings are declared with the errors (every stage adds to them); the database carries them.
pub use crate::error::Warning;
pub use json::database_json;
pub use stereo::{StereoDatabase, StereoInfo, StereoTimings};

use crate::contour::ObjectFeatures;
use crate::geometry::Point2;
use crate::grasps::GraspLists;
use crate::params::PlanParams;
use crate::polygon::Segment;
use crate::regions::{ExcludedSegment, Region};
use crate::search::Rejection;
use serde::Serialize;
use std::collections::BTreeMap;

/// Version of the JSON contract.
pub const API_VERSION: &str = "1";

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct ImageInfo {
    pub width: u32,
    pub height: u32,
}

/// The object's visual features plus the torque scale used by force closure.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ObjectInfo {
    #[serde(flatten)]
    pub features: ObjectFeatures,
    /// rho: the largest distance from the centre of mass to a polygon vertex, px.
    pub torque_scale_px: f64,
}

/// The polygon's vertices, counter-clockwise as displayed, and which of them are reflex.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema, Default)]
pub struct ContourInfo {
    pub vertices: Vec<Point2>,
    pub reflex: Vec<bool>,
}

/// An item with its position in its list as `id`.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Numbered<T> {
    pub id: usize,
    #[serde(flatten)]
    pub item: T,
}

pub fn numbered<T>(items: Vec<T>) -> Vec<Numbered<T>> {
    items
        .into_iter()
        .enumerate()
        .map(|(id, item)| Numbered { id, item })
        .collect()
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema, Default)]
pub struct Counts {
    pub segments: usize,
    pub regions: usize,
    pub excluded_segments: usize,
    pub contour_points: usize,
    /// Triplets of distinct regions searched (all of them unless `max_triplets` bit).
    pub triplets: usize,
    /// Every valid triplet, listed or not.
    pub valid: usize,
    /// How many of them `grasps.valid` lists (all, unless `max_valid` is set).
    pub valid_listed: usize,
    /// Every rejected triplet, listed or not.
    pub rejected: usize,
    /// How many of them `grasps.rejected` lists (at most `max_rejected`).
    pub rejected_listed: usize,
    /// Rejected triplets per reason.
    pub rejected_by_reason: BTreeMap<Rejection, usize>,
}

/// Wall-clock time per stage, milliseconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema, Default)]
pub struct Timings {
    pub decode: f64,
    pub mask: f64,
    pub contour: f64,
    pub polygon: f64,
    pub regions: f64,
    /// Friction cones, force closure and the placement search over all triplets.
    pub planning: f64,
    pub total: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct GraspDatabase {
    pub api_version: &'static str,
    /// Set by the service; absent from CLI output so that it stays byte-for-byte reproducible.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
    pub image: ImageInfo,
    pub params: PlanParams,
    /// `null` when no object was found.
    pub object: Option<ObjectInfo>,
    pub contour: ContourInfo,
    pub segments: Vec<Numbered<Segment>>,
    pub regions: Vec<Numbered<Region>>,
    pub excluded_segments: Vec<ExcludedSegment>,
    pub grasps: GraspLists,
    pub counts: Counts,
    pub timings_ms: Timings,
    pub warnings: Vec<Warning>,
}

impl GraspDatabase {
    /// The database of an image in which no object could be planned.
    pub fn empty(image: ImageInfo, params: PlanParams, warnings: Vec<Warning>) -> Self {
        Self {
            api_version: API_VERSION,
            request_id: None,
            image,
            params,
            object: None,
            contour: ContourInfo::default(),
            segments: Vec::new(),
            regions: Vec::new(),
            excluded_segments: Vec::new(),
            grasps: GraspLists::default(),
            counts: Counts::default(),
            timings_ms: Timings::default(),
            warnings,
        }
    }
}
