//! The hand line protocol (version 1): one JSON object per line, UTF-8, `\n` terminated, at most
//! [`MAX_LINE_BYTES`] per line, in both directions. Unknown fields are ignored by both ends.
//!
//! Agent -> controller: `{"id": <u64>, "type": "ping" | "open" | "grasp", ...}`. Ids increase by one
//! per command on a connection's lifetime; a `grasp` carries the base-frame poses and contacts.
//! Controller -> agent: `{"id": <same id>, "status": "ok" | "refused" | "error", "reason": "..."}`,
//! one reply per command. A `grasp` is acknowledged when the motion is done (or refused); `open`
//! and `ping` immediately. Commands on one connection may be answered out of order (a `ping` during
//! a grasp motion is answered at once).

use crate::geometry::Finger;
use crate::safety::CheckedGrasp;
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
    Grasp(GraspCommand),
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

impl GraspCommand {
    pub fn from_checked(grasp: &CheckedGrasp, aperture_m: f64) -> Self {
        let g = grasp.geometry();
        let v = |p: &nalgebra::Vector3<f64>| [p.x, p.y, p.z];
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
            command: Command::Grasp(GraspCommand::from_checked(&g, 0.12)),
        };
        let line = to_line(&request).expect("encode");
        assert!(line.ends_with('\n') && !line[..line.len() - 1].contains('\n'));
        let back: Request = serde_json::from_str(&line).expect("decode");
        assert_eq!(back, request);
        let Command::Grasp(cmd) = back.command else {
            panic!("not a grasp");
        };
        assert_eq!(cmd.fingers[0].finger, Finger::Thumb);
        assert_eq!((cmd.frame_seq, cmd.frame_id.as_str()), (5, "base"));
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
