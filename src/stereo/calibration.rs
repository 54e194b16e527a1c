//! Rectified stereo calibration: the left camera's intrinsics, the baseline and the principal-point
//! offset, parsed from our JSON shape, a ROS CameraInfo pair, or a Middlebury calib.txt.
//!
//! Depth of a left pixel with disparity d: Z = fx B / (d + doffs), with doffs = cx_right - cx_left
//! (0 when both cameras share the principal point). A pair is rectified only when both cameras have
//! the same fx, fy and cy (rows must match); otherwise it is refused.

use crate::error::InputError;
use crate::geometry::{Point3, Vec3};
use serde::Serialize;

/// Rectified pinhole stereo, pixels and metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Calibration {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub baseline_m: f64,
    /// cx_right - cx_left, px.
    pub doffs_px: f64,
}

/// Two cameras' focal lengths or principal rows may differ by this much, px, or this fraction.
const RECTIFIED_TOLERANCE_PX: f64 = 0.5;
const RECTIFIED_TOLERANCE_REL: f64 = 1e-3;

fn refuse(detail: impl Into<String>) -> InputError {
    InputError::InvalidCalibration {
        detail: detail.into(),
    }
}

impl Calibration {
    /// Check every number: finite, focal lengths and baseline positive.
    pub fn validated(self) -> Result<Self, InputError> {
        for (name, v) in [
            ("fx", self.fx),
            ("fy", self.fy),
            ("cx", self.cx),
            ("cy", self.cy),
            ("baseline_m", self.baseline_m),
            ("doffs_px", self.doffs_px),
        ] {
            if !v.is_finite() {
                return Err(refuse(format!("{name} = {v} is not a finite number")));
            }
        }
        for (name, v) in [("fx", self.fx), ("fy", self.fy), ("baseline_m", self.baseline_m)] {
            if v <= 0.0 {
                return Err(refuse(format!("{name} = {v} must be positive")));
            }
        }
        Ok(self)
    }

    /// Depth Z, m, of disparity `d_px` (`None` when d + doffs <= 0: at or beyond infinity).
    /// The left camera's intrinsics.
    pub fn pinhole(&self) -> crate::geometry::camera::Pinhole {
        crate::geometry::camera::Pinhole {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx,
            cy: self.cy,
        }
    }

    pub fn depth_m(&self, d_px: f64) -> Option<f64> {
        let denom = d_px + self.doffs_px;
        (denom > 0.0).then(|| self.fx * self.baseline_m / denom)
    }

    /// The disparity, px, of a point at depth `z_m`.
    pub fn disparity_px(&self, z_m: f64) -> f64 {
        self.fx * self.baseline_m / z_m - self.doffs_px
    }

    /// The camera-frame point of pixel position (u, v) at depth z.
    pub fn point_at_depth(&self, u: f64, v: f64, z_m: f64) -> Point3 {
        Point3::new((u - self.cx) * z_m / self.fx, (v - self.cy) * z_m / self.fy, z_m)
    }

    /// The viewing ray (not normalised, z = 1) of pixel position (u, v).
    pub fn ray(&self, u: f64, v: f64) -> Vec3 {
        Vec3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// Parse any of the JSON shapes: ours `{fx, fy, cx, cy, baseline_m, doffs_px?}` (no other
    /// fields), or `{left: CameraInfo, right: CameraInfo}` (ROS; `K`/`P` or ROS 2's `k`/`p`).
    pub fn from_json(json: &serde_json::Value) -> Result<Self, InputError> {
        let object = json.as_object().ok_or_else(|| refuse("expected a JSON object"))?;
        if object.contains_key("left") || object.contains_key("right") {
            return Self::from_camera_info(json);
        }
        const KNOWN: [&str; 6] = ["fx", "fy", "cx", "cy", "baseline_m", "doffs_px"];
        if let Some(unknown) = object.keys().find(|k| !KNOWN.contains(&k.as_str())) {
            return Err(refuse(format!(
                "unknown field `{unknown}` (known: {})",
                KNOWN.join(", ")
            )));
        }
        let field = |name: &str| -> Result<f64, InputError> {
            match object.get(name) {
                Some(v) => v
                    .as_f64()
                    .ok_or_else(|| refuse(format!("{name} = {v} is not a number"))),
                None if name == "doffs_px" => Ok(0.0),
                None => Err(refuse(format!("missing field `{name}`"))),
            }
        };
        Self {
            fx: field("fx")?,
            fy: field("fy")?,
            cx: field("cx")?,
            cy: field("cy")?,
            baseline_m: field("baseline_m")?,
            doffs_px: field("doffs_px")?,
        }
        .validated()
    }

    /// A ROS CameraInfo pair: `K` = [fx 0 cx; 0 fy cy; 0 0 1], `P` = [fx' 0 cx' Tx; 0 fy' cy' 0; 0 0 1 0]
    /// with the right camera's Tx = -fx' B. The rectified (P) intrinsics are the ones used.
    pub fn from_camera_info(json: &serde_json::Value) -> Result<Self, InputError> {
        let matrix = |side: &str, names: [&str; 2], len: usize| -> Result<Vec<f64>, InputError> {
            let cam = json
                .get(side)
                .and_then(|c| c.as_object())
                .ok_or_else(|| refuse(format!("missing CameraInfo object `{side}`")))?;
            let values = names
                .iter()
                .find_map(|n| cam.get(*n))
                .and_then(|v| v.as_array())
                .ok_or_else(|| refuse(format!("`{side}` has no `{}` array", names[0])))?;
            let numbers: Option<Vec<f64>> = values.iter().map(|v| v.as_f64()).collect();
            match numbers {
                Some(n) if n.len() == len => Ok(n),
                _ => Err(refuse(format!("`{side}.{}` must be {len} numbers", names[0]))),
            }
        };
        // K must be present and well-formed even though the rectified P is what is used.
        matrix("left", ["K", "k"], 9)?;
        matrix("right", ["K", "k"], 9)?;
        let pl = matrix("left", ["P", "p"], 12)?;
        let pr = matrix("right", ["P", "p"], 12)?;
        let (fx, fy, cx, cy) = (pl[0], pl[5], pl[2], pl[6]);
        check_rectified("fx", fx, pr[0])?;
        check_rectified("fy", fy, pr[5])?;
        check_rectified("cy", cy, pr[6])?;
        // Tx_right - Tx_left = -fx B (the left Tx is 0 for the usual left-as-reference setup).
        let baseline_m = -(pr[3] - pl[3]) / pr[0];
        Self {
            fx,
            fy,
            cx,
            cy,
            baseline_m,
            doffs_px: pr[2] - cx,
        }
        .validated()
    }

    /// A Middlebury calib.txt: `cam0=[f 0 cx; 0 f cy; 0 0 1]`, `cam1=[...]`, `doffs=`, `baseline=`
    /// in millimetres, and other keys (width, height, ndisp, ...) that are not needed here.
    pub fn from_middlebury(text: &str) -> Result<Self, InputError> {
        let value = |key: &str| -> Option<&str> {
            let start = text.find(&format!("{key}="))? + key.len() + 1;
            let rest = &text[start..];
            Some(if rest.trim_start().starts_with('[') {
                let open = rest.find('[')?;
                let close = rest.find(']')?;
                &rest[open + 1..close]
            } else {
                rest.split_whitespace().next().unwrap_or("")
            })
        };
        let camera = |key: &str| -> Result<[f64; 9], InputError> {
            let inner = value(key).ok_or_else(|| refuse(format!("calib.txt has no `{key}=`")))?;
            let numbers: Vec<f64> = inner
                .split(|c: char| c == ';' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(|t| t.parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| refuse(format!("`{key}` is not a 3x3 matrix of numbers")))?;
            numbers
                .try_into()
                .map_err(|_| refuse(format!("`{key}` is not a 3x3 matrix of numbers")))
        };
        let scalar = |key: &str| -> Result<f64, InputError> {
            value(key)
                .ok_or_else(|| refuse(format!("calib.txt has no `{key}=`")))?
                .parse::<f64>()
                .map_err(|_| refuse(format!("`{key}` is not a number")))
        };
        let (c0, c1) = (camera("cam0")?, camera("cam1")?);
        check_rectified("fx", c0[0], c1[0])?;
        check_rectified("fy", c0[4], c1[4])?;
        check_rectified("cy", c0[5], c1[5])?;
        let doffs_px = scalar("doffs").unwrap_or(c1[2] - c0[2]);
        Self {
            fx: c0[0],
            fy: c0[4],
            cx: c0[2],
            cy: c0[5],
            baseline_m: scalar("baseline")? / 1000.0,
            doffs_px,
        }
        .validated()
    }
}

fn check_rectified(name: &str, left: f64, right: f64) -> Result<(), InputError> {
    let tolerance = RECTIFIED_TOLERANCE_PX.max(RECTIFIED_TOLERANCE_REL * left.abs());
    if (left - right).abs() > tolerance || !left.is_finite() || !right.is_finite() {
        return Err(refuse(format!(
            "left {name} = {left} and right {name} = {right} differ by more than {tolerance:.3} px: \
             the pair is not rectified"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    const ARTL: &str = "cam0=[ 935 0 148 ; 0 935 138 ; 0 0 1 ]\ncam1=[ 935 0 198 ; 0 935 138 ; 0 0 1 ]\n \
                        doffs= 50\nbaseline= 160\n width= 347\nheight= 277\nndisp= 64\n";

    #[test]
    fn middlebury_baseline_is_read_in_millimetres() {
        let c = Calibration::from_middlebury(ARTL).unwrap();
        assert_eq!((c.fx, c.cx, c.cy, c.doffs_px), (935.0, 148.0, 138.0, 50.0));
        assert!(
            (c.baseline_m - 0.160).abs() < 1e-12,
            "{} (tolerance 1e-12)",
            c.baseline_m
        );
    }

    #[test]
    fn our_shape_and_ros_camera_info_give_the_same_calibration() {
        let ours = Calibration::from_json(&json!({
            "fx": 935, "fy": 935, "cx": 148, "cy": 138, "baseline_m": 0.16, "doffs_px": 50
        }))
        .unwrap();
        let ros = Calibration::from_json(&json!({
            "left": {"K": [935, 0, 148, 0, 935, 138, 0, 0, 1], "P": [935, 0, 148, 0, 0, 935, 138, 0, 0, 0, 1, 0]},
            "right": {"k": [935, 0, 198, 0, 935, 138, 0, 0, 1], "p": [935, 0, 198, -149.6, 0, 935, 138, 0, 0, 0, 1, 0]}
        }))
        .unwrap();
        assert!((ours.baseline_m - ros.baseline_m).abs() < 1e-12);
        assert_eq!((ours.fx, ours.cx, ours.doffs_px), (ros.fx, ros.cx, ros.doffs_px));
    }

    #[test]
    fn bad_numbers_unknown_fields_and_unrectified_pairs_are_refused_with_one_line() {
        let base = json!({"fx": 500, "fy": 500, "cx": 320, "cy": 240, "baseline_m": 0.1});
        let with = |k: &str, v: serde_json::Value| {
            let mut j = base.clone();
            j[k] = v;
            j
        };
        for bad in [
            with("baseline_m", json!(0)),
            with("baseline_m", json!(-0.1)),
            with("fx", json!(0)),
            with("fy", json!(-3)),
            with("fx", json!("many")),
            with("colour", json!(1)),
            json!([1, 2]),
            json!({"fx": 500}),
        ] {
            let err = Calibration::from_json(&bad).unwrap_err();
            assert_eq!(err.code(), "invalid_calibration", "{bad}");
            assert!(!err.to_string().contains('\n'), "{err}");
        }
        assert!(
            Calibration::from_middlebury(
                &ARTL.replace("cam1=[ 935 0 198 ; 0 935", "cam1=[ 935 0 198 ; 0 937")
            )
            .is_err()
        );
        assert!(
            Calibration::from_middlebury(
                &ARTL.replace("cam1=[ 935 0 198 ; 0 935 138", "cam1=[ 935 0 198 ; 0 935 140")
            )
            .is_err()
        );
        assert!(Calibration::from_middlebury(&ARTL.replace("cam1=[ 935", "cam1=[ 940")).is_err());
    }
}
