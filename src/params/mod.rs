//! Planning parameters: each declared once (name, type, default, allowed values, doc line), parsed
//! once at the boundary.
//!
//! Every source (a query string, a `params` JSON object, CLI flags `--finger-radius-px 8`) goes
//! through [`PlanParams::set`], so the names, ranges and error messages are the same everywhere. After
//! parsing, stages take `&PlanParams` and trust it. The effective parameters (defaults filled in)
//! are echoed in every database, in declaration order. [`declare`] says how a declaration reads
//! and what is made from it.

pub mod declare;

pub use declare::{Kind, ParamType, Spec, known_names, markdown_table};

use crate::error::InputError;
use declare::{declare_choices, declare_params};
use serde::Serialize;

declare_choices! {
    /// How the object is separated from the background.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
    pub enum Segmentation {
        /// `surface` for colour pictures (photos), `otsu` for one-channel ones (silhouettes, masks, grey renderings) (default).
        Auto = "auto",
        /// Colour photos: what differs, in either polarity or in colour, from a model of the table at a scale larger than the objects, beyond the image's own noise.
        Surface = "surface",
        /// Gaussian low-pass, then Otsu's global threshold on grey (one clean silhouette on a plain background).
        Otsu = "otsu",
        /// The paper's route: Gaussian low-pass, Sobel gradients, Canny edges, then the region they enclose.
        Canny = "canny",
    }
}

declare_choices! {
    /// Which side of the threshold the object is on.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
    pub enum Polarity {
        /// The background is the class holding the majority of the border pixels.
        Auto = "auto",
        DarkObject = "dark_object",
        LightObject = "light_object",
    }
}

declare_choices! {
    /// What `valid` grasps are sorted by.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
    pub enum RankBy {
        /// Ferrari-Canny epsilon (L1) at the reported contacts: resistance to the worst disturbance.
        Epsilon = "epsilon",
        /// The narrowest independent contact range: how far the least tolerant finger may miss.
        Robustness = "robustness",
    }
}

declare_choices! {
    /// Which of the objects found are planned.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
    pub enum Objects {
        /// Every object found (at most `max_objects`).
        All = "all",
        /// Only the largest object (holes filled).
        Largest = "largest",
    }
}

declare_choices! {
    /// What becomes of segmented components that touch the image's (or the roi's) edge.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
    pub enum BorderObjects {
        /// They are background: the table's edge, a tray's rim, a part cut by the frame.
        Drop = "drop",
        /// They are objects (their contour follows the edge there, with a warning).
        Keep = "keep",
    }
}

declare_choices! {
    /// Whether a segmented component made of touching round parts is cut into them.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
    pub enum SplitTouching {
        /// Cut at every neck between two compact parts (coins, nuts, balls); a tool stays whole.
        On = "on",
        /// Every 8-connected component is one object.
        Off = "off",
    }
}

/// One pixel `(x, y)` in image coordinates (column, row from the top-left).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(into = "[u32; 2]")]
pub struct Pixel {
    pub x: u32,
    pub y: u32,
}

impl From<Pixel> for [u32; 2] {
    fn from(p: Pixel) -> Self {
        [p.x, p.y]
    }
}

impl ParamType for Pixel {
    const EXPECTED: &'static str = "x,y: a pixel's column and row (non-negative integers)";

    /// `x,y` as text or a JSON string, or a JSON array of two integers.
    fn parse(value: &ParamValue<'_>, kind: &Kind) -> Option<Self> {
        if !matches!(kind, Kind::Parsed(_)) {
            return None;
        }
        let [x, y] = declare::integers::<2>(value)?;
        Some(Pixel { x, y })
    }

    fn show(&self) -> Option<String> {
        Some(format!("{},{}", self.x, self.y))
    }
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

impl ParamType for Roi {
    const EXPECTED: &'static str = "x0,y0,x1,y1 with x0 < x1 and y0 < y1 (non-negative integers)";

    /// `x0,y0,x1,y1` as text or a JSON string, or a JSON array of four integers.
    fn parse(value: &ParamValue<'_>, kind: &Kind) -> Option<Self> {
        if !matches!(kind, Kind::Parsed(_)) {
            return None;
        }
        let [x0, y0, x1, y1] = declare::integers::<4>(value)?;
        (x0 < x1 && y0 < y1).then_some(Roi { x0, y0, x1, y1 })
    }

    fn show(&self) -> Option<String> {
        Some(format!("{},{},{},{}", self.x0, self.y0, self.x1, self.y1))
    }
}

declare_params! {
    /// Validated planning parameters. Construct with [`PlanParams::default`] and [`PlanParams::set`].
    #[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
    pub struct PlanParams, table PARAMETERS {
        /// fingertip radius fr, px
        finger_radius_px: f64 = 6.0, number(0 < x <= 10000);
        /// standard deviation of the Gaussian low-pass, px (0 = none)
        blur_sigma: f64 = 1.4, number(0 <= x <= 50);
        /// object/background separation: `auto` (surface for colour pictures, Otsu for grey ones), the colour picture against its surface, Otsu's threshold, or the paper's Canny edges
        segmentation: Segmentation = Segmentation::Auto, choice;
        /// which side of the threshold is the object (`auto`: the class of most border pixels is the background)
        polarity: Polarity = Polarity::Auto, choice;
        /// largest distance of a boundary point from its segment's least-squares line, px
        fit_tolerance_px: f64 = 2.0, number(0.1 <= x <= 1000);
        /// neighbouring segments may merge when their directions differ by less than this, degrees
        merge_angle_deg: f64 = 5.0, number(0 <= x < 90);
        /// smallest object, px^2 (holes filled): smaller components are not objects (by default a thousandth of the image or roi, so that a photo's specks, seams and cables are not objects at any resolution; two thousandths on the depth routes, where a sensor's blurred edges and far clutter make more small pieces)
        min_area_px: Option<f64> = None, number(1 <= x <= 1e12), none = "0.1 % of the image (or roi; 0.2 % on the RGB-D and stereo routes), at least 64";
        /// region of interest: only pixels in [x0, x1) x [y0, y1) can be object (clipped to the image)
        roi: Option<Roi> = None, parsed, none = "whole image";
        /// which objects are planned: every one found, or only the largest
        objects: Objects = Objects::All, choice;
        /// plan only the object under this pixel (a click, the agent's target; with depth, the support is the plane under it); 422 outside the image
        at: Option<Pixel> = None, parsed, none = "no pixel";
        /// most objects planned; beyond it the largest are kept, with a warning
        max_objects: usize = 32, integer(1 <= n <= 100000);
        /// segmented objects touching the image's (or roi's) edge: background (`drop`) or objects (`keep`, their segments along the edge carry no grasping region: `picture_edge`)
        border_objects: BorderObjects = BorderObjects::Drop, choice;
        /// segmented components made of touching parts: cut into parts of different colours (colour pictures) and at the necks between compact parts (coins, nuts, balls) (`on`), or kept as one object (`off`); a client's labels are never cut
        split_touching: SplitTouching = SplitTouching::On, choice;
        /// Coulomb friction coefficient mu at the fingertips (cone half-angle atan(mu))
        friction: f64 = 0.5, number(0 < x <= 100);
        /// how many of the valid grasps are listed again as `best`
        best: usize = 5, integer(0 <= n <= 10000);
        /// no two contacts farther apart than this, px (`hand_span_exceeded` otherwise)
        max_hand_span_px: Option<f64> = None, number(0 < x <= 1e6);
        /// fingers of the hand: 3 (point fingers, every triplet of regions) or 2 (a parallel-jaw gripper, every pair of regions, closing from outside)
        fingers: usize = 3, integer(2 <= n <= 3);
        /// a parallel jaw's stroke: the widest opening at the contacts, px (`opening_exceeded` beyond; two fingers)
        max_opening_px: Option<f64> = None, number(0 < x <= 1e6), none = "no limit";
        /// how far a jaw's pad reaches past its contact across the closing line, px (two fingers): a pad wider than its face meets the sides beside it in a concave corner (`jaw_collision`)
        jaw_depth_px: Option<f64> = None, number(0 < x <= 1e6), none = "finger_radius_px";
        /// length of the drawn friction-cone edges, px
        cone_length_px: Option<f64> = None, number(0 < x <= 1e6), none = "major axis / 5";
        /// how many rejected triplets are listed (all are counted)
        max_rejected: usize = 200, integer(0 <= n <= 10000000);
        /// how many valid grasps are listed, best first (all are counted, `best` is unaffected; `max_valid=0` keeps a database to kilobytes)
        max_valid: Option<usize> = None, integer(0 <= n <= 100000000), none = "all";
        /// what `valid` grasps are sorted by: Ferrari-Canny epsilon, or the narrowest independent range
        rank_by: RankBy = RankBy::Epsilon, choice;
        /// most triplets searched; beyond it only the longest regions take part, with a warning
        max_triplets: usize = 1_000_000, integer(1 <= n <= 100000000);
        /// side of the surface model's window, px: parts narrower than it are objects, wider ones the table (surface and background segmentation)
        surface_scale_px: Option<f64> = None, number(1 <= x <= 1e6), none = "half the image's shorter side";
    }
}

/// One value as it arrives from a source: text (query string, CLI) or JSON.
#[derive(Clone, Debug)]
pub enum ParamValue<'a> {
    Text(&'a str),
    Json(&'a serde_json::Value),
}

impl ParamValue<'_> {
    /// The value as the error message quotes it.
    pub(crate) fn display(&self) -> String {
        match self {
            Self::Text(s) => s.to_string(),
            Self::Json(v) => v.to_string(),
        }
    }
}

/// The default smallest object, as a share of the image (or roi) area.
pub const MIN_AREA_SHARE: f64 = 0.001;

/// The default smallest object on the depth routes (RGB-D, stereo), as a share of the image (or
/// roi) area. A depth sensor's edges are blurred by a few pixels and its far clutter (cables on a
/// carpet, a shelf's things two metres off) breaks into small pieces: on the 16 shared depth
/// scenes (`cargo test --test pipeline scene_accuracy`) all 9 pieces between a thousandth and two
/// thousandths of the frame are false (pooled precision 0.70 -> 0.79, the same 61 of 86 matched),
/// while on the colour routes the drawn coins are below two thousandths.
pub const MIN_AREA_SHARE_DEPTH: f64 = 0.002;

/// The default smallest object is never smaller than this, px^2.
pub const MIN_AREA_FLOOR_PX: f64 = 64.0;

impl PlanParams {
    /// The smallest object in a window of `width` x `height` px: `min_area_px` when given, else
    /// [`MIN_AREA_SHARE`] of the window's area ([`MIN_AREA_SHARE_DEPTH`] when the objects come
    /// from depth) and at least [`MIN_AREA_FLOOR_PX`].
    pub fn min_area_in(&self, width: u32, height: u32, from_depth: bool) -> f64 {
        let share = if from_depth {
            MIN_AREA_SHARE_DEPTH
        } else {
            MIN_AREA_SHARE
        };
        self.min_area_px
            .unwrap_or_else(|| (share * f64::from(width) * f64::from(height)).max(MIN_AREA_FLOOR_PX))
    }

    /// Names of all parameters, comma separated (for error messages).
    pub fn known_names() -> String {
        known_names(PARAMETERS)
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
            ("objects", "largest"),
            ("at", "5,7"),
            ("max_objects", "3"),
            ("border_objects", "keep"),
            ("split_touching", "off"),
            ("friction", "0.3"),
            ("best", "3"),
            ("max_hand_span_px", "120"),
            ("cone_length_px", "15"),
            ("max_rejected", "0"),
            ("rank_by", "robustness"),
            ("max_triplets", "1000"),
            ("surface_scale_px", "90"),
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
            ("surface_scale_px", "0.5"),
            ("objects", "some"),
            ("at", "3"),
            ("at", "-1,4"),
            ("max_objects", "0"),
            ("border_objects", "maybe"),
            ("split_touching", "yes"),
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
    fn every_declared_default_as_shown_parses_back_to_the_default() {
        // Also proves each row's kind fits its Rust type: a mismatch parses nothing.
        let mut checked = 0;
        for spec in PARAMETERS {
            let Some(shown) = (spec.shown_default)() else {
                continue;
            };
            let mut p = PlanParams::default();
            p.set(spec.name, ParamValue::Text(&shown))
                .unwrap_or_else(|e| panic!("{}: {e}", spec.name));
            assert_eq!(p, PlanParams::default(), "{} = {shown}", spec.name);
            checked += 1;
        }
        assert_eq!(checked, 16, "every parameter but the nine unset options");
    }

    #[test]
    fn messages_quote_the_value_and_say_what_is_allowed() {
        for (name, value, message) in [
            (
                "finger_radius_px",
                "0",
                "parameter `finger_radius_px` = \"0\" is invalid: expected number in (0, 10000]",
            ),
            (
                "merge_angle_deg",
                "90",
                "parameter `merge_angle_deg` = \"90\" is invalid: expected number in [0, 90)",
            ),
            (
                "roi",
                "1,2,3",
                "parameter `roi` = \"1,2,3\" is invalid: expected x0,y0,x1,y1 with x0 < x1 and y0 < y1 (non-negative integers)",
            ),
            (
                "max_triplets",
                "0",
                "parameter `max_triplets` = \"0\" is invalid: expected integer in [1, 100000000]",
            ),
            (
                "rank_by",
                "abc",
                "parameter `rank_by` = \"abc\" is invalid: expected one of epsilon, robustness",
            ),
        ] {
            let err = PlanParams::from_pairs([(name, value)]).unwrap_err();
            assert_eq!(err.to_string(), message);
        }
        let unknown = PlanParams::from_pairs([("nope", "1")]).unwrap_err().to_string();
        assert_eq!(
            unknown,
            format!("unknown parameter `nope` (known: {})", PlanParams::known_names())
        );
        assert!(unknown.contains("(known: finger_radius_px, blur_sigma, segmentation, polarity,"));
    }

    #[test]
    fn the_help_line_is_meaning_default_and_allowed_values() {
        let spec = PARAMETERS.iter().find(|s| s.name == "max_valid").unwrap();
        assert!(
            spec.help().ends_with("[default: all]; integer in [0, 100000000]"),
            "{}",
            spec.help()
        );
        let spec = PARAMETERS.iter().find(|s| s.name == "segmentation").unwrap();
        assert!(
            spec.help()
                .ends_with("[default: auto]; one of auto, surface, otsu, canny"),
            "{}",
            spec.help()
        );
        assert_eq!(spec.flag(), "segmentation");
        assert_eq!(PARAMETERS[0].flag(), "finger-radius-px");
    }

    #[test]
    fn unknown_and_repeated_parameters_are_refused() {
        assert_eq!(
            PlanParams::from_pairs([("hands", "3")]).unwrap_err().code(),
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
