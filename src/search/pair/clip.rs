//! The placements of a pair whose contact line lies in a cone, as a convex polygon in the plane of
//! positions (beta_a, beta_b), and the range of contact distances |c_b - c_a| over it.
//!
//! d(beta) = c_b(beta_b) - c_a(beta_a) = D0 + beta_b t_b - beta_a t_a is affine, so each half-plane
//! h . d > 0 of the cone is a half-plane of positions, and the admissible placements are the box
//! [0, l_a] x [0, l_b] clipped by two lines (Sutherland-Hodgman, at most 6 vertices). Its image
//! under d is the part of the parallelogram of differences (the Minkowski difference of the two
//! regions) inside the cone.
//!
//! |d| is convex, so over the convex polygon it takes every value between its minimum and its
//! maximum (the polygon is connected). The maximum is at a vertex. The minimum is on the boundary:
//! an interior minimiser would be a critical point of |d|^2, where d = 0 (the cone's apex, which
//! lies on both clipping lines, so on the boundary) or, with parallel tangents, a whole line of
//! minimisers, which also meets the boundary. So the minimum is the least distance from the origin
//! to the images of the polygon's edges, which are segments.

use super::super::RegionLine;
use crate::geometry::{Point2, Vec2, distance_to_segment};

const MAX_VERTICES: usize = 8;

/// A convex polygon of placements (beta_a, beta_b), px, stored as points (x = beta_a, y = beta_b).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Placements {
    vertices: [Vec2; MAX_VERTICES],
    count: usize,
}

/// The affine map of a pair of regions: positions to contact-line vectors d, px.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Difference {
    /// D0 = u_b0 - u_a0.
    pub origin: Vec2,
    /// d(beta) = origin + beta_b t_b - beta_a t_a.
    pub t_a: Vec2,
    pub t_b: Vec2,
}

impl Difference {
    pub fn new(a: &RegionLine, b: &RegionLine) -> Self {
        Self {
            origin: b.start - a.start,
            t_a: a.tangent,
            t_b: b.tangent,
        }
    }

    pub fn at(&self, beta: Vec2) -> Vec2 {
        self.origin + self.t_b * beta.y - self.t_a * beta.x
    }

    /// h . d(beta) = constant + slope . beta (slope.x for beta_a, slope.y for beta_b).
    pub fn along(&self, h: Vec2) -> (f64, Vec2) {
        (h.dot(self.origin), Vec2::new(-h.dot(self.t_a), h.dot(self.t_b)))
    }
}

impl Placements {
    /// The box [lo.x, hi.x] x [lo.y, hi.y].
    pub fn rectangle(lo: Vec2, hi: Vec2) -> Self {
        let mut vertices = [Vec2::default(); MAX_VERTICES];
        vertices[..4].copy_from_slice(&[lo, Vec2::new(hi.x, lo.y), hi, Vec2::new(lo.x, hi.y)]);
        Self { vertices, count: 4 }
    }

    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices[..self.count]
    }

    /// The part where constant + slope . beta >= 0.
    pub fn clipped(&self, constant: f64, slope: Vec2) -> Self {
        let value = |p: Vec2| constant + slope.dot(p);
        let mut out = Self {
            vertices: [Vec2::default(); MAX_VERTICES],
            count: 0,
        };
        let mut push = |p: Vec2| {
            if out.count < MAX_VERTICES {
                out.vertices[out.count] = p;
                out.count += 1;
            }
        };
        let v = self.vertices();
        for (i, &p) in v.iter().enumerate() {
            let q = v[(i + 1) % v.len()];
            let (fp, fq) = (value(p), value(q));
            if fp >= 0.0 {
                push(p);
            }
            if (fp >= 0.0) != (fq >= 0.0) {
                let s = fp / (fp - fq);
                push(p + (q - p) * s);
            }
        }
        out
    }

    /// The placements whose contact line lies in the closed cone {h . d >= 0 for both h}.
    pub fn in_cone(self, difference: &Difference, half_planes: &[Vec2; 2]) -> Self {
        half_planes.iter().fold(self, |poly, &h| {
            let (constant, slope) = difference.along(h);
            poly.clipped(constant, slope)
        })
    }

    /// The least and the largest |d| over the polygon, with a placement where each is reached, or
    /// None for an empty polygon (module doc).
    pub fn distance_range(&self, difference: &Difference) -> Option<DistanceRange> {
        let v = self.vertices();
        let first = *v.first()?;
        let mut range = DistanceRange {
            least_px: f64::INFINITY,
            least_at: first,
            largest_px: f64::NEG_INFINITY,
            largest_at: first,
        };
        for (i, &p) in v.iter().enumerate() {
            let q = v[(i + 1) % v.len()];
            let length = difference.at(p).norm();
            if length > range.largest_px {
                range.largest_px = length;
                range.largest_at = p;
            }
            let (dp, dq) = (difference.at(p), difference.at(q));
            let least = distance_to_segment(Point2::default(), dp, dq);
            if least < range.least_px {
                range.least_px = least;
                // Where on the edge: the same projection as distance_to_segment.
                let e = dq - dp;
                let s = if e.norm_sq() > 0.0 {
                    (-dp.dot(e) / e.norm_sq()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                range.least_at = p + (q - p) * s;
            }
        }
        Some(range)
    }
}

/// The range of |d| over a polygon of placements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct DistanceRange {
    pub least_px: f64,
    pub least_at: Vec2,
    pub largest_px: f64,
    pub largest_at: Vec2,
}

impl DistanceRange {
    /// A placement with |d| in [lo, hi], if the range reaches that band: on the segment from
    /// `least_at` to `largest_at` (inside the polygon, which is convex) |d| is convex with its
    /// minimum at the start, so nondecreasing, and the middle of the reachable band is where
    /// |d0 + s e| = target, d0 + s e being d along the segment (d is affine in the placement): the
    /// larger root of |e|^2 s^2 + 2 (d0 . e) s + |d0|^2 - target^2 = 0. Bisection on s stands in
    /// when rounding puts the root's placement outside the band.
    pub fn placement_between(&self, difference: &Difference, lo_px: f64, hi_px: f64) -> Option<Vec2> {
        let (lo, hi) = (lo_px.max(self.least_px), hi_px.min(self.largest_px));
        if lo > hi {
            return None;
        }
        let target = 0.5 * (lo + hi);
        let at = |s: f64| self.least_at + (self.largest_at - self.least_at) * s;
        let in_band = |p: Vec2| (lo_px..=hi_px).contains(&difference.at(p).norm());
        let d0 = difference.at(self.least_at);
        let e = difference.at(self.largest_at) - d0;
        let (a, b, c) = (e.norm_sq(), d0.dot(e), d0.norm_sq() - target * target);
        let root = if a > 0.0 {
            (-b + (b * b - a * c).max(0.0).sqrt()) / a
        } else {
            0.0
        };
        let p = at(root.clamp(0.0, 1.0));
        if in_band(p) {
            return Some(p);
        }
        let (mut below, mut above) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (below + above);
            if difference.at(at(mid)).norm() < target {
                below = mid;
            } else {
                above = mid;
            }
        }
        // Either end of the final bracket is within the band unless rounding spoils it.
        [at(above), at(below)].into_iter().find(|&p| in_band(p))
    }
}
