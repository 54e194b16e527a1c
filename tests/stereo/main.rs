//! Stereo integration tests: the Middlebury accuracy gate, calibration parsing and refusals, and the
//! synthetic planar scene whose 3-D answer is known exactly.

mod calibration;
mod middlebury;
mod scene;
mod synthetic;
