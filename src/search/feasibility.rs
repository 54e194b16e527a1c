//! Step 2 of the search, first pass: the existence LP over the edge multipliers, exact and complete
//! (module doc of `search`): feasible with t > 0 iff some placement along the three regions is
//! force-closure, with the finger positions eliminated from the torque equation.

use super::{RegionLine, SearchSettings, Searcher};
use crate::cones::cone_edges;
use crate::geometry::Vec2;

/// Existence LP: t above this is a strictly positive equilibrium (multipliers sum to 1).
pub const EXISTENCE_TOL: f64 = 1e-9;

/// The first pass's optimum, which the centring pass starts from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Feasible {
    /// The margin: every edge multiplier is at least t.
    pub t: f64,
    /// alpha_0..alpha_5 (multipliers above t) and t, as the LP returned them.
    pub x: [f64; 7],
    /// Each finger's cone edges g+_i, g-_i.
    pub edges: [[Vec2; 2]; 3],
    /// k_i = l_i (t_i x n_i) / rho, the torque per unit of Z_i.
    pub k: [f64; 3],
}

impl Searcher {
    /// Step 2, first pass: the largest margin t of an equilibrium with every edge multiplier at
    /// least t, or None when no t above [`EXISTENCE_TOL`] exists (no placement is force-closure).
    ///
    /// Z is eliminated exactly (module doc): for fixed forces the torque equation
    /// tau(f) + sum_i k_i Z_i = 0 with k_i = l_i (t_i x n_i) / rho has a solution with
    /// 0 <= Z_i <= N_i iff -tau lies in [sum_i min(0, k_i) N_i, sum_i max(0, k_i) N_i]. With
    /// a_i = t + alpha_2i, b_i = t + alpha_2i+1 the LP is 7 variables, 3 equalities and 2
    /// inequalities instead of 13 variables and 19 rows.
    pub(super) fn feasibility(
        &mut self,
        regions: &[RegionLine; 3],
        settings: &SearchSettings,
    ) -> Option<Feasible> {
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
        let x = std::array::from_fn(|j| self.x.get(j).copied().unwrap_or(0.0));
        Some(Feasible { t, x, edges, k })
    }
}
