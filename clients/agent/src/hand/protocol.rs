//! The hand line protocol (version 1): one JSON object per line, UTF-8, `\n` terminated, at most
//! [`MAX_LINE_BYTES`] per line, in both directions. Unknown fields are ignored by both ends.
//!
//! Agent -> controller: `{"id": <u64>, "type": "ping" | "open" | "grasp", ...}`. Ids increase by one
//! per command on a connection's lifetime; a `grasp` carries the base-frame poses and contacts:
//! a three-finger hand's ([`GraspCommand`]: `fingers`, `span_m`, `aperture_m`) or, with
//! `"gripper": "parallel"`, a parallel-jaw gripper's ([`ParallelGraspCommand`]: `closing_axis`,
//! `jaws`, `opening_before_m`, `opening_after_m`).
//! Controller -> agent: `{"id": <same id>, "status": "ok" | "refused" | "error", "reason": "..."}`,
//! one reply per command. A `grasp` is acknowledged when the motion is done (or refused); `open`
//! and `ping` immediately. Commands on one connection may be answered out of order (a `ping` during
//! a grasp motion is answered at once).

use crate::geometry::{Finger, GraspGeometry, JawGeometry};
use crate::safety::{CheckedGrasp, Placement};
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

/// Longest line either end accepts.
pub const MAX_LINE_BYTES: usize = 64 * 1024;

pub const PROTOCOL_VERSION: u32 = 1;

#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
pub struct Request {
    pub id: u64,
    #[serde(flatten)]
    pub command: Command,
}

// One command per grasp: the size of the enum does not matter, the flat wire shape does.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Command {
    Ping,
    Open,
    Grasp(GraspOrder),
}

impl Command {
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ping => "ping",
            Self::Open => "open",
            Self::Grasp(_) => "grasp",
        }
    }
}

/// The body of a `grasp` command, by the hand: a parallel-jaw grasp names its `gripper`, a
/// three-finger grasp keeps the shape it always had (no `gripper` field).
#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
#[serde(untagged)]
pub enum GraspOrder {
    Parallel(ParallelGraspCommand),
    ThreeFinger(GraspCommand),
}

impl GraspOrder {
    /// The command for a checked grasp; `aperture_m` is what a three-finger hand opens to (a
    /// parallel grasp carries its own openings).
    pub fn from_checked(grasp: &CheckedGrasp, aperture_m: f64) -> Self {
        match grasp.placement() {
            Placement::ThreeFinger(g) => Self::ThreeFinger(GraspCommand::new(grasp, g, aperture_m)),
            Placement::Parallel {
                geometry,
                opening_before_m,
            } => Self::Parallel(ParallelGraspCommand::new(grasp, geometry, *opening_before_m)),
        }
    }

    pub fn grasp_id(&self) -> u64 {
        match self {
            Self::Parallel(g) => g.grasp_id,
            Self::ThreeFinger(g) => g.grasp_id,
        }
    }

    pub fn frame_seq(&self) -> u64 {
        match self {
            Self::Parallel(g) => g.frame_seq,
            Self::ThreeFinger(g) => g.frame_seq,
        }
    }
}

/// A pose in the base frame: position in metres, orientation as a unit quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Serialize)]
pub struct Pose {
    pub position_m: [f64; 3],
    pub orientation_xyzw: [f64; 4],
}

impl From<&Isometry3<f64>> for Pose {
    fn from(iso: &Isometry3<f64>) -> Self {
        let t = iso.translation.vector;
        let q = iso.rotation.coords;
        Self {
            position_m: [t.x, t.y, t.z],
            orientation_xyzw: [q.x, q.y, q.z, q.w],
        }
    }
}

#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
pub struct FingerTarget {
    pub finger: Finger,
    pub point_m: [f64; 3],
    /// Inward surface normal at the contact (the direction the finger pushes), unit.
    pub normal: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
pub struct GraspCommand {
    /// Always `base`: every pose and point is in the robot base frame.
    pub frame_id: String,
    pub frame_seq: u64,
    pub plan_id: String,
    pub grasp_id: u64,
    /// Hand frame: z along the approach (towards the object), x from the thumb towards the fingers.
    pub pregrasp: Pose,
    pub grasp_pose: Pose,
    pub approach: [f64; 3],
    /// Thumb, index, middle.
    pub fingers: Vec<FingerTarget>,
    pub span_m: f64,
    /// The aperture the hand should open to before approaching, m.
    pub aperture_m: f64,
}

fn v(p: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

impl GraspCommand {
    fn new(grasp: &CheckedGrasp, g: &GraspGeometry, aperture_m: f64) -> Self {
        Self {
            frame_id: "base".into(),
            frame_seq: grasp.frame_seq(),
            plan_id: grasp.plan_id().to_string(),
            grasp_id: grasp.grasp_id(),
            pregrasp: Pose::from(&g.base_from_pregrasp),
            grasp_pose: Pose::from(&g.base_from_grasp),
            approach: v(&g.approach_base),
            fingers: g
                .fingers
                .iter()
                .map(|f| FingerTarget {
                    finger: f.finger,
                    point_m: v(&f.point_base_m.coords),
                    normal: v(&f.normal_base),
                })
                .collect(),
            span_m: g.span_m,
            aperture_m,
        }
    }
}

/// The `gripper` of a parallel-jaw grasp command.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GripperKind {
    Parallel,
}

/// One jaw's contact.
#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
pub struct JawTarget {
    pub point_m: [f64; 3],
    /// Inward surface normal at the contact (the direction the jaw pushes), unit.
    pub normal: [f64; 3],
}

/// A parallel-jaw grasp: open to `opening_before_m`, move to `pregrasp`, approach to
/// `grasp_pose`, close along `closing_axis` to `opening_after_m` (the jaws at the contacts; the
/// grip force is the controller's).
#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
pub struct ParallelGraspCommand {
    /// Always `parallel`.
    pub gripper: GripperKind,
    /// Always `base`: every pose and point is in the robot base frame.
    pub frame_id: String,
    pub frame_seq: u64,
    pub plan_id: String,
    pub grasp_id: u64,
    /// Hand frame: z along the approach (towards the object), x the closing axis made orthogonal
    /// to z, y = z x x; origin at the contacts' midpoint (pre-grasp: `standoff_m` back along z).
    pub pregrasp: Pose,
    pub grasp_pose: Pose,
    pub approach: [f64; 3],
    /// Unit, from jaw 0's contact towards jaw 1's.
    pub closing_axis: [f64; 3],
    /// The contacts of jaw 0 and jaw 1.
    pub jaws: Vec<JawTarget>,
    /// The opening before the approach: min(max_opening_m, opening + 2 clearance_m), m.
    pub opening_before_m: f64,
    /// The opening at the contacts (their distance), m.
    pub opening_after_m: f64,
}

impl ParallelGraspCommand {
    fn new(grasp: &CheckedGrasp, g: &JawGeometry, opening_before_m: f64) -> Self {
        Self {
            gripper: GripperKind::Parallel,
            frame_id: "base".into(),
            frame_seq: grasp.frame_seq(),
            plan_id: grasp.plan_id().to_string(),
            grasp_id: grasp.grasp_id(),
            pregrasp: Pose::from(&g.base_from_pregrasp),
            grasp_pose: Pose::from(&g.base_from_grasp),
            approach: v(&g.approach_base),
            closing_axis: v(&g.closing_axis_base),
            jaws: g
                .jaws
                .iter()
                .map(|j| JawTarget {
                    point_m: v(&j.point_base_m.coords),
                    normal: v(&j.normal_base),
                })
                .collect(),
            opening_before_m,
            opening_after_m: g.width_m,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplyStatus {
    Ok,
    Refused,
    Error,
}

#[derive(Clone, Debug, Deserialize, PartialEq, Serialize)]
pub struct Reply {
    pub id: u64,
    pub status: ReplyStatus,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// One line (with its `\n`) for a value.
pub fn to_line<T: Serialize>(value: &T) -> Result<String, String> {
    let mut line = serde_json::to_string(value).map_err(|e| e.to_string())?;
    line.push('\n');
    Ok(line)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ping_is_one_line_with_its_id_and_type() {
        let line = to_line(&Request {
            id: 3,
            command: Command::Ping,
        })
        .expect("encode");
        assert_eq!(line, "{\"id\":3,\"type\":\"ping\"}\n");
    }

    #[test]
    fn grasp_round_trips_through_a_line() {
        let g = crate::safety::testing::checked(5);
        let request = Request {
            id: 9,
            command: Command::Grasp(GraspOrder::from_checked(&g, 0.12)),
        };
        let line = to_line(&request).expect("encode");
        assert!(line.ends_with('\n') && !line[..line.len() - 1].contains('\n'));
        let back: Request = serde_json::from_str(&line).expect("decode");
        assert_eq!(back, request);
        let Command::Grasp(GraspOrder::ThreeFinger(cmd)) = back.command else {
            panic!("not a three-finger grasp");
        };
        assert_eq!(cmd.fingers[0].finger, Finger::Thumb);
        assert_eq!((cmd.frame_seq, cmd.frame_id.as_str()), (5, "base"));
    }

    /// The three-finger command, byte for byte as before the parallel hand (no `gripper`).
    #[test]
    fn the_three_finger_grasp_line_keeps_its_bytes() {
        let request = Request {
            id: 9,
            command: Command::Grasp(GraspOrder::from_checked(
                &crate::safety::testing::checked(5),
                0.12,
            )),
        };
        let line = to_line(&request).expect("encode");
        assert_eq!(line, THREE_FINGER_LINE, "{line}");
    }

    const THREE_FINGER_LINE: &str = concat!(
        r#"{"id":9,"type":"grasp","frame_id":"base","frame_seq":5,"plan_id":"plan-5","grasp_id":0,"#,
        r#""pregrasp":{"position_m":[0.01,0.0,0.45],"orientation_xyzw":[0.0,0.0,0.0,1.0]},"#,
        r#""grasp_pose":{"position_m":[0.01,0.0,0.5],"orientation_xyzw":[0.0,0.0,0.0,1.0]},"#,
        r#""approach":[0.0,0.0,1.0],"fingers":["#,
        r#"{"finger":"thumb","point_m":[-0.03,0.0,0.5],"normal":[1.0,0.0,0.0]},"#,
        r#"{"finger":"index","point_m":[0.03,0.02,0.5],"normal":[-0.7071067811865476,-0.7071067811865476,0.0]},"#,
        r#"{"finger":"middle","point_m":[0.03,-0.02,0.5],"normal":[-0.7071067811865476,0.7071067811865476,0.0]}],"#,
        r#""span_m":0.06324555320336758,"aperture_m":0.12}"#,
        "\n"
    );

    #[test]
    fn a_parallel_grasp_round_trips_with_its_gripper_jaws_and_openings() {
        let g = crate::safety::testing::checked_pair(4);
        let request = Request {
            id: 2,
            command: Command::Grasp(GraspOrder::from_checked(&g, 0.0)),
        };
        let line = to_line(&request).expect("encode");
        assert!(
            line.starts_with("{\"id\":2,\"type\":\"grasp\",\"gripper\":\"parallel\","),
            "{line}"
        );
        let back: Request = serde_json::from_str(&line).expect("decode");
        assert_eq!(back, request);
        let Command::Grasp(GraspOrder::Parallel(cmd)) = back.command else {
            panic!("not a parallel grasp: {line}");
        };
        assert_eq!(
            (cmd.frame_seq, cmd.frame_id.as_str(), cmd.jaws.len()),
            (4, "base", 2)
        );
        assert_eq!(cmd.closing_axis, [1.0, 0.0, 0.0]);
        assert_eq!(cmd.jaws[0].normal, [1.0, 0.0, 0.0]);
        assert!((cmd.opening_after_m - 0.06).abs() < 1e-12);
        assert!((cmd.opening_before_m - 0.08).abs() < 1e-12);
        assert_eq!(cmd.grasp_pose.position_m, [0.0, 0.0, 0.5]);
        // A three-finger line never reads as a parallel one, nor the reverse.
        let three = serde_json::to_string(&Request {
            id: 3,
            command: Command::Grasp(GraspOrder::from_checked(&crate::safety::testing::checked(1), 0.1)),
        })
        .expect("encode");
        let back: Request = serde_json::from_str(&three).expect("decode");
        assert!(matches!(back.command, Command::Grasp(GraspOrder::ThreeFinger(_))));
    }

    #[test]
    fn reply_with_unknown_fields_parses() {
        let r: Reply =
            serde_json::from_str(r#"{"id":4,"status":"refused","reason":"busy","t":1}"#).expect("tolerant");
        assert_eq!(
            (r.id, r.status, r.reason.as_deref()),
            (4, ReplyStatus::Refused, Some("busy"))
        );
    }
}
