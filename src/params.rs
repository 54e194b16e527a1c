//! Planning parameters: one table of names, defaults and allowed ranges, parsed once at the boundary.
//!
//! Every source (a query string, a `params` JSON object, CLI flags `--finger-radius-px 8`) goes
//! through [`PlanParams::set`], so the names, ranges and error messages are the same everywhere. After
//! parsing, stages take `&PlanParams` and trust it. The effective parameters (defaults filled in)
//! are echoed in every database.

use crate::error::InputError;
use serde::Serialize;

/// How the object is separated from the background.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Segmentation {
    /// Gaussian low-pass, then Otsu's global threshold (default; robust on back-lit or high-contrast scenes).
    Otsu,
    /// The paper's route: Gaussian low-pass, Sobel gradients, Canny edges, then the region they enclose.
    Canny,
}

/// Which side of the threshold the object is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Polarity {
    /// The background is the class holding the majority of the border pixels.
    Auto,
    DarkObject,
    LightObject,
}

/// What `valid` grasps are sorted by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RankBy {
    /// Ferrari-Canny epsilon (L1) at the reported contacts: resistance to the worst disturbance.
    Epsilon,
    /// The narrowest independent contact range: how far the least tolerant finger may miss.
    Robustness,
}

/// A rectangle of pixels `[x0, x1) x [y0, y1)` in image coordinates; pixels outside it are background.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(into = "[u32; 4]")]
pub struct Roi {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl From<Roi> for [u32; 4] {
    fn from(r: Roi) -> Self {
        [r.x0, r.y0, r.x1, r.y1]
    }
}

/// Validated planning parameters. Construct with [`PlanParams::default`] and [`PlanParams::set`].
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct PlanParams {
    /// Fingertip radius fr, px. Default 6.
    pub finger_radius_px: f64,
    /// Standard deviation of the Gaussian low-pass, px; 0 disables it. Default 1.4.
    pub blur_sigma: f64,
    pub segmentation: Segmentation,
    pub polarity: Polarity,
    /// Largest distance of a boundary point from its segment's least-squares line, px. Default 2.0.
    pub fit_tolerance_px: f64,
    /// Neighbouring segments whose directions differ by less than this may merge, degrees. Default 5.
    pub merge_angle_deg: f64,
    /// Smallest object, px^2; a largest component below it means "no object". Default 64.
    pub min_area_px: f64,
    /// Optional region of interest `[x0, y0, x1, y1]`.
    pub roi: Option<Roi>,
    /// Coulomb friction coefficient mu between fingertip and object. Default 0.5.
    pub friction: f64,
    /// How many of the valid grasps are listed again as `best`. Default 5.
    pub best: usize,
    /// Largest distance between two contacts the hand can span, px; none by default.
    pub max_hand_span_px: Option<f64>,
    /// Length of the drawn friction-cone edges, px; by default a fifth of the object's major axis.
    pub cone_length_px: Option<f64>,
    /// How many rejected triplets are listed (their total is always counted). Default 200.
    pub max_rejected: usize,
    /// How many valid grasps are listed, best first (their total is always counted; `best` is
    /// unaffected). Default: all of them, as the grasp database's contract has it.
    pub max_valid: Option<usize>,
    pub rank_by: RankBy,
    /// Most triplets searched; beyond it only the longest regions take part. Default 1,000,000.
    pub max_triplets: usize,
}

impl Default for PlanParams {
    fn default() -> Self {
        Self {
            finger_radius_px: 6.0,
            blur_sigma: 1.4,
            segmentation: Segmentation::Otsu,
            polarity: Polarity::Auto,
            fit_tolerance_px: 2.0,
            merge_angle_deg: 5.0,
            min_area_px: 64.0,
            roi: None,
            friction: 0.5,
            best: 5,
            max_hand_span_px: None,
            cone_length_px: None,
            max_rejected: 200,
            max_valid: None,
            rank_by: RankBy::Epsilon,
            max_triplets: 1_000_000,
        }
    }
}

/// One value as it arrives from a source: text (query string, CLI) or JSON.
#[derive(Clone, Debug)]
pub enum ParamValue<'a> {
    Text(&'a str),
    Json(&'a serde_json::Value),
}

impl ParamValue<'_> {
    fn display(&self) -> String {
        match self {
            Self::Text(s) => s.to_string(),
            Self::Json(v) => v.to_string(),
        }
    }
}

/// The parameter table: name, what it accepts, and its doc line (shown by `graspd plan --help`).
pub const PARAMETERS: &[(&str, &str, &str)] = &[
    (
        "finger_radius_px",
        "number in (0, 10000]",
        "fingertip radius fr in pixels [default: 6]",
    ),
    (
        "blur_sigma",
        "number in [0, 50]",
        "Gaussian low-pass sigma in pixels, 0 = none [default: 1.4]",
    ),
    (
        "segmentation",
        "one of otsu, canny",
        "object/background separation [default: otsu]",
    ),
    (
        "polarity",
        "one of auto, dark_object, light_object",
        "which side of the threshold is the object [default: auto]",
    ),
    (
        "fit_tolerance_px",
        "number in [0.1, 1000]",
        "max boundary-point distance from its segment's line [default: 2.0]",
    ),
    (
        "merge_angle_deg",
        "number in [0, 90)",
        "max direction change for merging neighbouring segments [default: 5.0]",
    ),
    (
        "min_area_px",
        "number in [1, 1e12]",
        "smallest object area in pixels [default: 64]",
    ),
    (
        "roi",
        "x0,y0,x1,y1 with x0 < x1 and y0 < y1 (non-negative integers)",
        "region of interest in pixels [default: whole image]",
    ),
    (
        "friction",
        "number in (0, 100]",
        "Coulomb friction coefficient mu at the fingertips [default: 0.5]",
    ),
    (
        "best",
        "integer in [0, 10000]",
        "how many valid grasps to list as best [default: 5]",
    ),
    (
        "max_hand_span_px",
        "number in (0, 1e6]",
        "largest distance between two contacts, px [default: none]",
    ),
    (
        "cone_length_px",
        "number in (0, 1e6]",
        "drawn friction-cone edge length, px [default: major axis / 5]",
    ),
    (
        "max_rejected",
        "integer in [0, 10000000]",
        "how many rejected triplets to list [default: 200]",
    ),
    (
        "max_valid",
        "integer in [0, 100000000]",
        "how many valid grasps to list, best first (all are counted; best is unaffected) [default: all]",
    ),
    (
        "rank_by",
        "one of epsilon, robustness",
        "what valid grasps are sorted by [default: epsilon]",
    ),
    (
        "max_triplets",
        "integer in [1, 100000000]",
        "most triplets searched, longest regions first [default: 1000000]",
    ),
];

impl PlanParams {
    /// Names of all parameters, comma separated (for error messages).
    pub fn known_names() -> String {
        PARAMETERS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
    }

    /// Set one parameter from a source value, validating its range.
    pub fn set(&mut self, name: &str, value: ParamValue<'_>) -> Result<(), InputError> {
        let Some(&(_, expected, _)) = PARAMETERS.iter().find(|p| p.0 == name) else {
            return Err(InputError::UnknownParameter {
                name: name.to_string(),
                known: Self::known_names(),
            });
        };
        let bad = || InputError::invalid(name, value.display(), expected);
        match name {
            "finger_radius_px" => {
                self.finger_radius_px = number(&value, |x| x > 0.0 && x <= 1e4).ok_or_else(bad)?
            }
            "blur_sigma" => {
                self.blur_sigma = number(&value, |x| (0.0..=50.0).contains(&x)).ok_or_else(bad)?
            }
            "fit_tolerance_px" => {
                self.fit_tolerance_px = number(&value, |x| (0.1..=1000.0).contains(&x)).ok_or_else(bad)?
            }
            "merge_angle_deg" => {
                self.merge_angle_deg = number(&value, |x| (0.0..90.0).contains(&x)).ok_or_else(bad)?
            }
            "min_area_px" => {
                self.min_area_px = number(&value, |x| (1.0..=1e12).contains(&x)).ok_or_else(bad)?
            }
            "segmentation" => {
                self.segmentation = match text(&value).as_deref() {
                    Some("otsu") => Segmentation::Otsu,
                    Some("canny") => Segmentation::Canny,
                    _ => return Err(bad()),
                }
            }
            "polarity" => {
                self.polarity = match text(&value).as_deref() {
                    Some("auto") => Polarity::Auto,
                    Some("dark_object") => Polarity::DarkObject,
                    Some("light_object") => Polarity::LightObject,
                    _ => return Err(bad()),
                }
            }
            "roi" => self.roi = Some(roi(&value).ok_or_else(bad)?),
            "friction" => self.friction = number(&value, |x| x > 0.0 && x <= 100.0).ok_or_else(bad)?,
            "best" => self.best = integer(&value, 0, 10_000).ok_or_else(bad)?,
            "max_hand_span_px" => {
                self.max_hand_span_px = Some(number(&value, |x| x > 0.0 && x <= 1e6).ok_or_else(bad)?)
            }
            "cone_length_px" => {
                self.cone_length_px = Some(number(&value, |x| x > 0.0 && x <= 1e6).ok_or_else(bad)?)
            }
            "max_rejected" => self.max_rejected = integer(&value, 0, 10_000_000).ok_or_else(bad)?,
            "max_valid" => self.max_valid = Some(integer(&value, 0, 100_000_000).ok_or_else(bad)?),
            "max_triplets" => self.max_triplets = integer(&value, 1, 100_000_000).ok_or_else(bad)?,
            "rank_by" => {
                self.rank_by = match text(&value).as_deref() {
                    Some("epsilon") => RankBy::Epsilon,
                    Some("robustness") => RankBy::Robustness,
                    _ => return Err(bad()),
                }
            }
            _ => unreachable!("every name in PARAMETERS has a case"),
        }
        Ok(())
    }

    /// Parse `name=value` pairs (a query string's, or CLI flags with dashes already turned into
    /// underscores). A name given twice is an error rather than a silent override.
    pub fn from_pairs<'a>(pairs: impl IntoIterator<Item = (&'a str, &'a str)>) -> Result<Self, InputError> {
        let mut params = Self::default();
        let mut seen: Vec<&str> = Vec::new();
        for (name, value) in pairs {
            if seen.contains(&name) {
                return Err(InputError::invalid(name, value, "the parameter only once"));
            }
            seen.push(name);
            params.set(name, ParamValue::Text(value))?;
        }
        Ok(params)
    }

    /// Apply a JSON object of parameters on top of `self`.
    pub fn apply_json(mut self, json: &serde_json::Value) -> Result<Self, InputError> {
        let object = json
            .as_object()
            .ok_or_else(|| InputError::invalid("params", json, "a JSON object of parameters"))?;
        for (name, value) in object {
            self.set(name, ParamValue::Json(value))?;
        }
        Ok(self)
    }

    /// The merge angle in radians (converted once, here).
    pub fn merge_angle_rad(&self) -> f64 {
        self.merge_angle_deg.to_radians()
    }
}

fn number(value: &ParamValue<'_>, ok: impl Fn(f64) -> bool) -> Option<f64> {
    let x = match value {
        ParamValue::Text(s) => s.trim().parse::<f64>().ok()?,
        ParamValue::Json(v) => match v {
            serde_json::Value::Number(n) => n.as_f64()?,
            serde_json::Value::String(s) => s.trim().parse::<f64>().ok()?,
            _ => return None,
        },
    };
    (x.is_finite() && ok(x)).then_some(x)
}

fn integer(value: &ParamValue<'_>, min: usize, max: usize) -> Option<usize> {
    let x = number(value, |x| x.fract() == 0.0 && x >= min as f64 && x <= max as f64)?;
    Some(x as usize)
}

fn text(value: &ParamValue<'_>) -> Option<String> {
    match value {
        ParamValue::Text(s) => Some(s.trim().to_string()),
        ParamValue::Json(serde_json::Value::String(s)) => Some(s.trim().to_string()),
        ParamValue::Json(_) => None,
    }
}

fn roi(value: &ParamValue<'_>) -> Option<Roi> {
    let parts: Vec<u32> = match value {
        ParamValue::Text(s) => s
            .split(',')
            .map(|p| p.trim().parse::<u32>().ok())
            .collect::<Option<_>>()?,
        ParamValue::Json(serde_json::Value::Array(a)) => a
            .iter()
            .map(|v| v.as_u64().and_then(|x| u32::try_from(x).ok()))
            .collect::<Option<_>>()?,
        ParamValue::Json(serde_json::Value::String(s)) => s
            .split(',')
            .map(|p| p.trim().parse::<u32>().ok())
            .collect::<Option<_>>()?,
        ParamValue::Json(_) => return None,
    };
    let [x0, y0, x1, y1] = parts[..] else { return None };
    (x0 < x1 && y0 < y1).then_some(Roi { x0, y0, x1, y1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_in_the_table_parses_its_own_default_like_value() {
        let p = PlanParams::from_pairs([
            ("finger_radius_px", "8"),
            ("blur_sigma", "0"),
            ("segmentation", "canny"),
            ("polarity", "dark_object"),
            ("fit_tolerance_px", "1.5"),
            ("merge_angle_deg", "3"),
            ("min_area_px", "10"),
            ("roi", "1,2,30,40"),
            ("friction", "0.3"),
            ("best", "3"),
            ("max_hand_span_px", "120"),
            ("cone_length_px", "15"),
            ("max_rejected", "0"),
            ("rank_by", "robustness"),
            ("max_triplets", "1000"),
        ])
        .unwrap();
        assert_eq!(p.finger_radius_px, 8.0);
        assert_eq!(p.segmentation, Segmentation::Canny);
        assert_eq!(
            p.roi,
            Some(Roi {
                x0: 1,
                y0: 2,
                x1: 30,
                y1: 40
            })
        );
    }

    #[test]
    fn nan_negative_zero_and_absurd_values_name_the_parameter_and_its_range() {
        for (name, value) in [
            ("finger_radius_px", "NaN"),
            ("finger_radius_px", "-1"),
            ("finger_radius_px", "0"),
            ("finger_radius_px", "1e300"),
            ("blur_sigma", "inf"),
            ("merge_angle_deg", "90"),
            ("fit_tolerance_px", "abc"),
            ("roi", "5,5,5,9"),
            ("roi", "1,2,3"),
            ("polarity", "purple"),
            ("friction", "0"),
            ("best", "2.5"),
            ("max_rejected", "-1"),
            ("rank_by", "luck"),
            ("max_triplets", "0"),
        ] {
            let err = PlanParams::from_pairs([(name, value)]).unwrap_err();
            let message = err.to_string();
            assert_eq!(err.code(), "invalid_parameter", "{name}={value}");
            assert!(
                message.contains(name) && message.contains("expected"),
                "{message}"
            );
        }
    }

    #[test]
    fn unknown_and_repeated_parameters_are_refused() {
        assert_eq!(
            PlanParams::from_pairs([("fingers", "3")]).unwrap_err().code(),
            "unknown_parameter"
        );
        let err = PlanParams::from_pairs([("blur_sigma", "1"), ("blur_sigma", "2")]).unwrap_err();
        assert_eq!(err.code(), "invalid_parameter");
    }

    #[test]
    fn json_params_accept_numbers_strings_and_an_roi_array() {
        let json: serde_json::Value =
            serde_json::from_str(r#"{"finger_radius_px": 4, "blur_sigma": "2.5", "roi": [0, 0, 10, 10]}"#)
                .unwrap();
        let p = PlanParams::default().apply_json(&json).unwrap();
        assert_eq!((p.finger_radius_px, p.blur_sigma), (4.0, 2.5));
        assert!(
            PlanParams::default()
                .apply_json(&serde_json::json!([1, 2]))
                .is_err()
        );
        assert!(
            PlanParams::default()
                .apply_json(&serde_json::json!({"polarity": 3}))
                .is_err()
        );
    }
}
