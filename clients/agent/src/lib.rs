//! graspd-agent: the on-robot control loop that turns stereo or RGB-D frames into hand motions.
//!
//! The loop, in order:
//! 1. a [`camera::FrameSource`] captures rectified stereo pairs (or colour + registered depth),
//!    each with a sequence number and a capture timestamp; a capture task publishes only the newest
//!    one (latest frame wins);
//! 2. the [`planner::GraspdClient`] sends the newest frame to `POST /v1/plan/stereo` with the
//!    calibration of the config (or to `POST /v1/plan/rgbd` with the frame's intrinsics), asking for
//!    the object nearest the configured target ([`target`]: a pixel, by `at`, else an object search;
//!    a base-frame point, by the answer's 3-D scene part) or the scene's best, retrying with
//!    exponential backoff and jitter while the service is unreachable;
//! 3. [`safety::select`] walks the scene's `best` in order (the chosen object's grasps), lifts each
//!    grasp into the robot base frame
//!    ([`geometry`]), and returns the first one that passes every check as a [`safety::CheckedGrasp`]
//!    (the only type a [`hand::Hand`] accepts), journaling every refusal with its reason;
//! 4. the hand driver, wrapped in a [`hand::watchdog::Watchdog`], executes it and acknowledges;
//!    a missing heartbeat or ack opens the hand and pauses the loop until the hand answers again;
//! 5. on SIGINT or SIGTERM the hand is opened, the [`journal`] is closed, and the process exits 0.
//!
//! The agent owns its wire types ([`wire`]): it does not link the planning pipeline.

pub mod config;
pub mod camera;
pub mod wire;
pub mod target;
pub mod planner;
pub mod geometry;
pub mod safety;
pub mod hand;
pub mod journal;
pub mod status;
pub mod run;
pub mod check;

/// The linear-algebra crate of the public API (poses are `nalgebra::Isometry3<f64>`).
pub use nalgebra;

use std::future::Future;
use std::pin::Pin;

/// A boxed future: the async methods of the hardware traits stay object safe.
pub type BoxFuture<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;
