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
//! extreme directions are at corners). Beyond
//! S = |q_ref - o| + w / 2 + R + fr + 1 (o, R the polygon's bounding circle) every path is
//! outside that circle for good, so up to S each actual centre is within pad = w / 2 + S theta of
//! the reference centre at the same s (a chord is shorter than its arc), and a reference path with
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

/// The object the jaws close on: its polygon (any orientation) and bounding circle, and the
/// polygons of its neighbours in the scene, which the closing paths must clear as well.
#[derive(Clone, Debug)]
pub struct Obstacle<'a> {
    pub polygon: &'a [Point2],
    neighbours: Vec<&'a [Point2]>,
    centre: Point2,
    radius_px: f64,
}

impl<'a> Obstacle<'a> {
    /// The polygon's sides are those between consecutive vertices, the last back to the first.
    /// An empty polygon blocks nothing.
    pub fn new(polygon: &'a [Point2]) -> Self {
        // The vertices' mean, not the bounding box's centre: the same circle however the object
        // is turned, so verdicts do not change under rigid motions.
        let centre = polygon.iter().fold(Vec2::default(), |s, &p| s + p) / polygon.len().max(1) as f64;
        let radius_px = polygon.iter().fold(0.0, |r: f64, p| r.max(p.distance(centre)));
        Self {
            polygon,
            neighbours: Vec::new(),
            centre,
            radius_px,
        }
    }

    /// The same object with other objects beside it, whose sides block the open jaws where they
    /// come down and close (module doc, "Neighbours").
    pub fn with_neighbours(mut self, neighbours: impl IntoIterator<Item = &'a [Point2]>) -> Self {
        self.neighbours
            .extend(neighbours.into_iter().filter(|p| !p.is_empty()));
        self
    }

    fn own_sides(&self) -> impl Iterator<Item = (Point2, Point2)> + '_ {
        sides_of(self.polygon)
    }

    fn neighbour_sides(&self) -> impl Iterator<Item = (Point2, Point2)> + '_ {
        self.neighbours.iter().flat_map(|p| sides_of(p))
    }
}

fn sides_of(polygon: &[Point2]) -> impl Iterator<Item = (Point2, Point2)> + '_ {
    let n = polygon.len();
    (0..n).map(move |i| (polygon[i], polygon[(i + 1) % n]))
}

/// What the sweep says of every placement of a box of placements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Reach {
    /// Every placement's closing paths are clear.
    Clear,
    /// Every placement's closing paths cut the object.
    Blocked,
    /// Neither holds for the whole box; `pad_px` is how far a placement's path may stray from the
    /// reference path, the resolution of this verdict.
    Unsure { pad_px: f64 },
}

/// Whether both fingertip discs reach every placement of the box `range` (px along `a` and `b`)
/// without cutting into `obstacle` (module doc). The box's contact lines must lie in the pinch cone.
pub(super) fn approach_is_clear(
    obstacle: &Obstacle,
    regions: [&RegionLine; 2],
    difference: &Difference,
    range: [[f64; 2]; 2],
    finger_radius_px: f64,
    pad_reach_px: f64,
) -> bool {
    reach(
        obstacle,
        regions,
        difference,
        range,
        finger_radius_px,
        pad_reach_px,
        true,
    ) == Reach::Clear
}

/// The sweep's verdict on a whole box (module doc): the reference path at the box's centre
/// clear by the swept radius plus the pad clears every placement (checked on the whole path, then,
/// if `piecewise`, piece by piece with each piece's pad); `path_is_blocked` proves every
/// placement blocked.
pub(super) fn reach(
    obstacle: &Obstacle,
    regions: [&RegionLine; 2],
    difference: &Difference,
    range: [[f64; 2]; 2],
    finger_radius_px: f64,
    pad_reach_px: f64,
    piecewise: bool,
) -> Reach {
    let centre = Vec2::new(
        0.5 * (range[0][0] + range[0][1]),
        0.5 * (range[1][0] + range[1][1]),
    );
    let mut theta = 0.0f64;
    let Some(direction) = difference.at(centre).normalized() else {
        return Reach::Unsure {
            pad_px: f64::INFINITY,
        };
    };
    for beta_a in range[0] {
        for beta_b in range[1] {
            let d = difference.at(Vec2::new(beta_a, beta_b));
            theta = theta.max(direction.cross(d).atan2(direction.dot(d)).abs());
        }
    }
    let fr = finger_radius_px.max(0.0);
    // The swept disc about the tip's centre: the tip's, or the pad's reach across the line.
    let sweep_px = pad_reach_px.max(fr);
    let (mut clear, mut largest_pad) = (true, 0.0f64);
    // Finger a moves along +d, so it comes from -d; finger b the other way.
    for (i, from) in [(0, -1.0), (1, 1.0)] {
        let region = regions[i];
        let half_width = 0.5 * (range[i][1] - range[i][0]);
        let q = region.at(0.5 * (range[i][0] + range[i][1])) - region.normal * fr;
        let far = q.distance(obstacle.centre) + half_width + obstacle.radius_px + sweep_px + 1.0;
        let travel = OPEN_JAW_TRAVEL * sweep_px;
        // The pad grows along the path (w / 2 + s theta), so the path is checked in pieces, each
        // with the pad at its far end: a side the path meets near the contact settles a box
        // much larger than the pad at S would allow.
        let pieces = if theta > 0.0 { PATH_PIECES.len() } else { 1 };
        let at = |s: f64| q + direction * (from * s);
        let pad = |s: f64| half_width + s * theta;
        let piece = |k: usize, length: f64| {
            let to = length * PATH_PIECES[PATH_PIECES.len() - pieces + k];
            let from_s = if k == 0 {
                0.0
            } else {
                length * PATH_PIECES[PATH_PIECES.len() - pieces + k - 1]
            };
            (at(from_s), at(to), pad(to))
        };
        let (own_to, open_to) = (at(far), at(travel));
        let whole_is_clear = path_is_clear(obstacle.own_sides(), region, q, own_to, sweep_px + pad(far))
            && path_is_clear(
                obstacle.neighbour_sides(),
                region,
                q,
                open_to,
                sweep_px + pad(travel),
            );
        largest_pad = largest_pad.max(pad(far));
        if whole_is_clear {
            continue;
        }
        let (u, pads) = (direction * from, [half_width, theta]);
        // Every placement's own S is at least far - w (its start is within w / 2 of q).
        let shortest = far - 2.0 * half_width;
        if path_is_blocked(obstacle.own_sides(), region, q, u, far, shortest, sweep_px, pads)
            || path_is_blocked(
                obstacle.neighbour_sides(),
                region,
                q,
                u,
                travel,
                travel,
                sweep_px,
                pads,
            )
        {
            return Reach::Blocked;
        }
        if !piecewise {
            clear = false;
            continue;
        }
        for k in 0..pieces {
            let (own_from, own_to, own_pad) = piece(k, far);
            let (open_from, open_to, open_pad) = piece(k, travel);
            clear = clear
                && path_is_clear(obstacle.own_sides(), region, own_from, own_to, sweep_px + own_pad)
                && path_is_clear(
                    obstacle.neighbour_sides(),
                    region,
                    open_from,
                    open_to,
                    sweep_px + open_pad,
                );
        }
    }
    if clear {
        Reach::Clear
    } else {
        Reach::Unsure { pad_px: largest_pad }
    }
}

/// Whether every placement of the box is blocked, on the reference path q + s u, s in
/// [0, length], with pad(s) = w / 2 + s theta (`pad` = [w / 2, theta]) and every placement's own
/// path at least `shortest` long. Two proofs, per side outside `region`'s inner half-plane:
///
/// - **Near**: the side comes within sweep - pad(s) of the reference point at s, tried at the
///   points of its closest approach the segment distance looks at (a crossing, or an endpoint and
///   its projection), each a true pair (s, distance).
/// - **Across**: the side's endpoints e lie on opposite sides of the reference line, each farther
///   from it than theta |e - q| + w / 2, and their positions along it are within [0, shortest]
///   by that same slack: every placement's line (its start within w / 2 of q, its direction
///   within theta of u) then separates them too, so its path crosses the side. This settles
///   boxes whose pad is far wider than the swept disc, where a path crosses a long side.
///
/// A "blocked" is never wrong; a missed witness only makes a cell be split once more.
#[allow(clippy::too_many_arguments)]
fn path_is_blocked(
    mut sides: impl Iterator<Item = (Point2, Point2)>,
    region: &RegionLine,
    q: Point2,
    u: Vec2,
    length: f64,
    shortest: f64,
    sweep_px: f64,
    pad: [f64; 2],
) -> bool {
    let [half_width, theta] = pad;
    let reach_at = |s: f64| sweep_px - half_width - s * theta - TOUCH_TOLERANCE_PX;
    let near_can_block = reach_at(0.0) > 0.0;
    let end = q + u * length;
    let inner = |p: Point2| (p - region.start).dot(region.normal) >= -TOUCH_TOLERANCE_PX;
    let along = |p: Point2| (p - q).dot(u).clamp(0.0, length);
    let slack = |e: Point2| theta * e.distance(q) + half_width;
    let within = |e: Point2| {
        let s = (e - q).dot(u);
        s - slack(e) >= 0.0 && s + slack(e) <= shortest
    };
    // Either proof needs the side within reach_at(0) of the path, or crossing it: within the
    // path's bounding box grown by that.
    let grow = reach_at(0.0).max(0.0);
    let (lo, hi) = (
        Vec2::new(q.x.min(end.x) - grow, q.y.min(end.y) - grow),
        Vec2::new(q.x.max(end.x) + grow, q.y.max(end.y) + grow),
    );
    sides.any(|(s0, s1)| {
        let outside_box =
            s0.x.max(s1.x) < lo.x || s0.x.min(s1.x) > hi.x || s0.y.max(s1.y) < lo.y || s0.y.min(s1.y) > hi.y;
        if outside_box || (inner(s0) && inner(s1)) {
            return false;
        }
        let v = s1 - s0;
        let (c0, c1) = (u.cross(s0 - q), u.cross(s1 - q));
        if c0 * c1 < 0.0 {
            if c0.abs() > slack(s0) && c1.abs() > slack(s1) && within(s0) && within(s1) {
                return true;
            }
            // The side's line crosses the path's line at s; on the path if s is in [0, length].
            let s = (s0 + v * (c0 / (c0 - c1)) - q).dot(u);
            if near_can_block && (0.0..=length).contains(&s) && reach_at(s) > 0.0 {
                return true;
            }
        }
        if !near_can_block {
            return false;
        }
        let witnesses = [
            (along(s0), s0.distance(q + u * along(s0))),
            (along(s1), s1.distance(q + u * along(s1))),
            (0.0, distance_to_segment(q, s0, s1)),
            (length, distance_to_segment(end, s0, s1)),
        ];
        witnesses.iter().any(|&(s, d)| d < reach_at(s))
    })
}

/// No side outside `region`'s inner half-plane comes within `clearance` of the segment [q, far].
fn path_is_clear(
    mut sides: impl Iterator<Item = (Point2, Point2)>,
    region: &RegionLine,
    q: Point2,
    far: Point2,
    clearance: f64,
) -> bool {
    let needed = clearance - TOUCH_TOLERANCE_PX;
    let (lo, hi) = (
        Vec2::new(q.x.min(far.x) - needed, q.y.min(far.y) - needed),
        Vec2::new(q.x.max(far.x) + needed, q.y.max(far.y) + needed),
    );
    let inner = |p: Point2| (p - region.start).dot(region.normal) >= -TOUCH_TOLERANCE_PX;
    sides.all(|(s0, s1)| {
        let outside_box =
            s0.x.max(s1.x) < lo.x || s0.x.min(s1.x) > hi.x || s0.y.max(s1.y) < lo.y || s0.y.min(s1.y) > hi.y;
        outside_box || (inner(s0) && inner(s1)) || segment_distance(q, far, s0, s1) >= needed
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
