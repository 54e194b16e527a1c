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

use crate::closure::{
    Certificate, Contact, certificate_holds, certificate_holds_with_cones, find_certificate, wrench_hull_test,
};
use crate::cones::cone_edges;
use crate::geometry::{Point2, Vec2};
use crate::lp::{DenseSolver, Lp, LpOutcome, LpStatus, solve_clarabel};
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

/// Why a triplet has no grasp. Outcomes, not errors.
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
}

impl Rejection {
    /// Every reason, in declaration order.
    pub const ALL: [Rejection; 5] = [
        Rejection::Degenerate,
        Rejection::NormalsCannotBalance,
        Rejection::NoForceClosure,
        Rejection::FingersTooClose,
        Rejection::HandSpanExceeded,
    ];

    /// The wire name, as serde writes it (a test in `database::json` holds the two together).
    pub fn as_str(self) -> &'static str {
        match self {
            Rejection::Degenerate => "degenerate",
            Rejection::NormalsCannotBalance => "normals_cannot_balance",
            Rejection::NoForceClosure => "no_force_closure",
            Rejection::FingersTooClose => "fingers_too_close",
            Rejection::HandSpanExceeded => "hand_span_exceeded",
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
        self.independent_range_px
            .iter()
            .map(|r| r[1] - r[0])
            .fold(f64::INFINITY, f64::min)
    }
}

/// The verdict on one triplet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    Valid(Placement),
    Rejected(Rejection),
}

/// Existence LP: t above this is a strictly positive equilibrium (multipliers sum to 1).
pub const EXISTENCE_TOL: f64 = 1e-9;

/// Cone conditions in the box LP hold with this margin (units of rho), keeping them strict.
pub const CONE_MARGIN: f64 = 1e-9;

/// Bisection steps on the factor that shrinks a box towards its anchor until one certificate
/// covers it (the certified factors form an interval [0, f*], since smaller boxes are subsets).
pub const SHRINK_BISECTIONS: usize = 24;

/// Weight of the focus's distance from the anchor's contact lines in the box LP, against 1 for the
/// smallest width: the LP ignores the bilinear orientation conditions, so a focus with room to
/// spare is what lets the shrinking step keep a wide box.
pub const ORIENTATION_WEIGHT: f64 = 10.0;

/// A cone row of the box LP whose beta coefficient is at most this in magnitude is asked at both
/// interval ends (otherwise only at the end where it binds).
const END_SLOPE_TOL: f64 = 1e-9;

/// Sides of the polygon inscribed in the hand-span circle (the span limit is applied to it).
const SPAN_POLYGON_SIDES: usize = 8;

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
    /// None. Returns beta per finger, px.
    ///
    /// Z is eliminated exactly (module doc): for fixed forces the torque equation
    /// tau(f) + sum_i k_i Z_i = 0 with k_i = l_i (t_i x n_i) / rho has a solution with
    /// 0 <= Z_i <= N_i iff -tau lies in [sum_i min(0, k_i) N_i, sum_i max(0, k_i) N_i]. With
    /// a_i = t + alpha_2i, b_i = t + alpha_2i+1 the LP is 7 variables, 3 equalities and 2
    /// inequalities instead of 13 variables and 19 rows.
    fn existence(&mut self, regions: &[RegionLine; 3], settings: &SearchSettings) -> Option<Existence> {
        // Variables: alpha_k = 0..6 (edge multipliers above t), t = 6, m = 7 (torque room).
        let lp = &mut self.lp;
        lp.reset(8);
        lp.maximise_terms(&[(6, 1.0)]);
        for var in 0..6 {
            lp.set_bounds(var, 0.0, 1.0);
        }
        lp.set_bounds(6, 0.0, 1.0);
        lp.set_bounds(7, 0.0, 0.0);
        let mut fx = [0.0; 8];
        let mut fy = [0.0; 8];
        let mut sum = [0.0; 8];
        // tau + sum max(0, k) N - m >= 0 and -(tau + sum min(0, k) N) - m >= 0.
        let mut room_up = [0.0; 8];
        let mut room_down = [0.0; 8];
        let mut edges = [[Vec2::default(); 2]; 3];
        let mut k = [0.0; 3];
        for (i, r) in regions.iter().enumerate() {
            let g = cone_edges(r.normal, settings.mu);
            edges[i] = g;
            let arm = (r.start - settings.com) / settings.rho;
            k[i] = r.length_px / settings.rho * r.tangent.cross(r.normal);
            for (col, e) in [(2 * i, g[0]), (2 * i + 1, g[1])] {
                let w = arm.cross(e);
                for (row, v) in [
                    (&mut fx, e.x),
                    (&mut fy, e.y),
                    (&mut sum, 1.0),
                    (&mut room_up, w + k[i].max(0.0)),
                    (&mut room_down, -w - k[i].min(0.0)),
                ] {
                    row[col] = v;
                    row[6] += v;
                }
            }
        }
        room_up[7] = -1.0;
        room_down[7] = -1.0;
        lp.add_eq(&fx, 0.0)
            .add_eq(&fy, 0.0)
            .add_eq(&sum, 1.0)
            .add_ge(&room_up, 0.0)
            .add_ge(&room_down, 0.0);
        let t = self.solve(settings.solver)?;
        if t <= EXISTENCE_TOL {
            return None;
        }
        let first: [f64; 7] = std::array::from_fn(|j| self.x.get(j).copied().unwrap_or(0.0));
        // The first optimum sits at a vertex, typically with the torque at one end of its range
        // (fingers at region ends). Keeping half of its margin, a second pass centres the torque
        // in its range, so that the placement, and the box grown around it, has room on all sides.
        self.lp.set_bounds(6, 0.5 * t, 1.0);
        self.lp.set_bounds(7, 0.0, f64::INFINITY);
        self.lp.maximise_terms(&[(7, 1.0)]);
        // Only bounds and the objective changed: the dense solver goes on from the first optimum.
        let x: [f64; 7] = match self.solve_again(settings.solver) {
            Some(_) => std::array::from_fn(|j| self.x.get(j).copied().unwrap_or(0.0)),
            None => first,
        };
        let t = x[6];
        let forces: [Vec2; 3] =
            std::array::from_fn(|i| edges[i][0] * (t + x[2 * i]) + edges[i][1] * (t + x[2 * i + 1]));
        let n: [f64; 3] = std::array::from_fn(|i| 2.0 * t + x[2 * i] + x[2 * i + 1]);
        let tau: f64 = (0..3)
            .map(|i| ((regions[i].start - settings.com) / settings.rho).cross(forces[i]))
            .sum();
        // Z_i = N_i (1 + lambda sign(k_i)) / 2: every finger at the same relative offset from its
        // region's middle, lambda solving the torque equation (|lambda| <= 1 by the two rows).
        let half_k: f64 = (0..3).map(|i| k[i] * n[i]).sum::<f64>() * 0.5;
        let half_abs_k: f64 = (0..3).map(|i| k[i].abs() * n[i]).sum::<f64>() * 0.5;
        let lambda = if half_abs_k > 0.0 {
            ((-tau - half_k) / half_abs_k).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let beta_px = std::array::from_fn(|i| {
            let l = regions[i].length_px;
            (0.5 * l * (1.0 + lambda * k[i].signum())).clamp(0.0, l)
        });
        Some(Existence { beta_px, forces })
    }

    /// Step 3: the widest box of positions certified by one focus with signs `signs`, satisfying
    /// `limits` at its corners, or None when the LP is infeasible.
    fn independent_box(
        &mut self,
        regions: &[RegionLine; 3],
        settings: &SearchSettings,
        signs: [i8; 3],
        anchor: Option<&Anchor>,
        limits: &PairLimits,
    ) -> Option<BoxCert> {
        box_lp(
            &mut self.lp,
            regions,
            settings,
            signs,
            anchor,
            limits,
            ConeRows::BindingEnd,
        );
        self.solve(settings.solver)?;
        let rho = settings.rho;
        let mu = settings.mu;
        let x = &self.x;
        let focus = settings.com + Vec2::new(x[0], x[1]) * rho;
        let range: [[f64; 2]; 3] = std::array::from_fn(|i| {
            let l = regions[i].length_px;
            let (lo, hi) = (
                (x[2 + 2 * i] * rho).clamp(0.0, l),
                (x[3 + 2 * i] * rho).clamp(0.0, l),
            );
            [lo.min(hi), hi.max(lo)]
        });
        let centre = regions_at(regions, range.map(|r| 0.5 * (r[0] + r[1])));
        // With an anchor, the LP kept the focus consistent with its orientation, and the box holds
        // the anchor, so halving towards it must end in a certified box; without one, the box
        // centre decides the orientation and the halving goes towards it.
        let (orientation, towards) = match anchor {
            Some(a) => (a.orientation, a.beta_px),
            None => (
                orientation_at(focus, signs, &centre)?,
                range.map(|r| 0.5 * (r[0] + r[1])),
            ),
        };
        let full = BoxCert {
            range,
            cert: Certificate {
                focus,
                signs,
                orientation,
                slack: 0.0,
            },
        };
        let mut check = BoxCheck::new(regions, mu);
        if check.certified(&full) {
            return Some(full);
        }
        let shrunk = |f: f64| BoxCert {
            range: std::array::from_fn(|i| {
                let t = towards[i];
                [t + f * (full.range[i][0] - t), t + f * (full.range[i][1] - t)]
            }),
            cert: full.cert,
        };
        let (mut good, mut bad) = (0.0, 1.0);
        for _ in 0..SHRINK_BISECTIONS {
            let mid = 0.5 * (good + bad);
            if check.certified(&shrunk(mid)) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        let boxed = shrunk(good);
        check.certified(&boxed).then_some(boxed)
    }

    /// Solve the LP in `self.lp` with `solver`: the optimum's objective, with x in `self.x`;
    /// None when infeasible (or unbounded, which these LPs are not).
    fn solve(&mut self, solver: Solver) -> Option<f64> {
        self.solve_from(solver, false)
    }

    /// [`Searcher::solve`] for an LP that differs from the last one only in bounds and objective.
    fn solve_again(&mut self, solver: Solver) -> Option<f64> {
        self.solve_from(solver, true)
    }

    fn solve_from(&mut self, solver: Solver, warm: bool) -> Option<f64> {
        self.x.clear();
        if solver == Solver::Dense {
            let status = if warm {
                self.dense.resolve(&self.lp)
            } else {
                self.dense.solve(&self.lp)
            };
            match status {
                Ok(LpStatus::Optimal { objective }) => {
                    self.x.extend_from_slice(self.dense.x());
                    return Some(objective);
                }
                Ok(_) => return None,
                // A numerical breakdown of the fast path: the reference solver decides.
                Err(_) => {}
            }
        }
        match solve_clarabel(&self.lp) {
            Ok(LpOutcome::Optimal { x, objective }) => {
                self.x = x;
                Some(objective)
            }
            _ => None,
        }
    }
}

/// Which interval ends the box LP asks each cone row at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ConeRows {
    /// Only where it binds (the hot path).
    BindingEnd,
    /// At both (the textbook form, for tests).
    #[cfg_attr(not(test), allow(dead_code))]
    BothEnds,
}

/// The box LP of step 3 into `lp` (module doc); its solution x reads P = x[0..2], lo_i = x[2 + 2i],
/// hi_i = x[3 + 2i] (units of rho, P relative to the com), w = x[8], the orientation slack x[9].
fn box_lp(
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

/// A force-closure placement from step 2 and forces in equilibrium there, f_i strictly inside cone i.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Existence {
    beta_px: [f64; 3],
    forces: [Vec2; 3],
}

/// The contacts and orientation a box LP keeps its focus consistent with.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Anchor {
    beta_px: [f64; 3],
    contacts: [Contact; 3],
    orientation: i8,
}

/// A box of finger positions and the certificate that covers all of it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct BoxCert {
    range: [[f64; 2]; 3],
    cert: Certificate,
}

fn regions_at(regions: &[RegionLine; 3], beta: [f64; 3]) -> [Contact; 3] {
    std::array::from_fn(|i| regions[i].contact(beta[i]))
}

/// The certificate given by forces in equilibrium at `contacts` (each strictly inside its cone):
/// their lines of action meet at the focus p, s_i says whether p lies ahead of c_i along f_i, and
/// o is the sign of cross(d_1, d_2). None when the lines are too near parallel to intersect
/// accurately or the strict checks of `certificate_holds` fail in rounding.
fn certificate_of_forces(contacts: &[Contact; 3], forces: &[Vec2; 3], mu: f64) -> Option<Certificate> {
    // Intersect the pair of lines that meet at the widest angle.
    let sine = |i: usize, j: usize| {
        let (fi, fj) = (forces[i], forces[j]);
        fi.cross(fj) / (fi.norm() * fj.norm())
    };
    let (i, j) = PAIRS
        .into_iter()
        .max_by(|a, b| sine(a.0, a.1).abs().total_cmp(&sine(b.0, b.1).abs()))?;
    if sine(i, j).is_nan() || sine(i, j).abs() <= 1e-6 {
        return None;
    }
    let (ci, cj) = (contacts[i].point, contacts[j].point);
    let u = (cj - ci).cross(forces[j]) / forces[i].cross(forces[j]);
    let focus = ci + forces[i] * u;
    if !focus.is_finite() {
        return None;
    }
    let signs: [i8; 3] = std::array::from_fn(|k| {
        if (focus - contacts[k].point).dot(forces[k]) >= 0.0 {
            1
        } else {
            -1
        }
    });
    let d = |k: usize| (focus - contacts[k].point) * f64::from(signs[k]);
    let cert = Certificate {
        focus,
        signs,
        orientation: if d(0).cross(d(1)) > 0.0 { 1 } else { -1 },
        slack: 0.0,
    };
    certificate_holds(&cert, contacts, mu).then_some(cert)
}

/// The eight sign vectors s in {+1, -1}^3, in a fixed order.
fn all_signs() -> impl Iterator<Item = [i8; 3]> {
    (0..8u8).map(|k| std::array::from_fn(|i| if k >> (2 - i) & 1 == 0 { 1 } else { -1 }))
}

/// o such that o s_i s_j cross(c_j - c_i, p - c_i) > 0 for all three pairs, if one exists.
fn orientation_at(focus: Point2, signs: [i8; 3], contacts: &[Contact; 3]) -> Option<i8> {
    let v: [f64; 3] = std::array::from_fn(|k| {
        let (i, j) = (k, (k + 1) % 3);
        let (ci, cj) = (contacts[i].point, contacts[j].point);
        (signs[i] * signs[j]) as f64 * (cj - ci).cross(focus - ci)
    });
    if v.iter().all(|&x| x > 0.0) {
        Some(1)
    } else if v.iter().all(|&x| x < 0.0) {
        Some(-1)
    } else {
        None
    }
}

/// Checks boxes of finger positions on three regions against their certificates.
struct BoxCheck<'a> {
    regions: &'a [RegionLine; 3],
    /// Each region's cone edges: its normal is fixed, so they are the same at every corner.
    cones: [[Vec2; 2]; 3],
    mu: f64,
    /// The corner that failed last: the bisection's failing boxes mostly fail there again, so it
    /// is checked first (all eight still decide a box that holds).
    first: usize,
}

impl<'a> BoxCheck<'a> {
    fn new(regions: &'a [RegionLine; 3], mu: f64) -> Self {
        Self {
            regions,
            cones: regions.each_ref().map(|r| cone_edges(r.normal, mu)),
            mu,
            first: 0,
        }
    }

    /// The certificate holds at all eight corners of the box, hence on all of it: its cone
    /// conditions are linear in each c_i and its orientation conditions bilinear in (c_i, c_j).
    fn certified(&mut self, boxed: &BoxCert) -> bool {
        let ends: [[Point2; 2]; 3] = std::array::from_fn(|i| boxed.range[i].map(|b| self.regions[i].at(b)));
        for k in 0..8 {
            let corner = (self.first + k) % 8;
            let points = std::array::from_fn(|i| ends[i][(corner >> i) & 1]);
            if !certificate_holds_with_cones(&boxed.cert, &points, &self.cones, self.mu) {
                self.first = corner;
                return false;
            }
        }
        true
    }
}

/// Step 4: contacts at the box centre, accepted only if the exact hull test says force-closure.
fn verified(regions: &[RegionLine; 3], settings: &SearchSettings, boxed: BoxCert) -> Option<Placement> {
    let beta_px = boxed.range.map(|r| 0.5 * (r[0] + r[1]));
    let contacts = regions_at(regions, beta_px);
    let test = wrench_hull_test(&contacts, settings.mu, settings.com, settings.rho).ok()?;
    test.force_closure.then_some(Placement {
        beta_px,
        independent_range_px: boxed.range,
        focus: boxed.cert.focus,
        epsilon_l1: test.epsilon_l1,
    })
}

/// Angular tolerance of the normals prune, radians: borderline cases go on to the LP.
const PRUNE_ANGLE_TOL: f64 = 1e-9;

/// Whether forces inside the open cones can sum to zero: false iff all the cones fit in
/// one closed half-plane {d : m.d >= 0}. For cone i (axis angle nu_i, half-angle alpha) that holds
/// iff angle(m) is within h = pi/2 - alpha of nu_i, so the test is whether the arcs of half-width
/// h have a common point; if they do, it is at one of their start points.
pub fn cones_can_balance(normals: &[Vec2], mu: f64) -> bool {
    let h = std::f64::consts::FRAC_PI_2 - mu.atan() - PRUNE_ANGLE_TOL;
    if h < 0.0 {
        return true;
    }
    let (sin_h, cos_h) = h.sin_cos();
    let unit = |n: &Vec2| n.normalized().unwrap_or_default();
    // Angular distance <= h between unit vectors is a dot product >= cos h (h < pi/2). The arc's
    // own start is within h of its centre by construction; rounding must not say otherwise.
    !normals.iter().enumerate().any(|(k, nk)| {
        let n = unit(nk);
        let m = Vec2::new(n.x * cos_h + n.y * sin_h, -n.x * sin_h + n.y * cos_h);
        normals
            .iter()
            .enumerate()
            .all(|(i, ni)| i == k || m.dot(unit(ni)) >= cos_h)
    })
}

/// Whether the three regions lie on one line (then no placement gives torque).
fn collinear(regions: &[RegionLine; 3]) -> bool {
    let scale = regions.iter().map(|r| r.length_px).fold(1.0, f64::max);
    let t = regions[0].tangent;
    regions[1..].iter().all(|r| {
        r.tangent.cross(t).abs() < 1e-12 && (r.start - regions[0].start).cross(t).abs() < 1e-9 * scale
    })
}

/// Pairwise limits on finger placements that the box LP applies at the box corners.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PairLimits {
    /// For pairs (0, 1), (1, 2), (2, 0) that can come closer than 2 fr: a unit direction m with
    /// m.(c_i - c_j) >= 2 fr required (a half-plane inside |c_i - c_j| >= 2 fr).
    close: [Option<Vec2>; 3],
    /// For pairs that can be farther apart than the span: the span, px.
    span_px: [Option<f64>; 3],
}

const PAIRS: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

impl PairLimits {
    fn none() -> Self {
        Self {
            close: [None; 3],
            span_px: [None; 3],
        }
    }

    fn new(regions: &[RegionLine; 3], settings: &SearchSettings) -> Self {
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

    fn any(&self) -> bool {
        self.close.iter().any(Option::is_some) || self.span_px.iter().any(Option::is_some)
    }

    fn without_span(&self) -> Self {
        Self {
            close: self.close,
            span_px: [None; 3],
        }
    }

    /// Add the limits as linear constraints at the four corners of each limited pair.
    fn add_to(&self, lp: &mut Lp, regions: &[RegionLine; 3], settings: &SearchSettings) {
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

#[cfg(test)]
mod tests;
