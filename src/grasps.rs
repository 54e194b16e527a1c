//! Three-finger grasps for a planned polygon: every triplet of distinct grasping regions searched,
//! split into valid, best and rejected (paper, result database).
//!
//! Triplets are enumerated as i < j < k over region ids, searched in parallel (rayon) with one
//! [`Searcher`] workspace per thread, and collected in enumeration order, so the output does not
//! depend on the thread count. `valid` holds every force-closure triplet sorted by score
//! (descending; ties by region ids), or only its first `max_valid` when that is set (a cell that
//! reads only `best` need not receive thousands of grasps); `best` is its top k; `rejected` lists the first
//! `max_rejected` failures in enumeration order with their reason and the contacts at the region
//! midpoints, while the counts always cover all of them. When there are more triplets than
//! `max_triplets`, only the longest regions (ties by id) take part, with a warning.
//!
//! Cost follows what is listed: the search of every triplet decides its verdict and its score
//! (both need the independent box, whose centre holds the reported contacts), and the rest of a
//! valid entry (contacts with their cones, `min_friction`) is made after the ranking, only for the
//! grasps in `valid` or `best`.

use crate::cancel::Cancel;
use crate::closure::{Contact, min_friction_below};
use crate::cones::{FrictionCone, friction_cone};
use crate::error::Warning;
use crate::geometry::{Point2, Vec2};
use crate::params::{PlanParams, RankBy};
use crate::regions::Region;
use crate::search::{Outcome, Placement, Prunes, RegionLine, Rejection, SearchSettings, Searcher, Solver};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// One finger of a grasp. Its independent range belongs to the verdict ([`Verdict::Valid`]): only a
/// valid grasp has one.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspContact {
    /// Region id.
    pub region: usize,
    pub point: Point2,
    pub inward_normal: Vec2,
    /// Distance of `point` from the region's start along the region, px.
    pub beta_px: f64,
    pub cone: FrictionCone,
    /// The contact in the rectified left camera frame, m (stereo plans only).
    pub point_m: Option<crate::geometry::Point3>,
    /// The inward normal lifted into the object's top plane, unit, camera frame (stereo plans only).
    pub normal: Option<crate::geometry::Vec3>,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Quality {
    /// Ferrari-Canny epsilon (L1) at the reported contacts, torque scale rho: scale free.
    pub epsilon_l1: f64,
    /// The narrowest independent range, px: how far the least tolerant finger may miss.
    pub min_independent_range_px: f64,
    /// The smallest mu (to a relative 1e-7) at which the reported contacts still close: how much more
    /// slippery than `friction` the object may be before this grasp fails. At most `friction`.
    pub min_friction: Option<f64>,
    /// What `valid` is sorted by: `epsilon_l1` or `min_independent_range_px` per `rank_by`.
    pub score: f64,
}

/// What the search concluded for a triplet, each case with exactly what it owns.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Force-closure at the contacts, and anywhere in the box of independent ranges.
    Valid {
        /// Where the three lines of action meet (the certificate).
        focus: Point2,
        quality: Quality,
        /// Per finger, `[lo, hi]` along its region, px: each finger may sit anywhere in its range
        /// (independently of the others within theirs) and the grasp stays force-closure.
        independent_range_px: Vec<[f64; 2]>,
    },
    /// No force-closure placement, for this reason; the contacts are the regions' midpoints.
    Rejected(Rejection),
}

/// One triplet's grasp. On the wire (`database::wire`) it is the flat object of the JSON contract:
/// `force_closure`, then `focus`, `quality`, `reason` and each contact's `independent_range_px`,
/// `null` where the verdict has none.
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    /// Position of the triplet in enumeration order (i < j < k over region ids): the same grasp
    /// has the same id in `valid` and `best`.
    pub id: usize,
    /// The regions of the fingers, one per finger, ascending.
    pub regions: Vec<usize>,
    /// The fingers on `regions[0]`, `regions[1]`, ... in that order. On the heap: grasps are
    /// moved through the parallel collect and the ranking, and the contacts inline (about 200
    /// bytes each) would be copied at every move.
    pub contacts: Vec<GraspContact>,
    pub verdict: Verdict,
    /// Unit approach direction of the hand, camera frame: minus the top plane's normal, i.e. from
    /// the camera into the surface (stereo plans only).
    pub approach: Option<crate::geometry::Vec3>,
    /// A two-finger grasp's jaw pose in 3-D (RGB-D and stereo plans only).
    pub jaws: Option<JawPose>,
}

/// Where a parallel jaw closes, camera frame: from the two contacts' 3-D points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct JawPose {
    /// The midpoint of the two contacts, m.
    #[schema(value_type = crate::geometry::Vec3Schema)]
    pub center_m: crate::geometry::Point3,
    /// Unit direction from the first contact to the second: the line the jaws close along.
    #[schema(value_type = crate::geometry::Vec3Schema)]
    pub closing_axis: crate::geometry::Vec3,
    /// The distance between the contacts: the jaw opening at contact, m.
    pub opening_m: f64,
}

impl JawPose {
    /// The pose of jaws closing from `a` to `b` (`None` when the points coincide).
    pub fn between(a: crate::geometry::Point3, b: crate::geometry::Point3) -> Option<Self> {
        let opening_m = (b - a).norm();
        Some(Self {
            center_m: crate::geometry::Point3::from((a.coords + b.coords) * 0.5),
            closing_axis: crate::geometry::unit(b - a)?,
            opening_m,
        })
    }
}

impl Grasp {
    pub fn is_valid(&self) -> bool {
        matches!(self.verdict, Verdict::Valid { .. })
    }

    /// The certificate's focus of a valid grasp.
    pub fn focus(&self) -> Option<Point2> {
        match self.verdict {
            Verdict::Valid { focus, .. } => Some(focus),
            Verdict::Rejected(_) => None,
        }
    }

    pub fn quality(&self) -> Option<&Quality> {
        match &self.verdict {
            Verdict::Valid { quality, .. } => Some(quality),
            Verdict::Rejected(_) => None,
        }
    }

    /// Why a rejected grasp is not force-closure.
    pub fn reason(&self) -> Option<Rejection> {
        match self.verdict {
            Verdict::Valid { .. } => None,
            Verdict::Rejected(reason) => Some(reason),
        }
    }

    /// Finger `finger`'s independent range `[lo, hi]`, px, of a valid grasp.
    pub fn independent_range_px(&self, finger: usize) -> Option<[f64; 2]> {
        match &self.verdict {
            Verdict::Valid {
                independent_range_px, ..
            } => independent_range_px.get(finger).copied(),
            Verdict::Rejected(_) => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema, Default)]
pub struct GraspLists {
    pub valid: Vec<Grasp>,
    pub best: Vec<Grasp>,
    pub rejected: Vec<Grasp>,
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct GraspPlan {
    pub grasps: GraspLists,
    pub triplets: usize,
    /// Pairs of regions searched (two fingers, [`crate::jaw_grasps`]); 0 with three.
    pub pairs: usize,
    /// Every valid triplet, listed or not (`max_valid`).
    pub valid_total: usize,
    pub rejected_total: usize,
    pub rejected_by_reason: BTreeMap<Rejection, usize>,
    pub warnings: Vec<Warning>,
}

/// The object's mechanics for planning: centre of mass, torque scale, cone drawing length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectFrame {
    pub com: Point2,
    pub rho: f64,
    pub cone_length_px: f64,
}

pub(crate) fn region_line(r: &Region) -> RegionLine {
    let tangent = (r.end - r.start)
        .normalized()
        .unwrap_or(Vec2::new(r.inward_normal.y, -r.inward_normal.x));
    RegionLine {
        start: r.start,
        tangent,
        length_px: r.length_px,
        normal: r.inward_normal,
    }
}

/// The number of triplets of m regions.
pub fn triplet_count(m: usize) -> usize {
    if m < 3 { 0 } else { m * (m - 1) * (m - 2) / 6 }
}

/// Plan every triplet of `regions` with the hot-path solver and prunes.
pub fn plan_grasps(regions: &[Region], frame: ObjectFrame, params: &PlanParams) -> GraspPlan {
    plan_grasps_with(regions, frame, params, Solver::Dense, Prunes::On)
}

/// [`plan_grasps`] with a chosen solver and prunes (the benchmark's baseline uses clarabel, no prunes).
pub fn plan_grasps_with(
    regions: &[Region],
    frame: ObjectFrame,
    params: &PlanParams,
    solver: Solver,
    prunes: Prunes,
) -> GraspPlan {
    let never = Cancel::default();
    plan_grasps_until(regions, frame, params, solver, prunes, &never)
        .expect("a flag nobody raises never cancels")
}

/// [`plan_grasps_with`] that stops between triplets once `cancel` is raised (`None` then).
pub fn plan_grasps_until(
    regions: &[Region],
    frame: ObjectFrame,
    params: &PlanParams,
    solver: Solver,
    prunes: Prunes,
    cancel: &Cancel,
) -> Option<GraspPlan> {
    let mut plan = GraspPlan::default();
    let mut ids: Vec<usize> = (0..regions.len()).collect();
    if triplet_count(ids.len()) > params.max_triplets {
        ids.sort_by(|&a, &b| {
            regions[b]
                .length_px
                .total_cmp(&regions[a].length_px)
                .then(a.cmp(&b))
        });
        let mut keep = ids.len();
        while keep > 3 && triplet_count(keep) > params.max_triplets {
            keep -= 1;
        }
        ids.truncate(keep);
        ids.sort_unstable();
        plan.warnings.push(Warning::new(
            "max_triplets_reached",
            format!(
                "{} regions make {} triplets, over max_triplets = {}: only the {} longest regions were used",
                regions.len(),
                triplet_count(regions.len()),
                params.max_triplets,
                keep
            ),
        ));
    }
    let lines: Vec<RegionLine> = regions.iter().map(region_line).collect();
    let settings = SearchSettings {
        mu: params.friction,
        com: frame.com,
        rho: frame.rho,
        finger_radius_px: params.finger_radius_px,
        max_hand_span_px: params.max_hand_span_px,
        solver,
        prunes,
    };
    let m = ids.len();
    let triplets: Vec<[usize; 3]> = (0..m)
        .flat_map(|a| (a + 1..m).flat_map(move |b| (b + 1..m).map(move |c| [a, b, c])))
        .map(|t| t.map(|k| ids[k]))
        .collect();
    plan.triplets = triplets.len();
    // Collecting into Option stops every thread at its next triplet once one sees the flag.
    // The search alone decides validity and the score: the reported contacts sit at the centre
    // of the independent box and epsilon is measured there, so the box is needed for every valid
    // triplet whichever `rank_by`. What only a listed grasp needs (its contacts' cones and,
    // costing about as much as the search, min_friction) waits until the ranking has chosen.
    let outcomes: Vec<Outcome> = triplets
        .par_iter()
        .map_init(Searcher::new, |searcher, t| {
            (!cancel.is_cancelled()).then(|| searcher.search(&t.map(|k| lines[k]), &settings))
        })
        .collect::<Option<Vec<_>>>()?;

    let mut found: Vec<Found> = Vec::new();
    for (id, (t, outcome)) in triplets.iter().zip(outcomes).enumerate() {
        match outcome {
            Outcome::Valid(placement) => found.push(Found {
                id,
                regions: *t,
                placement,
            }),
            Outcome::Rejected(reason) => plan.reject(id, t, reason, regions, frame, params),
        }
    }
    // Stable on (score descending, region ids), as the entries were before they were deferred.
    found.sort_by(|a, b| {
        let score = |f: &Found| score(&f.placement, params.rank_by);
        score(b).total_cmp(&score(a)).then(a.regions.cmp(&b.regions))
    });
    // The entries are made for the union of `valid` and `best`, which are both prefixes of the
    // ranking, in parallel since without `max_valid` that is every valid triplet (and cancellable
    // between entries for the same reason).
    let entries: Vec<Grasp> = found[..entries_to_make(found.len(), params)]
        .par_iter()
        .map(|f| (!cancel.is_cancelled()).then(|| valid_grasp(f, regions, frame, params)))
        .collect::<Option<Vec<_>>>()?;
    plan.list_valid(found.len(), entries, params);
    Some(plan)
}

/// How many of `found` valid candidates, ranked, get an entry: the longer of the `valid` prefix
/// (`max_valid`) and the `best` one.
pub(crate) fn entries_to_make(found: usize, params: &PlanParams) -> usize {
    params
        .max_valid
        .map_or(found, |n| n.min(found))
        .max(params.best.min(found))
}

impl GraspPlan {
    /// Lists the ranked `entries` (the first [`entries_to_make`] of `found`) as `best`
    /// and `valid`, and counts `found`.
    pub(crate) fn list_valid(&mut self, found: usize, mut entries: Vec<Grasp>, params: &PlanParams) {
        self.valid_total = found;
        self.grasps.best = entries.iter().take(params.best).cloned().collect();
        entries.truncate(params.max_valid.map_or(found, |n| n.min(found)));
        self.grasps.valid = entries;
    }

    /// Counts candidate `id` on `on` (region ids) rejected for `reason`, and lists it, with its
    /// contacts at the regions' midpoints, while fewer than `max_rejected` are listed.
    pub(crate) fn reject(
        &mut self,
        id: usize,
        on: &[usize],
        reason: Rejection,
        regions: &[Region],
        frame: ObjectFrame,
        params: &PlanParams,
    ) {
        self.rejected_total += 1;
        *self.rejected_by_reason.entry(reason).or_default() += 1;
        if self.grasps.rejected.len() < params.max_rejected {
            self.grasps.rejected.push(Grasp {
                id,
                regions: on.to_vec(),
                contacts: on
                    .iter()
                    .map(|&r| {
                        contact_entry(r, &regions[r], 0.5 * regions[r].length_px, frame, params.friction)
                    })
                    .collect(),
                verdict: Verdict::Rejected(reason),
                approach: None,
                jaws: None,
            });
        }
    }
}

/// A valid triplet as the search left it: enough to rank it, before its entry is made.
#[derive(Clone, Copy, Debug)]
struct Found {
    /// Position in enumeration order.
    id: usize,
    regions: [usize; 3],
    placement: Placement,
}

/// What `valid` is sorted by, per `rank_by`.
fn score(p: &Placement, rank_by: RankBy) -> f64 {
    rank_score(rank_by, p.epsilon_l1, p.min_independent_range_px())
}

/// A grasp's `quality.score` per `rank_by`: its epsilon or its narrowest independent range.
pub(crate) fn rank_score(rank_by: RankBy, epsilon_l1: f64, min_independent_range_px: f64) -> f64 {
    match rank_by {
        RankBy::Epsilon => epsilon_l1,
        RankBy::Robustness => min_independent_range_px,
    }
}

pub(crate) fn contact_entry(
    region_id: usize,
    region: &Region,
    beta_px: f64,
    frame: ObjectFrame,
    mu: f64,
) -> GraspContact {
    let line = region_line(region);
    let point = line.at(beta_px);
    GraspContact {
        region: region_id,
        point,
        inward_normal: region.inward_normal,
        beta_px,
        cone: friction_cone(point, region.inward_normal, mu, frame.cone_length_px),
        point_m: None,
        normal: None,
    }
}

fn valid_grasp(found: &Found, regions: &[Region], frame: ObjectFrame, params: &PlanParams) -> Grasp {
    let Found {
        id,
        regions: t,
        placement: p,
    } = *found;
    let contacts: [GraspContact; 3] =
        std::array::from_fn(|i| contact_entry(t[i], &regions[t[i]], p.beta_px[i], frame, params.friction));
    let exact: Vec<Contact> = contacts
        .iter()
        .map(|c| Contact {
            point: c.point,
            inward_normal: c.inward_normal,
        })
        .collect();
    // The reported contacts close at the planning mu: step 4 of the search checked it, and for a
    // closed grasp the hull test's margin is its epsilon.
    let min_friction = min_friction_below(&exact, frame.com, frame.rho, params.friction, p.epsilon_l1).ok();
    let min_range = p.min_independent_range_px();
    let score = score(&p, params.rank_by);
    Grasp {
        id,
        regions: t.to_vec(),
        contacts: contacts.to_vec(),
        verdict: Verdict::Valid {
            focus: p.focus,
            quality: Quality {
                epsilon_l1: p.epsilon_l1,
                min_independent_range_px: min_range,
                min_friction,
                score,
            },
            independent_range_px: p.independent_range_px.to_vec(),
        },
        approach: None,
        jaws: None,
    }
}
