//! Stereo integration tests: the Middlebury accuracy gate, calibration parsing and refusals, and the
//! synthetic planar scene whose 3-D answer is known exactly, and the rendered multi-object scenes.

mod calibration;
mod middlebury;
#[path = "../../examples/test_rgbd_scenes/render.rs"]
#[allow(dead_code)]
mod render;
mod rendered_scenes;
mod scene;
#[path = "../common/scene_eval.rs"]
#[allow(dead_code)]
mod scene_eval;
mod synthetic;
