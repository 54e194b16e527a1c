//! Exact LP solver for the hot path: a two-phase, bounded-variable primal simplex on a dense tableau,
//! with Dantzig pricing that falls back to Bland's rule during degenerate stretches.
//!
//! Maths. Each `a.x <= b` row gets a slack s >= 0, so the rows read A x + S s = b with every variable
//! boxed, lower_j <= x_j <= upper_j (infinite sides allowed, s in [0, inf)). A non-basic variable sits
//! at one of its finite bounds (a free one at 0); the basic ones are x_B = B^-1 (b - N x_N). The solver
//! keeps the tableau T = B^-1 [A S | b] explicitly (rows first scaled to unit largest |a_ij|, c to
//! unit largest |c_j|) with two reduced-cost rows d = c - c_B T, updated by every pivot.
//!
//! - Start: non-basic x_j at lower_j if finite, else upper_j if finite, else 0. A `<=` row whose
//!   residual r = b - a.x_N is >= 0 starts with its slack basic; every other row (all `=` rows, and
//!   `<=` rows with r < 0) is multiplied by sign(r) and gets an artificial u >= 0 with u = |r|.
//! - Phase 1 maximises -sum(u). An artificial that leaves is dropped for good (its column is never
//!   stored). If sum(u) stays above [`FEASIBILITY_TOLERANCE`] the LP is infeasible. Artificials that
//!   are still basic at 0 are pivoted out on any usable column; a row with no usable column is a
//!   redundant equality and is deleted.
//! - Phase 2 maximises c.x. Entering: an improving reduced cost (|d_j| > [`OPTIMALITY_TOLERANCE`]) in a
//!   direction the variable can move; largest |d_j| (Dantzig), except after a run of more than
//!   [`DEGENERATE_RUN_BEFORE_BLAND`] degenerate steps, when the smallest index (Bland) enters until a
//!   step makes progress: a cycle, made of degenerate steps only, ends up under Bland's rule and
//!   cannot repeat. Ratio test: each basic variable stops at its bound, the entering
//!   one may flip to its opposite bound; among near-ties the leaving row is the largest |pivot|
//!   (Bland: smallest variable index). No limit at all means unbounded.
//! - The final basic values are recomputed from B^-1 b, and the answer is checked against the
//!   original rows and bounds ([`ACCURACY_TOLERANCE`]) before it is returned.
//! - [`DenseSolver::resolve`] solves an LP that differs from the last one only in bounds and
//!   objective from the last optimal tableau: an optimal basis stays primal feasible when no basic
//!   variable leaves its new bounds, so phase 1 is skipped and phase 2 starts with the new reduced
//!   costs d = c - c_B T (non-basic variables may then sit inside their bounds; the ratio test
//!   measures a bound flip from the current value).
//!
//! Cost: one pivot is O(rows x (variables + `<=` rows)); a 10-variable, 16-row LP takes about a
//! dozen pivots. The workspace is reused, so [`DenseSolver::solve`] allocates only when a problem is
//! larger than every earlier one.

use super::{Lp, LpError, LpOutcome, LpStatus, RowKind};

/// Tableau entries of at most this magnitude count as zero when choosing a pivot (rows are scaled to
/// unit largest coefficient, so this is relative to the row's scale).
pub const PIVOT_TOLERANCE: f64 = 1e-9;

/// A reduced cost must exceed this magnitude to count as improving (c is scaled to unit largest
/// coefficient).
pub const OPTIMALITY_TOLERANCE: f64 = 1e-9;

/// Phase 1 calls the LP infeasible when the artificials still sum to more than this times
/// (1 + the largest starting residual or right-hand side of the scaled rows).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-9;

/// The returned x must meet every row and bound within this, in the relative measure of
/// [`Lp::max_relative_violation`]; otherwise the solve is `Err(LpError::LostAccuracy)`.
pub const ACCURACY_TOLERANCE: f64 = 1e-7;

/// Ratio-test limits within this (relative) of the smallest one count as tied.
const TIE_TOLERANCE: f64 = 1e-12;

/// A step at most this long is degenerate and switches pricing to Bland's rule.
const DEGENERATE_STEP: f64 = 1e-12;

/// Degenerate steps in a row that Dantzig's rule may take before Bland's takes over: 8. Switching at
/// the first one (the textbook fallback) makes Bland's slow choices on every degenerate vertex of
/// the box LP, which costs the 40-gon plan 3 % of its instructions; real cycles are longer.
pub const DEGENERATE_RUN_BEFORE_BLAND: usize = 8;

/// Marks a variable that is not in the basis.
const NOT_BASIC: usize = usize::MAX;

/// Pivot cap of one solve: 100 + 20 x (rows + columns). Bland's rule already rules out cycling; the
/// cap turns any remaining numerical ping-pong into `Err(LpError::IterationLimit)`.
pub fn iteration_cap(n_rows: usize, n_columns: usize) -> usize {
    100 + 20 * (n_rows + n_columns)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Maximise -sum(artificials).
    One,
    /// Maximise c.x.
    Two,
}

/// Pricing and tie rules. Only the default is reachable outside this module's tests; the textbook
/// variants exist to show, in tests, that a degenerate LP really cycles and that the Bland fallback
/// is what ends the cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum PivotRules {
    /// Rows scaled, Dantzig entering with largest-|pivot| ties, Bland after a run of degenerate steps.
    #[default]
    DantzigThenBland,
    /// Rows unscaled (row scaling rescales slacks and so changes Dantzig's choices), Dantzig
    /// entering, smallest-index leaving on ties, never Bland.
    #[cfg(test)]
    TextbookDantzig,
    /// As `TextbookDantzig`, plus Bland after every degenerate step.
    #[cfg(test)]
    TextbookDantzigThenBland,
}

impl PivotRules {
    fn scales_rows(self) -> bool {
        self == PivotRules::DantzigThenBland
    }

    /// After how many degenerate steps in a row Bland's rule takes over (None: never).
    fn degenerate_steps_before_bland(self) -> Option<usize> {
        match self {
            PivotRules::DantzigThenBland => Some(DEGENERATE_RUN_BEFORE_BLAND),
            #[cfg(test)]
            PivotRules::TextbookDantzig => None,
            #[cfg(test)]
            PivotRules::TextbookDantzigThenBland => Some(0),
        }
    }

    fn breaks_ties_by_pivot_size(self) -> bool {
        self == PivotRules::DantzigThenBland
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PhaseEnd {
    Optimal,
    Unbounded,
}

/// A dense simplex with a reusable workspace: create once, call [`DenseSolver::solve`] per LP.
///
/// ```
/// use graspd::lp::{DenseSolver, Lp, LpStatus};
/// let mut solver = DenseSolver::new();
/// let mut lp = Lp::new(2);
/// for rhs in [1.0, 2.0] {
///     lp.reset(2);
///     // maximise x + y on the triangle x, y >= 0, x + y <= rhs
///     lp.maximise(&[1.0, 1.0]).set_all_bounds(0.0, f64::INFINITY).add_le(&[1.0, 1.0], rhs);
///     let LpStatus::Optimal { objective } = solver.solve(&lp)? else { panic!("bounded") };
///     assert!((objective - rhs).abs() < 1e-12 && solver.x().len() == 2);
/// }
/// # Ok::<(), graspd::lp::LpError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct DenseSolver {
    n_vars: usize,
    /// Structural variables, then one slack per `<=` row.
    n_columns: usize,
    /// Active rows; redundant equalities are deleted after phase 1.
    n_rows: usize,
    /// Rows of the LP last loaded (before any deletion).
    loaded_rows: usize,
    /// n_columns + 1: the last entry of each tableau row is (B^-1 b)_i.
    stride: usize,
    tableau: Vec<f64>,
    pivot_row: Vec<f64>,
    phase1_cost: Vec<f64>,
    phase2_cost: Vec<f64>,
    phase1_active: bool,
    /// Bounds and values of columns, then of one artificial per original row.
    lower: Vec<f64>,
    upper: Vec<f64>,
    value: Vec<f64>,
    /// Variable basic in each row.
    basis: Vec<usize>,
    /// Row of each basic variable, NOT_BASIC otherwise.
    row_of: Vec<usize>,
    /// Ratio-test scratch: each row's step limit (+inf when it does not limit) and the bound hit.
    limits: Vec<(f64, f64)>,
    x: Vec<f64>,
    /// `refresh_basic_values` scratch: (column, value) of the non-basic columns away from zero.
    nonzero_nonbasic: Vec<(usize, f64)>,
    iterations: usize,
    rules: PivotRules,
    /// The last solve ended optimal, so its tableau can seed [`DenseSolver::resolve`].
    warm: bool,
}

/// Solves `lp` with a fresh [`DenseSolver`]; use a kept solver in loops to skip the allocations.
pub fn solve_dense(lp: &Lp) -> Result<LpOutcome, LpError> {
    let mut solver = DenseSolver::new();
    Ok(match solver.solve(lp)? {
        LpStatus::Optimal { objective } => LpOutcome::Optimal {
            x: solver.x,
            objective,
        },
        LpStatus::Infeasible => LpOutcome::Infeasible,
        LpStatus::Unbounded => LpOutcome::Unbounded,
    })
}

impl DenseSolver {
    pub fn new() -> Self {
        DenseSolver::default()
    }

    /// The optimal x of the last solve when it returned `Optimal`, empty otherwise.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Pivots and bound flips taken by the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Solves `lp`; the solution vector is then in [`DenseSolver::x`].
    pub fn solve(&mut self, lp: &Lp) -> Result<LpStatus, LpError> {
        self.warm = false;
        let status = self.solve_cold(lp)?;
        self.warm = matches!(status, LpStatus::Optimal { .. });
        Ok(status)
    }

    /// Solves `lp`, which must have the rows of the LP solved last and differ from it only in its
    /// bounds and objective, starting from that solve's optimal basis: the basis stays, the
    /// non-basic variables move to their new bounds, and phase 2 starts at once with the new
    /// reduced costs d = c - c_B T. A cold [`DenseSolver::solve`] is made instead when the last
    /// solve did not end optimal, when the shape differs, or when the new bounds leave a basic
    /// variable outside its bounds (the old basis is then not primal feasible).
    pub fn resolve(&mut self, lp: &Lp) -> Result<LpStatus, LpError> {
        if !self.warm || lp.n_vars() != self.n_vars || lp.n_rows() != self.loaded_rows {
            return self.solve(lp);
        }
        self.warm = false;
        lp.check()?;
        if lp.has_crossed_bounds() {
            return Ok(LpStatus::Infeasible);
        }
        self.x.clear();
        self.iterations = 0;
        for j in 0..self.n_vars {
            let (lower, upper) = (lp.lower()[j], lp.upper()[j]);
            self.lower[j] = lower;
            self.upper[j] = upper;
            if self.row_of[j] == NOT_BASIC {
                self.value[j] = self.value[j].clamp(lower, upper);
            }
        }
        self.refresh_basic_values();
        let outside = self.basis[..self.n_rows].iter().any(|&var| {
            let value = self.value[var];
            value < self.lower[var] - FEASIBILITY_TOLERANCE * (1.0 + self.lower[var].abs())
                || value > self.upper[var] + FEASIBILITY_TOLERANCE * (1.0 + self.upper[var].abs())
        });
        if outside {
            return self.solve(lp);
        }
        let objective_scale = max_abs(lp.objective());
        let scale = if objective_scale > 0.0 {
            1.0 / objective_scale
        } else {
            0.0
        };
        let costs = |var: usize| {
            if var < self.n_vars {
                scale * lp.objective()[var]
            } else {
                0.0
            }
        };
        let mut reduced: Vec<f64> = std::mem::take(&mut self.phase2_cost);
        for (j, d) in reduced.iter_mut().enumerate() {
            *d = costs(j);
        }
        for (tableau_row, &var) in self
            .tableau
            .chunks_exact(self.stride)
            .zip(&self.basis[..self.n_rows])
        {
            let c = costs(var);
            if c != 0.0 {
                for (d, entry) in reduced.iter_mut().zip(tableau_row) {
                    *d -= c * entry;
                }
            }
        }
        for &var in &self.basis[..self.n_rows] {
            reduced[var] = 0.0;
        }
        self.phase2_cost = reduced;
        let cap = iteration_cap(self.n_rows, self.n_columns);
        let status = self.finish(lp, cap)?;
        self.warm = matches!(status, LpStatus::Optimal { .. });
        Ok(status)
    }

    fn solve_cold(&mut self, lp: &Lp) -> Result<LpStatus, LpError> {
        self.x.clear();
        self.iterations = 0;
        lp.check()?;
        if lp.has_crossed_bounds() {
            return Ok(LpStatus::Infeasible);
        }
        let residual_scale = self.load(lp);
        let cap = iteration_cap(self.n_rows, self.n_columns);

        if self.phase1_active {
            if self.run(Phase::One, cap)? == PhaseEnd::Unbounded {
                // -sum(artificials) <= 0 cannot grow without limit: only rounding gets here.
                return Err(LpError::NumericalBreakdown {
                    reason: "phase 1 found an unbounded ray",
                });
            }
            let infeasibility: f64 = (0..self.n_rows)
                .filter(|&i| self.basis[i] >= self.n_columns)
                .map(|i| self.value[self.basis[i]])
                .sum();
            if infeasibility > FEASIBILITY_TOLERANCE * residual_scale {
                return Ok(LpStatus::Infeasible);
            }
            self.drive_out_artificials();
            self.phase1_active = false;
            self.refresh_basic_values();
        }
        self.finish(lp, cap)
    }

    /// Phase 2 from a feasible basis, then the answer checked against `lp`.
    fn finish(&mut self, lp: &Lp, cap: usize) -> Result<LpStatus, LpError> {
        if self.run(Phase::Two, cap)? == PhaseEnd::Unbounded {
            return Ok(LpStatus::Unbounded);
        }
        self.refresh_basic_values();

        self.x.extend_from_slice(&self.value[..self.n_vars]);
        let violation = lp.max_relative_violation(&self.x);
        if violation.is_nan() || violation > ACCURACY_TOLERANCE {
            self.x.clear();
            return Err(LpError::LostAccuracy { violation });
        }
        Ok(LpStatus::Optimal {
            objective: lp.objective_value(&self.x),
        })
    }

    /// Builds the starting tableau; returns the scale that phase 1's infeasibility is compared with.
    fn load(&mut self, lp: &Lp) -> f64 {
        let n_vars = lp.n_vars();
        // Counted through `rows()` so that tableau rows and loaded rows cannot disagree.
        let n_rows = lp.rows().count();
        let n_le = lp
            .kinds()
            .iter()
            .filter(|&&kind| kind == RowKind::LessEqual)
            .count();
        self.n_vars = n_vars;
        self.n_columns = n_vars + n_le;
        self.n_rows = n_rows;
        self.loaded_rows = n_rows;
        self.stride = self.n_columns + 1;
        let n_all = self.n_columns + n_rows;

        refill(&mut self.tableau, n_rows * self.stride, 0.0);
        refill(&mut self.pivot_row, self.stride, 0.0);
        refill(&mut self.lower, n_all, 0.0);
        refill(&mut self.upper, n_all, f64::INFINITY);
        refill(&mut self.value, n_all, 0.0);
        refill(&mut self.row_of, n_all, NOT_BASIC);
        refill(&mut self.basis, n_rows, NOT_BASIC);
        refill(&mut self.phase1_cost, self.n_columns, 0.0);
        refill(&mut self.phase2_cost, self.n_columns, 0.0);
        self.phase1_active = false;

        for j in 0..n_vars {
            let (lower, upper) = (lp.lower()[j], lp.upper()[j]);
            self.lower[j] = lower;
            self.upper[j] = upper;
            self.value[j] = if lower.is_finite() {
                lower
            } else if upper.is_finite() {
                upper
            } else {
                0.0
            };
        }
        let objective_scale = max_abs(lp.objective());
        if objective_scale > 0.0 {
            for (cost, c) in self.phase2_cost.iter_mut().zip(lp.objective()) {
                *cost = c / objective_scale;
            }
        }

        let mut residual_scale = 1.0_f64;
        let mut next_slack = n_vars;
        for (i, row) in lp.rows().enumerate() {
            // One pass for the row's largest |a_j| and its activity a.x at the starting point.
            let (mut largest, mut activity) = (0.0_f64, 0.0_f64);
            for (a, v) in row.coefficients.iter().zip(&self.value[..n_vars]) {
                largest = largest.max(a.abs());
                activity += a * v;
            }
            let row_scale = if largest > 0.0 && self.rules.scales_rows() {
                1.0 / largest
            } else {
                1.0
            };
            let residual = row_scale * (row.rhs - activity);
            residual_scale = residual_scale
                .max(1.0 + residual.abs())
                .max(1.0 + (row_scale * row.rhs).abs());

            let slack = match row.kind {
                RowKind::LessEqual => {
                    next_slack += 1;
                    Some(next_slack - 1)
                }
                RowKind::Equal => None,
            };
            let slack_is_feasible = slack.is_some() && residual >= 0.0;
            let sign = if residual >= 0.0 { 1.0 } else { -1.0 };
            let start = i * self.stride;
            let tableau_row = &mut self.tableau[start..start + self.stride];
            for (entry, a) in tableau_row.iter_mut().zip(row.coefficients) {
                *entry = sign * row_scale * a;
            }
            if let Some(slack) = slack {
                tableau_row[slack] = sign;
            }
            tableau_row[self.n_columns] = sign * row_scale * row.rhs;

            let basic = match slack {
                Some(slack) if slack_is_feasible => slack,
                _ => {
                    for (cost, entry) in self.phase1_cost.iter_mut().zip(tableau_row.iter()) {
                        *cost += entry;
                    }
                    self.phase1_active = true;
                    self.n_columns + i
                }
            };
            self.value[basic] = residual.abs();
            self.basis[i] = basic;
            self.row_of[basic] = i;
        }
        residual_scale
    }

    /// Simplex iterations of one phase until optimal or unbounded.
    fn run(&mut self, phase: Phase, cap: usize) -> Result<PhaseEnd, LpError> {
        let mut bland = false;
        let mut degenerate_run = 0usize;
        loop {
            let Some((entering, direction)) = self.choose_entering(phase, bland) else {
                return Ok(PhaseEnd::Optimal);
            };
            if self.iterations >= cap {
                return Err(LpError::IterationLimit {
                    iterations: self.iterations,
                });
            }
            let (step, leaving) = self.ratio_test(entering, direction, bland);
            if step == f64::INFINITY {
                return Ok(PhaseEnd::Unbounded);
            }
            self.iterations += 1;

            let rows = self
                .tableau
                .chunks_exact(self.stride)
                .zip(&self.basis)
                .take(self.n_rows);
            for (tableau_row, &basic) in rows {
                let entry = tableau_row[entering];
                if entry != 0.0 {
                    self.value[basic] -= step * direction * entry;
                }
            }
            match leaving {
                Some((row, bound)) => {
                    self.value[entering] += step * direction;
                    self.value[self.basis[row]] = bound;
                    self.pivot(row, entering);
                }
                None => {
                    self.value[entering] = if direction > 0.0 {
                        self.upper[entering]
                    } else {
                        self.lower[entering]
                    };
                }
            }
            degenerate_run = if step <= DEGENERATE_STEP {
                degenerate_run + 1
            } else {
                0
            };
            bland = self
                .rules
                .degenerate_steps_before_bland()
                .is_some_and(|allowed| degenerate_run > allowed);
        }
    }

    /// An improving non-basic column and the direction (+1 up, -1 down) it moves in, if any.
    fn choose_entering(&self, phase: Phase, bland: bool) -> Option<(usize, f64)> {
        let cost = match phase {
            Phase::One => &self.phase1_cost,
            Phase::Two => &self.phase2_cost,
        };
        let mut best: Option<(usize, f64)> = None;
        let mut best_gain = 0.0;
        let n = cost.len();
        let (row_of, lower, upper, value) = (
            &self.row_of[..n],
            &self.lower[..n],
            &self.upper[..n],
            &self.value[..n],
        );
        for j in 0..n {
            let reduced_cost = cost[j];
            // Basic and fixed columns never enter (fixed ones fail lower < upper).
            if reduced_cost.abs() <= OPTIMALITY_TOLERANCE || row_of[j] != NOT_BASIC {
                continue;
            }
            let direction = if reduced_cost > 0.0 && value[j] < upper[j] {
                1.0
            } else if reduced_cost < 0.0 && value[j] > lower[j] {
                -1.0
            } else {
                continue;
            };
            if bland {
                return Some((j, direction));
            }
            if reduced_cost.abs() > best_gain {
                best_gain = reduced_cost.abs();
                best = Some((j, direction));
            }
        }
        best
    }

    /// How far the entering column can move, and the leaving row with the bound its basic variable
    /// stops at (`None`: the entering variable flips to its other bound, or the step is infinite).
    fn ratio_test(&mut self, entering: usize, direction: f64, bland: bool) -> (f64, Option<(usize, f64)>) {
        // A non-basic variable sits at a bound, or inside its bounds after `resolve` moved them.
        let flip = if direction > 0.0 {
            self.upper[entering] - self.value[entering]
        } else {
            self.value[entering] - self.lower[entering]
        };
        let mut smallest = f64::INFINITY;
        let n_rows = self.n_rows;
        if self.limits.len() < n_rows {
            self.limits.resize(n_rows, (f64::INFINITY, 0.0));
        }
        for i in 0..n_rows {
            let limit = self.row_limit(i, entering, direction);
            smallest = smallest.min(limit.0);
            self.limits[i] = limit;
        }
        // Neither is NaN: flip is +inf when a side is open, and limits are >= 0 or +inf.
        if smallest >= flip {
            return (flip, None);
        }
        let window = smallest + TIE_TOLERANCE * (1.0 + smallest);
        let smallest_index_ties = bland || !self.rules.breaks_ties_by_pivot_size();
        let mut chosen: Option<(usize, f64, f64)> = None;
        for (i, &(limit, bound)) in self.limits[..n_rows].iter().enumerate() {
            if limit > window {
                continue;
            }
            let size = self.tableau[i * self.stride + entering].abs();
            let better = match chosen {
                None => true,
                Some((row, _, _)) if smallest_index_ties => self.basis[i] < self.basis[row],
                Some((_, _, best_size)) => size > best_size,
            };
            if better {
                chosen = Some((i, bound, size));
            }
        }
        match chosen {
            Some((row, bound, _)) => (smallest, Some((row, bound))),
            None => (flip, None),
        }
    }

    /// Step at which row i's basic variable reaches a bound as the entering column moves, with that
    /// bound; the step is +inf when the row does not limit it.
    fn row_limit(&self, i: usize, entering: usize, direction: f64) -> (f64, f64) {
        let rate = direction * self.tableau[i * self.stride + entering];
        let var = self.basis[i];
        if rate > PIVOT_TOLERANCE && self.lower[var].is_finite() {
            (
                (self.value[var] - self.lower[var]).max(0.0) / rate,
                self.lower[var],
            )
        } else if rate < -PIVOT_TOLERANCE && self.upper[var].is_finite() {
            (
                (self.upper[var] - self.value[var]).max(0.0) / -rate,
                self.upper[var],
            )
        } else {
            (f64::INFINITY, 0.0)
        }
    }

    /// Gauss-Jordan pivot on (row, column): `column` becomes basic in `row`.
    fn pivot(&mut self, row: usize, column: usize) {
        let stride = self.stride;
        let start = row * stride;
        let inverse = 1.0 / self.tableau[start + column];
        for (target, entry) in self
            .pivot_row
            .iter_mut()
            .zip(&self.tableau[start..start + stride])
        {
            *target = entry * inverse;
        }
        self.pivot_row[column] = 1.0;
        for (i, tableau_row) in self
            .tableau
            .chunks_exact_mut(stride)
            .take(self.n_rows)
            .enumerate()
        {
            if i == row {
                tableau_row.copy_from_slice(&self.pivot_row);
                continue;
            }
            let factor = tableau_row[column];
            if factor != 0.0 {
                for (entry, p) in tableau_row.iter_mut().zip(&self.pivot_row) {
                    *entry -= factor * p;
                }
                tableau_row[column] = 0.0;
            }
        }
        if self.phase1_active {
            eliminate(&mut self.phase1_cost, &self.pivot_row, column);
        }
        eliminate(&mut self.phase2_cost, &self.pivot_row, column);
        let leaving = self.basis[row];
        self.row_of[leaving] = NOT_BASIC;
        self.basis[row] = column;
        self.row_of[column] = row;
    }

    /// After phase 1: swaps every artificial still basic (at value ~0) for a real column, or deletes
    /// its row when no column has a usable entry there (the row repeats others).
    fn drive_out_artificials(&mut self) {
        let mut i = 0;
        while i < self.n_rows {
            let artificial = self.basis[i];
            if artificial < self.n_columns {
                i += 1;
                continue;
            }
            let start = i * self.stride;
            let mut best: Option<(usize, f64)> = None;
            for j in 0..self.n_columns {
                let size = self.tableau[start + j].abs();
                if self.row_of[j] == NOT_BASIC
                    && size > PIVOT_TOLERANCE
                    && best.is_none_or(|(_, best_size)| size > best_size)
                {
                    best = Some((j, size));
                }
            }
            self.value[artificial] = 0.0;
            match best {
                Some((column, _)) => {
                    self.pivot(i, column);
                    i += 1;
                }
                None => {
                    let last = self.n_rows - 1;
                    if i != last {
                        let (head, tail) = self.tableau.split_at_mut(last * self.stride);
                        head[start..start + self.stride].copy_from_slice(&tail[..self.stride]);
                        self.basis[i] = self.basis[last];
                        self.row_of[self.basis[i]] = i;
                    }
                    self.row_of[artificial] = NOT_BASIC;
                    self.n_rows = last;
                }
            }
        }
    }

    /// x_B = B^-1 b - sum over non-basic j of T_j x_j, removing the drift of incremental updates.
    ///
    /// The non-basic columns at nonzero values are listed once (they are the same for every row), and
    /// each row subtracts their terms in increasing column order.
    fn refresh_basic_values(&mut self) {
        self.nonzero_nonbasic.clear();
        for j in 0..self.n_columns {
            if self.row_of[j] == NOT_BASIC && self.value[j] != 0.0 {
                self.nonzero_nonbasic.push((j, self.value[j]));
            }
        }
        for i in 0..self.n_rows {
            let row = &self.tableau[i * self.stride..(i + 1) * self.stride];
            let mut value = row[self.n_columns];
            for &(j, x) in &self.nonzero_nonbasic {
                value -= row[j] * x;
            }
            self.value[self.basis[i]] = value;
        }
    }
}

/// cost -= cost[column] * pivot_row, so that cost[column] becomes 0 (a reduced-cost row update).
fn eliminate(cost: &mut [f64], pivot_row: &[f64], column: usize) {
    let factor = cost[column];
    if factor != 0.0 {
        for (entry, p) in cost.iter_mut().zip(pivot_row) {
            *entry -= factor * p;
        }
        cost[column] = 0.0;
    }
}

/// `buffer` becomes `len` copies of `value`, keeping its allocation: existing entries are
/// overwritten by `fill` (a plain store loop), and the slower `resize` only runs when it grows.
fn refill<T: Copy>(buffer: &mut Vec<T>, len: usize, value: T) {
    buffer.truncate(len);
    buffer.fill(value);
    buffer.resize(len, value);
}

fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |largest: f64, v| largest.max(v.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed optima are vertices, so the exact solver must hit them to rounding.
    const EXACT_TOLERANCE: f64 = 1e-9;

    fn optimal(lp: &Lp) -> (Vec<f64>, f64) {
        match solve_dense(lp) {
            Ok(LpOutcome::Optimal { x, objective }) => {
                let violation = lp.max_relative_violation(&x);
                assert!(violation <= EXACT_TOLERANCE, "violation {violation:e}");
                assert!((lp.objective_value(&x) - objective).abs() <= EXACT_TOLERANCE);
                (x, objective)
            }
            other => panic!("expected an optimum, got {other:?}"),
        }
    }

    fn assert_close(got: f64, want: f64) {
        assert!(
            (got - want).abs() <= EXACT_TOLERANCE * (1.0 + want.abs()),
            "got {got}, want {want}"
        );
    }

    #[test]
    fn textbook_two_variable_lp_reaches_the_vertex_two_six() {
        let mut lp = Lp::new(2);
        lp.maximise(&[3.0, 5.0]).set_all_bounds(0.0, f64::INFINITY);
        lp.add_le(&[1.0, 0.0], 4.0)
            .add_le(&[0.0, 2.0], 12.0)
            .add_le(&[3.0, 2.0], 18.0);
        let (x, objective) = optimal(&lp);
        assert_close(objective, 36.0);
        assert_close(x[0], 2.0);
        assert_close(x[1], 6.0);
    }

    #[test]
    fn klee_minty_cubes_of_dimension_two_to_eight_reach_the_top_vertex() {
        // maximise sum 10^(n-j) x_j  s.t.  2 sum_{j<i} 10^(i-j) x_j + x_i <= 100^(i-1), x >= 0;
        // optimum x = (0, .., 0, 100^(n-1)), where Dantzig's rule visits every vertex.
        for n in 2..=8 {
            let mut lp = Lp::new(n);
            let objective: Vec<f64> = (0..n).map(|j| 10f64.powi((n - 1 - j) as i32)).collect();
            lp.maximise(&objective).set_all_bounds(0.0, f64::INFINITY);
            for i in 0..n {
                let mut row = vec![0.0; n];
                for (j, entry) in row.iter_mut().enumerate().take(i) {
                    *entry = 2.0 * 10f64.powi((i - j) as i32);
                }
                row[i] = 1.0;
                lp.add_le(&row, 100f64.powi(i as i32));
            }
            let (x, value) = optimal(&lp);
            let top = 100f64.powi(n as i32 - 1);
            assert_close(value, top);
            assert_close(x[n - 1], top);
            assert!(
                x[..n - 1].iter().all(|v| v.abs() <= EXACT_TOLERANCE * top),
                "n = {n}: {x:?}"
            );
        }
    }

    /// Beale (1955): minimise -3/4 x4 + 20 x5 - 1/2 x6 + 6 x7 (maximised negated) over two degenerate
    /// rows and x6 <= 1; optimum x = (1, 0, 1, 0), value 5/4.
    fn beale_cycling_example() -> (Lp, [f64; 4], f64) {
        let mut lp = Lp::new(4);
        lp.maximise(&[0.75, -20.0, 0.5, -6.0])
            .set_all_bounds(0.0, f64::INFINITY);
        lp.add_le(&[0.25, -8.0, -1.0, 9.0], 0.0)
            .add_le(&[0.5, -12.0, -0.5, 3.0], 0.0);
        lp.add_le(&[0.0, 0.0, 1.0, 0.0], 1.0);
        (lp, [1.0, 0.0, 1.0, 0.0], 1.25)
    }

    /// Chvatal (Linear Programming, ch. 3): maximise 10x1 - 57x2 - 9x3 - 24x4 over two degenerate
    /// rows and x1 <= 1; optimum x = (1, 0, 1, 0), value 1.
    fn chvatal_cycling_example() -> (Lp, [f64; 4], f64) {
        let mut lp = Lp::new(4);
        lp.maximise(&[10.0, -57.0, -9.0, -24.0])
            .set_all_bounds(0.0, f64::INFINITY);
        lp.add_le(&[0.5, -5.5, -2.5, 9.0], 0.0)
            .add_le(&[0.5, -1.5, -0.5, 1.0], 0.0);
        lp.add_le(&[1.0, 0.0, 0.0, 0.0], 1.0);
        (lp, [1.0, 0.0, 1.0, 0.0], 1.0)
    }

    #[test]
    fn beale_and_chvatal_examples_cycle_under_textbook_dantzig_until_the_iteration_cap() {
        for (lp, _, _) in [beale_cycling_example(), chvatal_cycling_example()] {
            let mut solver = DenseSolver {
                rules: PivotRules::TextbookDantzig,
                ..DenseSolver::default()
            };
            let cap = iteration_cap(3, 7);
            assert_eq!(
                solver.solve(&lp),
                Err(LpError::IterationLimit { iterations: cap })
            );
        }
    }

    #[test]
    fn textbook_dantzig_with_the_bland_fallback_ends_both_cycles_at_the_optimum() {
        for (lp, want_x, want_objective) in [beale_cycling_example(), chvatal_cycling_example()] {
            let mut solver = DenseSolver {
                rules: PivotRules::TextbookDantzigThenBland,
                ..DenseSolver::default()
            };
            match solver.solve(&lp) {
                Ok(LpStatus::Optimal { objective }) => assert_close(objective, want_objective),
                other => panic!("expected an optimum, got {other:?}"),
            }
            for (got, want) in solver.x().iter().zip(want_x) {
                assert_close(*got, want);
            }
        }
    }

    #[test]
    fn default_rules_solve_both_cycling_examples() {
        for (lp, want_x, want_objective) in [beale_cycling_example(), chvatal_cycling_example()] {
            let (x, objective) = optimal(&lp);
            assert_close(objective, want_objective);
            for (got, want) in x.iter().zip(want_x) {
                assert_close(*got, want);
            }
        }
    }

    #[test]
    fn many_rows_through_the_optimal_vertex_still_give_that_vertex() {
        // Ten rows all pass through (1, 1); the objective's direction picks that vertex uniquely.
        let mut lp = Lp::new(2);
        lp.maximise(&[1.0, 1.0]).set_all_bounds(0.0, f64::INFINITY);
        for k in 0..10 {
            let slope = 0.25 + 0.25 * f64::from(k);
            lp.add_le(&[slope, 1.0], slope + 1.0)
                .add_le(&[1.0, slope], slope + 1.0);
        }
        lp.add_le(&[1.0, 1.0], 2.0);
        let (x, objective) = optimal(&lp);
        assert_close(objective, 2.0);
        assert_close(x[0], 1.0);
        assert_close(x[1], 1.0);
    }

    #[test]
    fn pairwise_sum_rows_of_a_complete_graph_reach_the_half_integral_optimum() {
        // x_i + x_j <= 1 for all pairs of 5, x >= 0: every integral vertex is degenerate and the
        // optimum is x = 1/2 everywhere, value 5/2.
        let n = 5;
        let mut lp = Lp::new(n);
        lp.maximise(&vec![1.0; n]).set_all_bounds(0.0, f64::INFINITY);
        for i in 0..n {
            for j in i + 1..n {
                lp.add_le_terms(&[(i, 1.0), (j, 1.0)], 1.0);
            }
        }
        let (x, objective) = optimal(&lp);
        assert_close(objective, 2.5);
        assert!(x.iter().all(|v| (v - 0.5).abs() <= EXACT_TOLERANCE), "{x:?}");
    }

    #[test]
    fn contradictory_rows_are_infeasible() {
        let mut lp = Lp::new(2);
        lp.maximise(&[1.0, 0.0]).set_all_bounds(0.0, f64::INFINITY);
        lp.add_le(&[1.0, 1.0], 1.0).add_ge(&[1.0, 1.0], 2.0);
        assert_eq!(solve_dense(&lp), Ok(LpOutcome::Infeasible));
    }

    #[test]
    fn crossed_bounds_are_infeasible() {
        let mut lp = Lp::new(2);
        lp.set_bounds(1, 2.0, 1.0);
        assert_eq!(solve_dense(&lp), Ok(LpOutcome::Infeasible));
    }

    #[test]
    fn inconsistent_equalities_are_infeasible() {
        let mut lp = Lp::new(2);
        lp.add_eq(&[1.0, 1.0], 2.0).add_eq(&[2.0, 2.0], 5.0);
        assert_eq!(solve_dense(&lp), Ok(LpOutcome::Infeasible));
    }

    #[test]
    fn objective_growing_along_a_feasible_ray_is_unbounded() {
        let mut lp = Lp::new(2);
        lp.maximise(&[1.0, 0.0]).set_all_bounds(0.0, f64::INFINITY);
        lp.add_le(&[1.0, -1.0], 1.0);
        assert_eq!(solve_dense(&lp), Ok(LpOutcome::Unbounded));
    }

    #[test]
    fn free_variables_find_the_minimum_of_a_sum_of_absolute_values() {
        // maximise -(t1 + t2) with t1 >= |x - 3|, t2 >= |x + 1|: value -4 for any x in [-1, 3].
        let (x, t1, t2) = (0, 1, 2);
        let mut lp = Lp::new(3);
        lp.maximise_terms(&[(t1, -1.0), (t2, -1.0)]);
        lp.add_ge_terms(&[(t1, 1.0), (x, -1.0)], -3.0)
            .add_ge_terms(&[(t1, 1.0), (x, 1.0)], 3.0);
        lp.add_ge_terms(&[(t2, 1.0), (x, -1.0)], 1.0)
            .add_ge_terms(&[(t2, 1.0), (x, 1.0)], -1.0);
        let (solution, objective) = optimal(&lp);
        assert_close(objective, -4.0);
        assert!((-1.0 - EXACT_TOLERANCE..=3.0 + EXACT_TOLERANCE).contains(&solution[x]));
    }

    #[test]
    fn free_variable_unbounded_below_is_detected() {
        let mut lp = Lp::new(2);
        lp.maximise(&[-1.0, 0.0])
            .add_le(&[1.0, 1.0], 1.0)
            .set_bounds(1, 0.0, 1.0);
        assert_eq!(solve_dense(&lp), Ok(LpOutcome::Unbounded));
    }

    #[test]
    fn equality_only_system_of_free_variables_returns_its_unique_solution() {
        // x + y + z = 6, x - y = 1, y + z = 3.5  =>  x = 2.5, y = 1.5, z = 2.
        let mut lp = Lp::new(3);
        lp.maximise(&[1.0, -2.0, 0.5]);
        lp.add_eq(&[1.0, 1.0, 1.0], 6.0)
            .add_eq(&[1.0, -1.0, 0.0], 1.0)
            .add_eq(&[0.0, 1.0, 1.0], 3.5);
        let (x, objective) = optimal(&lp);
        for (got, want) in x.iter().zip([2.5, 1.5, 2.0]) {
            assert_close(*got, want);
        }
        assert_close(objective, 2.5 - 3.0 + 1.0);
    }

    #[test]
    fn redundant_equalities_are_dropped_without_changing_the_solution() {
        let mut lp = Lp::new(2);
        lp.maximise(&[1.0, 2.0]);
        lp.add_eq(&[1.0, 1.0], 2.0)
            .add_eq(&[2.0, 2.0], 4.0)
            .add_eq(&[-3.0, -3.0], -6.0);
        lp.add_eq(&[1.0, -1.0], 0.0).add_eq(&[0.0, 0.0], 0.0);
        let (x, objective) = optimal(&lp);
        assert_close(x[0], 1.0);
        assert_close(x[1], 1.0);
        assert_close(objective, 3.0);
    }

    #[test]
    fn fixed_variable_keeps_its_value() {
        let mut lp = Lp::new(2);
        lp.maximise(&[1.0, 1.0])
            .set_bounds(0, 0.75, 0.75)
            .set_bounds(1, 0.0, f64::INFINITY);
        lp.add_le(&[1.0, 1.0], 2.0);
        let (x, objective) = optimal(&lp);
        assert_close(x[0], 0.75);
        assert_close(objective, 2.0);
    }

    #[test]
    fn lp_without_rows_sits_on_the_bounds_its_objective_prefers() {
        let mut lp = Lp::new(3);
        lp.maximise(&[1.0, -2.0, 0.0])
            .set_bounds(0, -1.0, 4.0)
            .set_bounds(1, -3.0, 5.0);
        let (x, objective) = optimal(&lp);
        assert_close(x[0], 4.0);
        assert_close(x[1], -3.0);
        assert_close(objective, 10.0);
        lp.set_bounds(1, f64::NEG_INFINITY, 5.0);
        assert_eq!(solve_dense(&lp), Ok(LpOutcome::Unbounded));
    }

    #[test]
    fn lp_with_no_variables_is_decided_by_its_constant_rows() {
        let mut lp = Lp::new(0);
        lp.add_le(&[], 1.0);
        assert_eq!(
            solve_dense(&lp),
            Ok(LpOutcome::Optimal {
                x: vec![],
                objective: 0.0
            })
        );
        lp.add_le(&[], -1.0);
        assert_eq!(solve_dense(&lp), Ok(LpOutcome::Infeasible));
    }

    #[test]
    fn zero_objective_returns_a_feasible_point() {
        let mut lp = Lp::new(2);
        lp.add_ge(&[1.0, 1.0], 3.0)
            .add_le(&[1.0, -1.0], -1.0)
            .set_all_bounds(-5.0, 5.0);
        let (_, objective) = optimal(&lp);
        assert_close(objective, 0.0);
    }

    #[test]
    fn malformed_builder_calls_come_back_as_the_first_defect() {
        let mut lp = Lp::new(2);
        lp.add_le(&[1.0], 1.0).add_le(&[f64::NAN, 0.0], 1.0);
        assert_eq!(
            solve_dense(&lp),
            Err(LpError::WrongLength {
                what: "constraint row",
                got: 1,
                n_vars: 2
            })
        );
        let mut lp = Lp::new(2);
        lp.add_eq_terms(&[(2, 1.0)], 0.0);
        assert_eq!(
            solve_dense(&lp),
            Err(LpError::VariableOutOfRange {
                what: "constraint row",
                index: 2,
                n_vars: 2
            })
        );
        let mut lp = Lp::new(2);
        lp.set_bounds(1, f64::INFINITY, f64::INFINITY);
        assert!(matches!(
            solve_dense(&lp),
            Err(LpError::NotFinite {
                what: "lower bound",
                index: 1,
                ..
            })
        ));
        let mut lp = Lp::new(2);
        lp.add_le(&[1.0, 1.0], f64::NAN);
        assert!(matches!(
            solve_dense(&lp),
            Err(LpError::NotFinite {
                what: "right-hand side",
                ..
            })
        ));
    }

    /// Three contacts at 90, 210 and 330 degrees on the unit circle, normals to the centre, friction
    /// edges n +- mu t; variables a_i, b_i (edge multipliers), Z_i, t. By symmetry the balanced,
    /// normalised grasp with all multipliers equal exists, so max t = min(a, b) = 1/6.
    #[test]
    fn symmetric_three_contact_friction_lp_has_all_multipliers_at_one_sixth() {
        let mu = 0.4_f64;
        let (a, b, z, t) = (0, 3, 6, 9);
        let mut lp = Lp::new(10);
        lp.maximise_terms(&[(t, 1.0)]);
        for i in 0..6 {
            lp.set_bounds(i, 0.0, f64::INFINITY);
        }
        let mut force_x = Vec::new();
        let mut force_y = Vec::new();
        let mut torque = Vec::new();
        for i in 0..3 {
            let angle = (90.0 + 120.0 * i as f64).to_radians();
            let normal = (-angle.cos(), -angle.sin());
            let tangent = (-normal.1, normal.0);
            for (var, sign) in [(a + i, 1.0), (b + i, -1.0)] {
                force_x.push((var, normal.0 + sign * mu * tangent.0));
                force_y.push((var, normal.1 + sign * mu * tangent.1));
                torque.push((var, sign * mu));
            }
            let length = 1.0 + i as f64;
            lp.set_bounds(z + i, 0.0, f64::INFINITY);
            lp.add_le_terms(&[(z + i, 1.0), (a + i, -length), (b + i, -length)], 0.0);
            lp.add_ge_terms(&[(a + i, 1.0), (t, -1.0)], 0.0)
                .add_ge_terms(&[(b + i, 1.0), (t, -1.0)], 0.0);
        }
        torque.extend([(z, 1.0), (z + 1, -1.0)]);
        lp.add_eq_terms(&force_x, 0.0)
            .add_eq_terms(&force_y, 0.0)
            .add_eq_terms(&torque, 0.0);
        lp.add_eq_terms(&(0..6).map(|var| (var, 1.0)).collect::<Vec<_>>(), 1.0);
        let (x, objective) = optimal(&lp);
        assert_close(objective, 1.0 / 6.0);
        assert!(
            x[..6].iter().all(|v| (v - 1.0 / 6.0).abs() <= EXACT_TOLERANCE),
            "{x:?}"
        );
    }

    /// Point p in [-1, 1]^2, finger intervals 0 <= lo_i <= hi_i with hi_0 <= 4 - p_x,
    /// hi_1 <= 5 + p_x, hi_2 <= 6 - p_y, and width w <= hi_i - lo_i: max w = 4.5 at p_x = -0.5.
    #[test]
    fn three_finger_interval_lp_has_width_four_and_a_half() {
        let (px, py, lo, hi, w) = (0, 1, 2, 5, 8);
        let mut lp = Lp::new(9);
        lp.maximise_terms(&[(w, 1.0)])
            .set_bounds(px, -1.0, 1.0)
            .set_bounds(py, -1.0, 1.0);
        for i in 0..3 {
            lp.set_lower(lo + i, 0.0);
            lp.add_ge_terms(&[(hi + i, 1.0), (lo + i, -1.0), (w, -1.0)], 0.0);
        }
        lp.add_le_terms(&[(hi, 1.0), (px, 1.0)], 4.0);
        lp.add_le_terms(&[(hi + 1, 1.0), (px, -1.0)], 5.0);
        lp.add_le_terms(&[(hi + 2, 1.0), (py, 1.0)], 6.0);
        let (x, objective) = optimal(&lp);
        assert_close(objective, 4.5);
        assert_close(x[px], -0.5);
    }

    #[test]
    fn reused_solver_agrees_with_fresh_solvers_on_problems_of_changing_size() {
        let mut solver = DenseSolver::new();
        for n in [6, 2, 9, 3] {
            let mut lp = Lp::new(n);
            let objective: Vec<f64> = (0..n).map(|j| 1.0 + j as f64).collect();
            lp.maximise(&objective).set_all_bounds(0.0, 1.0);
            lp.add_le(&vec![1.0; n], 0.5 * n as f64);
            let fresh = solve_dense(&lp);
            let reused = solver.solve(&lp).map(|status| (status, solver.x().to_vec()));
            match (fresh, reused) {
                (
                    Ok(LpOutcome::Optimal { x, objective }),
                    Ok((LpStatus::Optimal { objective: again }, y)),
                ) => {
                    assert_eq!(x, y);
                    assert_eq!(objective, again);
                }
                other => panic!("expected two optima, got {other:?}"),
            }
        }
    }

    #[test]
    fn resolve_with_a_new_objective_starts_from_the_old_vertex() {
        // maximise 3x + 5y on x <= 4, 2y <= 12, 3x + 2y <= 18: optimum (2, 6); then 5x + 3y, whose
        // optimum (4, 3) is one pivot away along 3x + 2y = 18.
        let mut lp = Lp::new(2);
        lp.maximise(&[3.0, 5.0]).set_all_bounds(0.0, f64::INFINITY);
        lp.add_le(&[1.0, 0.0], 4.0)
            .add_le(&[0.0, 2.0], 12.0)
            .add_le(&[3.0, 2.0], 18.0);
        let mut solver = DenseSolver::new();
        assert!(matches!(solver.solve(&lp), Ok(LpStatus::Optimal { .. })));
        lp.maximise(&[5.0, 3.0]);
        let Ok(LpStatus::Optimal { objective }) = solver.resolve(&lp) else {
            panic!("bounded")
        };
        assert_close(objective, 29.0);
        assert_close(solver.x()[0], 4.0);
        assert_close(solver.x()[1], 3.0);
        assert_eq!(solver.iterations(), 1, "one pivot from (2, 6)");
        // A bound that cuts the old optimum off: the basis is infeasible and a cold solve decides.
        lp.set_bounds(0, 0.0, 1.0);
        let Ok(LpStatus::Optimal { objective }) = solver.resolve(&lp) else {
            panic!("bounded")
        };
        assert_close(objective, 5.0 + 18.0);
        assert_close(solver.x()[1], 6.0);
    }

    #[test]
    fn resolve_after_an_infeasible_solve_is_a_cold_solve() {
        let mut lp = Lp::new(1);
        lp.maximise(&[1.0]).set_bounds(0, 0.0, 1.0).add_ge(&[1.0], 2.0);
        let mut solver = DenseSolver::new();
        assert_eq!(solver.solve(&lp), Ok(LpStatus::Infeasible));
        lp.reset(1);
        lp.maximise(&[1.0]).set_bounds(0, 0.0, 1.0).add_ge(&[1.0], 0.5);
        let Ok(LpStatus::Optimal { objective }) = solver.resolve(&lp) else {
            panic!("feasible")
        };
        assert_close(objective, 1.0);
    }
}
