//! The pairwise limits of step 3: two fingers closer than 2 fr (a separating direction) and a hand
//! span limit (an inscribed polygon), as linear rows of the box LP at the corners of each limited
//! pair; both are sound, neither can admit a placement that breaks them.

use super::{PAIRS, RegionLine, SearchSettings};
use crate::geometry::{Point2, Vec2};
use crate::lp::Lp;

/// Sides of the polygon inscribed in the hand-span circle (the span limit is applied to it).
const SPAN_POLYGON_SIDES: usize = 8;

/// Pairwise limits on finger placements that the box LP applies at the box corners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PairLimits {
    /// For pairs (0, 1), (1, 2), (2, 0) that can come closer than 2 fr: a unit direction m with
    /// m.(c_i - c_j) >= 2 fr required (a half-plane inside |c_i - c_j| >= 2 fr).
    pub close: [Option<Vec2>; 3],
    /// For pairs that can be farther apart than the span: the span, px.
    pub span_px: [Option<f64>; 3],
}

impl PairLimits {
    pub(super) fn none() -> Self {
        Self {
            close: [None; 3],
            span_px: [None; 3],
        }
    }

    pub(super) fn new(regions: &[RegionLine; 3], settings: &SearchSettings) -> Self {
        let mut limits = Self::none();
        let cos = (std::f64::consts::PI / SPAN_POLYGON_SIDES as f64).cos();
        for (k, &(i, j)) in PAIRS.iter().enumerate() {
            let (a, b) = (&regions[i], &regions[j]);
            let (pa, pb) = closest_points(a, b);
            if pa.distance(pb) < 2.0 * settings.finger_radius_px {
                // Push the fingers apart along the line between the regions' nearest points; where
                // the regions meet, along the sum of their normals turned away from each other.
                let m = (pa - pb)
                    .normalized()
                    .unwrap_or_else(|| (b.normal - a.normal).normalized().unwrap_or(a.normal));
                limits.close[k] = Some(m);
            }
            if let Some(span) = settings.max_hand_span_px {
                let far = [a.start, a.at(a.length_px)]
                    .iter()
                    .flat_map(|p| [b.start, b.at(b.length_px)].map(|q| p.distance(q)))
                    .fold(0.0, f64::max);
                if far > span * cos {
                    limits.span_px[k] = Some(span);
                }
            }
        }
        limits
    }

    pub(super) fn any(&self) -> bool {
        self.close.iter().any(Option::is_some) || self.span_px.iter().any(Option::is_some)
    }

    pub(super) fn without_span(&self) -> Self {
        Self {
            close: self.close,
            span_px: [None; 3],
        }
    }

    /// Add the limits as linear constraints at the four corners of each limited pair.
    pub(super) fn add_to(&self, lp: &mut Lp, regions: &[RegionLine; 3], settings: &SearchSettings) {
        let rho = settings.rho;
        let cos = (std::f64::consts::PI / SPAN_POLYGON_SIDES as f64).cos();
        for (k, &(i, j)) in PAIRS.iter().enumerate() {
            let (a, b) = (&regions[i], &regions[j]);
            let offset = (a.start - b.start) / rho;
            let corners = [
                (2 + 2 * i, 2 + 2 * j),
                (2 + 2 * i, 3 + 2 * j),
                (3 + 2 * i, 2 + 2 * j),
                (3 + 2 * i, 3 + 2 * j),
            ];
            if let Some(m) = self.close[k] {
                for &(ei, ej) in &corners {
                    let rhs = 2.0 * settings.finger_radius_px / rho - m.dot(offset);
                    lp.add_ge_terms(&[(ei, m.dot(a.tangent)), (ej, -m.dot(b.tangent))], rhs);
                }
            }
            if let Some(span) = self.span_px[k] {
                for side in 0..SPAN_POLYGON_SIDES {
                    let angle = side as f64 * std::f64::consts::TAU / SPAN_POLYGON_SIDES as f64;
                    let m = Vec2::new(angle.cos(), angle.sin());
                    for &(ei, ej) in &corners {
                        let rhs = span * cos / rho - m.dot(offset);
                        lp.add_le_terms(&[(ei, m.dot(a.tangent)), (ej, -m.dot(b.tangent))], rhs);
                    }
                }
            }
        }
    }
}

/// The closest pair of points of two regions (segment to segment).
fn closest_points(a: &RegionLine, b: &RegionLine) -> (Point2, Point2) {
    let mut best = (a.start, b.start, f64::INFINITY);
    let mut consider = |p: Point2, q: Point2| {
        let d = p.distance(q);
        if d < best.2 {
            best = (p, q, d);
        }
    };
    let project = |r: &RegionLine, p: Point2| r.at((p - r.start).dot(r.tangent).clamp(0.0, r.length_px));
    for p in [a.start, a.at(a.length_px)] {
        consider(p, project(b, p));
    }
    for q in [b.start, b.at(b.length_px)] {
        consider(project(a, q), q);
    }
    (best.0, best.1)
}
