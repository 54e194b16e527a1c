//! Grasping regions (paper, docs/method.md section 2): the part of every segment that a fingertip disc
//! of radius fr can touch without cutting into the object, with a margin of fr at both segment ends.
//!
//! # The condition
//!
//! Segment i runs from A to B, length L, unit tangent t = (B - A) / L and inward unit normal
//! n = (t.y, -t.x) (the polygon is counter-clockwise as displayed). The contact c(s) = A + s t,
//! 0 <= s <= L, is touched by a fingertip disc centred just outside the object at
//! q(s) = c(s) - fr n. The contact is *reachable* iff the open disc D(q(s), fr) does not meet the
//! polygon's interior. For a simple polygon P (the closure of its interior) with c in the relative
//! interior of segment i this is exactly
//!
//! ```text
//!     dist(q(s), S_j) >= fr   for every segment j != i,
//! ```
//!
//! for these reasons:
//! - Segment i itself never blocks: its closest point to q(s) is c(s), at distance exactly fr.
//! - If some dist(q(s), S_j) < fr, the open disc contains a boundary point p of P, and every
//!   neighbourhood of p contains interior points of P, so the disc cuts into the object.
//! - If every distance is >= fr, the open disc misses the boundary; being connected, it lies wholly in
//!   the interior or wholly in the exterior. It contains c - e n for small e > 0, which is exterior
//!   because c lies in the relative interior of segment i (0 < fr <= s <= L - fr) where only segment i
//!   is near and the interior lies on the n side. So the disc lies outside: q(s) is never inside the
//!   polygon when all distances are >= fr, and no separate inside test is needed. (With fr = 0 the
//!   open disc is empty and every contact is reachable.)
//!
//! For a polygon that is not simple (a fitting failure) the condition still means "the disc crosses
//! no other segment", which is the useful reading there.
//!
//! # Computing it
//!
//! q(s) = Q0 + s t with Q0 = A - fr n moves on a line parallel to segment i. For each other segment j
//! (from P to R, unit tangent u, length Lj) the set of s with dist(q(s), S_j) < fr is the line's
//! chord through the open capsule of radius fr around S_j. The capsule is convex, so the chord is one
//! open interval: the hull of three closed-form pieces,
//! - the end discs: |Q0 + s t - P|^2 < fr^2, i.e. s in -d.t +- sqrt(fr^2 - (d x t)^2), d = Q0 - P
//!   (and the same around R);
//! - the rectangle: 0 <= (q - P).u <= Lj and |(q - P).u_perp| < fr, two linear inequalities in s.
//!
//! The reachable set is [fr, L - fr] minus all these open intervals, a finite union of closed
//! intervals; each one longer than [`MIN_REGION_LENGTH_PX`] becomes a [`Region`]. The capsules use
//! the radius fr - [`TOUCH_TOLERANCE_PX`], so that a neighbour that only *touches* the disc (a shared
//! convex corner, a collinear neighbour, a 90 degree reflex corner at s = L - fr, a facing wall
//! exactly 2 fr away) excludes nothing despite rounding.
//!
//! # Margins
//!
//! A margin of fr is kept at both ends of every segment: contacts on corners are not robust (the
//! paper's rule), and segments shorter than 2 fr carry no region ([`ExclusionReason::TooShort`]).
//! At a convex end the neighbour lies in the closed half-plane on the inner side of segment i's line,
//! at distance >= fr from q(s), so it excludes nothing and the margin is exactly fr. At a reflex end
//! with free-space opening angle phi the neighbour blocks the disc until the disc is inscribed in the
//! wedge, which touches both walls at fr cot(phi/2) from the corner; the margin is therefore
//! max(fr, fr cot(phi/2)) when the neighbour is at least that long, and less when the disc slips past
//! its far end (fr = 10: 10.000 at 90 degrees, 17.321 at 60, and 10.000 at 120 since
//! fr cot(60 deg) = 5.774 < fr). These margins are not special cases in the code: they fall out of
//! the capsule intervals. Notches narrower than 2 fr lose their regions: from either wall the
//! facing wall is closer than fr to q(s).
//!
//! # Cost
//!
//! O(m^2) capsule tests for m segments in the worst case, culled in three cheap steps: a uniform grid
//! over the segments' bounding boxes (about four segments per cell) yields the candidates near
//! segment i; a candidate's box must overlap the image-frame box of the local rectangle
//! [0, L] x [-2 fr, 0] (along t, along n), the only place where a point can come within fr of q(s)
//! for s in [fr, L - fr]; and in segment i's frame the candidate must meet that rectangle and must
//! not lie in the inner half-plane (both ends with n-coordinate >= 0), which is never within fr of
//! q(s). If long diagonal segments would list more than 64 grid entries per segment, the grid
//! collapses to a single cell and the cost is the plain O(m^2) pass. Measured times are in
//! BENCHMARKS.md (the pipeline table's `regions` column).
//!
//! The result is deterministic: regions in segment order and along each segment, excluded segments in
//! segment order. Input is assumed NaN-free; nothing here panics or indexes out of range, whatever
//! the polygon (fewer than 3 segments, zero-length segments). A radius that is not positive is treated
//! as 0 (a point fingertip: whole segments are regions).

use crate::geometry::{Point2, Vec2};
use crate::polygon::{Polygon, Segment};
use serde::Serialize;

/// A grasping region u(beta) = start + beta t, 0 <= beta <= length_px, on one segment.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Region {
    /// Index of the segment this region lies on.
    pub segment: usize,
    pub start: Point2,
    pub end: Point2,
    pub length_px: f64,
    pub inward_normal: Vec2,
    /// Distance of `start` from the segment's start along the segment, px.
    #[serde(skip)]
    pub offset_px: f64,
}

/// Why a segment carries no grasping region.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ExclusionReason {
    /// Shorter than 2 fr: no room for the corner margins.
    TooShort,
    /// Long enough, but no point of it can be touched by the fingertip disc.
    Unreachable,
    /// It lies along the picture's (or roi's) edge, where the object leaves the picture: no surface
    /// of the object is there to touch.
    PictureEdge,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
pub struct ExcludedSegment {
    pub segment: usize,
    pub reason: ExclusionReason,
}

/// The regions of a polygon, in segment order (and along each segment), and the excluded segments.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RegionSet {
    pub regions: Vec<Region>,
    pub excluded: Vec<ExcludedSegment>,
}

/// How far inside the fingertip disc another segment must reach before it excludes a contact, px.
/// Touching (distance exactly fr, up to rounding) is allowed.
pub const TOUCH_TOLERANCE_PX: f64 = 1e-9;

/// Shortest reachable interval reported as a region, px; a single reachable point is not a region.
pub const MIN_REGION_LENGTH_PX: f64 = 1e-9;

/// Below this a linear coefficient in s counts as zero (the line is parallel to that boundary).
const PARALLEL_EPS: f64 = 1e-12;

/// The grasping regions of `polygon` for a fingertip of radius `finger_radius_px` (module doc: a
/// contact is reachable iff the disc just outside it misses the interior, with a margin of fr kept at
/// both ends of every segment).
///
/// Lengths and directions come from each segment's end points (its `length_px` is not re-read); its
/// stored `inward_normal` is copied into its regions.
///
/// ```
/// use graspd::geometry::Vec2;
/// use graspd::polygon::{Polygon, Segment};
/// use graspd::regions::grasping_regions;
/// // A 100 px square, counter-clockwise as displayed (y down).
/// let v = [(0.0, 0.0), (0.0, 100.0), (100.0, 100.0), (100.0, 0.0)].map(|(x, y)| Vec2::new(x, y));
/// let segments = (0..4)
///     .map(|i| {
///         let (start, end) = (v[i], v[(i + 1) % 4]);
///         let t = (end - start) / 100.0;
///         Segment { start, end, length_px: 100.0, inward_normal: t.inward_normal_of_ccw_tangent(),
///                   fit_rms_px: 0.0, first_point: 0, point_count: 0 }
///     })
///     .collect();
/// let square = Polygon { vertices: v.to_vec(), reflex: vec![false; 4], segments };
/// let set = grasping_regions(&square, 10.0);
/// assert_eq!(set.regions.len(), 4);
/// assert!((set.regions[0].length_px - 80.0).abs() < 1e-9);
/// ```
pub fn grasping_regions(polygon: &Polygon, finger_radius_px: f64) -> RegionSet {
    // `> 0.0` is false for NaN as well, so every radius that is not positive becomes a point tip.
    let fr = if finger_radius_px > 0.0 {
        finger_radius_px
    } else {
        0.0
    };
    let segment_boxes: Vec<Aabb> = polygon
        .segments
        .iter()
        .map(|seg| Aabb::around(&[seg.start, seg.end]))
        .collect();
    let grid = SegmentGrid::new(&segment_boxes);
    let mut scratch = Scratch {
        blocked: Vec::new(),
        seen_by: vec![usize::MAX; polygon.segments.len()],
    };
    let mut set = RegionSet::default();
    for (i, seg) in polygon.segments.iter().enumerate() {
        let chord = seg.end - seg.start;
        let length_px = chord.norm();
        if length_px < 2.0 * fr {
            set.excluded.push(ExcludedSegment {
                segment: i,
                reason: ExclusionReason::TooShort,
            });
            continue;
        }
        let before = set.regions.len();
        if let Some(tangent) = chord.normalized() {
            let line = ContactLine::new(seg, tangent, length_px, fr);
            line.blocked_intervals(&polygon.segments, &segment_boxes, &grid, i, &mut scratch);
            line.push_regions(seg, i, &scratch.blocked, &mut set.regions);
        }
        if set.regions.len() == before {
            set.excluded.push(ExcludedSegment {
                segment: i,
                reason: ExclusionReason::Unreachable,
            });
        }
    }
    set
}

/// The segments of `polygon` that lie along a side of `frame` = [x0, y0, x1, y1] (pixel corners,
/// px, the picture's or roi's edge): both ends within `tolerance_px` of the same side. An object
/// that the frame cuts is outlined along the cut; those segments are the frame's, not the object's.
pub fn segments_on_frame(polygon: &Polygon, frame: [f64; 4], tolerance_px: f64) -> Vec<usize> {
    let [x0, y0, x1, y1] = frame;
    let near = |a: f64, b: f64| (a - b).abs() <= tolerance_px;
    polygon
        .segments
        .iter()
        .enumerate()
        .filter(|(_, s)| {
            let (p, q) = (s.start, s.end);
            (near(p.x, x0) && near(q.x, x0))
                || (near(p.x, x1) && near(q.x, x1))
                || (near(p.y, y0) && near(q.y, y0))
                || (near(p.y, y1) && near(q.y, y1))
        })
        .map(|(i, _)| i)
        .collect()
}

/// `set` with the regions on `segments` taken out and those segments excluded as
/// [`ExclusionReason::PictureEdge`] (whatever else excluded them), excluded segments in order.
pub fn exclude_picture_edge(set: &mut RegionSet, segments: &[usize]) {
    if segments.is_empty() {
        return;
    }
    set.regions.retain(|r| !segments.contains(&r.segment));
    set.excluded.retain(|e| !segments.contains(&e.segment));
    set.excluded
        .extend(segments.iter().map(|&segment| ExcludedSegment {
            segment,
            reason: ExclusionReason::PictureEdge,
        }));
    set.excluded.sort_by_key(|e| e.segment);
}

/// The line of fingertip centres q(s) = origin + s t in front of one segment, and the contact range
/// [s_min, s_max] left after the corner margins.
struct ContactLine {
    start: Point2,
    origin: Point2,
    tangent: Vec2,
    normal: Vec2,
    length_px: f64,
    finger_radius_px: f64,
    s_min: f64,
    s_max: f64,
}

impl ContactLine {
    fn new(seg: &Segment, tangent: Vec2, length_px: f64, fr: f64) -> Self {
        // The chord's own normal keeps q(s) exactly fr from the segment even if the stored normal
        // came from a least-squares direction; for a well-formed polygon the two agree.
        let normal = tangent.inward_normal_of_ccw_tangent();
        Self {
            start: seg.start,
            origin: seg.start - normal * fr,
            tangent,
            normal,
            length_px,
            finger_radius_px: fr,
            s_min: fr,
            s_max: length_px - fr,
        }
    }

    /// Collects into `scratch.blocked` the open intervals of s in [s_min, s_max] where some other
    /// segment comes closer than fr - TOUCH_TOLERANCE_PX to q(s), sorted by their start.
    fn blocked_intervals(
        &self,
        segments: &[Segment],
        boxes: &[Aabb],
        grid: &SegmentGrid,
        own: usize,
        scratch: &mut Scratch,
    ) {
        let Scratch { blocked, seen_by } = scratch;
        blocked.clear();
        let fr = self.finger_radius_px;
        let radius_px = fr - TOUCH_TOLERANCE_PX;
        if radius_px <= 0.0 {
            return;
        }
        // Every point within fr of q(s), s in [fr, L - fr], has local coordinates in
        // [0, L] x [-2 fr, 0] (along t, along n).
        let far = self.normal * (2.0 * fr);
        let end = self.start + self.tangent * self.length_px;
        let reach = Aabb::around(&[self.start, end, self.start - far, end - far]);
        grid.for_each_near(&reach, |j| {
            // A segment listed in several cells is looked at once.
            let (Some(other), Some(other_box), Some(seen)) =
                (segments.get(j), boxes.get(j), seen_by.get_mut(j))
            else {
                return;
            };
            if *seen == own || j == own || !reach.overlaps(other_box) {
                *seen = own;
                return;
            }
            *seen = own;
            let (p, r) = (other.start - self.start, other.end - self.start);
            let (pt, rt) = (p.dot(self.tangent), r.dot(self.tangent));
            let (pn, rn) = (p.dot(self.normal), r.dot(self.normal));
            // The inner half-plane (n-coordinate >= 0) is at least fr from q(s); the other three
            // tests are the local box above.
            let clear = (pn >= 0.0 && rn >= 0.0)
                || (pn <= -2.0 * fr && rn <= -2.0 * fr)
                || (pt <= 0.0 && rt <= 0.0)
                || (pt >= self.length_px && rt >= self.length_px);
            if clear {
                return;
            }
            if let Some((lo, hi)) =
                capsule_chord(self.origin, self.tangent, other.start, other.end, radius_px)
            {
                let (lo, hi) = (lo.max(self.s_min), hi.min(self.s_max));
                if lo < hi {
                    blocked.push((lo, hi));
                }
            }
        });
        // The grid visits segments in cell order; sorting the values makes the result independent
        // of it.
        blocked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    }

    /// Appends the regions [s_min, s_max] minus the sorted open intervals `blocked`.
    fn push_regions(&self, seg: &Segment, index: usize, blocked: &[(f64, f64)], out: &mut Vec<Region>) {
        let mut cursor = self.s_min;
        for &(lo, hi) in blocked {
            if lo > cursor {
                self.push_region(seg, index, cursor, lo.min(self.s_max), out);
            }
            cursor = cursor.max(hi);
        }
        self.push_region(seg, index, cursor, self.s_max, out);
    }

    fn push_region(&self, seg: &Segment, index: usize, s0: f64, s1: f64, out: &mut Vec<Region>) {
        let length_px = s1 - s0;
        if length_px > MIN_REGION_LENGTH_PX {
            out.push(Region {
                segment: index,
                start: self.start + self.tangent * s0,
                end: self.start + self.tangent * s1,
                length_px,
                inward_normal: seg.inward_normal,
                offset_px: s0,
            });
        }
    }
}

/// The open interval of s where the point origin + s t (t a unit vector) is closer than `radius`
/// to the segment [p, r], or `None` if it never is: the line's chord through the capsule, the hull of
/// its chords through the two end discs and the rectangle between them (module doc).
fn capsule_chord(origin: Point2, t: Vec2, p: Point2, r: Point2, radius: f64) -> Option<(f64, f64)> {
    let mut hull: Option<(f64, f64)> = None;
    let mut add = |piece: Option<(f64, f64)>| {
        if let Some((lo, hi)) = piece {
            hull = Some(match hull {
                Some((h0, h1)) => (h0.min(lo), h1.max(hi)),
                None => (lo, hi),
            });
        }
    };
    add(disc_chord(origin, t, p, radius));
    add(disc_chord(origin, t, r, radius));
    let axis = r - p;
    let length = axis.norm();
    if let Some(u) = axis.normalized() {
        let d = origin - p;
        let w = Vec2::new(-u.y, u.x);
        let along = linear_interval(d.dot(u), t.dot(u), 0.0, length);
        let across = linear_interval(d.dot(w), t.dot(w), -radius, radius);
        if let (Some(a), Some(b)) = (along, across) {
            let (lo, hi) = (a.0.max(b.0), a.1.min(b.1));
            if lo < hi {
                add(Some((lo, hi)));
            }
        }
    }
    hull
}

/// s with |origin + s t - centre| < radius: s = -d.t +- sqrt(radius^2 - (d x t)^2), d = origin - centre.
fn disc_chord(origin: Point2, t: Vec2, centre: Point2, radius: f64) -> Option<(f64, f64)> {
    let d = origin - centre;
    let offset = d.cross(t);
    let half_sq = radius * radius - offset * offset;
    if half_sq <= 0.0 {
        return None;
    }
    let (mid, half) = (-d.dot(t), half_sq.sqrt());
    Some((mid - half, mid + half))
}

/// s with lo < c0 + c1 s < hi; unbounded ends are infinite.
fn linear_interval(c0: f64, c1: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if c1.abs() < PARALLEL_EPS {
        return (lo < c0 && c0 < hi).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (a, b) = ((lo - c0) / c1, (hi - c0) / c1);
    Some((a.min(b), a.max(b)))
}

/// Buffers reused from one segment to the next.
struct Scratch {
    /// Blocked open intervals of s on the current segment.
    blocked: Vec<(f64, f64)>,
    /// `seen_by[j]` = the last segment whose query has already looked at segment j.
    seen_by: Vec<usize>,
}

/// A uniform grid over the polygon's bounding box, about one cell per four segments (at most 128
/// along a side), listing for each cell the segments whose bounding boxes overlap it (compressed rows).
struct SegmentGrid {
    origin: Point2,
    cell_w_px: f64,
    cell_h_px: f64,
    columns: usize,
    rows: usize,
    /// Segments of cell c are `entries[row_starts[c]..row_starts[c + 1]]`.
    row_starts: Vec<usize>,
    entries: Vec<usize>,
}

impl SegmentGrid {
    const MAX_CELLS_PER_SIDE: usize = 128;

    fn new(boxes: &[Aabb]) -> Self {
        let bounds = boxes.iter().fold(None, |acc: Option<Aabb>, b| {
            Some(match acc {
                Some(a) => Aabb::around(&[a.min, a.max, b.min, b.max]),
                None => *b,
            })
        });
        let bounds = bounds.unwrap_or(Aabb {
            min: Vec2::new(0.0, 0.0),
            max: Vec2::new(0.0, 0.0),
        });
        let (w, h) = (
            (bounds.max.x - bounds.min.x).max(1e-9),
            (bounds.max.y - bounds.min.y).max(1e-9),
        );
        let cells = (boxes.len().max(4) as f64) / 4.0;
        let side = |extent_ratio: f64| {
            // `as` saturates and maps NaN to 0, so the clamp keeps every count in range.
            ((cells * extent_ratio).sqrt().round() as usize).clamp(1, Self::MAX_CELLS_PER_SIDE)
        };
        let (columns, rows) = (side(w / h), side(h / w));
        let mut grid = Self::counted(boxes, bounds.min, (w, h), (columns, rows));
        if grid.row_starts.last().copied().unwrap_or(0) > Self::ENTRY_BUDGET_PER_SEGMENT * boxes.len() {
            // Long diagonal segments can sit in many cells each; past the budget a single cell
            // (brute force) costs less memory and little time.
            grid = Self::counted(boxes, bounds.min, (w, h), (1, 1));
        }
        grid.fill(boxes);
        grid
    }

    /// Most grid entries per segment before the grid falls back to a single cell.
    const ENTRY_BUDGET_PER_SEGMENT: usize = 64;

    /// A grid of `columns` x `rows` cells over the box at `origin` of size (w, h), with `row_starts`
    /// counted and summed but no entries yet.
    fn counted(boxes: &[Aabb], origin: Point2, (w, h): (f64, f64), (columns, rows): (usize, usize)) -> Self {
        let mut grid = Self {
            origin,
            cell_w_px: w / columns as f64,
            cell_h_px: h / rows as f64,
            columns,
            rows,
            row_starts: vec![0; columns * rows + 1],
            entries: Vec::new(),
        };
        for b in boxes {
            let (cols, rows) = grid.cells_under(b);
            for row in rows {
                for col in cols.clone() {
                    grid.row_starts[row * columns + col + 1] += 1;
                }
            }
        }
        for c in 1..grid.row_starts.len() {
            grid.row_starts[c] += grid.row_starts[c - 1];
        }
        grid
    }

    /// Lists every segment in the cells its box overlaps, in segment order within each cell.
    fn fill(&mut self, boxes: &[Aabb]) {
        let mut next = self.row_starts.clone();
        self.entries = vec![0; self.row_starts.last().copied().unwrap_or(0)];
        for (j, b) in boxes.iter().enumerate() {
            let (cols, rows) = self.cells_under(b);
            for row in rows {
                for col in cols.clone() {
                    let slot = &mut next[row * self.columns + col];
                    self.entries[*slot] = j;
                    *slot += 1;
                }
            }
        }
    }

    /// The column and row ranges of the cells a box overlaps, clamped to the grid.
    fn cells_under(&self, b: &Aabb) -> (std::ops::RangeInclusive<usize>, std::ops::RangeInclusive<usize>) {
        let index = |v: f64, origin: f64, size: f64, count: usize| {
            // Saturating `as` (NaN to 0) plus the clamp keep the index in range.
            (((v - origin) / size).floor().max(0.0) as usize).min(count - 1)
        };
        let cols = index(b.min.x, self.origin.x, self.cell_w_px, self.columns)
            ..=index(b.max.x, self.origin.x, self.cell_w_px, self.columns);
        let rows = index(b.min.y, self.origin.y, self.cell_h_px, self.rows)
            ..=index(b.max.y, self.origin.y, self.cell_h_px, self.rows);
        (cols, rows)
    }

    /// Calls `visit` with every segment listed in a cell that `b` overlaps (a segment may come more
    /// than once).
    fn for_each_near(&self, b: &Aabb, mut visit: impl FnMut(usize)) {
        let (cols, rows) = self.cells_under(b);
        for row in rows {
            for col in cols.clone() {
                let c = row * self.columns + col;
                let (from, to) = (self.row_starts[c], self.row_starts[c + 1]);
                for &j in self.entries.get(from..to).unwrap_or(&[]) {
                    visit(j);
                }
            }
        }
    }
}

/// Axis-aligned bounding box in the image frame.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    min: Point2,
    max: Point2,
}

impl Aabb {
    fn around(points: &[Point2]) -> Self {
        let mut b = Self {
            min: Vec2::new(f64::INFINITY, f64::INFINITY),
            max: Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        };
        for p in points {
            b.min = Vec2::new(b.min.x.min(p.x), b.min.y.min(p.y));
            b.max = Vec2::new(b.max.x.max(p.x), b.max.y.max(p.y));
        }
        b
    }

    fn overlaps(&self, o: &Self) -> bool {
        self.min.x <= o.max.x && o.min.x <= self.max.x && self.min.y <= o.max.y && o.min.y <= self.max.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{distance_to_segment, point_in_polygon, signed_area_displayed};
    use proptest::prelude::*;

    /// A polygon straight from its vertices (counter-clockwise as displayed): one segment per pair of
    /// consecutive vertices, normals from the crate helper, a perfect fit.
    fn polygon_from_vertices(vertices: &[Point2]) -> Polygon {
        let m = vertices.len();
        let segments = (0..m)
            .map(|i| {
                let (start, end) = (vertices[i], vertices[(i + 1) % m]);
                let tangent = (end - start).normalized().unwrap_or(Vec2::new(1.0, 0.0));
                Segment {
                    start,
                    end,
                    length_px: start.distance(end),
                    inward_normal: tangent.inward_normal_of_ccw_tangent(),
                    fit_rms_px: 0.0,
                    first_point: i,
                    point_count: 1,
                }
            })
            .collect();
        let reflex = (0..m)
            .map(|i| {
                let incoming = vertices[i] - vertices[(i + m - 1) % m];
                let outgoing = vertices[(i + 1) % m] - vertices[i];
                incoming.cross(outgoing) > 0.0
            })
            .collect();
        Polygon {
            vertices: vertices.to_vec(),
            reflex,
            segments,
        }
    }

    fn ccw_polygon(xy: &[(f64, f64)]) -> Polygon {
        let vertices: Vec<Point2> = xy.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
        assert!(
            signed_area_displayed(&vertices) > 0.0,
            "test polygon must be ccw as displayed"
        );
        polygon_from_vertices(&vertices)
    }

    fn regions_on(set: &RegionSet, segment: usize) -> Vec<&Region> {
        set.regions.iter().filter(|r| r.segment == segment).collect()
    }

    fn exclusion_of(set: &RegionSet, segment: usize) -> Option<ExclusionReason> {
        set.excluded
            .iter()
            .find(|e| e.segment == segment)
            .map(|e| e.reason)
    }

    /// The only region on `segment`, as (offset, end offset) along the segment.
    fn single_span(set: &RegionSet, segment: usize) -> (f64, f64) {
        let on = regions_on(set, segment);
        assert_eq!(
            on.len(),
            1,
            "segment {segment} should carry exactly one region: {set:?}"
        );
        (on[0].offset_px, on[0].offset_px + on[0].length_px)
    }

    /// A rectangle whose top edge has a V-notch with free-space opening `phi_deg` and walls 100 px
    /// long; segment 4 runs down the right wall into the reflex apex, segment 5 out of it.
    fn v_notch(phi_deg: f64) -> Polygon {
        let half = (phi_deg / 2.0).to_radians();
        let (wall, apex) = (100.0, (150.0, 120.0));
        let y_top = apex.1 - wall * half.cos();
        let dx = wall * half.sin();
        ccw_polygon(&[
            (apex.0 - dx - 50.0, y_top),
            (apex.0 - dx - 50.0, 250.0),
            (apex.0 + dx + 50.0, 250.0),
            (apex.0 + dx + 50.0, y_top),
            (apex.0 + dx, y_top),
            apex,
            (apex.0 - dx, y_top),
        ])
    }

    /// A 200 x 100 block with a slot `width_px` wide and 60 px deep cut into its top edge: segment 4
    /// is the slot's right wall, 5 its bottom, 6 its left wall.
    fn slotted_block(width_px: f64) -> Polygon {
        let right = 90.0 + width_px;
        ccw_polygon(&[
            (0.0, 0.0),
            (0.0, 100.0),
            (200.0, 100.0),
            (200.0, 0.0),
            (right, 0.0),
            (right, 60.0),
            (90.0, 60.0),
            (90.0, 0.0),
        ])
    }

    #[test]
    fn square_keeps_a_margin_of_one_finger_radius_at_every_corner() {
        let square = ccw_polygon(&[(0.0, 0.0), (0.0, 100.0), (100.0, 100.0), (100.0, 0.0)]);
        let set = grasping_regions(&square, 10.0);
        assert!(set.excluded.is_empty());
        assert_eq!(set.regions.len(), 4);
        for (i, region) in set.regions.iter().enumerate() {
            let seg = &square.segments[i];
            let t = (seg.end - seg.start) / seg.length_px;
            assert_eq!(region.segment, i);
            // Tolerance 1e-9 px: exact arithmetic on integers apart from the final products.
            assert!((region.offset_px - 10.0).abs() < 1e-9);
            assert!((region.length_px - 80.0).abs() < 1e-9);
            assert!(region.start.distance(seg.start + t * 10.0) < 1e-9);
            assert!(region.end.distance(seg.end - t * 10.0) < 1e-9);
            assert_eq!(region.inward_normal, seg.inward_normal);
        }
    }

    #[test]
    fn segments_along_the_frame_carry_no_region_and_say_so() {
        // The slotted block seen in a 200 x 150 picture that cuts it along x = 0 (segment 0),
        // x = 200 (segment 2) and y = 0 (segments 3 and 7, either side of the slot); one fitted
        // end 0.5 px off the edge.
        let mut block = slotted_block(40.0);
        block.segments[3].end.y = 0.5;
        let frame = [0.0, 0.0, 200.0, 150.0];
        assert_eq!(
            segments_on_frame(&block, frame, 0.4),
            vec![0, 2, 7],
            "segment 3 ends 0.5 px off"
        );
        let on_edge = segments_on_frame(&block, frame, 1.0);
        assert_eq!(
            on_edge,
            vec![0, 2, 3, 7],
            "x = 0, x = 200 and both stretches of y = 0"
        );
        let mut set = grasping_regions(&block, 10.0);
        let slot_floor = exclusion_of(&set, 5);
        exclude_picture_edge(&mut set, &on_edge);
        for s in &on_edge {
            assert!(regions_on(&set, *s).is_empty());
            assert_eq!(exclusion_of(&set, *s), Some(ExclusionReason::PictureEdge));
        }
        // The bottom and the slot's walls and floor are as before.
        assert_eq!(regions_on(&set, 1).len(), 1);
        assert_eq!(exclusion_of(&set, 5), slot_floor);
        assert!(set.excluded.windows(2).all(|w| w[0].segment < w[1].segment));
        // Inside a larger picture nothing lies on its edge.
        assert!(segments_on_frame(&block, [-5.0, -5.0, 300.0, 300.0], 1.0).is_empty());
    }

    #[test]
    fn reflex_corner_of_an_l_shape_keeps_a_margin_of_one_finger_radius() {
        // Reflex vertex at (50, 50): segment 3 ends there, segment 4 starts there.
        let l_shape = ccw_polygon(&[
            (0.0, 0.0),
            (0.0, 100.0),
            (100.0, 100.0),
            (100.0, 50.0),
            (50.0, 50.0),
            (50.0, 0.0),
        ]);
        assert!(l_shape.reflex[4]);
        let set = grasping_regions(&l_shape, 10.0);
        let (s0, s1) = single_span(&set, 3);
        // Tolerance 1e-6 px, as for every margin below.
        assert!((s0 - 10.0).abs() < 1e-6 && (s1 - 40.0).abs() < 1e-6, "{s0} {s1}");
        let (s0, s1) = single_span(&set, 4);
        assert!((s0 - 10.0).abs() < 1e-6 && (s1 - 40.0).abs() < 1e-6, "{s0} {s1}");
    }

    #[test]
    fn sixty_degree_free_space_corner_needs_a_margin_of_fr_cot_thirty_degrees() {
        let notch = v_notch(60.0);
        assert!(notch.reflex[5]);
        let set = grasping_regions(&notch, 10.0);
        let expected = 10.0 / 30f64.to_radians().tan();
        assert!((expected - 17.320_508).abs() < 1e-6);
        let (s0, s1) = single_span(&set, 4);
        assert!((s0 - 10.0).abs() < 1e-6, "mouth end is a convex corner: {s0}");
        assert!((100.0 - s1 - expected).abs() < 1e-6, "apex margin {}", 100.0 - s1);
        let (s0, s1) = single_span(&set, 5);
        assert!(
            (s0 - expected).abs() < 1e-6 && (s1 - 90.0).abs() < 1e-6,
            "{s0} {s1}"
        );
    }

    #[test]
    fn one_hundred_twenty_degree_free_space_corner_keeps_the_plain_finger_radius_margin() {
        // fr cot(60 deg) = 5.774 < fr, so the corner margin fr is the binding one.
        let notch = v_notch(120.0);
        assert!(notch.reflex[5]);
        let set = grasping_regions(&notch, 10.0);
        let (s0, s1) = single_span(&set, 4);
        assert!(
            (s0 - 10.0).abs() < 1e-6 && (100.0 - s1 - 10.0).abs() < 1e-6,
            "{s0} {s1}"
        );
        let (s0, s1) = single_span(&set, 5);
        assert!((s0 - 10.0).abs() < 1e-6 && (s1 - 90.0).abs() < 1e-6, "{s0} {s1}");
    }

    #[test]
    fn slot_narrower_than_two_finger_radii_has_no_region_on_its_walls_or_bottom() {
        let set = grasping_regions(&slotted_block(15.0), 10.0);
        assert_eq!(exclusion_of(&set, 4), Some(ExclusionReason::Unreachable));
        assert_eq!(exclusion_of(&set, 5), Some(ExclusionReason::TooShort));
        assert_eq!(exclusion_of(&set, 6), Some(ExclusionReason::Unreachable));
        // The outer edges are untouched, and the top edge pieces beside the slot keep theirs.
        for i in [0, 1, 2, 3, 7] {
            assert_eq!(regions_on(&set, i).len(), 1, "segment {i}: {set:?}");
        }
    }

    #[test]
    fn slot_wider_than_two_finger_radii_has_regions_on_its_walls_and_bottom() {
        let set = grasping_regions(&slotted_block(30.0), 10.0);
        assert!(set.excluded.is_empty(), "{set:?}");
        for (i, expected) in [(4, (10.0, 50.0)), (5, (10.0, 20.0)), (6, (10.0, 50.0))] {
            let (s0, s1) = single_span(&set, i);
            // Tolerance 1e-6 px.
            assert!(
                (s0 - expected.0).abs() < 1e-6 && (s1 - expected.1).abs() < 1e-6,
                "{i}: {s0} {s1}"
            );
        }
    }

    #[test]
    fn slot_exactly_two_finger_radii_wide_keeps_its_walls_at_any_rotation_because_touching_is_allowed() {
        // Rotated, the facing wall lands at fr give or take rounding; the touch tolerance absorbs it.
        for step in 0..48 {
            let angle = f64::from(step) * 7.5f64.to_radians() + 0.1;
            let (sin, cos) = angle.sin_cos();
            let rotated: Vec<Point2> = slotted_block(20.0)
                .vertices
                .iter()
                .map(|v| Vec2::new(300.0 + cos * v.x - sin * v.y, 300.0 + sin * v.x + cos * v.y))
                .collect();
            let set = grasping_regions(&polygon_from_vertices(&rotated), 10.0);
            for i in [4, 6] {
                let (s0, s1) = single_span(&set, i);
                // Tolerance 1e-6 px.
                assert!(
                    (s0 - 10.0).abs() < 1e-6 && (s1 - 50.0).abs() < 1e-6,
                    "{angle} {i}: {s0} {s1}"
                );
            }
            // The bottom is 2 fr long up to rounding: at most one reachable point, never a region
            // (TooShort or Unreachable depending on the last bit of its length).
            assert!(regions_on(&set, 5).is_empty() && exclusion_of(&set, 5).is_some());
        }
    }

    #[test]
    fn segment_shorter_than_two_finger_radii_has_no_grasping_region() {
        let bar = ccw_polygon(&[(0.0, 0.0), (0.0, 15.0), (100.0, 15.0), (100.0, 0.0)]);
        let set = grasping_regions(&bar, 10.0);
        assert_eq!(exclusion_of(&set, 0), Some(ExclusionReason::TooShort));
        assert_eq!(exclusion_of(&set, 2), Some(ExclusionReason::TooShort));
        for i in [1, 3] {
            let (s0, s1) = single_span(&set, i);
            assert!(
                (s0 - 10.0).abs() < 1e-9 && (s1 - 90.0).abs() < 1e-9,
                "{i}: {s0} {s1}"
            );
        }
    }

    #[test]
    fn segment_facing_a_wall_closer_than_two_finger_radii_is_unreachable() {
        // A block with a 15 px deep horizontal cut open to the right: the cut's long walls face each
        // other 15 px apart, closer than 2 fr = 20.
        let set = grasping_regions(
            &ccw_polygon(&[
                (0.0, 0.0),
                (0.0, 130.0),
                (200.0, 130.0),
                (200.0, 100.0),
                (20.0, 100.0),
                (20.0, 85.0),
                (200.0, 85.0),
                (200.0, 0.0),
            ]),
            10.0,
        );
        assert_eq!(exclusion_of(&set, 3), Some(ExclusionReason::Unreachable));
        assert_eq!(exclusion_of(&set, 4), Some(ExclusionReason::TooShort));
        assert_eq!(exclusion_of(&set, 5), Some(ExclusionReason::Unreachable));
        let excluded: Vec<usize> = set.excluded.iter().map(|e| e.segment).collect();
        assert_eq!(
            excluded,
            vec![3, 4, 5],
            "only the cut is excluded, in segment order"
        );
    }

    #[test]
    fn bump_in_front_of_the_middle_of_a_long_edge_splits_its_region_in_two() {
        // A C-shape whose upper arm carries a bump (x in [95, 105]) reaching down to y = 94, 6 px in
        // front of the long edge y = 100 (segment 3, from x = 200 to x = 20), less than 2 fr = 10.
        let c_shape = ccw_polygon(&[
            (0.0, 0.0),
            (0.0, 120.0),
            (200.0, 120.0),
            (200.0, 100.0),
            (20.0, 100.0),
            (20.0, 20.0),
            (95.0, 20.0),
            (95.0, 94.0),
            (105.0, 94.0),
            (105.0, 20.0),
            (200.0, 20.0),
            (200.0, 0.0),
        ]);
        let set = grasping_regions(&c_shape, 5.0);
        let on = regions_on(&set, 3);
        assert_eq!(on.len(), 2, "{set:?}");
        // Fingertip centres run along y = 95, 1 px below the bump's tip: blocked while within 5 px
        // of the tip's corners, i.e. for |x - corner| < sqrt(24) outside [95, 105].
        let reach = 24f64.sqrt();
        let (first, second) = (on[0], on[1]);
        // Tolerance 1e-8 px: the blocked chord is computed with radius fr - 1e-9, which moves its
        // ends by fr / sqrt(24) * 1e-9.
        assert!((first.offset_px - 5.0).abs() < 1e-8);
        assert!((first.offset_px + first.length_px - (95.0 - reach)).abs() < 1e-8);
        assert!((second.offset_px - (105.0 + reach)).abs() < 1e-8);
        assert!((second.offset_px + second.length_px - 175.0).abs() < 1e-8);
        assert!(first.end.distance(Vec2::new(105.0 + reach, 100.0)) < 1e-8);
        assert!(second.start.distance(Vec2::new(95.0 - reach, 100.0)) < 1e-8);
        // The bump's tip faces the long edge 6 px away.
        assert_eq!(exclusion_of(&set, 7), Some(ExclusionReason::Unreachable));
    }

    #[test]
    fn duplicated_vertex_makes_a_too_short_segment_and_changes_nothing_else() {
        let square = ccw_polygon(&[(0.0, 0.0), (0.0, 100.0), (100.0, 100.0), (100.0, 0.0)]);
        let doubled = ccw_polygon(&[
            (0.0, 0.0),
            (0.0, 100.0),
            (0.0, 100.0),
            (100.0, 100.0),
            (100.0, 0.0),
        ]);
        let plain = grasping_regions(&square, 10.0);
        let with_zero_length = grasping_regions(&doubled, 10.0);
        assert_eq!(
            with_zero_length.excluded,
            vec![ExcludedSegment {
                segment: 1,
                reason: ExclusionReason::TooShort,
            }]
        );
        let shifted: Vec<(usize, f64, f64)> = with_zero_length
            .regions
            .iter()
            .map(|r| {
                (
                    if r.segment > 1 { r.segment - 1 } else { r.segment },
                    r.offset_px,
                    r.length_px,
                )
            })
            .collect();
        let expected: Vec<(usize, f64, f64)> = plain
            .regions
            .iter()
            .map(|r| (r.segment, r.offset_px, r.length_px))
            .collect();
        assert_eq!(shifted, expected);
    }

    #[test]
    fn degenerate_polygons_and_radii_give_well_formed_answers() {
        assert_eq!(grasping_regions(&Polygon::default(), 10.0), RegionSet::default());
        let point = polygon_from_vertices(&[Vec2::new(3.0, 4.0)]);
        assert_eq!(
            grasping_regions(&point, 10.0).excluded,
            vec![ExcludedSegment {
                segment: 0,
                reason: ExclusionReason::TooShort,
            }]
        );
        // A point fingertip on a point segment: long enough, but no positive length to offer.
        assert_eq!(
            grasping_regions(&point, 0.0).excluded,
            vec![ExcludedSegment {
                segment: 0,
                reason: ExclusionReason::Unreachable,
            }]
        );
        // A sheet of zero thickness: each side is reachable from its own half-plane.
        let sheet = polygon_from_vertices(&[Vec2::new(0.0, 0.0), Vec2::new(100.0, 0.0)]);
        let set = grasping_regions(&sheet, 10.0);
        assert_eq!(set.regions.len(), 2);
        assert!(set.regions.iter().all(|r| (r.length_px - 80.0).abs() < 1e-9));
        // Radii that are not positive mean a point fingertip: whole segments, no margins.
        let square = ccw_polygon(&[(0.0, 0.0), (0.0, 100.0), (100.0, 100.0), (100.0, 0.0)]);
        for fr in [0.0, -3.0, f64::NAN] {
            let set = grasping_regions(&square, fr);
            assert_eq!(set.regions.len(), 4, "fr = {fr}");
            assert!(
                set.regions
                    .iter()
                    .all(|r| r.offset_px == 0.0 && r.length_px == 100.0)
            );
        }
        let set = grasping_regions(&square, f64::INFINITY);
        assert!(set.excluded.iter().all(|e| e.reason == ExclusionReason::TooShort));
        assert_eq!(set.excluded.len(), 4);
    }

    #[test]
    fn grid_falls_back_to_one_cell_when_long_diagonals_would_fill_it() {
        // 400 diagonals across the whole box: each would sit in about every cell of a 10 x 10 grid.
        let boxes: Vec<Aabb> = (0..400)
            .map(|k| {
                let d = f64::from(k) * 0.01;
                Aabb::around(&[Vec2::new(d, d), Vec2::new(1000.0 - d, 1000.0 - d)])
            })
            .collect();
        let grid = SegmentGrid::new(&boxes);
        assert_eq!((grid.columns, grid.rows), (1, 1));
        assert_eq!(grid.entries.len(), 400);
        // Short segments spread out keep a fine grid.
        let spread: Vec<Aabb> = (0..400)
            .map(|k| {
                let p = Vec2::new(f64::from(k % 20) * 50.0, f64::from(k / 20) * 50.0);
                Aabb::around(&[p, p + Vec2::new(10.0, 10.0)])
            })
            .collect();
        let grid = SegmentGrid::new(&spread);
        assert_eq!((grid.columns, grid.rows), (10, 10));
    }

    // ---- Independent reachability, for the property tests: brute force, no interval code. ----

    /// The fingertip centre q(s) in front of segment `own`.
    fn fingertip_centre(polygon: &Polygon, own: usize, s: f64, fr: f64) -> Point2 {
        let seg = &polygon.segments[own];
        let t = (seg.end - seg.start) / seg.start.distance(seg.end);
        seg.start + t * s - t.inward_normal_of_ccw_tangent() * fr
    }

    /// Distance from `q` to the nearest segment other than `own`.
    fn clearance_px(polygon: &Polygon, own: usize, q: Point2) -> f64 {
        polygon
            .segments
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != own)
            .map(|(_, seg)| distance_to_segment(q, seg.start, seg.end))
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether any of a dense set of points of the disc (centre, 8 rings, up to 96 points each)
    /// lies inside the polygon.
    fn sampled_disc_meets_interior(polygon: &Polygon, q: Point2, radius: f64) -> bool {
        let outline: Vec<Point2> = polygon.segments.iter().map(|s| s.start).collect();
        (0..=8).any(|ring| {
            let r = radius * f64::from(ring) / 8.0;
            let count = (12 * ring).max(1);
            (0..count).any(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / f64::from(count);
                point_in_polygon(q + Vec2::new(a.cos(), a.sin()) * r, &outline)
            })
        })
    }

    fn independently_reachable(polygon: &Polygon, own: usize, s: f64, fr: f64) -> bool {
        let q = fingertip_centre(polygon, own, s, fr);
        clearance_px(polygon, own, q) >= fr - 1e-6
            && !sampled_disc_meets_interior(polygon, q, fr * (1.0 - 1e-6))
    }

    /// Strictly blocked: some other segment reaches into the open disc, which then meets the interior.
    fn independently_blocked(polygon: &Polygon, own: usize, s: f64, fr: f64) -> bool {
        clearance_px(polygon, own, fingertip_centre(polygon, own, s, fr)) < fr
    }

    /// Star-shaped (hence simple) polygons about (200, 200): 3 to 24 spokes at increasing angles, no
    /// two consecutive ones half a turn apart, with
    /// radii 5 to 150 px, counter-clockwise as displayed, and a fingertip radius 0.5 to 25 px.
    fn star_polygon_and_radius() -> impl Strategy<Value = (Polygon, f64)> {
        (3usize..=24)
            .prop_flat_map(|m| {
                (
                    prop::collection::vec((0.05f64..0.95, 5.0f64..150.0), m),
                    0.5f64..25.0,
                )
            })
            // With an angular gap of half a turn or more the loop stops being star-shaped about its
            // centre and may even run clockwise (seen with three spokes): keep the gaps smaller.
            .prop_filter("every angular gap under half a turn", |(spokes, _)| {
                let m = spokes.len() as f64;
                let angle = |k: usize| (k as f64 + spokes[k % spokes.len()].0) / m;
                (0..spokes.len()).all(|k| {
                    let next = if k + 1 == spokes.len() {
                        1.0 + angle(0)
                    } else {
                        angle(k + 1)
                    };
                    next - angle(k) < 0.49
                })
            })
            .prop_map(|(spokes, fr)| {
                let m = spokes.len() as f64;
                let vertices: Vec<Point2> = spokes
                    .iter()
                    .enumerate()
                    .map(|(k, &(jitter, radius))| {
                        let a = std::f64::consts::TAU * (k as f64 + jitter) / m;
                        // -sin: increasing angle turns counter-clockwise on screen (y down).
                        Vec2::new(200.0 + radius * a.cos(), 200.0 - radius * a.sin())
                    })
                    .collect();
                (polygon_from_vertices(&vertices), fr)
            })
    }

    /// A C-shaped block (bottom bar, left pillar, ceiling) with up to five teeth hanging from the
    /// ceiling towards the bottom bar's long top edge, tips 0.3 to 40 px short of it (so some split
    /// the edge's region and some do not), the whole rotated by a random angle; fr 1 to 15 px.
    fn comb_polygon_and_radius() -> impl Strategy<Value = (Polygon, f64)> {
        let tooth = (0.0f64..15.0, 2.0f64..25.0, 0.3f64..40.0, 0.3f64..40.0);
        (
            prop::collection::vec(tooth, 0..=5),
            0.0f64..std::f64::consts::TAU,
            1.0f64..15.0,
        )
            .prop_map(|(teeth, angle, fr)| {
                let edge_y = 200.0;
                let mut xy = vec![
                    (0.0, 0.0),
                    (0.0, 240.0),
                    (300.0, 240.0),
                    (300.0, edge_y),
                    (20.0, edge_y),
                    (20.0, 20.0),
                ];
                for (k, &(shift, width, gap_left, gap_right)) in teeth.iter().enumerate() {
                    let x_left = 30.0 + 50.0 * k as f64 + shift;
                    xy.extend([
                        (x_left, 20.0),
                        (x_left, edge_y - gap_left),
                        (x_left + width, edge_y - gap_right),
                        (x_left + width, 20.0),
                    ]);
                }
                xy.extend([(300.0, 20.0), (300.0, 0.0)]);
                let (sin, cos) = angle.sin_cos();
                // A rotation keeps the orientation, so the loop stays counter-clockwise as displayed.
                let vertices: Vec<Point2> = xy
                    .iter()
                    .map(|&(x, y)| {
                        let (dx, dy) = (x - 150.0, y - 120.0);
                        Vec2::new(250.0 + cos * dx - sin * dy, 250.0 + sin * dx + cos * dy)
                    })
                    .collect();
                (polygon_from_vertices(&vertices), fr)
            })
    }

    fn simple_polygon_and_radius() -> impl Strategy<Value = (Polygon, f64)> {
        prop_oneof![star_polygon_and_radius(), comb_polygon_and_radius()]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(192))]

        #[test]
        fn grid_lists_every_segment_whose_box_meets_the_query(
            boxes in prop::collection::vec((0.0f64..500.0, 0.0f64..500.0, 0.0f64..200.0, 0.0f64..200.0), 0..60),
            query in (-100.0f64..600.0, -100.0f64..600.0, 0.0f64..300.0, 0.0f64..300.0),
        ) {
            let to_box = |(x, y, w, h): (f64, f64, f64, f64)| Aabb::around(&[Vec2::new(x, y), Vec2::new(x + w, y + h)]);
            let boxes: Vec<Aabb> = boxes.into_iter().map(to_box).collect();
            let query = to_box(query);
            let grid = SegmentGrid::new(&boxes);
            let mut listed = vec![false; boxes.len()];
            grid.for_each_near(&query, |j| listed[j] = true);
            for (j, b) in boxes.iter().enumerate() {
                prop_assert!(!b.overlaps(&query) || listed[j], "box {} missed", j);
            }
        }

        #[test]
        fn regions_are_ordered_inside_the_margins_and_every_segment_is_accounted_for(
            (polygon, fr) in simple_polygon_and_radius()
        ) {
            let set = grasping_regions(&polygon, fr);
            for pair in set.regions.windows(2) {
                let (a, b) = (&pair[0], &pair[1]);
                prop_assert!(a.segment < b.segment || (a.segment == b.segment && a.offset_px + a.length_px < b.offset_px));
            }
            for (i, seg) in polygon.segments.iter().enumerate() {
                let length = seg.start.distance(seg.end);
                let on = regions_on(&set, i);
                let excluded: Vec<_> = set.excluded.iter().filter(|e| e.segment == i).collect();
                prop_assert_eq!(on.is_empty(), excluded.len() == 1);
                prop_assert!(excluded.len() <= 1);
                if let Some(e) = excluded.first() {
                    prop_assert_eq!(e.reason == ExclusionReason::TooShort, length < 2.0 * fr);
                }
                let t = (seg.end - seg.start) / length;
                for r in on {
                    // Tolerance 1e-9 px on positions computed from the same offsets.
                    prop_assert!(r.length_px > MIN_REGION_LENGTH_PX);
                    prop_assert!(r.offset_px >= fr - 1e-9 && r.offset_px + r.length_px <= length - fr + 1e-9);
                    prop_assert!(r.start.distance(seg.start + t * r.offset_px) < 1e-9);
                    prop_assert!(r.end.distance(seg.start + t * (r.offset_px + r.length_px)) < 1e-9);
                    prop_assert_eq!(r.inward_normal, seg.inward_normal);
                }
            }
        }

        #[test]
        fn every_region_point_is_reachable_by_an_independent_check((polygon, fr) in simple_polygon_and_radius()) {
            let set = grasping_regions(&polygon, fr);
            for r in &set.regions {
                for fraction in [0.0, 0.25, 0.5, 0.75, 1.0] {
                    let s = r.offset_px + fraction * r.length_px;
                    prop_assert!(
                        independently_reachable(&polygon, r.segment, s, fr),
                        "segment {} s {} clearance {}", r.segment, s,
                        clearance_px(&polygon, r.segment, fingertip_centre(&polygon, r.segment, s, fr))
                    );
                }
            }
        }

        #[test]
        fn regions_cannot_be_extended_past_their_ends((polygon, fr) in simple_polygon_and_radius()) {
            let set = grasping_regions(&polygon, fr);
            for (k, r) in set.regions.iter().enumerate() {
                let length = polygon.segments[r.segment].start.distance(polygon.segments[r.segment].end);
                let neighbour = |index: Option<usize>| {
                    index.and_then(|x| set.regions.get(x)).filter(|n| n.segment == r.segment)
                };
                let (s0, s1) = (r.offset_px, r.offset_px + r.length_px);
                let after = s1 + 1e-3;
                if after <= length - fr && !independently_blocked(&polygon, r.segment, after, fr) {
                    // Only a blocked gap narrower than 1e-3 px lies between this region and the next.
                    let next = neighbour(Some(k + 1));
                    prop_assert!(next.is_some_and(|n| n.offset_px < after + 1e-6), "region {:?} extends", r);
                    if let Some(n) = next {
                        let middle = 0.5 * (s1 + n.offset_px);
                        prop_assert!(independently_blocked(&polygon, r.segment, middle, fr));
                    }
                }
                let before = s0 - 1e-3;
                if before >= fr && !independently_blocked(&polygon, r.segment, before, fr) {
                    let previous = neighbour(k.checked_sub(1));
                    prop_assert!(
                        previous.is_some_and(|p| p.offset_px + p.length_px > before - 1e-6),
                        "region {:?} extends backwards", r
                    );
                    if let Some(p) = previous {
                        let middle = 0.5 * (p.offset_px + p.length_px + s0);
                        prop_assert!(independently_blocked(&polygon, r.segment, middle, fr));
                    }
                }
            }
        }

        #[test]
        fn clearly_reachable_contacts_lie_in_a_region_and_clearly_blocked_ones_do_not(
            (polygon, fr) in simple_polygon_and_radius()
        ) {
            let set = grasping_regions(&polygon, fr);
            for (i, seg) in polygon.segments.iter().enumerate() {
                let length = seg.start.distance(seg.end);
                if length < 2.0 * fr {
                    continue;
                }
                for step in 0..=16 {
                    let s = fr + (length - 2.0 * fr) * f64::from(step) / 16.0;
                    let q = fingertip_centre(&polygon, i, s, fr);
                    let clearance = clearance_px(&polygon, i, q);
                    let covered = regions_on(&set, i)
                        .iter()
                        .any(|r| r.offset_px - 1e-9 <= s && s <= r.offset_px + r.length_px + 1e-9);
                    if clearance > fr + 1e-7 {
                        // All distances >= fr puts the disc outside: the module doc's argument.
                        prop_assert!(!sampled_disc_meets_interior(&polygon, q, fr * (1.0 - 1e-6)));
                        prop_assert!(covered, "segment {} s {} clearance {} not covered", i, s, clearance);
                    } else if clearance < fr - 1e-7 {
                        prop_assert!(!covered, "segment {} s {} clearance {} covered", i, s, clearance);
                    }
                }
            }
        }
    }
}
