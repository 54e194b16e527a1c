//! graspd: from a picture of a planar object to a three-finger grasp database.
//!
//! The pipeline follows "Grasping Points Determination Using Visual Features" (Boudaba, Casals,
//! Woern), one module per stage, in order:
//!
//! 1. [`decode`]: bytes to grey and colour (or a client's labels), size limits checked from the header;
//! 2. [`mask`]: Gaussian low-pass, Otsu or Canny, polarity, components with their holes filled;
//!    [`scene`]: the objects of a picture (segmented, from a reference picture of the empty
//!    scene, or a client's labels), numbered by area and selected (`objects`, `at`, `max_objects`);
//! 3. [`contour`]: counter-clockwise boundary following and the object's visual features;
//! 4. [`polygon`]: curve fitting (split) and least-squares merging into straight segments;
//! 5. [`regions`]: grasping regions that keep a fingertip of radius fr off corners and out of notches;
//! 6. [`cones`]: friction cones of point contacts; [`closure`]: the exact force-closure test, its
//!    epsilon and the focus certificate (on [`lp`]'s fixed-size simplex); [`search`]: the placement
//!    search for one triplet of regions, on the small LPs of [`lp`] ([`search::pair`]: for one
//!    pair of regions and a parallel jaw); [`grasps`]: every triplet,
//!    split into valid, best and rejected; [`analyze`]: the same analysis for contacts given directly;
//! 7. [`database`]: the result as data (every object's plan and the scene's best grasps), and
//!    [`overlay`] as a picture.
//!
//! [`stereo`] turns a rectified pair into disparity and depth, and [`lift`] gives a planar plan its
//! 3-D contacts on the object's top plane.
//!
//! [`pipeline`] runs the stages in order and times them (a [`cancel::Cancel`] flag stops it early);
//! [`params`] parses every parameter once; [`error`] holds the input errors that make an image
//! unplannable and the warnings of a plan that went ahead. [`geometry`] is shared by all.
//! [`service`] puts the pipeline on HTTP: it is the only module that knows HTTP or axum.

pub mod geometry;

pub mod error;
pub mod params;
pub mod cancel;

pub mod decode;
pub mod mask;
pub mod scene;
pub mod contour;
pub mod polygon;
pub mod regions;
pub mod cones;
pub mod lp;
pub mod closure;
pub mod search;
pub mod grasps;
pub mod jaw_grasps;
pub mod analyze;
pub mod database;
pub mod overlay;
pub mod stereo;
pub mod lift;
pub mod pipeline;

pub mod service;

#[cfg(test)]
pub(crate) mod test_shapes;
