//! Collision-free closing: the two fingertip discs travel along the contact line from outside the
//! object to their contacts, and neither may cut into the object on the way.
//!
//! At its contact c a disc of radius fr touching the side with inward normal n has its centre at
//! q = c - fr n (the contact is where the disc's normal is the side's). Closing, finger a moves
//! along d = c_b - c_a and finger b along -d, so finger a's centre comes from q_a - s d^ (s from far
//! away to 0) and finger b's from q_b + s d^. A disc cuts the object's interior iff it comes closer
//! than fr to the polygon's boundary, or lies inside it; the swept discs form one connected set
//! whose far end lies outside the object's bounding circle, so (as in `regions`) they cut into
//! the object iff some polygon side comes within fr of the centre's path. Sides that touch the disc
//! (distance fr up to [`TOUCH_TOLERANCE_PX`]) do not count, which is what lets the finger touch its
//! own side.
//!
//! **Whole boxes of placements.** For every placement in a box [lo_a, hi_a] x [lo_b, hi_b] the
//! centre's start is within w / 2 of the reference (the box centre's), w the finger's interval
//! width, and its direction d^ within the angle theta of the reference direction, theta the largest
//! angle between d at a corner and d at the centre (the differences form a parallelogram, whose
//! extreme directions are at corners): |d^ - u| <= k = 2 sin(theta / 2), the chord of theta. Beyond
//! S = |q_ref - o| + w / 2 + R + fr + 1 (o, R the polygon's bounding circle) every path is
//! outside that circle for good, so up to S each actual centre is within pad = w / 2 + S k of
//! the reference centre at the same s, and a reference path with
//! clearance fr + pad from every side clears the whole box. Sides in the closed inner half-plane of
//! the finger's own region line are skipped: every path point of every placement lies at least fr
//! outside that line (d^ . n > 0 inside the cone), so they are never within fr.
//!
//! **Neighbours.** Other objects of the scene block where the open jaws come down and close: each
//! finger's centre path from its contact back [`OPEN_JAW_TRAVEL`] swept radii (the jaws open by
//! a pad's width on each side; the object's own sides are checked all the way out, as above). The
//! same pad argument covers a box, the path's length being the same for every placement.
//!
//! **Pads.** A jaw's pad reaching `jaw_depth_px` past its contact across the closing line (wider
//! than the tip) sweeps within that distance of the centre's path: the path is checked with that
//! clearance instead of fr (a disc of the pad's reach about the centre holds the pad), so a pad
//! wider than its face meets the sides beside it in a concave corner, while at a convex corner the
//! next side turns into the region's inner half-plane and is skipped.

use super::super::RegionLine;
use super::clip::Difference;
use crate::geometry::{Point2, Vec2, distance_to_segment};
use crate::regions::TOUCH_TOLERANCE_PX;

/// How far back along the closing line each finger comes down before it closes, in swept radii
/// (the tip's, or the pad's reach): 2, so the open jaws stand a whole pad clear of the contact.
/// Only the neighbours are checked over this travel.
pub const OPEN_JAW_TRAVEL: f64 = 2.0;

/// Where a path is cut into pieces for a box's verdict, as fractions of its length (`reach`).
const PATH_PIECES: [f64; 5] = [1.0 / 16.0, 1.0 / 8.0, 0.25, 0.5, 1.0];

/// Sides per chunk of [`Sides`]: consecutive sides of a polygon lie close together, so a chunk's
/// bounding circle is small and one distance test skips all of them.
const SIDES_PER_CHUNK: usize = 8;

/// The object the jaws close on: its sides (of a polygon in any orientation) and bounding
/// circle, and the sides of its neighbours in the scene, which the closing paths must clear as
/// well.
#[derive(Clone, Debug)]
pub struct Obstacle {
    own: Sides,
    neighbours: Sides,
    centre: Point2,
    radius_px: f64,
}

impl Obstacle {
    /// The polygon's sides are those between consecutive vertices, the last back to the first.
    /// An empty polygon blocks nothing.
    pub fn new(polygon: &[Point2]) -> Self {
        // The vertices' mean, not the bounding box's centre: the same circle however the object
        // is turned, so verdicts do not change under rigid motions.
        let centre = polygon.iter().fold(Vec2::default(), |s, &p| s + p) / polygon.len().max(1) as f64;
        let radius_px = polygon.iter().fold(0.0, |r: f64, p| r.max(p.distance(centre)));
        let mut own = Sides::default();
        own.add(polygon);
        Self {
            own,
            neighbours: Sides::default(),
            centre,
            radius_px,
        }
    }

    /// The same object with other objects beside it, whose sides block the open jaws where they
    /// come down and close (module doc, "Neighbours").
    pub fn with_neighbours<'p>(mut self, neighbours: impl IntoIterator<Item = &'p [Point2]>) -> Self {
        for polygon in neighbours {
            self.neighbours.add(polygon);
        }
        self
    }
}

/// Polygon sides in chunks of consecutive ones, each chunk with a bounding circle, so that the
/// sides near a path are found without testing every side.
#[derive(Clone, Debug, Default)]
struct Sides {
    sides: Vec<(Point2, Point2)>,
    /// Each polygon's sides: (first, one past the last).
    polygons: Vec<(usize, usize)>,
    /// (first side, one past the last, circle centre, circle radius px), within one polygon.
    chunks: Vec<(usize, usize, Point2, f64)>,
}

impl Sides {
    /// The closed polygon's sides, the last vertex back to the first; nothing for no vertex.
    fn add(&mut self, polygon: &[Point2]) {
        let n = polygon.len();
        let first = self.sides.len();
        self.sides
            .extend((0..n).map(|i| (polygon[i], polygon[(i + 1) % n])));
        if n > 0 {
            self.polygons.push((first, self.sides.len()));
        }
        for start in (first..self.sides.len()).step_by(SIDES_PER_CHUNK) {
            let end = (start + SIDES_PER_CHUNK).min(self.sides.len());
            let chunk = &self.sides[start..end];
            // Endpoints' bounding-box centre: every side lies within the radius of it (a side is
            // the convex hull of its endpoints).
            let (lo, hi) = chunk.iter().fold(
                (
                    Vec2::new(f64::INFINITY, f64::INFINITY),
                    Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
                ),
                |(lo, hi), &(a, b)| {
                    (
                        Vec2::new(lo.x.min(a.x).min(b.x), lo.y.min(a.y).min(b.y)),
                        Vec2::new(hi.x.max(a.x).max(b.x), hi.y.max(a.y).max(b.y)),
                    )
                },
            );
            let centre = (lo + hi) * 0.5;
            let radius = chunk.iter().fold(0.0, |r: f64, &(a, b)| {
                r.max(a.distance(centre)).max(b.distance(centre))
            });
            self.chunks.push((start, end, centre, radius));
        }
    }

    /// The sides of every chunk that may come within `within_px` of the segment [p0, p1] (a
    /// superset of the sides that do).
    fn near(&self, p0: Point2, p1: Point2, within_px: f64) -> impl Iterator<Item = (Point2, Point2)> + '_ {
        self.near_indices(p0, p1, within_px).map(|k| self.sides[k])
    }

    /// The indices of the sides `near` yields.
    fn near_indices(&self, p0: Point2, p1: Point2, within_px: f64) -> impl Iterator<Item = usize> + '_ {
        self.chunks
            .iter()
            .filter(move |&&(_, _, centre, radius)| distance_to_segment(centre, p0, p1) <= radius + within_px)
            .flat_map(|&(start, end, _, _)| start..end)
    }

    /// The first vertex `settles` decides, walking the polygon's boundary from side `k`'s start
    /// backwards (`forward` false) or from its end forwards, while `keeps` holds of each vertex:
    /// None when a vertex fails `keeps` first or the walk comes all the way round.
    fn walk(
        &self,
        k: usize,
        forward: bool,
        keeps: impl Fn(Point2) -> bool,
        settles: impl Fn(Point2) -> Option<bool>,
    ) -> Option<bool> {
        let &(first, end) = self
            .polygons
            .iter()
            .find(|&&(first, end)| (first..end).contains(&k))?;
        let n = end - first;
        let mut j = k;
        for _ in 0..n {
            let v = if forward { self.sides[j].1 } else { self.sides[j].0 };
            if !keeps(v) {
                return None;
            }
            if let Some(verdict) = settles(v) {
                return Some(verdict);
            }
            j = if forward {
                if j + 1 == end { first } else { j + 1 }
            } else if j == first {
                end - 1
            } else {
                j - 1
            };
        }
        None
    }
}

/// What the blocked proofs say of every placement of a box of placements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Reach {
    /// Every placement's closing paths cut the object.
    Blocked,
    /// Not proved; `pad_px` is how far a placement's path may stray from the reference path, the
    /// resolution of this verdict.
    Unsure { pad_px: f64 },
}

/// One finger's closing path at a box's centre, and how far the box's other paths may stray.
struct FingerPath<'r> {
    region: &'r RegionLine,
    /// The reference start: the tip's centre at its contact.
    q: Point2,
    /// The direction the tip comes from, towards q's far side.
    u: Vec2,
    half_width: f64,
    /// The own polygon is checked over [0, far] (S, module doc), the neighbours over [0, travel].
    far: f64,
    travel: f64,
}

/// One pair's closing check: the obstacle, the two regions and their difference, and the
/// fingertip's radius and pad reach, px. Built once per pair; every box and placement the search
/// tries is checked against it.
pub(super) struct Approach<'a> {
    pub obstacle: &'a Obstacle,
    pub regions: [&'a RegionLine; 2],
    pub difference: &'a Difference,
    pub finger_radius_px: f64,
    pub pad_reach_px: f64,
}

impl<'a> Approach<'a> {
    /// Both fingers' reference paths of the box `range`, the chord k of the widest turn of
    /// direction and the swept radius (module doc); None when the centre's contacts coincide.
    fn box_paths(&self, range: [[f64; 2]; 2]) -> Option<([FingerPath<'a>; 2], f64, f64)> {
        let centre = Vec2::new(
            0.5 * (range[0][0] + range[0][1]),
            0.5 * (range[1][0] + range[1][1]),
        );
        let direction = self.difference.at(centre).normalized()?;
        // The chord from the widest turn's cosine.
        let mut least_cos = 1.0f64;
        for beta_a in range[0] {
            for beta_b in range[1] {
                if let Some(d) = self.difference.at(Vec2::new(beta_a, beta_b)).normalized() {
                    least_cos = least_cos.min(direction.dot(d));
                }
            }
        }
        let chord = (2.0 * (1.0 - least_cos)).max(0.0).sqrt();
        let fr = self.finger_radius_px.max(0.0);
        // The swept disc about the tip's centre: the tip's, or the pad's reach across the line.
        let sweep_px = self.pad_reach_px.max(fr);
        let obstacle = self.obstacle;
        // Finger a moves along +d, so it comes from -d; finger b the other way.
        let finger = |i: usize, from: f64| {
            let region = self.regions[i];
            let half_width = 0.5 * (range[i][1] - range[i][0]);
            let q = region.at(0.5 * (range[i][0] + range[i][1])) - region.normal * fr;
            FingerPath {
                region,
                q,
                u: direction * from,
                half_width,
                far: q.distance(obstacle.centre) + half_width + obstacle.radius_px + sweep_px + 1.0,
                travel: OPEN_JAW_TRAVEL * sweep_px,
            }
        };
        Some(([finger(0, -1.0), finger(1, 1.0)], chord, sweep_px))
    }

    /// Whether both fingertip discs reach every placement of the box `range` (px along `a` and
    /// `b`) without cutting into the obstacle (module doc): each reference path clear by the
    /// swept radius plus the pad, on the whole path or else piece by piece with each piece's pad
    /// (the pad grows along the path, w / 2 + s k, so a side the path passes near the contact
    /// settles a box much larger than the pad at S would allow). The box's contact lines must lie
    /// in the pinch cone.
    pub(super) fn is_clear(&self, range: [[f64; 2]; 2]) -> bool {
        let Some((fingers, chord, sweep_px)) = self.box_paths(range) else {
            return false;
        };
        let obstacle = self.obstacle;
        fingers.iter().all(|f| {
            let pad = |s: f64| f.half_width + s * chord;
            let at = |s: f64| f.q + f.u * s;
            let clear = |from: f64, to: f64, own: f64, open: f64| {
                path_is_clear(
                    &obstacle.own,
                    f.region,
                    at(from * own),
                    at(to * own),
                    sweep_px + pad(to * own),
                ) && path_is_clear(
                    &obstacle.neighbours,
                    f.region,
                    at(from * open),
                    at(to * open),
                    sweep_px + pad(to * open),
                )
            };
            // With no turn (a single placement, or a box along one line) one piece is the whole.
            clear(0.0, 1.0, f.far, f.travel)
                || (chord > 0.0
                    && (0..PATH_PIECES.len()).all(|k| {
                        let from = if k == 0 { 0.0 } else { PATH_PIECES[k - 1] };
                        clear(from, PATH_PIECES[k], f.far, f.travel)
                    }))
        })
    }

    /// How far the closing paths of the single placement `p` (px along `a` and `b`) come inside
    /// the swept radius of the nearest side, px: zero when they are clear (`is_clear` on the
    /// point), more the deeper they cut. The refinement tries the least blocked cells first.
    pub(super) fn shortfall_px(&self, p: Vec2) -> f64 {
        let Some((fingers, _, sweep_px)) = self.box_paths([[p.x, p.x], [p.y, p.y]]) else {
            return f64::INFINITY;
        };
        let obstacle = self.obstacle;
        fingers
            .iter()
            .map(|f| {
                shortfalls(&obstacle.own, f.region, f.q, f.q + f.u * f.far, sweep_px)
                    .chain(shortfalls(
                        &obstacle.neighbours,
                        f.region,
                        f.q,
                        f.q + f.u * f.travel,
                        sweep_px,
                    ))
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }

    /// Whether `path_is_blocked` proves every placement of the box `range` blocked, for either
    /// finger (module doc). Whether the box is clear is not asked: the refinement tries a
    /// placement of every unproved cell exactly, which a clear cell's would pass.
    pub(super) fn reach(&self, range: [[f64; 2]; 2]) -> Reach {
        let Some((fingers, chord, sweep_px)) = self.box_paths(range) else {
            return Reach::Unsure {
                pad_px: f64::INFINITY,
            };
        };
        let obstacle = self.obstacle;
        let blocked = fingers.iter().any(|f| {
            let pads = [f.half_width, chord];
            // Every placement's own S is at least far - w (its start is within w / 2 of q).
            let shortest = f.far - 2.0 * f.half_width;
            path_is_blocked(&obstacle.own, f.region, f.q, f.u, f.far, shortest, sweep_px, pads)
                || path_is_blocked(
                    &obstacle.neighbours,
                    f.region,
                    f.q,
                    f.u,
                    f.travel,
                    f.travel,
                    sweep_px,
                    pads,
                )
        });
        if blocked {
            Reach::Blocked
        } else {
            Reach::Unsure {
                pad_px: fingers
                    .iter()
                    .map(|f| f.half_width + f.far * chord)
                    .fold(0.0, f64::max),
            }
        }
    }
}

/// Whether every placement of the box is blocked, on the reference path q + s u, s in
/// [0, length], with pad(s) = w / 2 + s k (`pad` = [w / 2, k], k the chord of the widest turn of
/// direction, module doc) and every placement's own path at least `shortest` long. Three proofs,
/// per side outside `region`'s inner half-plane:
///
/// - **Near**: the side comes within sweep - pad(s) of the reference point at s, tried at the
///   points of its closest approach the segment distance looks at (a crossing, or an endpoint and
///   its projection), each a true pair (s, distance).
/// - **Across**: a chain of consecutive sides through one the reference path crosses has its
///   two end vertices on opposite sides of the reference line, each farther from it than
///   k |e - q| + w / 2, and all its vertices e more than w / 2 ahead of q along u and within
///   shortest - w / 2 of q (with k < sqrt 2): every placement's line (its start within w / 2 of
///   q, its direction within the chord k of u) then separates the chain's ends too, so it
///   crosses one of the chain's sides; the crossing lies beyond the line across the path w / 2
///   ahead of q, which every start is behind and every direction heads across (u . u' > 0), so
///   it is ahead of the start, and no farther from it than a vertex, on the path. This settles
///   boxes whose pad is far wider than the swept disc, where paths cross a long side or a spike
///   (its two sides) on either side of its tip.
/// - **Ahead**: a side the reference path crosses has its ends on opposite sides of the
///   reference line by that slack, q lies farther than w / 2 in front of the side's line, u
///   heads towards it by more than k (its component along the side's normal), and both ends are
///   within shortest - w / 2 of q: every placement's line then crosses the side, from a start in
///   front of its line and heading towards it, so ahead of the start, and no farther than the
///   farther end, on the path. This settles the side beside a notch, whose end at the notch's
///   bottom lies behind the paths' starts.
///
/// A "blocked" is never wrong; a missed witness only makes a cell be split once more.
#[allow(clippy::too_many_arguments)]
fn path_is_blocked(
    sides: &Sides,
    region: &RegionLine,
    q: Point2,
    u: Vec2,
    length: f64,
    shortest: f64,
    sweep_px: f64,
    pad: [f64; 2],
) -> bool {
    let [half_width, chord] = pad;
    let reach_at = |s: f64| sweep_px - half_width - s * chord - TOUCH_TOLERANCE_PX;
    let near_can_block = reach_at(0.0) > 0.0;
    let end = q + u * length;
    let inner = |p: Point2| (p - region.start).dot(region.normal) >= -TOUCH_TOLERANCE_PX;
    let slack = |e: Point2| chord * e.distance(q) + half_width;
    // A vertex beyond the line across the path w / 2 ahead of q (every start is behind it, and
    // with k < sqrt 2 every direction heads across it), and near enough for every path to reach.
    let within = |e: Point2| {
        chord < std::f64::consts::SQRT_2
            && (e - q).dot(u) > half_width
            && e.distance(q) + half_width <= shortest
    };
    // Which side of every placement's line a vertex is on, if the slack settles it.
    let side_of = |e: Point2| {
        let c = u.cross(e - q);
        (c.abs() > slack(e)).then_some(c > 0.0)
    };
    let misses = |(s0, s1): (Point2, Point2), (lo, hi): (Vec2, Vec2)| {
        s0.x.max(s1.x) < lo.x || s0.x.min(s1.x) > hi.x || s0.y.max(s1.y) < lo.y || s0.y.min(s1.y) > hi.y
    };
    let bounds = |a: Point2, b: Point2, grow: f64| {
        (
            Vec2::new(a.x.min(b.x) - grow, a.y.min(b.y) - grow),
            Vec2::new(a.x.max(b.x) + grow, a.y.max(b.y) + grow),
        )
    };
    // Sides the reference path crosses: a crossing near enough the contact is a "near" witness
    // at distance 0, each may be "ahead", and each starts the chains of "across".
    let path_box = bounds(q, end, 0.0);
    let crossed = sides.near_indices(q, end, 0.0).any(|k| {
        let (s0, s1) = sides.sides[k];
        if misses((s0, s1), path_box) || (inner(s0) && inner(s1)) {
            return false;
        }
        let (c0, c1) = (u.cross(s0 - q), u.cross(s1 - q));
        if c0 * c1 >= 0.0 {
            return false;
        }
        let s = (s0 + (s1 - s0) * (c0 / (c0 - c1)) - q).dot(u);
        if !(0.0..=length).contains(&s) {
            return false;
        }
        if reach_at(s) > 0.0 {
            return true;
        }
        // "Ahead": the side's ends split every placement's line, and every placement starts in
        // front of the side's line and heads towards it, close enough to reach it.
        if let (Some(a), Some(b)) = (side_of(s0), side_of(s1)) {
            let v = s1 - s0;
            let n = Vec2::new(-v.y, v.x) / v.norm();
            let (front, towards) = (n.dot(q - s0), n.dot(u));
            if a != b
                && front.abs() > half_width
                && towards.abs() > chord
                && front * towards < 0.0
                && s0.distance(q).max(s1.distance(q)) + half_width <= shortest
            {
                return true;
            }
        }
        let behind = || sides.walk(k, false, within, side_of);
        let ahead = || sides.walk(k, true, within, side_of);
        behind().is_some_and(|b| ahead().is_some_and(|a| a != b))
    });
    if crossed || !near_can_block {
        return crossed;
    }
    // "Near" can only hold where reach_at(s) > 0: on the path's first stretch, up to `reach`.
    let reach = if chord > 0.0 {
        (reach_at(0.0) / chord).min(length)
    } else {
        length
    };
    let near_end = q + u * reach;
    let near_box = bounds(q, near_end, reach_at(0.0));
    let along = |p: Point2| (p - q).dot(u).clamp(0.0, reach);
    sides.near(q, near_end, reach_at(0.0)).any(|(s0, s1)| {
        if misses((s0, s1), near_box) || (inner(s0) && inner(s1)) {
            return false;
        }
        let witnesses = [
            (along(s0), s0.distance(q + u * along(s0))),
            (along(s1), s1.distance(q + u * along(s1))),
            (0.0, distance_to_segment(q, s0, s1)),
            (reach, distance_to_segment(near_end, s0, s1)),
        ];
        witnesses.iter().any(|&(s, d)| d < reach_at(s))
    })
}

/// No side outside `region`'s inner half-plane comes within `clearance` of the segment [q, far].
fn path_is_clear(sides: &Sides, region: &RegionLine, q: Point2, far: Point2, clearance: f64) -> bool {
    shortfalls(sides, region, q, far, clearance).all(|short| short <= 0.0)
}

/// How far each side that may matter comes inside `clearance` of the segment [q, far], px
/// (positive: the side is too close; zero or less: it is not): every side outside `region`'s
/// inner half-plane that is too close is among them.
fn shortfalls<'s>(
    sides: &'s Sides,
    region: &'s RegionLine,
    q: Point2,
    far: Point2,
    clearance: f64,
) -> impl Iterator<Item = f64> + 's {
    let needed = clearance - TOUCH_TOLERANCE_PX;
    let (lo, hi) = (
        Vec2::new(q.x.min(far.x) - needed, q.y.min(far.y) - needed),
        Vec2::new(q.x.max(far.x) + needed, q.y.max(far.y) + needed),
    );
    let inner = move |p: Point2| (p - region.start).dot(region.normal) >= -TOUCH_TOLERANCE_PX;
    sides.near(q, far, needed.max(0.0)).map(move |(s0, s1)| {
        let outside_box =
            s0.x.max(s1.x) < lo.x || s0.x.min(s1.x) > hi.x || s0.y.max(s1.y) < lo.y || s0.y.min(s1.y) > hi.y;
        if outside_box || (inner(s0) && inner(s1)) {
            return 0.0;
        }
        needed - segment_distance(q, far, s0, s1)
    })
}

/// Distance between the closed segments [p0, p1] and [q0, q1].
fn segment_distance(p0: Point2, p1: Point2, q0: Point2, q1: Point2) -> f64 {
    let (u, v) = (p1 - p0, q1 - q0);
    let crossing = u.cross(q0 - p0) * u.cross(q1 - p0) < 0.0 && v.cross(p0 - q0) * v.cross(p1 - q0) < 0.0;
    if crossing {
        return 0.0;
    }
    distance_to_segment(p0, q0, q1)
        .min(distance_to_segment(p1, q0, q1))
        .min(distance_to_segment(q0, p0, p1))
        .min(distance_to_segment(q1, p0, p1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `path_is_blocked` on `polygon` for the path going up from q = (0, 0), 100 px long, with
    /// starts `half_width` px either way along the region line just below q, no turn, and a
    /// swept radius of 0.2 px (so that no "near" proof holds: only the crossings decide).
    fn blocked_upwards(polygon: &[Point2], half_width: f64) -> bool {
        let mut sides = Sides::default();
        sides.add(polygon);
        let region = RegionLine {
            start: Point2::new(-50.0, -1.0),
            tangent: Vec2::new(1.0, 0.0),
            length_px: 100.0,
            normal: Vec2::new(0.0, -1.0),
        };
        let (q, u) = (Point2::new(0.0, 0.0), Vec2::new(0.0, 1.0));
        path_is_blocked(&sides, &region, q, u, 100.0, 100.0, 0.2, [half_width, 0.0])
    }

    #[test]
    fn a_side_the_path_crosses_blocks_the_box_only_if_every_start_is_in_front_of_it() {
        // One long side crosses the path at s = 1 px, at 45 degrees, its ends 60 px either side.
        // A start 10 px to the left, (-10, 0), lies beyond the side's line and its path up never
        // meets the side, so a box that wide is not blocked; one 0.3 px wide is (every start in
        // front of the side, heading towards it).
        let side = [Point2::new(-60.0, -59.0), Point2::new(60.0, 61.0)];
        assert!(blocked_upwards(&side, 0.3));
        assert!(!blocked_upwards(&side, 10.0));
    }

    #[test]
    fn a_chain_across_the_path_blocks_the_box_only_if_it_lies_ahead_of_every_start() {
        // The path crosses the side (-8, -5) -> (30, 20) at s = 0.26 px; the chain (-30, 20),
        // (-8, -5), (30, 20) has its ends 30 px either side. With starts 10 px either way, the
        // start (-9, 0) lies above the chain's lower vertex and its path up meets nothing: the
        // chain's vertex behind the starts settles nothing. The rest of the polygon lies below,
        // behind every start.
        let p = Point2::new;
        let polygon = [
            p(-30.0, 20.0),
            p(-8.0, -5.0),
            p(30.0, 20.0),
            p(30.0, -50.0),
            p(-30.0, -50.0),
        ];
        assert!(!blocked_upwards(&polygon, 10.0));
        // Starts within 0.1 px all lie in front of the crossed side, 0.22 px from its line.
        assert!(blocked_upwards(&polygon, 0.1));
    }

    #[test]
    fn segment_distance_is_zero_for_crossing_segments_and_the_gap_otherwise() {
        let p = Point2::new;
        assert_eq!(
            segment_distance(p(0.0, 0.0), p(2.0, 2.0), p(0.0, 2.0), p(2.0, 0.0)),
            0.0
        );
        assert_eq!(
            segment_distance(p(0.0, 0.0), p(2.0, 0.0), p(1.0, 3.0), p(1.0, 1.0)),
            1.0
        );
        assert_eq!(
            segment_distance(p(0.0, 0.0), p(2.0, 0.0), p(3.0, 0.0), p(5.0, 0.0)),
            1.0
        );
    }
}
