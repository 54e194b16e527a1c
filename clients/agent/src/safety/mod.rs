//! Safety as types: a grasp from the service becomes a [`CheckedGrasp`] only here, after every check
//! passed, and a [`CheckedGrasp`] is the only thing a [`crate::hand::Hand`] executes.
//!
//! Checks, for each grasp of the scene's `best` in order (the first that passes all of them is
//! chosen; the planner asked for the chosen object, so these are its grasps, best first):
//! - `object`: the grasp names an object the answer planned (a grasp of an unknown object is not
//!   acted on);
//! - `epsilon`: quality.epsilon_l1 >= min_epsilon;
//! - `independent_range`: quality.min_independent_range_px >= min_independent_range_px;
//! - `plan_age`: now - frame capture <= max_plan_age;
//! - `gripper`: the grasp has as many contacts as the hand has fingers (3 for a three-finger hand,
//!   2 for a parallel one); a grasp for the other hand is refused here and not placed;
//! - `three_d`: three (parallel: two) contacts with `point_m` and unit `normal`, a unit `approach`,
//!   a hand orientation; for a pair, the answer's `jaws` (when given) agree with its contacts
//!   within [`JAWS_TOLERANCE`];
//! - `workspace`: every contact and the pre-grasp position inside the base-frame box;
//! - `hand_span` (three-finger): the largest contact distance <= the hand's aperture;
//! - `opening` (parallel): width_m + 2 * clearance_m <= max_opening_m, the opening the jaws
//!   need before closing on the contacts (width_m: the contacts' separation along the direction
//!   the jaws close in, [`crate::geometry::JawGeometry::width_m`]).
//!
//! The guards that wrap a hand ([`crate::hand::watchdog::Watchdog`],
//! [`crate::hand::once::OncePerFrame`]) implement the hand trait themselves and live with the
//! drivers, above this module: the driver stack is built like
//! `OncePerFrame::new(Watchdog::start(tcp, ..))`.

use crate::config::{AgentConfig, ConfigError, Gripper};
use crate::geometry::{GraspGeometry, JawGeometry, place_grasp, place_pair};
use crate::planner::Plan;
use crate::wire;
use nalgebra::{Isometry3, Point3, Vector3};
use serde::Serialize;
use std::time::{Duration, Instant};

/// The limits of [`select`], built once from the config.
#[derive(Clone, Debug)]
pub struct SafetyLimits {
    pub min_epsilon: f64,
    pub min_independent_range_px: f64,
    pub max_plan_age: Duration,
    pub workspace_min_m: Point3<f64>,
    pub workspace_max_m: Point3<f64>,
    /// The hand's kind and size.
    pub gripper: Gripper,
    pub standoff_m: f64,
    pub base_from_camera: Isometry3<f64>,
}

impl SafetyLimits {
    pub fn from_config(config: &AgentConfig) -> Result<Self, ConfigError> {
        let s = &config.safety;
        Ok(Self {
            min_epsilon: s.min_epsilon,
            min_independent_range_px: s.min_independent_range_px,
            max_plan_age: Duration::from_millis(s.max_plan_age_ms),
            workspace_min_m: Point3::from(s.workspace_min_m),
            workspace_max_m: Point3::from(s.workspace_max_m),
            gripper: config.hand.gripper()?,
            standoff_m: config.hand.standoff_m,
            base_from_camera: config.hand_eye.base_from_camera.isometry()?,
        })
    }

    fn inside_workspace(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.workspace_min_m[i] && p[i] <= self.workspace_max_m[i])
    }
}

/// One check of one grasp, as journaled.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckOutcome {
    pub check: &'static str,
    pub passed: bool,
    /// The measured value (None when it could not be measured).
    pub value: Option<f64>,
    pub limit: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

/// Every check of one candidate grasp.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspReport {
    /// The object the grasp is on.
    pub object: u64,
    pub grasp_id: u64,
    pub passed: bool,
    pub checks: Vec<CheckOutcome>,
}

impl GraspReport {
    /// Names of the checks that failed.
    pub fn refused_because(&self) -> Vec<&'static str> {
        self.checks
            .iter()
            .filter(|c| !c.passed)
            .map(|c| c.check)
            .collect()
    }
}

/// A checked grasp's placement in the base frame, by the hand it is for.
#[derive(Clone, Debug, PartialEq)]
pub enum Placement {
    ThreeFinger(GraspGeometry),
    Parallel {
        geometry: JawGeometry,
        /// How wide the jaws open before closing: min(max_opening_m, width_m + 2 clearance_m).
        opening_before_m: f64,
    },
}

impl Placement {
    /// The base-frame points that must lie in the workspace: the contacts (with their index).
    fn contacts(&self) -> Vec<(usize, Point3<f64>)> {
        match self {
            Self::ThreeFinger(g) => g
                .fingers
                .iter()
                .map(|f| (f.contact_index, f.point_base_m))
                .collect(),
            Self::Parallel { geometry, .. } => geometry
                .jaws
                .iter()
                .map(|j| (j.contact_index, j.point_base_m))
                .collect(),
        }
    }

    fn base_from_pregrasp(&self) -> &Isometry3<f64> {
        match self {
            Self::ThreeFinger(g) => &g.base_from_pregrasp,
            Self::Parallel { geometry, .. } => &geometry.base_from_pregrasp,
        }
    }
}

/// A grasp that passed every check. Its constructor is private to this module.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedGrasp {
    frame_seq: u64,
    plan_id: String,
    object_id: u64,
    grasp_id: u64,
    placement: Placement,
    epsilon_l1: f64,
    /// The capture time of the frame it was planned from (ages are measured from it).
    captured_mono: Instant,
}

impl CheckedGrasp {
    pub fn frame_seq(&self) -> u64 {
        self.frame_seq
    }
    pub fn plan_id(&self) -> &str {
        &self.plan_id
    }
    pub fn grasp_id(&self) -> u64 {
        self.grasp_id
    }
    /// The object the grasp is on (its `id` in the plan's `objects`).
    pub fn object_id(&self) -> u64 {
        self.object_id
    }
    /// Contacts, fingers (or jaws) and poses in the robot base frame.
    pub fn placement(&self) -> &Placement {
        &self.placement
    }
    pub fn epsilon_l1(&self) -> f64 {
        self.epsilon_l1
    }
    pub fn captured_mono(&self) -> Instant {
        self.captured_mono
    }
}

/// The outcome of [`select`]: the chosen grasp (if any) and the report of every candidate examined.
#[derive(Debug)]
pub struct Selection {
    pub chosen: Option<CheckedGrasp>,
    pub reports: Vec<GraspReport>,
}

fn outcome(check: &'static str, passed: bool, value: Option<f64>, limit: Option<f64>) -> CheckOutcome {
    CheckOutcome {
        check,
        passed,
        value,
        limit,
        detail: None,
    }
}

/// Check one candidate; `Ok` only if every check passed.
fn check_grasp(
    grasp: &wire::Grasp,
    plan: &Plan,
    captured_mono: Instant,
    limits: &SafetyLimits,
    now: Instant,
) -> (GraspReport, Option<CheckedGrasp>) {
    let mut checks = Vec::with_capacity(7);
    let planned = plan.database.objects.iter().any(|o| o.id == grasp.object);
    checks.push(CheckOutcome {
        check: "object",
        passed: planned,
        value: Some(grasp.object as f64),
        limit: None,
        detail: (!planned).then(|| format!("object {} is not among the planned objects", grasp.object)),
    });
    let quality = grasp.quality;
    let epsilon = quality.map(|q| q.epsilon_l1);
    checks.push(outcome(
        "epsilon",
        epsilon.is_some_and(|e| e.is_finite() && e >= limits.min_epsilon),
        epsilon,
        Some(limits.min_epsilon),
    ));
    let range = quality.map(|q| q.min_independent_range_px);
    checks.push(outcome(
        "independent_range",
        range.is_some_and(|r| r.is_finite() && r >= limits.min_independent_range_px),
        range,
        Some(limits.min_independent_range_px),
    ));
    let age = now.saturating_duration_since(captured_mono);
    checks.push(outcome(
        "plan_age",
        age <= limits.max_plan_age,
        Some(age.as_secs_f64() * 1e3),
        Some(limits.max_plan_age.as_secs_f64() * 1e3),
    ));

    let wanted = limits.gripper.contacts();
    let fits = grasp.contacts.len() == wanted;
    checks.push(CheckOutcome {
        check: "gripper",
        passed: fits,
        value: Some(grasp.contacts.len() as f64),
        limit: Some(wanted as f64),
        detail: (!fits).then(|| {
            format!(
                "a grasp of {} contacts; the {} hand takes grasps of {wanted}",
                grasp.contacts.len(),
                limits.gripper.name()
            )
        }),
    });
    // A grasp for the other hand is not placed: `gripper` alone says why it is refused.
    let placement = match fits.then(|| place(grasp, limits)) {
        None => None,
        Some(Ok(p)) => {
            checks.push(outcome("three_d", true, None, None));
            let pregrasp = Point3::from(p.base_from_pregrasp().translation.vector);
            let outside: Vec<String> = p
                .contacts()
                .into_iter()
                .filter(|(_, p)| !limits.inside_workspace(p))
                .map(|(i, p)| format!("contact {i} at [{:.4}, {:.4}, {:.4}] m", p.x, p.y, p.z))
                .chain((!limits.inside_workspace(&pregrasp)).then(|| {
                    format!(
                        "pre-grasp at [{:.4}, {:.4}, {:.4}] m",
                        pregrasp.x, pregrasp.y, pregrasp.z
                    )
                }))
                .collect();
            checks.push(CheckOutcome {
                check: "workspace",
                passed: outside.is_empty(),
                value: None,
                limit: None,
                detail: (!outside.is_empty())
                    .then(|| format!("outside the workspace box: {}", outside.join("; "))),
            });
            match (&p, limits.gripper) {
                (Placement::ThreeFinger(g), Gripper::ThreeFinger { max_aperture_m }) => {
                    checks.push(outcome(
                        "hand_span",
                        g.span_m <= max_aperture_m,
                        Some(g.span_m),
                        Some(max_aperture_m),
                    ));
                }
                (
                    Placement::Parallel { geometry, .. },
                    Gripper::Parallel {
                        max_opening_m,
                        clearance_m,
                    },
                ) => {
                    let needed = geometry.width_m + 2.0 * clearance_m;
                    checks.push(CheckOutcome {
                        check: "opening",
                        passed: needed <= max_opening_m,
                        value: Some(needed),
                        limit: Some(max_opening_m),
                        detail: (needed > max_opening_m).then(|| {
                            format!(
                                "width {:.4} m + 2 x clearance {clearance_m} m exceeds the stroke",
                                geometry.width_m
                            )
                        }),
                    });
                }
                // `place` builds the placement of the configured hand's kind.
                _ => checks.push(CheckOutcome {
                    check: "gripper",
                    passed: false,
                    value: None,
                    limit: None,
                    detail: Some("placement of another hand".into()),
                }),
            }
            Some(p)
        }
        Some(Err(detail)) => {
            checks.push(CheckOutcome {
                check: "three_d",
                passed: false,
                value: None,
                limit: None,
                detail: Some(detail),
            });
            None
        }
    };
    let passed = checks.iter().all(|c| c.passed);
    let report = GraspReport {
        object: grasp.object,
        grasp_id: grasp.id,
        passed,
        checks,
    };
    let checked = match (passed, placement, epsilon) {
        (true, Some(placement), Some(epsilon_l1)) => Some(CheckedGrasp {
            frame_seq: plan.frame_seq,
            plan_id: plan.plan_id.clone(),
            object_id: grasp.object,
            grasp_id: grasp.id,
            placement,
            epsilon_l1,
            captured_mono,
        }),
        _ => None,
    };
    (report, checked)
}

/// The grasp placed in the base frame for the configured hand, or why it cannot be.
fn place(grasp: &wire::Grasp, limits: &SafetyLimits) -> Result<Placement, String> {
    let (contacts, approach) = three_d(grasp)?;
    match limits.gripper {
        Gripper::ThreeFinger { .. } => {
            let three: [(Point3<f64>, Vector3<f64>); 3] = contacts
                .try_into()
                .map_err(|c: Vec<_>| format!("{} contacts; a three-finger grasp needs 3", c.len()))?;
            place_grasp(&limits.base_from_camera, &three, approach, limits.standoff_m)
                .map(Placement::ThreeFinger)
                .map_err(|e| e.to_string())
        }
        Gripper::Parallel {
            max_opening_m,
            clearance_m,
        } => {
            let two: [(Point3<f64>, Vector3<f64>); 2] = contacts
                .try_into()
                .map_err(|c: Vec<_>| format!("{} contacts; a parallel-jaw grasp needs 2", c.len()))?;
            if let Some(jaws) = &grasp.jaws {
                jaws_agree(jaws, &two)?;
            }
            let geometry = place_pair(&limits.base_from_camera, &two, approach, limits.standoff_m)
                .map_err(|e| e.to_string())?;
            let opening_before_m = max_opening_m.min(geometry.width_m + 2.0 * clearance_m);
            Ok(Placement::Parallel {
                geometry,
                opening_before_m,
            })
        }
    }
}

/// Largest disagreement tolerated between the service's `jaws` and its two contacts: m for the
/// centre and the opening, unit-vector length for the closing axis.
pub const JAWS_TOLERANCE: f64 = 1e-4;

/// Whether the service's `jaws` (camera frame) are the jaws of its two contacts; else why not.
fn jaws_agree(jaws: &wire::Jaws, two: &[(Point3<f64>, Vector3<f64>); 2]) -> Result<(), String> {
    let line = two[1].0 - two[0].0;
    let opening = line.norm();
    let centre = Point3::from((two[0].0.coords + two[1].0.coords) / 2.0);
    let centre_off = (Point3::from(jaws.center_m) - centre).norm();
    let axis_off = if opening > 0.0 {
        (Vector3::from(jaws.closing_axis) - line / opening).norm()
    } else {
        f64::INFINITY
    };
    let opening_off = (jaws.opening_m - opening).abs();
    // NaN fails every comparison: not finite is disagreement too.
    if centre_off <= JAWS_TOLERANCE && axis_off <= JAWS_TOLERANCE && opening_off <= JAWS_TOLERANCE {
        Ok(())
    } else {
        Err(format!(
            "the answer's jaws disagree with its contacts (centre off by {centre_off:.6} m, closing axis by {axis_off:.6}, opening by {opening_off:.6} m)"
        ))
    }
}

/// Each contact's camera-frame point and inward normal, and the approach.
type CameraContacts = (Vec<(Point3<f64>, Vector3<f64>)>, Vector3<f64>);

/// The camera-frame 3-D data a grasp needs, or why it is missing.
fn three_d(grasp: &wire::Grasp) -> Result<CameraContacts, String> {
    let mut out = Vec::with_capacity(grasp.contacts.len());
    for (i, c) in grasp.contacts.iter().enumerate() {
        match (c.point_m, c.normal) {
            (Some(p), Some(n)) => out.push((Point3::from(p), Vector3::from(n))),
            _ => return Err(format!("contact {i} has no point_m/normal (not a stereo plan?)")),
        }
    }
    let approach = grasp
        .approach
        .ok_or_else(|| "no approach direction (not a stereo plan?)".to_string())?;
    Ok((out, Vector3::from(approach)))
}

/// The first grasp of `plan.database.best` that passes every check. Examines candidates in order
/// and stops at the first that passes; every examined candidate gets a report.
pub fn select(plan: &Plan, captured_mono: Instant, limits: &SafetyLimits, now: Instant) -> Selection {
    let mut reports = Vec::new();
    for grasp in &plan.database.best {
        let (report, checked) = check_grasp(grasp, plan, captured_mono, limits, now);
        reports.push(report);
        if checked.is_some() {
            return Selection {
                chosen: checked,
                reports,
            };
        }
    }
    Selection {
        chosen: None,
        reports,
    }
}

/// Test support for other modules' tests: a checked grasp of a plausible plan, through [`select`].
#[cfg(test)]
pub(crate) mod testing {
    use super::*;

    pub fn limits() -> SafetyLimits {
        SafetyLimits {
            min_epsilon: 0.01,
            min_independent_range_px: 1.0,
            max_plan_age: Duration::from_secs(2),
            workspace_min_m: Point3::new(-1.0, -1.0, -1.0),
            workspace_max_m: Point3::new(1.0, 1.0, 1.0),
            gripper: Gripper::ThreeFinger { max_aperture_m: 0.15 },
            standoff_m: 0.05,
            base_from_camera: Isometry3::identity(),
        }
    }

    pub fn grasp(id: u64, epsilon: f64, offset_m: [f64; 3]) -> wire::Grasp {
        let c = |x: f64, y: f64, n: [f64; 3]| wire::Contact {
            region: None,
            point: [0.0, 0.0],
            point_m: Some([x + offset_m[0], y + offset_m[1], 0.5 + offset_m[2]]),
            normal: Some(n),
        };
        let s = std::f64::consts::FRAC_1_SQRT_2;
        wire::Grasp {
            object: 0,
            id,
            contacts: vec![
                c(-0.03, 0.0, [1.0, 0.0, 0.0]),
                c(0.03, -0.02, [-s, s, 0.0]),
                c(0.03, 0.02, [-s, -s, 0.0]),
            ],
            quality: Some(wire::Quality {
                epsilon_l1: epsilon,
                min_independent_range_px: 4.0,
                min_friction: None,
                score: None,
            }),
            approach: Some([0.0, 0.0, 1.0]),
            jaws: None,
        }
    }

    /// The limits of a parallel hand of 10 cm stroke, 1 cm clearance.
    pub fn parallel_limits() -> SafetyLimits {
        SafetyLimits {
            gripper: Gripper::Parallel {
                max_opening_m: 0.10,
                clearance_m: 0.01,
            },
            ..limits()
        }
    }

    /// A two-contact grasp across a block `width_m` wide centred at (0, 0, 0.5) + offset, seen
    /// from above (approach +z).
    pub fn pair(id: u64, width_m: f64, offset_m: [f64; 3]) -> wire::Grasp {
        let mut g = grasp(id, 0.2, offset_m);
        let half = width_m / 2.0;
        g.contacts.truncate(2);
        g.contacts[0].point_m = Some([-half + offset_m[0], offset_m[1], 0.5 + offset_m[2]]);
        g.contacts[0].normal = Some([1.0, 0.0, 0.0]);
        g.contacts[1].point_m = Some([half + offset_m[0], offset_m[1], 0.5 + offset_m[2]]);
        g.contacts[1].normal = Some([-1.0, 0.0, 0.0]);
        g
    }

    /// A checked parallel grasp across a 6 cm block.
    pub fn checked_pair(frame_seq: u64) -> CheckedGrasp {
        let now = Instant::now();
        let selection = select(
            &plan(frame_seq, vec![pair(0, 0.06, [0.0; 3])]),
            now,
            &parallel_limits(),
            now,
        );
        match selection.chosen {
            Some(g) => g,
            None => panic!("test pair refused: {:?}", selection.reports),
        }
    }

    pub fn plan(frame_seq: u64, best: Vec<wire::Grasp>) -> Plan {
        Plan {
            plan_id: format!("plan-{frame_seq}"),
            frame_seq,
            database: wire::GraspDatabase {
                objects: vec![wire::SceneObject {
                    id: 0,
                    ..Default::default()
                }],
                best,
                ..Default::default()
            },
            choice: crate::planner::Choice::SceneBest,
            requests: 1,
            latency: Duration::from_millis(10),
        }
    }

    pub fn checked(frame_seq: u64) -> CheckedGrasp {
        let now = Instant::now();
        let selection = select(
            &plan(frame_seq, vec![grasp(0, 0.2, [0.0; 3])]),
            now,
            &limits(),
            now,
        );
        match selection.chosen {
            Some(g) => g,
            None => panic!("test grasp refused: {:?}", selection.reports),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testing::{grasp, limits, pair, parallel_limits, plan};
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn first_grasp_passing_every_check_is_chosen() {
        let now = Instant::now();
        let p = plan(
            7,
            vec![
                grasp(0, 0.001, [0.0; 3]),
                grasp(1, 0.2, [0.0; 3]),
                grasp(2, 0.3, [0.0; 3]),
            ],
        );
        let s = select(&p, now, &limits(), now);
        let chosen = s.chosen.expect("grasp 1 passes");
        assert_eq!(
            (chosen.grasp_id(), chosen.frame_seq(), chosen.plan_id()),
            (1, 7, "plan-7")
        );
        assert_eq!(s.reports.len(), 2, "stops at the first passing grasp");
        assert_eq!(s.reports[0].refused_because(), ["epsilon"]);
    }

    #[test]
    fn stale_plan_is_refused_with_its_age() {
        let captured = Instant::now();
        let now = captured + Duration::from_millis(2500);
        let s = select(&plan(1, vec![grasp(0, 0.2, [0.0; 3])]), captured, &limits(), now);
        assert!(s.chosen.is_none());
        let age = &s.reports[0].checks[3];
        assert_eq!((age.check, age.passed), ("plan_age", false));
        assert!((age.value.unwrap_or(0.0) - 2500.0).abs() < 1e-6, "{age:?}");
    }

    #[test]
    fn grasp_outside_the_workspace_is_refused_naming_the_contact() {
        let now = Instant::now();
        let s = select(
            &plan(1, vec![grasp(0, 0.2, [0.0, 0.0, 0.6])]),
            now,
            &limits(),
            now,
        );
        assert!(s.chosen.is_none());
        assert_eq!(s.reports[0].refused_because(), ["workspace"]);
        let detail = s.reports[0].checks[6].detail.clone().unwrap_or_default();
        assert!(
            detail.contains("contact 0 at [-0.0300, 0.0000, 1.1000] m"),
            "{detail}"
        );
    }

    #[test]
    fn a_grasp_of_an_object_the_answer_did_not_plan_is_refused_and_the_next_one_checked() {
        let now = Instant::now();
        let mut stray = grasp(0, 0.3, [0.0; 3]);
        stray.object = 4;
        let p = plan(2, vec![stray, grasp(1, 0.2, [0.0; 3])]);
        let s = select(&p, now, &limits(), now);
        assert_eq!(s.reports[0].refused_because(), ["object"]);
        assert_eq!(s.reports[0].object, 4);
        let chosen = s.chosen.expect("the second grasp passes");
        assert_eq!((chosen.object_id(), chosen.grasp_id()), (0, 1));
    }

    #[test]
    fn grasp_wider_than_the_hand_is_refused() {
        let now = Instant::now();
        let mut l = limits();
        l.gripper = Gripper::ThreeFinger { max_aperture_m: 0.05 };
        let s = select(&plan(1, vec![grasp(0, 0.2, [0.0; 3])]), now, &l, now);
        assert_eq!(s.reports[0].refused_because(), ["hand_span"]);
    }

    #[test]
    fn a_pair_within_the_stroke_is_placed_with_its_opening_before_closing() {
        let now = Instant::now();
        let s = select(
            &plan(1, vec![pair(0, 0.06, [0.0; 3])]),
            now,
            &parallel_limits(),
            now,
        );
        let chosen = s.chosen.expect("a 6 cm pair fits a 10 cm stroke");
        let names: Vec<&str> = s.reports[0].checks.iter().map(|c| c.check).collect();
        assert_eq!(
            names,
            [
                "object",
                "epsilon",
                "independent_range",
                "plan_age",
                "gripper",
                "three_d",
                "workspace",
                "opening"
            ]
        );
        let opening = &s.reports[0].checks[7];
        assert!((opening.value.unwrap_or(0.0) - 0.08).abs() < 1e-12, "{opening:?}");
        let Placement::Parallel {
            geometry,
            opening_before_m,
        } = chosen.placement()
        else {
            panic!("{:?}", chosen.placement());
        };
        assert!((geometry.opening_m - 0.06).abs() < 1e-12);
        assert!((opening_before_m - 0.08).abs() < 1e-12);
    }

    #[test]
    fn a_pair_wider_than_the_stroke_less_the_clearances_is_refused_as_opening() {
        let now = Instant::now();
        // 8.5 cm + 2 x 1 cm > 10 cm, though 8.5 cm alone fits.
        let s = select(
            &plan(1, vec![pair(0, 0.085, [0.0; 3])]),
            now,
            &parallel_limits(),
            now,
        );
        assert!(s.chosen.is_none());
        assert_eq!(s.reports[0].refused_because(), ["opening"]);
        let detail = s.reports[0].checks[7].detail.clone().unwrap_or_default();
        assert!(detail.contains("exceeds the stroke"), "{detail}");
        // Exactly at the stroke is allowed.
        let s = select(
            &plan(1, vec![pair(0, 0.08, [0.0; 3])]),
            now,
            &parallel_limits(),
            now,
        );
        assert!(s.chosen.is_some(), "{:?}", s.reports);
    }

    #[test]
    fn a_grasp_for_the_other_hand_is_refused_as_gripper_and_not_placed() {
        let now = Instant::now();
        let s = select(
            &plan(1, vec![grasp(0, 0.2, [0.0; 3])]),
            now,
            &parallel_limits(),
            now,
        );
        assert_eq!(s.reports[0].refused_because(), ["gripper"]);
        let detail = s.reports[0].checks[4].detail.clone().unwrap_or_default();
        assert_eq!(
            detail,
            "a grasp of 3 contacts; the parallel hand takes grasps of 2"
        );
        let s = select(&plan(1, vec![pair(0, 0.06, [0.0; 3])]), now, &limits(), now);
        assert_eq!(s.reports[0].refused_because(), ["gripper"]);
        let detail = s.reports[0].checks[4].detail.clone().unwrap_or_default();
        assert_eq!(
            detail,
            "a grasp of 2 contacts; the three_finger hand takes grasps of 3"
        );
    }

    #[test]
    fn a_pair_without_3d_fields_or_along_the_approach_or_outside_the_workspace_is_refused() {
        let now = Instant::now();
        let mut flat = pair(0, 0.06, [0.0; 3]);
        flat.contacts[1].normal = None;
        let mut along = pair(1, 0.06, [0.0; 3]);
        along.contacts[0].point_m = Some([0.0, 0.0, 0.47]);
        along.contacts[1].point_m = Some([0.0, 0.0, 0.53]);
        let far = pair(2, 0.06, [0.0, 0.0, 0.6]);
        let mut lying = pair(3, 0.06, [0.0; 3]);
        lying.jaws = Some(wire::Jaws {
            center_m: [0.0, 0.0, 0.5],
            closing_axis: [-1.0, 0.0, 0.0],
            opening_m: 0.06,
        });
        let mut agreeing = pair(4, 0.06, [0.0; 3]);
        agreeing.jaws = Some(wire::Jaws {
            center_m: [0.0, 0.0, 0.5],
            closing_axis: [1.0, 0.0, 0.0],
            opening_m: 0.06,
        });
        let s = select(
            &plan(1, vec![lying.clone(), agreeing]),
            now,
            &parallel_limits(),
            now,
        );
        assert_eq!(s.reports[0].refused_because(), ["three_d"]);
        let detail = s.reports[0].checks[5].detail.clone().unwrap_or_default();
        assert!(detail.contains("jaws disagree with its contacts"), "{detail}");
        assert_eq!(s.chosen.map(|g| g.grasp_id()), Some(4));
        let s = select(&plan(1, vec![flat, along, far]), now, &parallel_limits(), now);
        assert!(s.chosen.is_none());
        assert_eq!(s.reports[0].refused_because(), ["three_d"]);
        assert_eq!(s.reports[1].refused_because(), ["three_d"]);
        let detail = s.reports[1].checks[5].detail.clone().unwrap_or_default();
        assert!(detail.contains("do not define a hand orientation"), "{detail}");
        assert_eq!(s.reports[2].refused_because(), ["workspace"]);
    }

    #[test]
    fn planar_grasp_without_3d_fields_is_refused_not_guessed() {
        let now = Instant::now();
        let mut g = grasp(0, 0.2, [0.0; 3]);
        g.contacts[1].point_m = None;
        let s = select(&plan(1, vec![g]), now, &limits(), now);
        assert_eq!(s.reports[0].refused_because(), ["three_d"]);
    }

    #[test]
    fn grasp_without_quality_fails_both_quality_checks() {
        let now = Instant::now();
        let mut g = grasp(0, 0.2, [0.0; 3]);
        g.quality = None;
        let s = select(&plan(1, vec![g]), now, &limits(), now);
        assert_eq!(s.reports[0].refused_because(), ["epsilon", "independent_range"]);
    }

    proptest! {
        #[test]
        fn a_chosen_grasp_satisfies_every_limit(
            offset in prop::array::uniform3(-1.2..1.2f64),
            epsilon in -0.1..0.5f64,
            age_ms in 0u64..4000,
            aperture in 0.01..0.2f64,
        ) {
            let captured = Instant::now();
            let now = captured + Duration::from_millis(age_ms);
            let mut l = limits();
            l.gripper = Gripper::ThreeFinger { max_aperture_m: aperture };
            let s = select(&plan(1, vec![grasp(0, epsilon, offset)]), captured, &l, now);
            let report = &s.reports[0];
            prop_assert_eq!(report.passed, s.chosen.is_some());
            if let Some(g) = s.chosen {
                prop_assert!(g.epsilon_l1() >= l.min_epsilon);
                prop_assert!(now - g.captured_mono() <= l.max_plan_age);
                let Placement::ThreeFinger(geometry) = g.placement() else {
                    return Err(TestCaseError::fail("a three-finger hand's grasp placed for another"));
                };
                prop_assert!(geometry.span_m <= aperture);
                for f in &geometry.fingers {
                    prop_assert!(l.inside_workspace(&f.point_base_m));
                }
            } else {
                prop_assert!(!report.refused_because().is_empty());
            }
        }

        #[test]
        fn a_chosen_pair_fits_the_stroke_with_both_clearances(
            offset in prop::array::uniform3(-1.2..1.2f64),
            width in 0.001..0.2f64,
            stroke in 0.03..0.2f64,
        ) {
            let now = Instant::now();
            let l = SafetyLimits {
                gripper: Gripper::Parallel { max_opening_m: stroke, clearance_m: 0.01 },
                ..parallel_limits()
            };
            let s = select(&plan(1, vec![pair(0, width, offset)]), now, &l, now);
            prop_assert_eq!(s.reports[0].passed, s.chosen.is_some());
            if let Some(g) = s.chosen {
                let Placement::Parallel { geometry, opening_before_m } = g.placement() else {
                    return Err(TestCaseError::fail("a parallel hand's grasp placed for another"));
                };
                prop_assert!(geometry.width_m + 0.02 <= stroke && geometry.width_m <= geometry.opening_m + 1e-12);
                prop_assert!(*opening_before_m <= stroke && *opening_before_m >= geometry.width_m);
                for j in &geometry.jaws {
                    prop_assert!(l.inside_workspace(&j.point_base_m));
                }
            } else {
                let refused = s.reports[0].refused_because();
                prop_assert!(width + 0.02 > stroke || refused.contains(&"workspace"), "{:?}", refused);
            }
        }
    }
}
