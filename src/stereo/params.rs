//! Stereo parameters: each declared once (name, type, place, allowed values, doc line) like
//! [`crate::params::PARAMETERS`] and parsed through the same [`ParamValue`], so a request's names can
//! be routed with [`is_stereo_parameter`] to either [`StereoParams`] or
//! [`crate::params::PlanParams`]. The matcher's settings live in [`DisparityParams`], whose
//! `Default` is these parameters' defaults.

use super::disparity::DisparityParams;
use crate::error::InputError;
use crate::params::declare::declare_params;
use serde::Serialize;

/// Validated stereo parameters.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct StereoParams {
    pub finger_radius_m: Option<f64>,
    pub disparity: DisparityParams,
    /// Margin around `roi` within which disparity is computed, px (context for the matcher).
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

declare_params! {
    impl StereoParams, table STEREO_PARAMETERS {
        /// fingertip radius in metres, converted to pixels at the object's depth
        finger_radius_m: Option<f64> => finger_radius_m, number(0 < x <= 10), none = "use finger_radius_px";
        /// smallest disparity searched, px
        min_disparity: u32 => disparity.min_disparity, integer(0 <= n <= 2048);
        /// how many disparities are searched
        num_disparities: u32 => disparity.num_disparities, integer(1 <= n <= 2048);
        /// census window side, px
        block_size: u32 => disparity.block_size, one_of(3, 5, 7);
        /// SGM penalty for a one-pixel disparity change
        p1: u16 => disparity.p1, integer(1 <= n <= 4000);
        /// SGM penalty for a larger disparity jump
        p2: u16 => disparity.p2, integer(1 <= n <= 4000), expected = "integer in [p1, 4000]";
        /// winner margin over the runner-up, percent
        uniqueness_pct: u32 => disparity.uniqueness_pct, integer(0 <= n <= 99);
        /// left-right check tolerance, px
        lr_max_diff: Option<u32> => disparity.lr_max_diff, integer(0 <= n <= 2048);
        /// smaller regions of similar disparity are invalidated, px
        speckle_window_px: u32 => disparity.speckle_window_px, integer(0 <= n <= 1000000);
        /// pixels left without a disparity take the farther disparity bounding them in their row (false: only measured pixels)
        fill_invalid: bool => disparity.fill_invalid, flag;
        /// margin around `roi` for the disparity, px
        roi_margin_px: u32 => roi_margin_px, integer(0 <= n <= 10000);
    }
}

/// Whether `name` belongs to [`STEREO_PARAMETERS`].
pub fn is_stereo_parameter(name: &str) -> bool {
    STEREO_PARAMETERS.iter().any(|p| p.name == name)
}

impl StereoParams {
    /// Check the combination (p2 >= p1 and the rest), after all `set` calls.
    pub fn validate(&self) -> Result<(), InputError> {
        self.disparity.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;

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
    fn every_declared_default_as_shown_parses_back_to_the_default() {
        let mut checked = 0;
        for spec in STEREO_PARAMETERS {
            let Some(shown) = (spec.shown_default)() else {
                continue;
            };
            let mut p = StereoParams::default();
            p.set(spec.name, ParamValue::Text(&shown))
                .unwrap_or_else(|e| panic!("{}: {e}", spec.name));
            assert_eq!(p, StereoParams::default(), "{} = {shown}", spec.name);
            checked += 1;
        }
        assert_eq!(checked, STEREO_PARAMETERS.len() - 1, "all but finger_radius_m");
        let p2 = StereoParams::default()
            .set("p2", ParamValue::Text("4001"))
            .unwrap_err();
        assert_eq!(
            p2.to_string(),
            "parameter `p2` = \"4001\" is invalid: expected integer in [p1, 4000]"
        );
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
