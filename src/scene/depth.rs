//! Object pixels of a depth frame: what stands on the support surface.
//!
//! 1. Points: every pixel with depth, back-projected through the pinhole camera (registered depth:
//!    the colour image's pixels and intrinsics).
//! 2. The support plane: RANSAC with a fixed seed, then least squares on its inliers
//!    ([`fit_plane`]), on the points of every [`PLANE_STRIDE_PX`]-th pixel of every such row, with
//!    an inlier band of [`plane_band_m`] (half the smallest height that counts, so that the table's
//!    own noise stays in the band and the lowest parts out of it). RANSAC keeps the plane with
//!    the most inliers: the largest plane in view, which a tabletop camera sees as the table.
//!    With `at` (the pixel of the object to plan), the support is the plane under that pixel's
//!    point instead. The pixels standing on the largest plane that connect to `at` (the shelf and
//!    what stands on it, a tote and its parts) get planes fitted one after another, each on the
//!    points the earlier ones leave (at most [`MAX_SUPPORT_PLANES`]); of those within
//!    [`SUPPORT_TILT_DEG`] of the largest that carry the point (it stands between `min_height_m`
//!    and `max_height_m` above the plane and its foot there is not seen through,
//!    [`super::support`]), the nearest below it is the support: a shelf, a tray or a tote's floor
//!    above the table. With none (a part standing on the table, a click on the table), the largest
//!    plane stays the support.
//! 3. Heights: h = n . X - c for the plane n . X = c with n facing the camera (positive towards
//!    the camera); object pixels have `min_height_m` < h < `max_height_m`.
//! 4. Depth jumps: a pixel whose depth differs from a 4-neighbour's by more than
//!    [`super::jump::jump_m`] (a fraction of the depth, as a sensor's noise and quantisation grow with it)
//!    lies on an occluding edge and is cut, so that two parts touching in the picture but
//!    at different depths (a box in front of another) come apart.
//! 5. Creases ([`super::crease`]): where two candidate surfaces meet in a concave fold sharper
//!    than `CREASE_ANGLE_DEG` (two boxes face to face at one depth, a can on a block), or sharper
//!    than `COLOUR_CREASE_ANGLE_DEG` where the colour image changes across it, the pixels are cut
//!    too.
//! 6. A 3 x 3 opening of what is left takes out single pixels of noise above the band; the
//!    pieces left are labelled, the cut pixels given back to the piece that reaches them first,
//!    and one pixel of every boundary between two pieces dropped ([`super::crease::regrow`],
//!    [`super::crease::separate`]): each object keeps its pixels up to the cut, and the objects
//!    stage sees separate components.
//! 7. Depth holes: a pixel without depth within [`HOLE_REACH_PX`] 4-neighbour steps of a piece
//!    joins the piece that reaches it first ([`super::crease::grow`]): the sensor's shadow band
//!    beside an object's edge and the dropout on its dark or shiny rims are the object's (larger
//!    holes inside a part the objects stage fills as the part's holes).
//! 8. Support ([`super::support`]): a piece whose feet on the plane the camera sees through (the
//!    plane does not reach under it: a far desk, a shelf, the floor beyond the table) or finds on
//!    a second surface at the plane's height across a gap (a robot's stand behind the table), or
//!    that does not rise to twice `min_height_m` anywhere (the support's own warp or far edge), is
//!    dropped.
//! 9. Dropouts ([`super::dropout`]): on a depth sensor's frame, a larger region without depth that
//!    the support carries and that borders one piece (glass below its rim, a black marker) joins
//!    that piece.
//!
//! Measured on the 16 depth scenes of `../shared/data/scenes` (`cargo test --test pipeline
//! scene_accuracy -- --nocapture`; matched / labelled, pooled P and R, `_partial` scenes recall
//! only) and on the rendered scenes (table, tote, touching):
//!
//! | rules | shared scenes | rendered |
//! |---|---|---|
//! | 1-4, 6 (opening only, before) | 51/86, P 0.68, R 0.59 | 9/12, touching 1/4 |
//! | + regrow and separate | 51/86, P 0.65, R 0.59 | 9/12 |
//! | + support | 51/86, P 0.68, R 0.59 | 9/12 |
//! | + creases at 60 deg | 54/86, P 0.67, R 0.63 | 12/12, touching 4/4 |
//! | creases at 40 deg / 90 deg | 55/86, P 0.53 / 51/86, P 0.68 | 12/12 / 12/12 |
//! | + depth holes within 2 px | 56/86, P 0.68, R 0.65 | 12/12 |
//! | holes within 3 / 4 / 8 px | 56, 0.67, 0.65 / 57, 0.66, 0.66 / 57, 0.62, 0.66 | 12/12 |
//! | holes within 3 px and heights from the band (5 mm) up within 2-3 px | 55/86, P 0.61, R 0.64 | |
//! | + softer creases (35 deg) where the colour changes by 100 | 61/86, P 0.70, R 0.71 | 12/12 |
//! | + pieces below twice the smallest height dropped | 61/86, P 0.72, R 0.71 | 12/12 |
//! | + the objects stage's smallest object at 0.2 % of the frame, not 0.1 % (just before, 54 of 77 returned were matched, then 54 of 68) | 61/86, P 0.79, R 0.71 | 12/12 |
//! | + enclosed dropouts joined (today: 56 of 69 returned matched) | 62/86, P 0.81, R 0.72 | 12/12 |
//!
//! At 40 degrees the real scenes' creases that belong to one object (a drill's handle against
//! its body, a mug's inside against its wall, glass with noisy depth) cut it apart.
//!
//! Other pixels without depth (0: glass, black or shiny parts) are not object here: the dropouts
//! at the picture's edge, beyond the support, between two pieces or touching none. Where they lie
//! inside a part, the objects stage fills them as the part's holes.
//! Components, splits, the border rule and `min_area_px` are the objects stage's, as for the colour
//! routes.

use super::dropout::{self, Dropouts};
use super::jump::jump_m;
use super::{crease, morphology, support};
use crate::decode::DepthFrame;
use crate::error::{InputError, Warning};
use crate::geometry::camera::Pinhole;
use crate::geometry::plane::{Plane, fit_plane};
use crate::geometry::space::Point3;
use crate::mask::Mask;
use crate::mask::bitmap::neighbours_4;
use crate::params::declare::declare_params;
use serde::Serialize;

/// What the depth scene step needs from the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthSettings {
    /// Smallest height above the support plane that is object, m.
    pub min_height_m: f64,
    /// Heights from this up are not object (a robot arm, a lamp), m.
    pub max_height_m: f64,
}

impl Default for DepthSettings {
    fn default() -> Self {
        Self {
            min_height_m: 0.01,
            max_height_m: 1.0,
        }
    }
}

/// The parameters of every plan made with depth (RGB-D and stereo) beside the planar ones: each
/// declared once, like [`crate::params::PARAMETERS`], and routed by name with
/// [`is_depth_parameter`].
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DepthParams {
    pub finger_radius_m: Option<f64>,
    pub max_opening_m: Option<f64>,
    pub min_height_m: f64,
    pub max_height_m: f64,
}

impl Default for DepthParams {
    fn default() -> Self {
        let depth = DepthSettings::default();
        Self {
            finger_radius_m: None,
            max_opening_m: None,
            min_height_m: depth.min_height_m,
            max_height_m: depth.max_height_m,
        }
    }
}

declare_params! {
    impl DepthParams, table DEPTH_PARAMETERS {
        /// fingertip radius, m: each object planned with it in pixels at its own depth
        finger_radius_m: Option<f64> => finger_radius_m, number(0 < x <= 10), none = "use finger_radius_px";
        /// a parallel jaw's stroke, m: each object planned with it in pixels at its own depth (two fingers)
        max_opening_m: Option<f64> => max_opening_m, number(0 < x <= 10), none = "use max_opening_px";
        /// smallest height above the support plane that is object, m
        min_height_m: f64 => min_height_m, number(0 < x <= 10);
        /// heights from this up are not object (an arm, a lamp), m
        max_height_m: f64 => max_height_m, number(0 < x <= 100);
    }
}

/// Whether `name` belongs to [`DEPTH_PARAMETERS`].
pub fn is_depth_parameter(name: &str) -> bool {
    DEPTH_PARAMETERS.iter().any(|p| p.name == name)
}

impl DepthParams {
    /// The heights of the scene step (`max_height_m` above `min_height_m`, checked after all
    /// `set` calls).
    pub fn settings(&self) -> Result<DepthSettings, InputError> {
        if self.max_height_m <= self.min_height_m {
            return Err(InputError::invalid(
                "max_height_m",
                self.max_height_m,
                format!("a number above min_height_m = {}", self.min_height_m),
            ));
        }
        Ok(DepthSettings {
            min_height_m: self.min_height_m,
            max_height_m: self.max_height_m,
        })
    }
}

/// The parameter of an RGB-D request alone (beside [`DEPTH_PARAMETERS`] and the planar ones).
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct RgbdParams {
    pub depth_scale_m: f64,
}

impl Default for RgbdParams {
    fn default() -> Self {
        Self { depth_scale_m: 0.001 }
    }
}

declare_params! {
    impl RgbdParams, table RGBD_PARAMETERS {
        /// metres per unit of the 16-bit depth image (0.001: millimetres)
        depth_scale_m: f64 => depth_scale_m, number(0 < x <= 10);
    }
}

/// Whether `name` belongs to [`RGBD_PARAMETERS`].
pub fn is_rgbd_parameter(name: &str) -> bool {
    RGBD_PARAMETERS.iter().any(|p| p.name == name)
}

/// Sampling step of the plane fit's points, px (both directions).
pub const PLANE_STRIDE_PX: usize = 4;

/// RANSAC samples of the plane fit.
pub const PLANE_ITERATIONS: usize = 300;

/// Pixels without depth this close to a piece (4-neighbour steps) join it, px.
pub const HOLE_REACH_PX: usize = 2;

/// The inlier band of the plane fit, m.
pub fn plane_band_m(settings: &DepthSettings) -> f64 {
    0.5 * settings.min_height_m
}

/// The object mask of a depth frame and the support plane it stands on.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthOutcome {
    /// 1 = object pixel, at the frame's size.
    pub mask: Mask,
    /// The support plane (`None` when too few pixels have depth to fit one).
    pub plane: Option<Plane>,
    pub warnings: Vec<Warning>,
}

/// Most planes examined, largest first, for the support under `at` (module doc, 2).
pub const MAX_SUPPORT_PLANES: usize = 6;

/// A plane can carry the object under `at` only within this angle of the largest plane, degrees:
/// a shelf, a tray or a tote's floor, not a wall or a box's side.
pub const SUPPORT_TILT_DEG: f64 = 35.0;

/// The point at `at` takes the median depth of the pixels with depth this close to it (Chebyshev
/// distance), px: a click on a depth hole or a pixel of sensor noise still has a point.
pub const AT_REACH_PX: u32 = 3;

/// The points of every [`PLANE_STRIDE_PX`]-th pixel of every such row that has depth.
fn plane_points(frame: &DepthFrame, camera: &Pinhole) -> Vec<Point3> {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let mut points = Vec::new();
    for y in (0..h).step_by(PLANE_STRIDE_PX) {
        for x in (0..w).step_by(PLANE_STRIDE_PX) {
            let z = frame.z_m[y * w + x];
            if z > 0.0 {
                points.push(camera.point_at_depth(x as f64 + 0.5, y as f64 + 0.5, f64::from(z)));
            }
        }
    }
    points
}

/// The 3-D point at pixel `at`: its ray at the median depth within [`AT_REACH_PX`] (`None` when no
/// pixel there has depth).
fn point_at(frame: &DepthFrame, camera: &Pinhole, at: [u32; 2]) -> Option<Point3> {
    let r = AT_REACH_PX;
    let mut depths: Vec<f32> = (at[1].saturating_sub(r)..(at[1] + r + 1).min(frame.height))
        .flat_map(|y| {
            (at[0].saturating_sub(r)..(at[0] + r + 1).min(frame.width))
                .map(move |x| frame.z_m[(y * frame.width + x) as usize])
        })
        .filter(|&z| z > 0.0)
        .collect();
    if depths.is_empty() {
        return None;
    }
    depths.sort_by(f32::total_cmp);
    let z = f64::from(depths[depths.len() / 2]);
    Some(camera.point_at_depth(f64::from(at[0]) + 0.5, f64::from(at[1]) + 0.5, z))
}

/// The support plane of `frame` (module doc, 2): the largest plane, or with `at` the plane under
/// that pixel's point; a warning when `at` has no depth (the largest plane is the support then).
pub fn support_plane(
    frame: &DepthFrame,
    camera: &Pinhole,
    settings: &DepthSettings,
    at: Option<[u32; 2]>,
) -> (Option<Plane>, Option<Warning>) {
    let band = plane_band_m(settings);
    let Some(largest) = fit_plane(&plane_points(frame, camera), band, PLANE_ITERATIONS) else {
        return (None, None);
    };
    let Some(at) = at else {
        return (Some(largest), None);
    };
    let Some(p) = point_at(frame, camera, at) else {
        let warning = Warning::new(
            "no_depth_at",
            format!(
                "no pixel within {AT_REACH_PX} px of at ({}, {}) has depth: the support is the largest plane",
                at[0], at[1]
            ),
        );
        return (Some(largest), Some(warning));
    };
    let (w, h) = (frame.width as usize, frame.height as usize);
    let mut points = standing_points(frame, camera, settings, &largest, at);
    let min_cos = SUPPORT_TILT_DEG.to_radians().cos();
    // The nearest plane below the point that carries it: the smallest height above one.
    let mut under: Option<(f64, Plane)> = None;
    for _ in 0..MAX_SUPPORT_PLANES {
        let Some(candidate) = fit_plane(&points, band, PLANE_ITERATIONS) else {
            break;
        };
        let height_m = candidate.height_m(&p);
        if candidate.normal.dot(&largest.normal) >= min_cos
            && height_m > settings.min_height_m
            && height_m < settings.max_height_m
            && support::foot_seen_through(&p, &candidate, &frame.z_m, w, h, camera) != Some(true)
            && under.is_none_or(|(lowest, _)| height_m < lowest)
        {
            under = Some((height_m, candidate));
        }
        points.retain(|q| candidate.height_m(q).abs() > band);
    }
    (Some(under.map_or(largest, |(_, plane)| plane)), None)
}

/// Every other pixel's point (both directions) of the 4-connected region, grown from `at`, of
/// pixels standing on `largest` (between `min_height_m` and `max_height_m` over it): the stack the
/// point at `at` belongs to (a shelf and what stands on it, a tote with its parts); empty when
/// `at` itself does not stand on `largest`.
fn standing_points(
    frame: &DepthFrame,
    camera: &Pinhole,
    settings: &DepthSettings,
    largest: &Plane,
    at: [u32; 2],
) -> Vec<Point3> {
    let (w, h) = (frame.width as usize, frame.height as usize);
    let point = |i: usize| {
        let z = frame.z_m[i];
        (z > 0.0).then(|| camera.point_at_depth((i % w) as f64 + 0.5, (i / w) as f64 + 0.5, f64::from(z)))
    };
    let stands = |q: &Point3| {
        let height_m = largest.height_m(q);
        height_m > settings.min_height_m && height_m < settings.max_height_m
    };
    let seed = at[1] as usize * w + at[0] as usize;
    let mut seen = vec![false; w * h];
    let mut stack = vec![seed];
    seen[seed] = true;
    let mut points = Vec::new();
    while let Some(i) = stack.pop() {
        // A seed without depth of its own (a hole within AT_REACH_PX of depth) still grows.
        if let Some(q) = point(i) {
            if !stands(&q) {
                continue;
            }
            let (x, y) = (i % w, i / w);
            if x % 2 == 0 && y % 2 == 0 {
                points.push(q);
            }
        } else if i != seed {
            continue;
        }
        for n in neighbours_4(i, w, h) {
            if !seen[n] {
                seen[n] = true;
                stack.push(n);
            }
        }
    }
    points
}

/// The object pixels of `frame` (module doc).
pub fn depth_mask(
    frame: &DepthFrame,
    camera: &Pinhole,
    settings: &DepthSettings,
    colour: Option<&image::RgbImage>,
    at: Option<[u32; 2]>,
    dropouts: Dropouts,
) -> DepthOutcome {
    let (width, height) = (frame.width, frame.height);
    let (w, h) = (width as usize, height as usize);
    let mut warnings = Vec::new();
    let mut mask = Mask::new(width, height);
    if frame.valid_count() == 0 {
        warnings.push(Warning::new(
            "no_depth",
            "no pixel of the depth image has data (0 everywhere): no object can stand on a surface",
        ));
        return DepthOutcome {
            mask,
            plane: None,
            warnings,
        };
    }
    let (plane, at_warning) = support_plane(frame, camera, settings, at);
    warnings.extend(at_warning);
    let Some(plane) = plane else {
        warnings.push(Warning::new(
            "no_support_plane",
            "too few pixels have depth to fit the support plane",
        ));
        return DepthOutcome {
            mask,
            plane: None,
            warnings,
        };
    };
    let z = &frame.z_m;
    let mut candidate = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let zi = z[i];
            if zi <= 0.0 {
                continue;
            }
            let p = camera.point_at_depth(x as f64 + 0.5, y as f64 + 0.5, f64::from(zi));
            let height_m = plane.height_m(&p);
            candidate[i] = height_m > settings.min_height_m && height_m < settings.max_height_m;
        }
    }
    let crease = crease::crease_pixels(z, w, h, camera, &candidate, colour);
    let mut cut = vec![false; w * h];
    let out = mask.as_bytes_mut();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !candidate[i] {
                continue;
            }
            let zi = z[i];
            let jump = jump_m(f64::from(zi)) as f32;
            let edge = neighbours_4(i, w, h).any(|n| z[n] > 0.0 && (z[n] - zi).abs() > jump);
            cut[i] = edge || crease[i];
            out[i] = u8::from(!cut[i]);
        }
    }
    morphology::open3(&mut mask);
    let kept: Vec<bool> = mask.as_bytes().iter().map(|&v| v != 0).collect();
    let (mut pieces, count) = crease::regrow(&kept, &cut, w, h);
    // Depth holes at the outline (a sensor's shadow beside an edge, dark or shiny rims).
    let no_depth: Vec<bool> = z.iter().map(|&v| v <= 0.0).collect();
    crease::grow(&mut pieces, &no_depth, w, h, HOLE_REACH_PX);
    let mut pieces = crease::separate(&pieces, w, h);
    support::drop_unsupported(&mut pieces, count, z, w, h, camera, &plane, settings.min_height_m);
    if dropouts == Dropouts::Sensor {
        dropout::join_enclosed(&mut pieces, z, w, h, camera, &plane);
        // A joined dropout may reach a second piece it borders.
        pieces = crease::separate(&pieces, w, h);
    }
    for (o, piece) in mask.as_bytes_mut().iter_mut().zip(pieces) {
        *o = u8::from(piece != 0);
    }
    DepthOutcome {
        mask,
        plane: Some(plane),
        warnings,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec3;

    const CAMERA: Pinhole = Pinhole {
        fx: 500.0,
        fy: 500.0,
        cx: 160.0,
        cy: 120.0,
    };

    /// `depth` (a [`frame`], 320 px wide) without data in columns `us` of rows `vs`.
    fn clear_depth(depth: &mut DepthFrame, us: std::ops::Range<usize>, vs: std::ops::Range<usize>) {
        for v in vs {
            depth.z_m[v * 320 + us.start..v * 320 + us.end].fill(0.0);
        }
    }

    /// The depth mask of a sensor's frame without colour.
    fn sensor_mask(depth: &DepthFrame, settings: &DepthSettings, at: Option<[u32; 2]>) -> DepthOutcome {
        depth_mask(depth, &CAMERA, settings, None, at, Dropouts::Sensor)
    }

    /// A 320 x 240 frame of a table tilted 30 degrees about the x axis, 1 m away at the centre,
    /// with boxes standing on it: (u0, v0, u1, v1, height m) in pixels of the table's picture
    /// (each box's top drawn at its height over the table along the table's normal).
    fn frame(boxes: &[(u32, u32, u32, u32, f64)]) -> (DepthFrame, Vec3, f64) {
        let tilt = 30f64.to_radians();
        // Table: n . X = c, n facing the camera.
        let n = Vec3::new(0.0, -tilt.cos(), -tilt.sin());
        let c = n.dot(&Vec3::new(0.0, 0.0, 1.0));
        let z_m = (0..240u32)
            .flat_map(|v| (0..320u32).map(move |u| (u, v)))
            .map(|(u, v)| {
                let ray = CAMERA.ray(f64::from(u) + 0.5, f64::from(v) + 0.5);
                let height = boxes
                    .iter()
                    .find(|b| (b.0..b.1).contains(&u) && (b.2..b.3).contains(&v))
                    .map_or(0.0, |b| b.4);
                // The plane lifted by `height` towards the camera: n . X = c + height.
                ((c + height) / n.dot(&ray)) as f32
            })
            .collect();
        (
            DepthFrame {
                width: 320,
                height: 240,
                z_m,
            },
            n,
            c,
        )
    }

    #[test]
    fn the_table_is_the_plane_and_what_stands_on_it_is_object() {
        let (depth, n, c) = frame(&[(40, 100, 60, 120, 0.05), (150, 200, 130, 200, 0.2)]);
        let outcome = sensor_mask(&depth, &DepthSettings::default(), None);
        let plane = outcome.plane.expect("a plane");
        assert!(plane.normal.dot(&n) > 1.0 - 1e-9, "{:?}", plane.normal);
        assert!((plane.offset_m - c).abs() < 1e-6, "{} vs {c}", plane.offset_m);
        // Both boxes, less a pixel of jump at their edges; nothing of the table.
        let inside = |u0: u32, u1: u32, v0: u32, v1: u32| {
            (v0 + 2..v1 - 2)
                .flat_map(|v| (u0 + 2..u1 - 2).map(move |u| (u, v)))
                .all(|(u, v)| outcome.mask.get(i64::from(u), i64::from(v)))
        };
        assert!(inside(40, 100, 60, 120) && inside(150, 200, 130, 200));
        let outside = (0..240i64)
            .flat_map(|v| (0..320i64).map(move |u| (u, v)))
            .filter(|&(u, v)| {
                let in_box = |u0: i64, u1: i64, v0: i64, v1: i64| {
                    (u0 - 1..u1 + 1).contains(&u) && (v0 - 1..v1 + 1).contains(&v)
                };
                !in_box(40, 100, 60, 120) && !in_box(150, 200, 130, 200) && outcome.mask.get(u, v)
            })
            .count();
        assert_eq!(outside, 0);
        assert!(outcome.warnings.is_empty());
    }

    #[test]
    fn a_part_lower_than_the_smallest_height_is_table_and_an_empty_frame_warns() {
        let (depth, _, _) = frame(&[(40, 100, 60, 120, 0.008)]);
        assert_eq!(
            sensor_mask(&depth, &DepthSettings::default(), None).mask.count(),
            0
        );
        let low = DepthSettings {
            min_height_m: 0.004,
            ..DepthSettings::default()
        };
        assert!(sensor_mask(&depth, &low, None).mask.count() > 3000);
        let empty = DepthFrame {
            width: 4,
            height: 3,
            z_m: vec![0.0; 12],
        };
        let outcome = sensor_mask(&empty, &DepthSettings::default(), None);
        assert_eq!(outcome.plane, None);
        assert_eq!(outcome.warnings[0].code, "no_depth");
    }

    #[test]
    fn pixels_without_depth_at_a_box_edge_are_the_box_s() {
        let (mut depth, _, _) = frame(&[(40, 100, 60, 120, 0.05)]);
        // The box's two left columns and the table's column beside them lose their depth.
        clear_depth(&mut depth, 39..42, 0..240);
        let outcome = sensor_mask(&depth, &DepthSettings::default(), None);
        let column = |u: i64| (62..118).filter(|&v| outcome.mask.get(u, v)).count();
        // Columns 41 and 40 lie within HOLE_REACH_PX steps of the box's first column with depth
        // (42); the table's 39, three steps out, does not.
        assert_eq!((column(40), column(41)), (56, 56));
        assert_eq!(column(39), 0, "the hole joins the box only within its reach");
    }

    #[test]
    fn a_sensor_s_dropout_below_a_box_s_top_is_the_box_s_and_a_matcher_s_is_not() {
        // A 10 cm box whose lower half has no depth (glass seen by a depth sensor, or a band the
        // stereo matcher found no match in), the table round it.
        let (mut depth, _, _) = frame(&[(100, 160, 60, 120, 0.1)]);
        clear_depth(&mut depth, 100..160, 90..120);
        let lower = |mask: &Mask| (92..118).filter(|&v| mask.get(130, v)).count();
        let sensor = sensor_mask(&depth, &DepthSettings::default(), None);
        assert_eq!(lower(&sensor.mask), 26, "the dropout is the box's");
        let matcher = depth_mask(
            &depth,
            &CAMERA,
            &DepthSettings::default(),
            None,
            None,
            Dropouts::Unmatched,
        );
        assert_eq!(lower(&matcher.mask), 0, "only the box's top");
        assert!(matcher.mask.get(130, 75));
    }

    #[test]
    fn touching_boxes_at_different_depths_come_apart_at_the_jump() {
        // Two boxes sharing a side in the picture, 5 cm and 20 cm tall: the side is a depth jump.
        let (depth, _, _) = frame(&[(40, 100, 60, 120, 0.05), (100, 160, 60, 120, 0.2)]);
        let outcome = sensor_mask(&depth, &DepthSettings::default(), None);
        let column_99 = (62..118).filter(|&v| outcome.mask.get(99, v)).count();
        let column_100 = (62..118).filter(|&v| outcome.mask.get(100, v)).count();
        // The cut pixels go back to their boxes but one column, which parts them.
        assert_eq!((column_99, column_100), (56, 0), "the shared side is parted");
        let blobs = crate::mask::component::components_filled(&outcome.mask, 64.0);
        assert_eq!(blobs.len(), 2, "two objects");
    }
    #[test]
    fn with_at_the_support_is_the_nearest_plane_under_the_point_there() {
        // A platform 15 cm over the table with a 5 cm box standing on it (20 cm over the table).
        let (depth, n, c) = frame(&[(130, 190, 100, 150, 0.20), (60, 260, 40, 200, 0.15)]);
        let settings = DepthSettings::default();
        let table = sensor_mask(&depth, &settings, None);
        let plane = table.plane.expect("a plane");
        assert!(
            (plane.offset_m - c).abs() < 1e-6,
            "the largest plane is the table"
        );
        assert!(table.mask.get(80, 60), "the platform is object over the table");
        let on_platform = sensor_mask(&depth, &settings, Some([160, 125]));
        let plane = on_platform.plane.expect("a plane");
        assert!(plane.normal.dot(&n) > 1.0 - 1e-9, "{:?}", plane.normal);
        assert!(
            (plane.offset_m - (c + 0.15)).abs() < 1e-6,
            "the platform's top carries the box: {} vs {}",
            plane.offset_m,
            c + 0.15
        );
        assert!(on_platform.warnings.is_empty(), "{:?}", on_platform.warnings);
        // The box is object, less a pixel of jump at its edges; the platform and the table are not.
        let mask = &on_platform.mask;
        assert!((102..148).all(|v| (132..188).all(|u| mask.get(u, v))));
        let outside = (0..240i64)
            .flat_map(|v| (0..320i64).map(move |u| (u, v)))
            .filter(|&(u, v)| !((129..191).contains(&u) && (99..151).contains(&v)) && mask.get(u, v))
            .count();
        assert_eq!(outside, 0);
        // On the table, and on a part standing on the table, the table stays the support.
        let on_table = sensor_mask(&depth, &settings, Some([20, 220]));
        assert!((on_table.plane.expect("a plane").offset_m - c).abs() < 1e-6);
        assert!(on_table.warnings.is_empty(), "{:?}", on_table.warnings);
        let (lone, _, _) = frame(&[(130, 190, 100, 150, 0.05)]);
        let on_part = sensor_mask(&lone, &settings, Some([160, 125]));
        assert!((on_part.plane.expect("a plane").offset_m - c).abs() < 1e-6);
    }

    #[test]
    fn at_on_a_hole_in_the_depth_keeps_the_largest_plane_and_warns() {
        let (mut depth, _, c) = frame(&[(130, 190, 100, 150, 0.05)]);
        clear_depth(&mut depth, 140..180, 110..140);
        let outcome = sensor_mask(&depth, &DepthSettings::default(), Some([160, 125]));
        assert!((outcome.plane.expect("a plane").offset_m - c).abs() < 1e-6);
        assert_eq!(outcome.warnings[0].code, "no_depth_at");
        // Within AT_REACH_PX of depth the point is found: the box's own depth.
        let near = sensor_mask(&depth, &DepthSettings::default(), Some([160, 108]));
        assert!(near.warnings.is_empty(), "{:?}", near.warnings);
    }
}
