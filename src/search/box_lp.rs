//! Step 3 of the search, the LP: over the focus P, each finger's interval [lo_i, hi_i] and the
//! smallest width w, the cone conditions asked at the interval end where each binds, the anchor's
//! orientation rows with their rewarded slack, and the pairwise limits at the box corners.

use super::pair_limits::PairLimits;
use super::{PAIRS, RegionLine, SearchSettings};
use crate::closure::Contact;
use crate::geometry::Vec2;
use crate::lp::Lp;

/// Cone conditions in the box LP hold with this margin (units of rho), keeping them strict.
pub const CONE_MARGIN: f64 = 1e-9;

/// Weight of the focus's distance from the anchor's contact lines in the box LP, against 1 for the
/// smallest width: the LP ignores the bilinear orientation conditions, so a focus with room to
/// spare is what lets the shrinking step keep a wide box.
pub const ORIENTATION_WEIGHT: f64 = 10.0;

/// A cone row of the box LP whose beta coefficient is at most this in magnitude is asked at both
/// interval ends (otherwise only at the end where it binds).
const END_SLOPE_TOL: f64 = 1e-9;

/// The contacts and orientation a box LP keeps its focus consistent with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Anchor {
    pub beta_px: [f64; 3],
    pub contacts: [Contact; 3],
    pub orientation: i8,
}

/// Which interval ends the box LP asks each cone row at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ConeRows {
    /// Only where it binds (the hot path).
    BindingEnd,
    /// At both (the textbook form, for tests).
    #[cfg_attr(not(test), allow(dead_code))]
    BothEnds,
}

/// The box LP of step 3 into `lp` (module doc); its solution x reads P = x[0..2], lo_i = x[2 + 2i],
/// hi_i = x[3 + 2i] (units of rho, P relative to the com), w = x[8], the orientation slack x[9].
pub(super) fn box_lp(
    lp: &mut Lp,
    regions: &[RegionLine; 3],
    settings: &SearchSettings,
    signs: [i8; 3],
    anchor: Option<&Anchor>,
    limits: &PairLimits,
    rows: ConeRows,
) {
    // Variables: P = (p - com) / rho (0, 1), lo_i = 2 + 2i, hi_i = 3 + 2i (units of rho), w = 8.
    // P is free: the objective is bounded by the widths and the capped slack whatever the
    // focus, and a free variable starts at 0 (the centre of mass, usually inside or near every
    // cone) instead of at a far bound, which saves phase 1 most of its pivots.
    let rho = settings.rho;
    // Variable 9: the orientation slack at the anchor (distance of the focus from the lines
    // through the anchor's contacts, units of rho), rewarded so that the focus keeps room
    // for the contacts to move before the orientation conditions bite.
    lp.reset(10);
    let mut objective = [0.0; 10];
    objective[8] = 1.0;
    objective[9] = if anchor.is_some() { ORIENTATION_WEIGHT } else { 0.0 };
    for i in 0..3 {
        objective[3 + 2 * i] = 0.05;
        objective[2 + 2 * i] = -0.05;
    }
    lp.maximise(&objective);
    lp.set_bounds(0, f64::NEG_INFINITY, f64::INFINITY);
    lp.set_bounds(1, f64::NEG_INFINITY, f64::INFINITY);
    lp.set_bounds(8, 0.0, f64::INFINITY);
    lp.set_bounds(9, 0.0, if anchor.is_some() { 1.0 } else { 0.0 });
    let mu = settings.mu;
    for (i, r) in regions.iter().enumerate() {
        let l = r.length_px / rho;
        lp.set_bounds(2 + 2 * i, 0.0, l);
        lp.set_bounds(3 + 2 * i, 0.0, l);
        lp.add_ge_terms(&[(3 + 2 * i, 1.0), (2 + 2 * i, -1.0), (8, -1.0)], 0.0);
        let s = signs[i] as f64;
        let u = (r.start - settings.com) / rho;
        let tau = Vec2::new(-r.normal.y, r.normal.x);
        // d = s (P - U - beta T) is inside the cone iff mu d.n -+ d.tau > 0 (tau = n rotated).
        for side in [1.0, -1.0] {
            let e = (r.normal * mu - tau * side) / (1.0 + mu * mu).sqrt();
            // s (e.P - e.U - beta e.T) >= margin bounds beta from below when its coefficient
            // -s e.T is positive, from above when negative (|e.T| = 1 / sqrt(1 + mu^2) on a
            // straight region): asked at lo, resp. hi, it holds on all of [lo, hi], since the
            // width row keeps lo <= hi. Both ends only if the coefficient is near zero.
            let slope = -s * e.dot(r.tangent);
            let ends: &[usize] = if rows == ConeRows::BothEnds {
                &[2 + 2 * i, 3 + 2 * i]
            } else if slope > END_SLOPE_TOL {
                &[2 + 2 * i]
            } else if slope < -END_SLOPE_TOL {
                &[3 + 2 * i]
            } else {
                &[2 + 2 * i, 3 + 2 * i]
            };
            for &end in ends {
                lp.add_ge_terms(
                    &[(0, s * e.x), (1, s * e.y), (end, slope)],
                    CONE_MARGIN + s * e.dot(u),
                );
            }
        }
    }
    // Keep the focus on the side of each line c_i c_j that the anchor's certificate proved: the
    // orientation conditions are linear in p for fixed contacts, and this stops the LP from
    // centring the box on a focus where the three directions fail to span the plane.
    if let Some(anchor) = anchor {
        for (i, &beta) in anchor.beta_px.iter().enumerate() {
            lp.set_upper(2 + 2 * i, beta / rho);
            lp.set_lower(3 + 2 * i, beta / rho);
        }
        for (i, j) in PAIRS {
            let ci = (anchor.contacts[i].point - settings.com) / rho;
            let a = (anchor.contacts[j].point - settings.com) / rho - ci;
            let k = (anchor.orientation * signs[i] * signs[j]) as f64;
            let norm = a.norm().max(1e-12);
            lp.add_ge_terms(
                &[(0, -k * a.y), (1, k * a.x), (9, -norm)],
                CONE_MARGIN + k * a.cross(ci),
            );
        }
    }
    limits.add_to(lp, regions, settings);
}
