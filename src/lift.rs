//! Lifting a planar grasp plan into 3-D with a depth frame registered to the image (an RGB-D
//! sensor's, or the depth of a stereo pair's disparity): each object's points, top plane, height
//! and metric size, and every listed grasp's contacts, normals and approach (docs/method.md
//! section 6).
//!
//! Points: X = ((u - cx) Z / fx, (v - cy) Z / fy, Z) at the pixel centres inside the object's
//! outline that have a depth, in the camera's optical frame (m).
//!
//! - Top plane: RANSAC with a fixed seed, then least squares on the inliers ([`fit_plane`]), within
//!   the source's depth tolerance at the object's median depth. With a support plane, the top is
//!   the largest plane within [`MAX_TOP_TILT_DEG`] of the support's normal: at a steep view a tall
//!   box's side can show more pixels than its top, and fingers approach along the top's normal.
//! - Height: the [`HEIGHT_QUANTILE`] of the points' heights above the support plane (a robust
//!   maximum: a few noisy points above the top do not count).
//! - Centroid: the mean of the points (the visible surface); `depth_m` the depth where the image
//!   centroid's ray meets the top plane (the centroid's z without one); metres per pixel
//!   `depth_m / fx`.
//! - A contact: the ray through its image point meets the surface where the depth near it says. The
//!   depths of the object's pixels up to [`LOCAL_DEPTH_PX`] inward along the contact's normal (up to
//!   [`LOCAL_DEPTH_MAX_PX`] while fewer than four have a depth; three
//!   lanes, one pixel apart) are fitted by a line in the distance t from the contact,
//!   z = a + b t, and the contact lies at depth a. When a agrees with the top plane's depth on the
//!   ray within the tolerance, the contact is on the top's rim and the plane's point is used (the
//!   plane averages thousands of points' noise away); otherwise the contact is on a side (a box's
//!   face below its top, a can's wall) and the local depth is. An object without a top plane (only
//!   a box's side was seen as it) uses its largest plane the same way. Pixels lower than half of the
//!   smallest object height above the support are the table behind the outline, not the object.
//! - A contact's inward normal: the rays of the contact and of contact + normal (1 px) meet the
//!   plane through the contact parallel to the top, and the difference is the lifted normal (unit);
//!   the approach is minus the top's normal (the support's without a top plane).
//!
//! It sits above [`crate::grasps`] (the planar plan it gives 3-D fields) and beside the scene's
//! depth step; [`crate::pipeline`] composes them.

use crate::closure::Contact;
use crate::decode::DepthFrame;
use crate::geometry::camera::Pinhole;
pub use crate::geometry::plane::{MIN_PLANE_POINTS, Plane, fit_plane};
use crate::geometry::{Point2, Point3, Vec2, Vec3, Vec3Schema, row_crossings, unit};
use crate::grasps::{Grasp, GraspLists};
use crate::search::pair::PairRejection;
use serde::Serialize;

/// Largest angle between an object's top plane and the support plane, degrees.
pub const MAX_TOP_TILT_DEG: f64 = 35.0;

/// Quantile of the heights above the support that is an object's height.
pub const HEIGHT_QUANTILE: f64 = 0.95;

/// How far inward from a contact its local depth is read, px.
pub const LOCAL_DEPTH_PX: u32 = 6;

/// How far inward the local depth reads at most when the first [`LOCAL_DEPTH_PX`] have too few
/// depths, px.
pub const LOCAL_DEPTH_MAX_PX: u32 = 16;

/// Fewest depth samples for a contact's local depth.
const MIN_LOCAL_SAMPLES: usize = 4;

/// Planes tried for an object's top: each one tilted too far from the support is taken out.
const MAX_TOP_FITS: usize = 8;

/// RANSAC samples of a top-plane fit.
const TOP_PLANE_ITERATIONS: usize = 200;

/// How precise a depth source is: a tolerance of `quadratic_per_m * z^2 + constant_m` at depth z,
/// the plane fits' inlier band and the rim test of a contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthTolerance {
    pub quadratic_per_m: f64,
    pub constant_m: f64,
}

impl DepthTolerance {
    /// A structured-light or time-of-flight sensor: three standard deviations of its noise
    /// (1.5e-3 z^2 m, a Kinect-class sensor's axial noise) plus a millimetre of quantisation.
    pub const RGBD: Self = Self {
        quadratic_per_m: 3.0 * 1.5e-3,
        constant_m: 1e-3,
    };

    /// A stereo pair: one pixel of disparity, dZ = Z^2 / (f B).
    pub fn stereo(fx_px: f64, baseline_m: f64) -> Self {
        Self {
            quadratic_per_m: 1.0 / (fx_px * baseline_m),
            constant_m: 0.0,
        }
    }

    pub fn at(&self, z_m: f64) -> f64 {
        self.quadratic_per_m * z_m * z_m + self.constant_m
    }
}

/// A depth frame registered to the image, and how precise its depths are.
#[derive(Clone, Copy, Debug)]
pub struct DepthView<'a> {
    pub frame: &'a DepthFrame,
    pub camera: Pinhole,
    pub tolerance: DepthTolerance,
    /// Points lower than half of this above the support are not the object, m.
    pub min_height_m: f64,
}

impl DepthView<'_> {
    fn tolerance_m(&self, z_m: f64) -> f64 {
        self.tolerance.at(z_m)
    }

    /// The depth at pixel (x, y), m (`None` outside the frame or without data).
    fn depth_at(&self, x: i64, y: i64) -> Option<f64> {
        let (w, h) = (i64::from(self.frame.width), i64::from(self.frame.height));
        if !(0..w).contains(&x) || !(0..h).contains(&y) {
            return None;
        }
        let z = self.frame.z_m[(y * w + x) as usize];
        (z > 0.0 && z.is_finite()).then_some(f64::from(z))
    }
}

/// The 3-D description of one planned object.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ObjectGeometry {
    /// The object's `id`.
    pub id: usize,
    /// Pixels inside the object's outline.
    pub pixels: usize,
    /// Of them, those with a depth.
    pub depth_pixels: usize,
    /// `depth_pixels / pixels`.
    pub coverage: f64,
    /// The object's top surface (module doc), camera frame.
    pub top_plane: Option<Plane>,
    /// Mean of the object's visible 3-D points, camera frame, m.
    #[schema(value_type = Option<Vec3Schema>)]
    pub centroid_m: Option<Point3>,
    /// Height of the object's top above the support plane, m.
    pub height_m: Option<f64>,
    /// Depth of the image centroid's ray on the top plane, m.
    pub depth_m: Option<f64>,
    /// Size of one pixel at the object, m.
    pub metres_per_px: Option<f64>,
    pub major_axis_m: Option<f64>,
    pub minor_axis_m: Option<f64>,
    /// The finger radius this object was planned with, px (`finger_radius_m` at its depth when
    /// given).
    pub finger_radius_px: f64,
    /// The plane contacts are lifted onto at their rims: the top plane, or without one the
    /// object's largest plane (a box of which only a side is seen).
    #[serde(skip)]
    pub rim_plane: Option<Plane>,
}

/// The 3-D part of a database: the camera, the support plane and every planned object's geometry.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SceneGeometry {
    pub camera: Pinhole,
    /// The plane the objects stand on, camera frame (`None` when none could be fitted).
    pub support_plane: Option<Plane>,
    /// One entry per planned object, in the order of `objects`.
    pub objects: Vec<ObjectGeometry>,
}

/// What an object's outline says about it in the image.
#[derive(Clone, Copy, Debug)]
pub struct ObjectOutline<'a> {
    pub id: usize,
    /// The pixel contour, image coordinates.
    pub outline: &'a [Point2],
    pub bbox: [u32; 4],
    pub centroid: Point2,
    pub major_axis_px: f64,
    pub minor_axis_px: f64,
}

/// The object's 3-D points (camera frame, m): pixel centres inside `outline` with a depth, and how
/// many pixel centres are inside.
pub fn object_points(view: &DepthView<'_>, outline: &[Point2], bbox: [u32; 4]) -> (Vec<Point3>, usize) {
    let mut points = Vec::new();
    let mut inside = 0usize;
    let [x0, y0, x1, y1] = bbox;
    let rows = y0..y1.min(view.frame.height).max(y0);
    // The outline is the pixel contour (thousands of vertices): one pass per row, not per pixel.
    let crossings = row_crossings(outline, rows.clone());
    for (y, row) in rows.zip(&crossings) {
        // Crossings at or left of the pixel centre so far; inside iff an odd number lie right of it.
        let mut passed = 0;
        for x in x0..x1.min(view.frame.width) {
            let (u, v) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            while passed < row.len() && row[passed] <= u {
                passed += 1;
            }
            if (row.len() - passed) % 2 == 0 {
                continue;
            }
            inside += 1;
            if let Some(z) = view.depth_at(i64::from(x), i64::from(y)) {
                points.push(view.camera.point_at_depth(u, v, z));
            }
        }
    }
    (points, inside)
}

/// The object's top plane (module doc): the largest plane of `points`, within
/// [`MAX_TOP_TILT_DEG`] of the support's normal when there is a support.
pub fn top_plane(points: &[Point3], tolerance_m: f64, support: Option<&Plane>) -> Option<Plane> {
    let Some(support) = support else {
        return fit_plane(points, tolerance_m, TOP_PLANE_ITERATIONS);
    };
    let min_cos = MAX_TOP_TILT_DEG.to_radians().cos();
    let mut rest = points.to_vec();
    // A box shows at most three faces, but a can's wall is many strips of planes before its cap.
    for _ in 0..MAX_TOP_FITS {
        let plane = fit_plane(&rest, tolerance_m, TOP_PLANE_ITERATIONS)?;
        if plane.normal.dot(&support.normal) >= min_cos {
            return Some(plane);
        }
        rest.retain(|p| (plane.normal.dot(&p.coords) - plane.offset_m).abs() > tolerance_m);
    }
    None
}

/// The 3-D description of one object: its points, top plane, height and metric size, and the
/// finger radius to plan it with.
pub fn measure_object(
    view: &DepthView<'_>,
    support: Option<&Plane>,
    object: ObjectOutline<'_>,
    finger_radius_m: Option<f64>,
    finger_radius_px: f64,
) -> ObjectGeometry {
    let (mut points, pixels) = object_points(view, object.outline, object.bbox);
    if let Some(support) = support {
        // Pixels of the table inside the outline (a hole's edge, a mask's fringe) are not the object.
        points.retain(|p| support.height_m(p) >= 0.5 * view.min_height_m);
    }
    let depth_pixels = points.len();
    let mut depths: Vec<f64> = points.iter().map(|p| p.z).collect();
    depths.sort_by(f64::total_cmp);
    let tolerance_m = depths.get(depths.len() / 2).map(|&z| view.tolerance_m(z));
    let top = tolerance_m.and_then(|t| top_plane(&points, t, support));
    let rim_plane = top.or_else(|| tolerance_m.and_then(|t| fit_plane(&points, t, TOP_PLANE_ITERATIONS)));
    let centroid_m = (!points.is_empty()).then(|| {
        let sum = points.iter().fold(Vec3::zeros(), |s, p| s + p.coords);
        Point3::from(sum / points.len() as f64)
    });
    let height_m = support.and_then(|s| {
        let mut heights: Vec<f64> = points.iter().map(|p| s.height_m(p)).collect();
        heights.sort_by(f64::total_cmp);
        let k = ((heights.len() as f64 - 1.0) * HEIGHT_QUANTILE).round() as usize;
        heights.get(k).copied()
    });
    let depth_m = top
        .and_then(|t| t.intersect_ray(view.camera.ray(object.centroid.x, object.centroid.y)))
        .map(|p| p.z)
        .or(centroid_m.map(|c| c.z));
    let metres_per_px = depth_m.map(|z| z / view.camera.fx);
    let finger_radius_px = match (finger_radius_m, metres_per_px) {
        (Some(fr_m), Some(mpp)) => (fr_m / mpp).clamp(1e-3, 1e4),
        _ => finger_radius_px,
    };
    ObjectGeometry {
        id: object.id,
        pixels,
        depth_pixels,
        coverage: depth_pixels as f64 / pixels.max(1) as f64,
        top_plane: top,
        centroid_m,
        height_m,
        depth_m,
        metres_per_px,
        major_axis_m: metres_per_px.map(|m| object.major_axis_px * m),
        minor_axis_m: metres_per_px.map(|m| object.minor_axis_px * m),
        finger_radius_px,
        rim_plane,
    }
}

/// The depth of the surface at contact `point` (module doc): a line through the depths of the
/// object's pixels inward along `inward`, at distance 0.
pub fn local_depth(
    view: &DepthView<'_>,
    support: Option<&Plane>,
    point: Point2,
    inward: Vec2,
) -> Option<f64> {
    let tangent = Vec2::new(-inward.y, inward.x);
    let mut samples: Vec<(f64, f64)> = Vec::new();
    // Sensors lose depth along edges (a stereo matcher's window straddling them, a structured-light
    // shadow): the reach grows until enough of the object's pixels are read.
    for step in 1..=LOCAL_DEPTH_MAX_PX {
        if step > LOCAL_DEPTH_PX && samples.len() >= MIN_LOCAL_SAMPLES {
            break;
        }
        for lane in [-1.0, 0.0, 1.0] {
            let q = point + inward * f64::from(step) + tangent * lane;
            let (x, y) = (q.x.floor(), q.y.floor());
            let Some(z) = view.depth_at(x as i64, y as i64) else {
                continue;
            };
            let (u, v) = (x + 0.5, y + 0.5);
            if support
                .is_some_and(|s| s.height_m(&view.camera.point_at_depth(u, v, z)) < 0.5 * view.min_height_m)
            {
                continue;
            }
            let t = (u - point.x) * inward.x + (v - point.y) * inward.y;
            samples.push((t, z));
        }
    }
    if samples.len() < MIN_LOCAL_SAMPLES {
        return None;
    }
    let mut zs: Vec<f64> = samples.iter().map(|s| s.1).collect();
    zs.sort_by(f64::total_cmp);
    let median = zs[zs.len() / 2];
    // Another surface seen past a thin part or through a hole is not this one.
    let band = 4.0 * view.tolerance_m(median);
    samples.retain(|s| (s.1 - median).abs() <= band);
    let n = samples.len() as f64;
    if samples.len() < MIN_LOCAL_SAMPLES {
        return Some(median);
    }
    let (st, sz) = samples.iter().fold((0.0, 0.0), |a, s| (a.0 + s.0, a.1 + s.1));
    let (mt, mz) = (st / n, sz / n);
    let (stt, stz) = samples.iter().fold((0.0, 0.0), |a, s| {
        (a.0 + (s.0 - mt).powi(2), a.1 + (s.0 - mt) * (s.1 - mz))
    });
    let slope = if stt > 1e-9 { stz / stt } else { 0.0 };
    let at_contact = mz - slope * mt;
    // The extrapolation past the nearest sample stays within the band of what was measured.
    Some(at_contact.clamp(median - band, median + band))
}

/// The contact's 3-D point (module doc), `rim` the plane of the object's rim.
pub fn lift_point(
    view: &DepthView<'_>,
    support: Option<&Plane>,
    rim: Option<&Plane>,
    point: Point2,
    inward: Vec2,
) -> Option<Point3> {
    let on_top = rim.and_then(|t| t.intersect_ray(view.camera.ray(point.x, point.y)));
    match (local_depth(view, support, point, inward), on_top) {
        (Some(z), Some(p)) if (z - p.z).abs() <= view.tolerance_m(p.z) => Some(p),
        (Some(z), _) => Some(view.camera.point_at_depth(point.x, point.y, z)),
        (None, p) => p,
    }
}

/// The contact's inward normal lifted into the plane through `at` with normal `normal` (unit).
pub fn lift_direction(
    camera: &Pinhole,
    normal: Vec3,
    at: Point3,
    point: Point2,
    direction: Vec2,
) -> Option<Vec3> {
    let plane = Plane {
        normal,
        offset_m: normal.dot(&at.coords),
        rms_m: 0.0,
        inliers: 0,
    };
    let a = plane.intersect_ray(camera.ray(point.x, point.y))?;
    let b = plane.intersect_ray(camera.ray(point.x + direction.x, point.y + direction.y))?;
    let d = b - a;
    unit(d - normal * d.dot(&normal))
}

/// Give `grasp` its 3-D contacts, normals and approach on the object `geometry` describes, and a
/// two-finger grasp its jaw pose (its contacts levelled, [`lift_pair`]).
pub fn lift_grasp(
    grasp: &mut Grasp,
    view: &DepthView<'_>,
    support: Option<&Plane>,
    geometry: &ObjectGeometry,
) {
    let up = up_of(support, geometry);
    for c in grasp.contacts.iter_mut() {
        (c.point_m, c.normal) = lift_contact(view, support, geometry, up, c.point, c.inward_normal);
    }
    grasp.approach = up.map(|n| -n);
    grasp.jaws = None;
    if let [a, b] = grasp.contacts.as_mut_slice()
        && let (Some(pa), Some(pb)) = (a.point_m, b.point_m)
    {
        let [pa, pb] = up.map_or([pa, pb], |up| levelled([pa, pb], up));
        (a.point_m, b.point_m) = (Some(pa), Some(pb));
        grasp.jaws = crate::grasps::JawPose::between(pa, pb);
    }
}

/// The direction fingers approach against: the top plane's normal, else the support's.
fn up_of(support: Option<&Plane>, geometry: &ObjectGeometry) -> Option<Vec3> {
    geometry.top_plane.as_ref().or(support).map(|p| p.normal)
}

/// A contact's 3-D point and lifted inward normal (module doc).
fn lift_contact(
    view: &DepthView<'_>,
    support: Option<&Plane>,
    geometry: &ObjectGeometry,
    up: Option<Vec3>,
    point: Point2,
    inward: Vec2,
) -> (Option<Point3>, Option<Vec3>) {
    let point_m = lift_point(view, support, geometry.rim_plane.as_ref(), point, inward);
    let normal = match (up, point_m) {
        (Some(n), Some(at)) => lift_direction(&view.camera, n, at, point, inward),
        _ => None,
    };
    (point_m, normal)
}

/// Two contacts moved along `up` to the mean of their heights, so that the jaws close level
/// (module doc: a side is taken to rise along `up` from the support to the rim, so the point
/// below or above a contact on its side is on the object too).
fn levelled(points: [Point3; 2], up: Vec3) -> [Point3; 2] {
    let half = 0.5 * up.dot(&(points[1] - points[0]));
    [points[0] + up * half, points[1] - up * half]
}

/// A two-finger grasp's contacts in 3-D as [`lift_grasp`] gives them (levelled) with their lifted
/// inward normals, or None when a contact has no depth or the object no plane.
fn lift_pair(
    view: &DepthView<'_>,
    support: Option<&Plane>,
    geometry: &ObjectGeometry,
    contacts: &[Contact; 2],
) -> Option<[(Point3, Vec3); 2]> {
    let up = up_of(support, geometry)?;
    let [(Some(a), Some(n_a)), (Some(b), Some(n_b))] =
        contacts.map(|c| lift_contact(view, support, geometry, Some(up), c.point, c.inward_normal))
    else {
        return None;
    };
    let [a, b] = levelled([a, b], up);
    Some([(a, n_a), (b, n_b)])
}

/// Why a pair certified in the image does not hold once lifted, if it does not (docs/method.md
/// section 6): lifted and levelled as [`lift_grasp`] gives them, the contact line must lie
/// strictly inside both contacts' lifted friction cones (`no_force_closure`) and the contacts
/// must be at most `max_opening_m` apart (`opening_exceeded`: a line foreshortened in the image
/// is longer in 3-D). A pair that cannot be lifted keeps the image's verdict.
pub fn pair_in_3d(
    view: &DepthView<'_>,
    support: Option<&Plane>,
    geometry: &ObjectGeometry,
    contacts: &[Contact; 2],
    mu: f64,
    max_opening_m: Option<f64>,
) -> Option<PairRejection> {
    let [(a, n_a), (b, n_b)] = lift_pair(view, support, geometry, contacts)?;
    let d = b - a;
    let inside = |v: Vec3, n: Vec3| v.cross(&n).norm() < mu * v.dot(&n);
    if !(inside(d, n_a) && inside(-d, n_b)) {
        return Some(PairRejection::NoForceClosure);
    }
    max_opening_m
        .is_some_and(|m| d.norm() > m)
        .then_some(PairRejection::OpeningExceeded)
}

/// Give every valid and best grasp of an object its 3-D fields.
pub fn lift_grasps(
    grasps: &mut GraspLists,
    view: &DepthView<'_>,
    support: Option<&Plane>,
    geometry: &ObjectGeometry,
) {
    for g in grasps.valid.iter_mut().chain(grasps.best.iter_mut()) {
        lift_grasp(g, view, support, geometry);
    }
}
