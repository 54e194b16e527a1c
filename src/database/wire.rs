//! A grasp's JSON form: the flat object of the contract (`force_closure`, then `focus`, `quality`,
//! `reason` and each contact's `independent_range_px`, `null` where the verdict has none), written
//! from the library's [`Verdict`], which cannot hold a valid grasp without a focus or a rejected one
//! with a quality.
//!
//! The structs here are the wire shape, declared once: serde writes a [`crate::grasps::Grasp`]
//! through them, and the OpenAPI schemas `Grasp` and `GraspContact` are theirs. `database::json`
//! writes the same bytes by hand, and its tests compare the two.

use crate::cones::FrictionCone;
use crate::geometry::{Point2, Vec2};
use crate::geometry::{Point3, Vec3, Vec3Schema};
use crate::grasps::{self, Quality, Verdict};
use crate::search::Rejection;
use serde::{Serialize, Serializer};
use std::borrow::Cow;
use utoipa::openapi::{RefOr, Schema};
use utoipa::{PartialSchema, ToSchema};

/// One finger of a grasp.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub(crate) struct GraspContact {
    /// Region id.
    pub region: usize,
    pub point: Point2,
    pub inward_normal: Vec2,
    /// Distance of `point` from the region's start along the region, px.
    pub beta_px: f64,
    /// `[lo, hi]` in the same measure: the finger may sit anywhere in it (independently of the
    /// others within theirs) and the grasp stays force-closure. `null` for rejected grasps.
    pub independent_range_px: Option<[f64; 2]>,
    pub cone: FrictionCone,
    /// The contact in the rectified left camera frame, m (stereo plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec3Schema>)]
    pub point_m: Option<Point3>,
    /// The inward normal lifted into the object's top plane, unit, camera frame (stereo plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec3Schema>)]
    pub normal: Option<Vec3>,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub(crate) struct Grasp {
    /// Position of the triplet in enumeration order (i < j < k over region ids): the same grasp
    /// has the same id in `valid` and `best`.
    pub id: usize,
    /// One region per finger, ascending.
    #[schema(min_items = 2, max_items = 3)]
    pub regions: Vec<usize>,
    pub force_closure: bool,
    /// One per finger, on `regions` in order.
    #[schema(min_items = 2, max_items = 3)]
    pub contacts: Vec<GraspContact>,
    /// Where the three lines of action meet (the certificate); `null` for rejected grasps.
    pub focus: Option<Point2>,
    pub quality: Option<Quality>,
    pub reason: Option<Rejection>,
    /// Unit approach direction of the hand, camera frame: minus the top plane's normal, i.e. from
    /// the camera into the surface (stereo plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec3Schema>)]
    pub approach: Option<Vec3>,
    /// A two-finger grasp's jaw pose in 3-D (RGB-D and stereo plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jaws: Option<grasps::JawPose>,
}

impl Grasp {
    /// The wire form of `g`.
    pub(crate) fn of(g: &grasps::Grasp) -> Self {
        let (focus, quality, ranges, reason) = match &g.verdict {
            Verdict::Valid {
                focus,
                quality,
                independent_range_px,
            } => (
                Some(*focus),
                Some(*quality),
                Some(independent_range_px.as_slice()),
                None,
            ),
            Verdict::Rejected(reason) => (None, None, None, Some(*reason)),
        };
        Self {
            id: g.id,
            regions: g.regions.clone(),
            force_closure: g.is_valid(),
            contacts: g
                .contacts
                .iter()
                .enumerate()
                .map(|(i, c)| GraspContact {
                    region: c.region,
                    point: c.point,
                    inward_normal: c.inward_normal,
                    beta_px: c.beta_px,
                    independent_range_px: ranges.map(|r| r[i]),
                    cone: c.cone,
                    point_m: c.point_m,
                    normal: c.normal,
                })
                .collect(),
            focus,
            quality,
            reason,
            approach: g.approach,
            jaws: g.jaws,
        }
    }
}

impl Serialize for grasps::Grasp {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        Grasp::of(self).serialize(serializer)
    }
}

impl PartialSchema for grasps::Grasp {
    fn schema() -> RefOr<Schema> {
        Grasp::schema()
    }
}

impl ToSchema for grasps::Grasp {
    fn name() -> Cow<'static, str> {
        Grasp::name()
    }

    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        Grasp::schemas(schemas)
    }
}
