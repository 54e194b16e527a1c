//! The LPs' solver for the search: the dense simplex on the hot path (warm-started when only bounds
//! and the objective changed), clarabel as the reference and as the fallback when the dense simplex
//! breaks down numerically.

use super::{Searcher, Solver};
use crate::lp::{LpOutcome, LpStatus, solve_clarabel};

impl Searcher {
    /// Solve the LP in `self.lp` with `solver`: the optimum's objective, with x in `self.x`;
    /// None when infeasible (or unbounded, which these LPs are not).
    pub(super) fn solve(&mut self, solver: Solver) -> Option<f64> {
        self.solve_from(solver, false)
    }

    /// [`Searcher::solve`] for an LP that differs from the last one only in bounds and objective.
    pub(super) fn solve_again(&mut self, solver: Solver) -> Option<f64> {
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
