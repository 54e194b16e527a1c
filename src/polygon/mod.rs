//! Polygonal approximation of the contour (paper, "curve fitting" then "merging"): straight sides
//! whose total least-squares lines keep every contour point within `fit_tolerance_px`.
//!
//! # Method
//!
//! The contour p_0 .. p_{n-1} is cut at breakpoints b_0 < b_1 < ... < b_{m-1} into m cyclic *runs*;
//! run k is p_{b_k} ..= p_{b_{k+1}} (indices mod n, the last run wraps across the seam at index 0).
//! Neighbouring runs share their breakpoint, so a corner pixel point is fitted by both sides that
//! meet there. Every run gets its total least-squares (orthogonal regression) line, computed in
//! O(1) from prefix moments ([`crate::geometry::line_fit`]), oriented along the contour.
//!
//! 1. Curve fitting (`split.rs`): start from two far-apart points (a = the point farthest from the
//!    contour's mean, b = the point farthest from a), then, with an explicit stack, split any run
//!    that has a point farther than the tolerance from ITS OWN least-squares line at the interior
//!    point farthest from the run's chord (the classic Ramer-Douglas-Peucker choice, which lands on
//!    corners). A run of two points fits exactly, so this terminates. At least three runs are
//!    kept (a two-run result is split once more).
//! 2. Merging (`merge.rs`): two neighbouring runs (cyclically, across the seam too) merge when the
//!    merged run's least-squares line still keeps every point within the tolerance AND the
//!    direction change between the two runs' lines is below `merge_angle_rad`. Candidates sit in a
//!    min-heap keyed by the merged line's rms residual, ties broken by the left run's position along
//!    the contour, so the cheapest merge happens first and the result is deterministic. Merging stops
//!    at three runs.
//! 3. Vertices (`vertices.rs`): vertex k, between runs k-1 and k, is the intersection of their lines
//!    (sub-pixel). When the lines are within 1 degree of parallel, or the intersection lies more
//!    than 3 tolerances from the breakpoint p_{b_k}, the vertex is instead the mean of the
//!    projections of p_{b_k} onto both lines (a point within one tolerance of each line).
//!    - A short run can come out *crossed*: its vertex-to-vertex direction opposes its fitted
//!      direction (or it has zero length). Each such run is dissolved, its points going to its two
//!      neighbours at the new breakpoint that minimises their summed squared residuals, and the
//!      vertices are recomputed, until no run is crossed. Every segment therefore runs the way its
//!      points do, and the polygon is simple in practice.
//!    - A fallback vertex tilts its segments off their fitted lines. A run with a point farther
//!      than the tolerance from its own segment's line is cut at the worst such point (and the
//!      pieces split until they fit), then the vertices are recomputed; at most 16 such passes.
//!    - Should no polygon with positive area come out (objects of a few pixels, slivers), the
//!      fallback is the *chord triangle*: three contour points in contour order, the far-apart
//!      pair and the third point making the largest positive triangle whose three runs each
//!      advance along their own fitted lines (else the largest such triangle of the fan from a).
//!
//! # Output
//!
//! Segment i runs from vertex i to vertex i + 1 (cyclically), counter-clockwise as displayed; its
//! `inward_normal` is `t.inward_normal_of_ccw_tangent()` for its unit vertex-to-vertex tangent t,
//! `fit_rms_px` the rms perpendicular residual of its run's points from its least-squares line, and
//! `first_point`, `point_count` its run (`first_point + point_count - 1` is the next segment's
//! `first_point`, mod n; the counts minus one sum to n). `reflex[i]` is true when the interior angle
//! at vertex i exceeds 180 degrees, i.e. when the triangle (v_{i-1}, v_i, v_{i+1}) turns clockwise
//! as displayed ([`crate::geometry::signed_area_displayed`] < 0). Segment 0 is the run that starts
//! at the smallest contour index. The output is a pure function of the input (no hashing, no
//! randomness, ties broken by index).
//!
//! # Guarantees and limits
//!
//! - Every contour point is within the tolerance of its run's least-squares line, except after a
//!   crossed-run repair, which hands a short run's points to its neighbours without re-checking;
//!   that happens at tolerances near the pixel scale (under about 1 px), where a pixel staircase's
//!   corners are themselves a tolerance apart.
//! - Distance to the polygon's boundary: at tolerances of 1 to 3 px no contour point was found
//!   beyond the tolerance over 20,000 random shapes. Two effects can exceed it: a fallback vertex
//!   moves a segment end by up to one tolerance off its line, and at a sharp convex corner the
//!   breakpoint, within the tolerance of both lines, can lie beyond both segment ends (corner
//!   cutting, worst with large tolerances). Both touch only points near vertices.
//! - A result with fewer than 3 segments (the empty [`Polygon`]) means that no polygon makes
//!   sense: fewer than 3 contour points, a non-finite coordinate, all points equal, or a contour
//!   without positive displayed area (clockwise as displayed, or folded onto itself). Every traced
//!   object, down to a single pixel, gets a polygon. A tolerance that is not a positive number
//!   splits down to two-point runs; a merge angle that is not positive disables merging.
//!
//! Cost: splitting is O(n log n) for the usual shapes (Douglas-Peucker's O(n^2) worst case needs a
//! spiral), merging O(m log m) heap operations each scanning the merged run once, vertex placement
//! and each repair or refinement pass O(n + m). Measured times are in BENCHMARKS.md (the pipeline
//! table's `polygon` column, and "Figures moved from code comments").

use crate::contour::Contour;
use crate::geometry::line_fit::{Line, PrefixMoments};
use crate::geometry::{Point2, Vec2};
use serde::Serialize;

mod merge;
mod split;
mod vertices;

/// One polygon side: the paper's S_i between vertices V_i and V_{i+1}.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Segment {
    pub start: Point2,
    pub end: Point2,
    pub length_px: f64,
    /// Unit normal pointing into the object.
    pub inward_normal: Vec2,
    /// Rms perpendicular distance of the segment's contour points from its least-squares line, px.
    pub fit_rms_px: f64,
    /// Index of the first contour point fitted by this segment, and how many (cyclic). The last
    /// point is shared with the next segment: it is that segment's first point.
    #[serde(skip)]
    pub first_point: usize,
    #[serde(skip)]
    pub point_count: usize,
}

/// A closed polygon, counter-clockwise as displayed. Segment i runs from vertex i to vertex i + 1
/// (cyclically); `reflex[i]` tells whether the interior angle at vertex i exceeds 180 degrees.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Polygon {
    pub vertices: Vec<Point2>,
    pub reflex: Vec<bool>,
    pub segments: Vec<Segment>,
}

/// Approximate a closed contour by a polygon: split until every point is within
/// `fit_tolerance_px` of its run's least-squares line, merge neighbours while that holds and their
/// directions differ by less than `merge_angle_rad`, and put the vertices where neighbouring lines
/// meet. See the module documentation for the details; never panics.
///
/// ```
/// use graspd::contour::Contour;
/// use graspd::geometry::Vec2;
/// // The 4 x 3 pixel outline of a rectangle, counter-clockwise as displayed.
/// let mut points = Vec::new();
/// points.extend((0..3).map(|y| Vec2::new(0.0, y as f64)));
/// points.extend((0..4).map(|x| Vec2::new(x as f64, 3.0)));
/// points.extend((0..3).map(|k| Vec2::new(4.0, 3.0 - k as f64)));
/// points.extend((0..4).map(|k| Vec2::new(4.0 - k as f64, 0.0)));
/// let polygon = graspd::polygon::approximate(&Contour { points }, 0.5, 5f64.to_radians());
/// assert_eq!(polygon.segments.len(), 4);
/// assert!(polygon.vertices[0].distance(Vec2::new(0.0, 0.0)) < 1e-9);
/// assert!(polygon.reflex.iter().all(|&r| !r));
/// ```
pub fn approximate(contour: &Contour, fit_tolerance_px: f64, merge_angle_rad: f64) -> Polygon {
    let points = &contour.points;
    if points.len() < 3 || !points.iter().all(|p| p.is_finite()) {
        return Polygon::default();
    }
    let runs = Runs::new(points);
    let breakpoints = split::split(&runs, fit_tolerance_px);
    if breakpoints.len() < 3 {
        return Polygon::default();
    }
    let breakpoints = merge::merge(&runs, breakpoints, fit_tolerance_px, merge_angle_rad);
    vertices::build_polygon(&runs, breakpoints, fit_tolerance_px)
}

/// The contour with its prefix moments: fits and residual checks of cyclic runs `from ..= to`.
struct Runs<'a> {
    points: &'a [Point2],
    moments: PrefixMoments,
}

impl<'a> Runs<'a> {
    fn new(points: &'a [Point2]) -> Self {
        Self {
            points,
            moments: PrefixMoments::new(points),
        }
    }

    fn len(&self) -> usize {
        self.points.len()
    }

    /// Number of points in the cyclic run `from ..= to`; `from == to` counts one point.
    fn count(&self, from: usize, to: usize) -> usize {
        let n = self.len();
        (to + n - from) % n + 1
    }

    /// Least-squares line of the run `from ..= to` (`from != to`), oriented along the contour.
    fn fit(&self, from: usize, to: usize) -> Line {
        self.moments.fit(self.points, from, self.count(from, to))
    }

    /// Contour indices of the run `from ..= to`, in order (two plain ranges, no modulo per point).
    fn indices(&self, from: usize, to: usize) -> impl Iterator<Item = usize> + use<> {
        let n = self.len();
        let (head, tail) = if from <= to {
            (from..to + 1, 0..0)
        } else {
            (from..n, 0..to + 1)
        };
        head.chain(tail)
    }

    /// Whether every point of the run `from ..= to` is within `tolerance_px` of `line`; false for
    /// a tolerance that is not a number.
    fn fits_within(&self, line: &Line, from: usize, to: usize, tolerance_px: f64) -> bool {
        self.indices(from, to)
            .all(|i| line.distance(self.points[i]) <= tolerance_px)
    }

    /// Largest distance from `line` of a point of the run `from ..= to`.
    fn max_deviation(&self, line: &Line, from: usize, to: usize) -> f64 {
        self.indices(from, to)
            .map(|i| line.distance(self.points[i]))
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests;
