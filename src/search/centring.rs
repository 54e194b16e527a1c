//! Step 2 of the search, second pass: keeping half of the first pass's margin, the centring LP puts
//! the torque of the forces in the middle of its interval, and the placement puts every finger at
//! the same relative offset from its region's middle (all at the middle when the torque is centred).

use super::feasibility::Feasible;
use super::{RegionLine, SearchSettings, Searcher};
use crate::geometry::Vec2;

/// A force-closure placement from step 2 and forces in equilibrium there, f_i strictly inside cone i.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Existence {
    pub beta_px: [f64; 3],
    pub forces: [Vec2; 3],
}

impl Searcher {
    /// Step 2, second pass: from the first pass's optimum, a placement with room on all sides and
    /// its equilibrium forces (f_i, image frame); beta per finger, px.
    pub(super) fn centred(
        &mut self,
        regions: &[RegionLine; 3],
        settings: &SearchSettings,
        first: &Feasible,
    ) -> Existence {
        let Feasible {
            t,
            x: first,
            edges,
            k,
        } = *first;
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
        Existence { beta_px, forces }
    }
}
