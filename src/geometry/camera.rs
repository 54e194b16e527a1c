//! The pinhole camera of a depth frame: pixel position (u, v) and depth Z (along the optical axis)
//! to the camera-frame point X = ((u - cx) Z / fx, (v - cy) Z / fy, Z), and back.

use super::space::{Point3, Vec3};
use crate::error::InputError;
use serde::{Deserialize, Serialize};

/// Intrinsics, px (registered depth: the colour image's camera).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Pinhole {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Pinhole {
    /// The intrinsics of a JSON camera: ours `{fx, fy, cx, cy}` (other fields, such as a width, a
    /// height or notes, are ignored), or a ROS CameraInfo (`K` or ROS 2's `k`: [fx 0 cx; 0 fy cy;
    /// 0 0 1]). Every number finite, the focal lengths positive; the error's text says what is
    /// wrong.
    pub fn from_json(json: &serde_json::Value) -> Result<Self, InputError> {
        Self::parse(json).map_err(|detail| InputError::InvalidCamera { detail })
    }

    fn parse(json: &serde_json::Value) -> Result<Self, String> {
        let object = json.as_object().ok_or("the camera must be a JSON object")?;
        let camera = if let Some(k) = object.get("K").or_else(|| object.get("k")) {
            let k: Option<Vec<f64>> = k.as_array().and_then(|a| a.iter().map(|v| v.as_f64()).collect());
            match k {
                Some(k) if k.len() == 9 => Pinhole {
                    fx: k[0],
                    fy: k[4],
                    cx: k[2],
                    cy: k[5],
                },
                _ => return Err("`K` must be 9 numbers (row-major 3 x 3)".into()),
            }
        } else {
            let number = |name: &str| {
                object.get(name).and_then(|v| v.as_f64()).ok_or_else(|| {
                    format!("missing number `{name}` (expected fx, fy, cx, cy or a CameraInfo `K`)")
                })
            };
            Pinhole {
                fx: number("fx")?,
                fy: number("fy")?,
                cx: number("cx")?,
                cy: number("cy")?,
            }
        };
        for (name, v) in [
            ("fx", camera.fx),
            ("fy", camera.fy),
            ("cx", camera.cx),
            ("cy", camera.cy),
        ] {
            if !v.is_finite() {
                return Err(format!("{name} = {v} is not a finite number"));
            }
        }
        for (name, v) in [("fx", camera.fx), ("fy", camera.fy)] {
            if v <= 0.0 {
                return Err(format!("{name} = {v} must be positive"));
            }
        }
        Ok(camera)
    }

    /// The camera-frame point of pixel position (u, v) at depth `z_m`.
    pub fn point_at_depth(&self, u: f64, v: f64, z_m: f64) -> Point3 {
        Point3::new((u - self.cx) * z_m / self.fx, (v - self.cy) * z_m / self.fy, z_m)
    }

    /// The viewing ray (not normalised, z = 1) of pixel position (u, v).
    pub fn ray(&self, u: f64, v: f64) -> Vec3 {
        Vec3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// The pixel position of a camera-frame point in front of the camera.
    pub fn project(&self, p: &Point3) -> Option<(f64, f64)> {
        (p.z > 0.0).then(|| (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_projects_back_to_its_pixel_and_lies_on_its_ray() {
        let camera = Pinhole {
            fx: 600.0,
            fy: 590.0,
            cx: 320.5,
            cy: 240.25,
        };
        let p = camera.point_at_depth(100.5, 400.5, 1.25);
        let (u, v) = camera.project(&p).expect("in front");
        assert!((u - 100.5).abs() < 1e-12 && (v - 400.5).abs() < 1e-12, "{u}, {v}");
        let ray = camera.ray(100.5, 400.5);
        assert!((ray * 1.25 - p.coords).norm() < 1e-12);
        assert_eq!(camera.project(&Point3::new(0.0, 0.0, -1.0)), None);
    }

    #[test]
    fn cameras_are_read_from_our_json_or_a_camera_info_and_bad_ones_say_why() {
        let ours = serde_json::json!({"fx": 600.0, "fy": 590.0, "cx": 320.5, "cy": 240.25, "width": 640});
        let info = serde_json::json!({"k": [600.0, 0.0, 320.5, 0.0, 590.0, 240.25, 0.0, 0.0, 1.0]});
        let expected = Pinhole {
            fx: 600.0,
            fy: 590.0,
            cx: 320.5,
            cy: 240.25,
        };
        assert_eq!(Pinhole::from_json(&ours).expect("ours"), expected);
        assert_eq!(Pinhole::from_json(&info).expect("CameraInfo"), expected);
        for (bad, says) in [
            (serde_json::json!([1, 2]), "JSON object"),
            (serde_json::json!({"fx": 1.0, "fy": 1.0, "cx": 0.0}), "`cy`"),
            (
                serde_json::json!({"fx": -1.0, "fy": 1.0, "cx": 0.0, "cy": 0.0}),
                "positive",
            ),
            (serde_json::json!({"K": [1.0, 0.0]}), "9 numbers"),
        ] {
            let error = Pinhole::from_json(&bad).expect_err("refused");
            assert_eq!(error.code(), "invalid_camera");
            assert!(error.to_string().contains(says), "{bad}: {error}");
        }
    }
}
