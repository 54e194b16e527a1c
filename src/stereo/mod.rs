//! Stereo (PAPER.md section 6): dense disparity of a rectified pair, the camera calibration, and the
//! lifting of planar grasps into the rectified left camera's optical frame (metres, x right, y down,
//! z forward): Z = f B / (d + doffs), X = (u - cx) Z / fx, Y = (v - cy) Z / fy.

pub mod census;
pub mod sgm;
pub mod disparity;

pub use disparity::{DisparityMap, DisparityParams, disparity_map, disparity_map_roi};
pub use sgm::Paths;
