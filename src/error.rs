//! What the caller is told besides the result: typed input errors that make a request unplannable,
//! each carrying the numbers that explain it, and the warnings of a plan that went ahead.
//!
//! Outcomes (no object in the image, a segment too short for a finger) are data in the database;
//! the errors are only for input that cannot be planned at all. [`Warning`] lives here, at the
//! bottom layer, because every stage (`mask`, `grasps`, `pipeline`) adds to it and the database
//! only carries it. The service maps each variant to
//! an HTTP status and a stable `code` in one place; the CLI prints the message on one line.

use serde::Serialize;
use thiserror::Error;

/// Something the caller should know that did not stop the plan (an empty image, a clipped ROI...).
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Warning {
    /// Stable machine-readable code, e.g. `no_object_found`.
    pub code: &'static str,
    pub message: String,
    /// The object it concerns (its `id` in `objects`), when it concerns one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub object: Option<usize>,
}

impl Warning {
    pub fn new(code: &'static str, message: impl Into<String>) -> Self {
        Self {
            code,
            message: message.into(),
            object: None,
        }
    }

    /// The same warning, naming object `id`.
    pub fn about(mut self, id: usize) -> Self {
        self.object = Some(id);
        self
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum InputError {
    #[error("the image body is empty (0 bytes)")]
    EmptyImage,

    #[error("the image could not be decoded: {detail}")]
    UndecodableImage { detail: String },

    #[error(
        "the image is {width}x{height} = {pixels} pixels, over the limit of {max_pixels} pixels \
         (max side {max_side_px} px)"
    )]
    ImageTooLarge {
        width: u64,
        height: u64,
        pixels: u64,
        max_pixels: u64,
        max_side_px: u64,
    },

    #[error("parameter `{name}` = {value:?} is invalid: expected {expected}")]
    InvalidParameter {
        name: String,
        value: String,
        expected: String,
    },

    #[error("unknown parameter `{name}` (known: {known})")]
    UnknownParameter { name: String, known: String },

    #[error("the mask is {mask_width}x{mask_height} but the image is {image_width}x{image_height}")]
    MaskSizeMismatch {
        mask_width: u32,
        mask_height: u32,
        image_width: u32,
        image_height: u32,
    },

    #[error(
        "the background picture is {background_width}x{background_height} but the image is \
         {image_width}x{image_height} (the empty scene must come from the same camera at the same size)"
    )]
    BackgroundSizeMismatch {
        background_width: u32,
        background_height: u32,
        image_width: u32,
        image_height: u32,
    },

    #[error("`at` = {x},{y} is outside the {width}x{height} image (0 <= x < {width}, 0 <= y < {height})")]
    AtOutsideImage { x: u32, y: u32, width: u32, height: u32 },

    #[error("invalid calibration: {detail}")]
    InvalidCalibration { detail: String },

    #[error("invalid camera: {detail}")]
    InvalidCamera { detail: String },

    #[error("invalid depth image: {detail}")]
    InvalidDepth { detail: String },

    #[error(
        "the depth image is {depth_width}x{depth_height} but the colour image is {image_width}x{image_height}: \
         registered depth (one depth per colour pixel) is expected"
    )]
    DepthSizeMismatch {
        depth_width: u32,
        depth_height: u32,
        image_width: u32,
        image_height: u32,
    },

    #[error(
        "the stereo pair's images differ in size: left {left_width}x{left_height}, right \
         {right_width}x{right_height}"
    )]
    StereoSizeMismatch {
        left_width: u32,
        left_height: u32,
        right_width: u32,
        right_height: u32,
    },
}

impl InputError {
    /// A stable, machine-readable code for this error (used as the problem+json `code`).
    pub fn code(&self) -> &'static str {
        match self {
            Self::EmptyImage => "empty_image",
            Self::UndecodableImage { .. } => "undecodable_image",
            Self::ImageTooLarge { .. } => "image_too_large",
            Self::InvalidParameter { .. } => "invalid_parameter",
            Self::UnknownParameter { .. } => "unknown_parameter",
            Self::MaskSizeMismatch { .. } => "mask_size_mismatch",
            Self::AtOutsideImage { .. } => "at_outside_image",
            Self::BackgroundSizeMismatch { .. } => "background_size_mismatch",
            Self::InvalidCalibration { .. } => "invalid_calibration",
            Self::StereoSizeMismatch { .. } => "stereo_size_mismatch",
            Self::InvalidCamera { .. } => "invalid_camera",
            Self::InvalidDepth { .. } => "invalid_depth",
            Self::DepthSizeMismatch { .. } => "depth_size_mismatch",
        }
    }

    pub(crate) fn invalid(name: &str, value: impl ToString, expected: impl Into<String>) -> Self {
        Self::InvalidParameter {
            name: name.to_string(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}
