//! Stereo parameters: a table like [`crate::params::PARAMETERS`], parsed through the same
//! [`ParamValue`], so a request's names can be routed with [`is_stereo_parameter`] to either
//! [`StereoParams`] or [`crate::params::PlanParams`].

use super::disparity::DisparityParams;
use crate::error::InputError;
use crate::params::ParamValue;
use serde::Serialize;

/// Name, what it accepts, doc line.
pub const STEREO_PARAMETERS: &[(&str, &str, &str)] = &[
    (
        "finger_radius_m",
        "number in (0, 10]",
        "fingertip radius in metres, converted to pixels at the object's depth [default: use finger_radius_px]",
    ),
    (
        "min_disparity",
        "integer in [0, 2048]",
        "smallest disparity searched, px [default: 0]",
    ),
    (
        "num_disparities",
        "integer in [1, 2048]",
        "how many disparities are searched [default: 64]",
    ),
    (
        "block_size",
        "one of 3, 5, 7",
        "census window side, px [default: 7]",
    ),
    (
        "p1",
        "integer in [1, 4000]",
        "SGM penalty for a one-pixel disparity change [default: 10]",
    ),
    (
        "p2",
        "integer in [p1, 4000]",
        "SGM penalty for a larger disparity jump [default: 60]",
    ),
    (
        "uniqueness_pct",
        "integer in [0, 99]",
        "winner margin over the runner-up, percent [default: 0]",
    ),
    (
        "lr_max_diff",
        "integer in [0, 2048]",
        "left-right check tolerance, px [default: 2]",
    ),
    (
        "speckle_window_px",
        "integer in [0, 1000000]",
        "smallest kept region of similar disparity, px [default: 60]",
    ),
    (
        "fill_invalid",
        "one of 0, 1, false, true",
        "1: pixels left without a disparity take the farther bounding disparity of their row [default: 1]",
    ),
    (
        "roi_margin_px",
        "integer in [0, 10000]",
        "margin around the object's box for the disparity, px [default: 24]",
    ),
];

/// Whether `name` belongs to [`STEREO_PARAMETERS`].
pub fn is_stereo_parameter(name: &str) -> bool {
    STEREO_PARAMETERS.iter().any(|p| p.0 == name)
}

/// Validated stereo parameters.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct StereoParams {
    pub finger_radius_m: Option<f64>,
    pub disparity: DisparityParams,
    /// Margin around the object's bounding box within which disparity is computed, px.
    pub roi_margin_px: u32,
}

impl Default for StereoParams {
    fn default() -> Self {
        Self {
            finger_radius_m: None,
            disparity: DisparityParams::default(),
            roi_margin_px: 24,
        }
    }
}

impl StereoParams {
    /// Set one stereo parameter. Names outside the table are refused (`unknown_parameter`); route
    /// with [`is_stereo_parameter`] first.
    pub fn set(&mut self, name: &str, value: ParamValue<'_>) -> Result<(), InputError> {
        let Some(&(_, expected, _)) = STEREO_PARAMETERS.iter().find(|p| p.0 == name) else {
            return Err(InputError::UnknownParameter {
                name: name.to_string(),
                known: STEREO_PARAMETERS
                    .iter()
                    .map(|p| p.0)
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        let shown = match &value {
            ParamValue::Text(s) => s.to_string(),
            ParamValue::Json(v) => v.to_string(),
        };
        let bad = || InputError::invalid(name, &shown, expected);
        // The echo shows `fill_invalid` as a JSON boolean, so a boolean (or its text) is taken
        // back as well as 0 / 1.
        if name == "fill_invalid"
            && let Some(flag) = match &value {
                ParamValue::Json(serde_json::Value::Bool(b)) => Some(*b),
                ParamValue::Text(s) => boolean_text(s),
                ParamValue::Json(serde_json::Value::String(s)) => boolean_text(s),
                ParamValue::Json(_) => None,
            }
        {
            self.disparity.fill_invalid = flag;
            return Ok(());
        }
        let x = match &value {
            ParamValue::Text(s) => s.trim().parse::<f64>().ok(),
            ParamValue::Json(serde_json::Value::Number(n)) => n.as_f64(),
            ParamValue::Json(serde_json::Value::String(s)) => s.trim().parse::<f64>().ok(),
            ParamValue::Json(_) => None,
        }
        .filter(|x| x.is_finite())
        .ok_or_else(bad)?;
        let int = |lo: f64, hi: f64| -> Result<u32, InputError> {
            (x.fract() == 0.0 && x >= lo && x <= hi)
                .then_some(x as u32)
                .ok_or_else(bad)
        };
        let d = &mut self.disparity;
        match name {
            "finger_radius_m" => {
                self.finger_radius_m = Some((x > 0.0 && x <= 10.0).then_some(x).ok_or_else(bad)?)
            }
            "min_disparity" => d.min_disparity = int(0.0, 2048.0)?,
            "num_disparities" => d.num_disparities = int(1.0, 2048.0)?,
            "block_size" => {
                d.block_size = int(3.0, 7.0)?;
                if d.block_size.is_multiple_of(2) {
                    return Err(bad());
                }
            }
            "p1" => d.p1 = int(1.0, 4000.0)? as u16,
            "p2" => d.p2 = int(1.0, 4000.0)? as u16,
            "uniqueness_pct" => d.uniqueness_pct = int(0.0, 99.0)?,
            "lr_max_diff" => d.lr_max_diff = Some(int(0.0, 2048.0)?),
            "speckle_window_px" => d.speckle_window_px = int(0.0, 1e6)?,
            "fill_invalid" => d.fill_invalid = int(0.0, 1.0)? == 1,
            "roi_margin_px" => self.roi_margin_px = int(0.0, 1e4)?,
            _ => return Err(bad()),
        }
        Ok(())
    }

    /// Check the combination (p2 >= p1 and the rest), after all `set` calls.
    pub fn validate(&self) -> Result<(), InputError> {
        self.disparity.validate()
    }
}

fn boolean_text(s: &str) -> Option<bool> {
    match s.trim() {
        "true" => Some(true),
        "false" => Some(false),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stereo_parameter_parses_and_routes() {
        let mut p = StereoParams::default();
        for (name, value) in [
            ("finger_radius_m", "0.01"),
            ("min_disparity", "2"),
            ("num_disparities", "96"),
            ("block_size", "5"),
            ("p1", "8"),
            ("p2", "100"),
            ("uniqueness_pct", "10"),
            ("lr_max_diff", "1"),
            ("speckle_window_px", "0"),
            ("fill_invalid", "0"),
            ("roi_margin_px", "10"),
        ] {
            assert!(is_stereo_parameter(name));
            p.set(name, ParamValue::Text(value)).unwrap();
        }
        assert_eq!(p.finger_radius_m, Some(0.01));
        assert_eq!((p.disparity.num_disparities, p.disparity.block_size), (96, 5));
        assert!(!p.disparity.fill_invalid);
        p.validate().unwrap();
        assert!(!is_stereo_parameter("finger_radius_px"));
    }

    #[test]
    fn fill_invalid_takes_back_the_boolean_it_is_echoed_as() {
        let mut p = StereoParams::default();
        let (yes, no) = (serde_json::Value::Bool(true), serde_json::Value::Bool(false));
        for (value, want) in [
            (ParamValue::Json(&no), false),
            (ParamValue::Json(&yes), true),
            (ParamValue::Text("false"), false),
            (ParamValue::Text("1"), true),
        ] {
            p.set("fill_invalid", value).unwrap();
            assert_eq!(p.disparity.fill_invalid, want);
        }
        assert!(p.set("fill_invalid", ParamValue::Text("yes")).is_err());
        assert!(
            p.set("num_disparities", ParamValue::Json(&yes)).is_err(),
            "booleans only for the flag"
        );
    }

    #[test]
    fn out_of_range_stereo_values_name_the_parameter() {
        for (name, value) in [
            ("finger_radius_m", "0"),
            ("finger_radius_m", "NaN"),
            ("block_size", "4"),
            ("fill_invalid", "2"),
            ("num_disparities", "0"),
            ("p1", "1.5"),
            ("roi_margin_px", "-1"),
        ] {
            let err = StereoParams::default()
                .set(name, ParamValue::Text(value))
                .unwrap_err();
            assert_eq!(err.code(), "invalid_parameter");
            assert!(err.to_string().contains(name), "{err}");
        }
        let mut p = StereoParams::default();
        p.set("p2", ParamValue::Json(&serde_json::json!(5))).unwrap();
        assert_eq!(p.validate().unwrap_err().code(), "invalid_parameter");
    }
}
