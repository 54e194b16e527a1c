//! Whole-pipeline tests through the library's public entry point and the `graspd` binary.

mod bad_input;
mod cli;
mod golden;
mod grasps;
mod helpers;
mod jaws;
mod oracle;
mod properties;
mod readme_tables;
mod rgbd_lift;
mod scene;
mod scene_accuracy;
// Shared with the scenes bench; one copy for this binary, used by `scene` and `scene_accuracy`.
#[path = "../common/scene_eval.rs"]
mod scene_eval;
mod shapes;
mod test_images;
mod test_rgbd_scenes;
mod test_scenes;
