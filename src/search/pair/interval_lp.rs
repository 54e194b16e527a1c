//! The independent intervals of a pair as one LP: over (lo_a, hi_a, lo_b, hi_b, w), the widest box
//! of placements whose contact lines all lie in the (narrowed) pinch cone and keep the distance
//! limits.
//!
//! Every condition is an affine function g(beta) = c + s . beta of the placement that must stay
//! above (or below) a bound on the whole box. On a box an affine function is smallest at the corner
//! that takes lo where its coefficient is positive and hi where it is negative, so "g >= m on the
//! box" is the single linear row c + s_a beta_a* + s_b beta_b* >= m at that corner (lo <= hi holds
//! through the width rows): the parallelogram of differences lies in the convex cone iff its four
//! corners do, and these rows ask it at the one corner that binds for each half-plane. The rows:
//!
//! ```text
//! h_lo . d >= 0,  h_hi . d >= 0              (the cone: module cone)
//! bisector . d >= 2 fr                       (implies |d| >= 2 fr: fingers not too close)
//! bisector . d <= max_opening cos(gamma)     (implies |d| <= max_opening, since every d of the
//!                                             cone has bisector . d >= |d| cos(gamma))
//! hi_a - lo_a >= w,  hi_b - lo_b >= w,  0 <= lo <= hi <= l
//! ```
//!
//! and the objective is w + 0.01 (widths' sum): the smaller width is maximised, and among boxes
//! as narrow in the smaller width the other interval is made as wide as it can be. Both distance
//! rows are sound but not exact (they are exact on the cone's axis); the search falls back to a
//! single placement when they leave no box although placements exist. Units inside: px / rho;
//! every row holds with [`ROW_MARGIN`] to spare.

use super::clip::Difference;
use super::cone::DirectionCone;
use crate::lp::Lp;

/// Weight of the sum of both widths in the objective, against 1 for the smaller width.
pub const TOTAL_WIDTH_WEIGHT: f64 = 0.01;

/// Every row holds with this margin (units of rho), so that the box still passes the exact corner
/// checks after the solver's rounding. 1e-9.
pub const ROW_MARGIN: f64 = 1e-9;

/// The interval LP into `lp`: x = [lo_a, hi_a, lo_b, hi_b, w] in units of rho.
pub(super) fn interval_lp(
    lp: &mut Lp,
    difference: &Difference,
    lengths_px: [f64; 2],
    cone: &DirectionCone,
    limits_px: [f64; 2],
    rho: f64,
) {
    lp.reset(5);
    lp.maximise(&[
        -TOTAL_WIDTH_WEIGHT,
        TOTAL_WIDTH_WEIGHT,
        -TOTAL_WIDTH_WEIGHT,
        TOTAL_WIDTH_WEIGHT,
        1.0,
    ]);
    for (i, length) in lengths_px.iter().enumerate() {
        lp.set_bounds(2 * i, 0.0, length / rho);
        lp.set_bounds(2 * i + 1, 0.0, length / rho);
        lp.add_ge_terms(&[(2 * i + 1, 1.0), (2 * i, -1.0), (4, -1.0)], 0.0);
    }
    lp.set_bounds(4, 0.0, f64::INFINITY);
    let [closest_px, farthest_px] = limits_px;
    for h in cone.half_planes {
        at_binding_corner(lp, difference, h, Bound::AtLeast(0.0), rho);
    }
    at_binding_corner(lp, difference, cone.bisector, Bound::AtLeast(closest_px), rho);
    if farthest_px.is_finite() {
        let along_axis = farthest_px * cone.half_angle_rad.cos();
        at_binding_corner(lp, difference, cone.bisector, Bound::AtMost(along_axis), rho);
    }
}

#[derive(Clone, Copy, Debug)]
enum Bound {
    AtLeast(f64),
    AtMost(f64),
}

/// The row "h . d >= m" (or "<= m") at the corner of the box where it binds.
fn at_binding_corner(lp: &mut Lp, difference: &Difference, h: crate::geometry::Vec2, bound: Bound, rho: f64) {
    let (constant, slope) = difference.along(h);
    // Smallest at lo for a positive slope; for an upper bound the largest, at the other end.
    let lower_end = |s: f64, lo: usize| match bound {
        Bound::AtLeast(_) if s >= 0.0 => lo,
        Bound::AtMost(_) if s < 0.0 => lo,
        _ => lo + 1,
    };
    let terms = [(lower_end(slope.x, 0), slope.x), (lower_end(slope.y, 2), slope.y)];
    match bound {
        Bound::AtLeast(m) => lp.add_ge_terms(&terms, (m - constant) / rho + ROW_MARGIN),
        Bound::AtMost(m) => lp.add_le_terms(&terms, (m - constant) / rho - ROW_MARGIN),
    };
}
