//! Placement search for one triplet of grasping regions: is there a force-closure placement of
//! three fingers sliding along their regions, and where is the most robust one?
//!
//! Each region is a straight piece u_i(beta) = u_i0 + beta t_i, 0 <= beta <= l_i, with one inward
//! normal n_i, so each finger's friction cone (edges g+_i, g-_i) is the same all along its region.
//! The search is exact in four steps, cheapest first:
//!
//! 1. **Normals** (no LP). Force closure needs forces f_i in the open cones summing to zero, so the
//!    three cones must not fit in one closed half-plane: if the largest angular gap between the
//!    cones is at least pi, the triplet is rejected (`normals_cannot_balance`). Three regions on
//!    one line are `degenerate` (their wrenches never span torque).
//! 2. **Existence** (one LP, exact and complete). Write f_i = a_i g+_i + b_i g-_i. Because the
//!    region is straight and t_i is parallel to the cone's tangent, t_i x g+-_i = t_i x n_i, so the
//!    torque of finger i at beta_i is (u_i0 - com) x f_i + beta_i (a_i + b_i) (t_i x n_i): the only
//!    nonlinearity is the product beta_i N_i with N_i = a_i + b_i. With Z_i = beta_i N_i / l_i the
//!    map (beta_i, a_i, b_i) -> (a_i, b_i, Z_i) is a bijection onto {0 <= Z_i <= N_i}, so
//!
//!    ```text
//!    maximise t  s.t.  sum_i f_i = 0,  sum_i (u_i0 - com) x f_i + l_i Z_i (t_i x n_i) = 0,
//!                      sum_i N_i = 1,  a_i >= t,  b_i >= t,  0 <= Z_i <= N_i
//!    ```
//!
//!    is feasible with t > 0 iff some placement is force-closure: an equilibrium with every edge
//!    multiplier strictly positive puts the origin in the relative interior of the wrench hull, and
//!    three distinct contacts always give rank 3. This is the paper's linear program over finger
//!    displacements, made exact. Infeasible: `no_force_closure`. The LP actually solved eliminates
//!    Z exactly: for fixed forces, Z_i in [0, N_i] solving the torque equation exist iff the
//!    torque of the forces about the regions' starts lies in an interval linear in N, so two rows
//!    replace the torque equation and the Z bounds (7 variables, 5 rows). A second pass keeps half
//!    the margin and centres that torque in its interval (only bounds and the objective change, so
//!    it starts from the first pass's optimal basis); the placement puts every finger at the
//!    same relative offset from its region's middle (all at the middle when the torque is centred).
//! 3. **Independent contact regions** (one LP). At that placement the equilibrium's lines of
//!    action meet at a focus p, which with the signs s and the orientation o is a certificate
//!    (the 16-case search of `closure::find_certificate` only when rounding spoils it). With the
//!    certificate's s fixed, the cone conditions "s_i (p - c_i) strictly inside cone i" are linear in
//!    (p, beta_i), so the LP over (p, lo_i, hi_i, w) that asks them on the whole intervals and
//!    maximises the smallest width w (plus a little of the total width) is the paper's LP over the
//!    common point and the finger positions. Each cone edge bounds beta_i from one side only, so
//!    it is asked at the one interval end where it binds (6 rows instead of 12; lo_i <= hi_i
//!    holds through the width rows), and the focus is a free variable. The box must contain the step-2 placement (the
//!    anchor), and the orientation conditions at the anchor's contacts, linear in p, are rows of
//!    the LP whose slack is rewarded, so the focus keeps room to spare. Off the anchor the
//!    orientation conditions are bilinear in (beta_i, beta_j) for fixed p, so they are checked
//!    exactly at the box's corners; a box that fails is shrunk towards the anchor by bisection on
//!    one common factor (a smaller box is a subset, so the certified factors form an interval)
//!    until one certificate covers all eight corners. Two fingers closer than 2 fr, and a hand
//!    span limit, enter this LP as linear constraints at the box corners (a separating direction for
//!    the first, an inscribed octagon for the second: both sound, neither can admit a placement
//!    that breaks them).
//! 4. **Verification.** The reported contacts sit at the centre of the box; the exact wrench-hull
//!    test (`closure::wrench_hull_test`) must pass there, and gives epsilon. If it does not (only in a
//!    numerical band around the boundary), the step-2 placement is tried, and failing that the
//!    triplet is rejected: a valid triplet is never reported without the exact test agreeing.
//!
//! Coordinates inside the LPs are relative to the centre of mass and divided by rho, so every
//! coefficient is of order one whatever the image size.
//!
//! One file per step: `prunes` (step 1); `feasibility` and `centring` (the two passes of step 2);
//! `focus` (the certificate the equilibrium gives, the sign cases), `box_lp`, `pair_limits` and
//! `boxes` (step 3: the LP, the pairwise limits as its rows, solving it and shrinking the box until
//! its corners are certified); `verify` (step 4). `solve` runs an LP on the chosen solver. This file
//! holds the search's types and [`Searcher::search`], which runs the steps in order.

mod box_lp;
mod boxes;
mod centring;
mod feasibility;
mod focus;
pub mod pair;
mod pair_limits;
mod prunes;
mod solve;
mod verify;

pub use self::box_lp::{CONE_MARGIN, ORIENTATION_WEIGHT};
pub use self::boxes::SHRINK_BISECTIONS;
pub use self::feasibility::EXISTENCE_TOL;
pub use self::prunes::cones_can_balance;

use self::box_lp::Anchor;
use self::boxes::BoxCert;
use self::centring::Existence;
use self::focus::{all_signs, certificate_of_forces};
use self::pair_limits::PairLimits;
use self::prunes::collinear;
use self::verify::verified;
use crate::closure::{Contact, find_certificate};
use crate::geometry::{Point2, Vec2};
use crate::lp::{DenseSolver, Lp};
use serde::Serialize;

/// A grasping region as the search sees it: a straight piece with one inward normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegionLine {
    /// u_i0, the region's start, px.
    pub start: Point2,
    /// t_i, unit direction from start to end.
    pub tangent: Vec2,
    /// l_i, px.
    pub length_px: f64,
    /// n_i, unit inward normal.
    pub normal: Vec2,
}

impl RegionLine {
    pub fn at(&self, beta_px: f64) -> Point2 {
        self.start + self.tangent * beta_px
    }

    pub fn contact(&self, beta_px: f64) -> Contact {
        Contact {
            point: self.at(beta_px),
            inward_normal: self.normal,
        }
    }
}

/// Which LP solver decides: the specialised dense simplex (hot path), or clarabel (reference).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    Dense,
    Clarabel,
}

/// Whether the cheap exact prunes run before the LPs (off only to measure what they save).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prunes {
    On,
    Off,
}

/// What the search needs besides the three regions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchSettings {
    pub mu: f64,
    pub com: Point2,
    /// rho, the torque scale, px.
    pub rho: f64,
    pub finger_radius_px: f64,
    pub max_hand_span_px: Option<f64>,
    pub solver: Solver,
    pub prunes: Prunes,
}

/// Why a triplet (or, with two fingers, a pair) has no grasp. Outcomes, not errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Rejection {
    /// The three regions lie on one line: their wrenches cannot span torque.
    Degenerate,
    /// The three friction cones fit in one half-plane: no forces in them sum to zero.
    NormalsCannotBalance,
    /// No placement along the regions is force-closure.
    NoForceClosure,
    /// Force closure needs two fingertips closer than 2 fr.
    FingersTooClose,
    /// Force closure needs two contacts farther apart than `max_hand_span_px`.
    HandSpanExceeded,
    /// Two fingers: no direction lies in one friction cone with its opposite in the other.
    NotAntipodal,
    /// Two fingers: every closing placement is wider than the jaw's stroke (`max_opening_px`).
    OpeningExceeded,
    /// Two fingers: the jaws cannot close onto the contacts from outside without cutting the object.
    JawCollision,
}

impl Rejection {
    /// Every reason, in declaration order.
    pub const ALL: [Rejection; 8] = [
        Rejection::Degenerate,
        Rejection::NormalsCannotBalance,
        Rejection::NoForceClosure,
        Rejection::FingersTooClose,
        Rejection::HandSpanExceeded,
        Rejection::NotAntipodal,
        Rejection::OpeningExceeded,
        Rejection::JawCollision,
    ];

    /// The wire name, as serde writes it (a test in `database::json` holds the two together).
    pub fn as_str(self) -> &'static str {
        match self {
            Rejection::Degenerate => "degenerate",
            Rejection::NormalsCannotBalance => "normals_cannot_balance",
            Rejection::NoForceClosure => "no_force_closure",
            Rejection::FingersTooClose => "fingers_too_close",
            Rejection::HandSpanExceeded => "hand_span_exceeded",
            Rejection::NotAntipodal => "not_antipodal",
            Rejection::OpeningExceeded => "opening_exceeded",
            Rejection::JawCollision => "jaw_collision",
        }
    }
}

impl From<pair::PairRejection> for Rejection {
    fn from(r: pair::PairRejection) -> Self {
        match r {
            pair::PairRejection::NotAntipodal => Rejection::NotAntipodal,
            pair::PairRejection::NoForceClosure => Rejection::NoForceClosure,
            pair::PairRejection::OpeningExceeded => Rejection::OpeningExceeded,
            pair::PairRejection::FingersTooClose => Rejection::FingersTooClose,
            pair::PairRejection::JawCollision => Rejection::JawCollision,
        }
    }
}

/// A force-closure placement and how far each finger may miss it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Reported contact positions along the regions, px.
    pub beta_px: [f64; 3],
    /// Independent contact intervals [lo, hi] along each region, px (lo <= beta <= hi): every
    /// combination of positions in the box is force-closure, proven by one certificate.
    pub independent_range_px: [[f64; 2]; 3],
    /// The certificate's focus: where the three lines of action meet.
    pub focus: Point2,
    /// Ferrari-Canny epsilon (L1) at the reported contacts.
    pub epsilon_l1: f64,
}

impl Placement {
    pub fn min_independent_range_px(&self) -> f64 {
        narrowest_width_px(&self.independent_range_px)
    }
}

/// The smallest hi - lo of some intervals [lo, hi], px (infinite for none).
pub fn narrowest_width_px(ranges: &[[f64; 2]]) -> f64 {
    ranges.iter().map(|r| r[1] - r[0]).fold(f64::INFINITY, f64::min)
}

/// The verdict on one triplet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    Valid(Placement),
    Rejected(Rejection),
}

/// Per-thread workspace: one LP buffer and one dense solver, reused across triplets.
#[derive(Debug, Default)]
pub struct Searcher {
    lp: Lp,
    dense: DenseSolver,
    x: Vec<f64>,
}

impl Searcher {
    pub fn new() -> Self {
        Self::default()
    }

    /// The verdict on `regions` (three distinct grasping regions).
    pub fn search(&mut self, regions: &[RegionLine; 3], settings: &SearchSettings) -> Outcome {
        if settings.prunes == Prunes::On {
            if collinear(regions) {
                return Outcome::Rejected(Rejection::Degenerate);
            }
            if !cones_can_balance(&regions.map(|r| r.normal), settings.mu) {
                return Outcome::Rejected(Rejection::NormalsCannotBalance);
            }
        }
        let found = self.existence(regions, settings);
        let Some(Existence {
            beta_px: beta,
            forces,
        }) = found
        else {
            return Outcome::Rejected(Rejection::NoForceClosure);
        };
        let contacts = regions_at(regions, beta);
        // The equilibrium's lines of action meet at a focus: a certificate for free, if rounding
        // lets it pass the strict checks; the 16-case search otherwise.
        let cert = certificate_of_forces(&contacts, &forces, settings.mu)
            .or_else(|| find_certificate(&contacts, settings.mu));
        let Some(cert) = cert else {
            // The LP's margin was within rounding of zero: no certificate, so not valid.
            return Outcome::Rejected(Rejection::NoForceClosure);
        };
        let limits = PairLimits::new(regions, settings);
        let anchor = Anchor {
            beta_px: beta,
            contacts,
            orientation: cert.orientation,
        };
        // Other sign cases have no certified focus at these contacts to stay consistent with.
        let anchor_for = |signs: [i8; 3]| (signs == cert.signs).then_some(anchor);
        let at_placement = BoxCert {
            range: beta.map(|b| [b, b]),
            cert,
        };
        if !limits.any() {
            let boxed = self.independent_box(regions, settings, cert.signs, Some(&anchor), &limits);
            return boxed
                .and_then(|b| verified(regions, settings, b))
                .or_else(|| verified(regions, settings, at_placement))
                .map_or(Outcome::Rejected(Rejection::NoForceClosure), Outcome::Valid);
        }
        // With pairwise limits the placement's own sign case may not fit them: try all eight, its own first.
        let order = std::iter::once(cert.signs).chain(all_signs().filter(|s| *s != cert.signs));
        for signs in order {
            if let Some(p) = self
                .independent_box(regions, settings, signs, anchor_for(signs).as_ref(), &limits)
                .and_then(|b| verified(regions, settings, b))
            {
                return Outcome::Valid(p);
            }
        }
        // Force closure exists (step 2), so a limit is to blame: the span, if lifting it alone helps.
        let close_only = limits.without_span();
        let span_limited = limits.span_px.iter().any(Option::is_some);
        let span_to_blame = span_limited
            && (!close_only.any()
                || all_signs().any(|s| {
                    self.independent_box(regions, settings, s, anchor_for(s).as_ref(), &close_only)
                        .is_some()
                }));
        Outcome::Rejected(if span_to_blame {
            Rejection::HandSpanExceeded
        } else {
            Rejection::FingersTooClose
        })
    }

    /// Step 2: some force-closure placement and its equilibrium forces (f_i, image frame), or
    /// None: the feasibility LP, then the centring LP from its optimum.
    fn existence(&mut self, regions: &[RegionLine; 3], settings: &SearchSettings) -> Option<Existence> {
        let feasible = self.feasibility(regions, settings)?;
        Some(self.centred(regions, settings, &feasible))
    }
}

const PAIRS: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

fn regions_at(regions: &[RegionLine; 3], beta: [f64; 3]) -> [Contact; 3] {
    std::array::from_fn(|i| regions[i].contact(beta[i]))
}

#[cfg(test)]
mod tests;
