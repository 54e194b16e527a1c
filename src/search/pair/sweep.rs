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
//! **Pads.** A jaw's pad reaching `jaw_depth_px` past its contact across the closing line (wider
//! than the tip) sweeps within that distance of the centre's path: the path is checked with that
//! clearance instead of fr (a disc of the pad's reach about the centre holds the pad), so a pad
//! wider than its face meets the sides beside it in a concave corner, while at a convex corner the
//! next side turns into the region's inner half-plane and is skipped.

use super::super::RegionLine;
use super::clip::Difference;
use crate::geometry::{Point2, Vec2, distance_to_segment};
use crate::regions::TOUCH_TOLERANCE_PX;

/// The object the jaws close on: its polygon (any orientation) and bounding circle.
#[derive(Clone, Copy, Debug)]
pub struct Obstacle<'a> {
    pub polygon: &'a [Point2],
    centre: Point2,
    radius_px: f64,
}

impl<'a> Obstacle<'a> {
    /// The polygon's sides are those between consecutive vertices, the last back to the first.
    /// An empty polygon blocks nothing.
    pub fn new(polygon: &'a [Point2]) -> Self {
        let (mut lo, mut hi) = (
            Vec2::new(f64::INFINITY, f64::INFINITY),
            Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for p in polygon {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let centre = if polygon.is_empty() {
            Vec2::default()
        } else {
            (lo + hi) * 0.5
        };
        let radius_px = polygon.iter().fold(0.0, |r: f64, p| r.max(p.distance(centre)));
        Self {
            polygon,
            centre,
            radius_px,
        }
    }

    fn sides(&self) -> impl Iterator<Item = (Point2, Point2)> + '_ {
        let n = self.polygon.len();
        (0..n).map(move |i| (self.polygon[i], self.polygon[(i + 1) % n]))
    }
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
    let centre = Vec2::new(
        0.5 * (range[0][0] + range[0][1]),
        0.5 * (range[1][0] + range[1][1]),
    );
    let Some(direction) = difference.at(centre).normalized() else {
        return false;
    };
    let mut theta = 0.0f64;
    for beta_a in range[0] {
        for beta_b in range[1] {
            let d = difference.at(Vec2::new(beta_a, beta_b));
            theta = theta.max(direction.cross(d).atan2(direction.dot(d)).abs());
        }
    }
    let fr = finger_radius_px.max(0.0);
    // The swept disc about the tip's centre: the tip's, or the pad's reach across the line.
    let sweep_px = pad_reach_px.max(fr);
    // Finger a moves along +d, so it comes from -d; finger b the other way.
    [(0, -1.0), (1, 1.0)].into_iter().all(|(i, from)| {
        let region = regions[i];
        let half_width = 0.5 * (range[i][1] - range[i][0]);
        let q = region.at(0.5 * (range[i][0] + range[i][1])) - region.normal * fr;
        let far = q.distance(obstacle.centre) + half_width + obstacle.radius_px + sweep_px + 1.0;
        let pad = half_width + far * theta;
        path_is_clear(obstacle, region, q, q + direction * (from * far), sweep_px + pad)
    })
}

/// No side outside `region`'s inner half-plane comes within `clearance` of the segment [q, far].
fn path_is_clear(obstacle: &Obstacle, region: &RegionLine, q: Point2, far: Point2, clearance: f64) -> bool {
    let needed = clearance - TOUCH_TOLERANCE_PX;
    let (lo, hi) = (
        Vec2::new(q.x.min(far.x) - needed, q.y.min(far.y) - needed),
        Vec2::new(q.x.max(far.x) + needed, q.y.max(far.y) + needed),
    );
    let inner = |p: Point2| (p - region.start).dot(region.normal) >= -TOUCH_TOLERANCE_PX;
    obstacle.sides().all(|(s0, s1)| {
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
