//! Stereo (docs/method.md section 6): dense disparity of a rectified pair and the camera
//! calibration that turns it into depth in the rectified left camera's optical frame (metres,
//! x right, y down, z forward): Z = f B / (d + doffs), X = (u - cx) Z / fx, Y = (v - cy) Z / fy.
//!
//! The disparity's depth ([`depth_frame`]) goes through the scene's depth step like an RGB-D
//! frame's; the lifting of grasps into 3-D is [`crate::lift`]; the stereo part of the database is
//! [`crate::database::stereo`].

mod simd;
pub mod census;
pub mod sgm;
pub mod disparity;
pub mod fill;
pub mod calibration;
pub mod params;

pub use calibration::Calibration;
pub use disparity::{DisparityMap, DisparityParams, depth_frame, disparity_map, disparity_map_roi};
pub use params::{STEREO_PARAMETERS, StereoParams, is_stereo_parameter};
pub use sgm::Paths;
