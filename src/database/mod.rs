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
use crate::grasps::{Grasp, GraspLists};
use crate::params::PlanParams;
use crate::polygon::Segment;
use crate::regions::{ExcludedSegment, Region};
use crate::search::Rejection;
use serde::Serialize;
use std::collections::BTreeMap;

/// Version of the JSON contract.
pub const API_VERSION: &str = "2";

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct ImageInfo {
    pub width: u32,
    pub height: u32,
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
    /// Triplets of distinct regions searched (all of them unless `max_triplets` bit); 0 with two
    /// fingers.
    pub triplets: usize,
    /// Pairs of distinct regions searched with two fingers (all of them); 0 with three.
    pub pairs: usize,
    /// Every valid triplet (or pair), listed or not.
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

/// Time per stage, milliseconds. `decode`, `mask` (the scene's segmentation) and `total` are wall
/// clock; the per-object stages (`contour` to `planning`) are summed over the objects, which are
/// planned in parallel, so together they may exceed `total`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema, Default)]
pub struct Timings {
    pub decode: f64,
    pub mask: f64,
    pub contour: f64,
    pub polygon: f64,
    pub regions: f64,
    /// Friction cones, force closure and the placement search over all triplets.
    pub planning: f64,
    /// Plans with depth: measuring the objects in 3-D and lifting their grasps (wall clock).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lift: Option<f64>,
    pub total: f64,
}

/// One object of the scene and everything planned on it.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SceneObject {
    /// Position among every object found, largest first: the same object has the same id whether
    /// a request plans all of them, the largest or the one under `at`.
    pub id: usize,
    /// The client's label value, when the object came from a label image.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<u32>,
    #[serde(flatten)]
    pub features: ObjectFeatures,
    /// rho: the largest distance from the centre of mass to a polygon vertex, px.
    pub torque_scale_px: f64,
    pub contour: ContourInfo,
    pub segments: Vec<Numbered<Segment>>,
    pub regions: Vec<Numbered<Region>>,
    pub excluded_segments: Vec<ExcludedSegment>,
    pub grasps: GraspLists,
    pub counts: Counts,
}

/// A grasp of the scene's `best` list: the grasp as in its object's lists, naming the object.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SceneGrasp {
    /// The object's `id`.
    pub object: usize,
    #[serde(flatten)]
    pub grasp: Grasp,
}

/// The scene's totals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema, Default)]
pub struct SceneCounts {
    /// Objects found (at least `min_area_px`, after the border rule), planned or not.
    pub objects_found: usize,
    /// Objects planned: the length of `objects`.
    pub objects_planned: usize,
    /// Segmented components taken as background because they touch the image's (or roi's) edge.
    pub border_dropped: usize,
    /// Sums over the planned objects.
    pub triplets: usize,
    pub pairs: usize,
    pub valid: usize,
    pub rejected: usize,
}

/// The top `k` of every object's `best` (each object's top k suffices), by score, ties by object
/// id then region ids.
pub fn scene_best(objects: &[SceneObject], k: usize) -> Vec<SceneGrasp> {
    let mut all: Vec<(f64, usize, &[usize], &Grasp)> = objects
        .iter()
        .flat_map(|o| {
            o.grasps.best.iter().map(move |g| {
                let score = g.quality().map_or(f64::NEG_INFINITY, |q| q.score);
                (score, o.id, g.regions.as_slice(), g)
            })
        })
        .collect();
    all.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(b.2)));
    all.into_iter()
        .take(k)
        .map(|(_, object, _, g)| SceneGrasp {
            object,
            grasp: g.clone(),
        })
        .collect()
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct GraspDatabase {
    pub api_version: &'static str,
    /// Set by the service; absent from CLI output so that it stays byte-for-byte reproducible.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
    pub image: ImageInfo,
    pub params: PlanParams,
    /// The objects planned, by id (empty when none was found; the warnings say why).
    pub objects: Vec<SceneObject>,
    /// The top `best` valid grasps across all objects, by score (ties by object id, then region ids).
    pub best: Vec<SceneGrasp>,
    pub counts: SceneCounts,
    pub timings_ms: Timings,
    pub warnings: Vec<Warning>,
    /// The 3-D part of a plan made with depth (RGB-D, stereo): the camera, the support plane and
    /// each object's top plane, height and size. Absent from plans of a picture alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene: Option<crate::lift::SceneGeometry>,
}

impl GraspDatabase {
    /// The database of an image in which no object could be planned.
    pub fn empty(image: ImageInfo, params: PlanParams, warnings: Vec<Warning>) -> Self {
        Self {
            api_version: API_VERSION,
            request_id: None,
            image,
            params,
            objects: Vec::new(),
            best: Vec::new(),
            counts: SceneCounts::default(),
            timings_ms: Timings::default(),
            warnings,
            scene: None,
        }
    }

    /// The object with id `id`, when it was planned.
    pub fn object(&self, id: usize) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.id == id)
    }
}
