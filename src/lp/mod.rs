//! Small dense linear programs: maximise c.x subject to a.x <= b rows, a.x = b rows and per-variable
//! bounds lower_j <= x_j <= upper_j, solved exactly by a bounded-variable simplex ([`dense`], the hot
//! path) and, as the reference, by clarabel's interior-point method ([`clarabel`]).
//!
//! The grasp planner states one tiny LP per candidate triplet of grasping regions (5 to 12 variables,
//! 5 to 30 rows), so an [`Lp`] is a flat, row-major store whose buffers survive [`Lp::reset`], and
//! [`DenseSolver`] keeps its workspace between solves. `small` is a second, tinier simplex for the
//! force-closure certificate's LPs (at most 16 rows, 4 free variables, started from a known feasible
//! point): fixed-size arrays, no bounds, no phase one, nothing allocated.
//!
//! Layering: `lp` is a leaf of the crate (it imports no other module of graspd), below its two users:
//! `closure::certificate` (the small simplex) and `search` (the dense simplex), which sit below
//! `grasps`. The agreement tests against clarabel are in `tests.rs` beside this file.
//!
//! Conventions:
//! - the objective is always MAXIMISED (negate c to minimise);
//! - a new variable is FREE (lower = -inf, upper = +inf) until a bound is set, because a silent
//!   x >= 0 is the classic LP surprise; infinite bounds are written `f64::NEG_INFINITY` /
//!   `f64::INFINITY`;
//! - `a.x >= b` is stored as `-a.x <= -b`, so [`Lp::row`] shows it negated;
//! - builder calls never panic: a malformed call (wrong length, index out of range, NaN) is ignored,
//!   its defect is remembered, and both solvers return it as `Err` (see [`Lp::check`]);
//! - crossed bounds (lower > upper) are a valid, infeasible LP, not an error.
//!
//! ```
//! use graspd::lp::{Lp, LpOutcome, solve_dense};
//! // maximise 3x + 5y  s.t.  x <= 4, 2y <= 12, 3x + 2y <= 18, x, y >= 0
//! let mut lp = Lp::new(2);
//! lp.maximise(&[3.0, 5.0]).set_all_bounds(0.0, f64::INFINITY);
//! lp.add_le(&[1.0, 0.0], 4.0).add_le(&[0.0, 2.0], 12.0).add_le(&[3.0, 2.0], 18.0);
//! let LpOutcome::Optimal { x, objective } = solve_dense(&lp)? else { panic!("feasible and bounded") };
//! assert!((objective - 36.0).abs() < 1e-9 && (x[0] - 2.0).abs() < 1e-9 && (x[1] - 6.0).abs() < 1e-9);
//! # Ok::<(), graspd::lp::LpError>(())
//! ```

pub mod clarabel;
pub mod dense;
pub(crate) mod small;

pub use self::clarabel::{ClarabelLp, solve_clarabel};
pub use self::dense::{DenseSolver, solve_dense};

/// Whether a stored row reads `a.x <= b` or `a.x = b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// `a.x <= b` (a `>=` row is stored negated).
    LessEqual,
    /// `a.x = b`.
    Equal,
}

/// One stored constraint row, borrowed from an [`Lp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<'a> {
    /// One coefficient per variable.
    pub coefficients: &'a [f64],
    pub kind: RowKind,
    pub rhs: f64,
}

/// What a solve found. `x` has one entry per variable and `objective` is c.x at that x.
#[derive(Debug, Clone, PartialEq)]
pub enum LpOutcome {
    Optimal {
        x: Vec<f64>,
        objective: f64,
    },
    /// No x satisfies all rows and bounds.
    Infeasible,
    /// Feasible, and c.x grows without limit.
    Unbounded,
}

/// [`LpOutcome`] without the solution vector, for allocation-free solves ([`DenseSolver::solve`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LpStatus {
    Optimal { objective: f64 },
    Infeasible,
    Unbounded,
}

impl LpOutcome {
    /// The outcome without its solution vector.
    pub fn status(&self) -> LpStatus {
        match self {
            LpOutcome::Optimal { objective, .. } => LpStatus::Optimal {
                objective: *objective,
            },
            LpOutcome::Infeasible => LpStatus::Infeasible,
            LpOutcome::Unbounded => LpStatus::Unbounded,
        }
    }
}

/// Why an LP could not be solved: a malformed problem, or a solver that stopped without a verdict.
/// Infeasible and unbounded problems are outcomes ([`LpOutcome`]), not errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LpError {
    #[error("{what} has {got} coefficients but the LP has {n_vars} variables")]
    WrongLength {
        what: &'static str,
        got: usize,
        n_vars: usize,
    },
    #[error("{what} names variable {index}, but the LP has {n_vars} variables")]
    VariableOutOfRange {
        what: &'static str,
        index: usize,
        n_vars: usize,
    },
    #[error("{what} (variable or row {index}) is {value}, which is not allowed")]
    NotFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("dense simplex stopped at its cap of {iterations} pivots without a verdict")]
    IterationLimit { iterations: usize },
    #[error("dense simplex broke down: {reason}")]
    NumericalBreakdown { reason: &'static str },
    #[error("dense simplex lost accuracy: its solution violates a constraint by {violation:e} (relative)")]
    LostAccuracy { violation: f64 },
    #[error("clarabel refused the problem: {message}")]
    ClarabelSetup { message: String },
    #[error("clarabel stopped with status {status:?}")]
    ClarabelStatus {
        status: ::clarabel::solver::SolverStatus,
    },
    #[error("a re-solve needs the same shape (variables, row kinds, finite bounds) as the first problem")]
    ShapeChanged,
}

/// A linear program: maximise c.x subject to rows and bounds (see the module doc for conventions).
///
/// Storage is flat and row-major; [`Lp::reset`] keeps every buffer's capacity, so a planner that
/// builds one LP per triplet allocates only while its problems grow.
#[derive(Debug, Clone, Default)]
pub struct Lp {
    n_vars: usize,
    objective: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// n_rows * n_vars, row-major.
    coefficients: Vec<f64>,
    rhs: Vec<f64>,
    kinds: Vec<RowKind>,
    /// First malformed builder call, reported by both solvers.
    defect: Option<LpError>,
}

impl Lp {
    /// An LP over `n_vars` free variables, objective 0, no rows.
    pub fn new(n_vars: usize) -> Self {
        let mut lp = Lp::default();
        lp.reset(n_vars);
        lp
    }

    /// Empties the LP and gives it `n_vars` free variables, keeping allocated capacity.
    pub fn reset(&mut self, n_vars: usize) {
        self.n_vars = n_vars;
        self.objective.clear();
        self.objective.resize(n_vars, 0.0);
        self.lower.clear();
        self.lower.resize(n_vars, f64::NEG_INFINITY);
        self.upper.clear();
        self.upper.resize(n_vars, f64::INFINITY);
        self.coefficients.clear();
        self.rhs.clear();
        self.kinds.clear();
        self.defect = None;
    }

    pub fn n_vars(&self) -> usize {
        self.n_vars
    }

    pub fn n_rows(&self) -> usize {
        self.rhs.len()
    }

    /// Objective coefficients c (maximised).
    pub fn objective(&self) -> &[f64] {
        &self.objective
    }

    /// Lower bounds, `f64::NEG_INFINITY` where none.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper bounds, `f64::INFINITY` where none.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Row `index` as stored (a `>=` row appears negated), or `None` past the end.
    pub fn row(&self, index: usize) -> Option<Row<'_>> {
        let start = index.checked_mul(self.n_vars)?;
        Some(Row {
            coefficients: self.coefficients.get(start..start + self.n_vars)?,
            kind: *self.kinds.get(index)?,
            rhs: *self.rhs.get(index)?,
        })
    }

    /// Every stored row in order.
    pub fn rows(&self) -> impl Iterator<Item = Row<'_>> + '_ {
        (0..self.n_rows()).filter_map(|i| self.row(i))
    }

    /// The first malformed builder call, if any; both solvers return it as their error.
    pub fn check(&self) -> Result<(), LpError> {
        match &self.defect {
            Some(defect) => Err(defect.clone()),
            None => Ok(()),
        }
    }

    /// Sets c, one coefficient per variable; the solvers maximise c.x.
    pub fn maximise(&mut self, objective: &[f64]) -> &mut Self {
        if self.length_ok("objective", objective.len()) && self.all_finite("objective coefficient", objective)
        {
            self.objective.copy_from_slice(objective);
        }
        self
    }

    /// Sets c from `(variable, coefficient)` terms, others 0; repeated variables add up.
    pub fn maximise_terms(&mut self, terms: &[(usize, f64)]) -> &mut Self {
        if self.terms_ok("objective", terms) {
            self.objective.fill(0.0);
            for &(var, coefficient) in terms {
                self.objective[var] += coefficient;
            }
        }
        self
    }

    /// Sets `lower <= x_var <= upper`; use infinities for a missing side.
    pub fn set_bounds(&mut self, var: usize, lower: f64, upper: f64) -> &mut Self {
        if self.var_ok("bound", var) && self.bounds_ok(var, lower, upper) {
            self.lower[var] = lower;
            self.upper[var] = upper;
        }
        self
    }

    /// Sets the lower bound of one variable, keeping its upper bound.
    pub fn set_lower(&mut self, var: usize, lower: f64) -> &mut Self {
        match self.upper.get(var) {
            Some(&upper) => self.set_bounds(var, lower, upper),
            None => self.set_bounds(var, lower, f64::INFINITY),
        }
    }

    /// Sets the upper bound of one variable, keeping its lower bound.
    pub fn set_upper(&mut self, var: usize, upper: f64) -> &mut Self {
        match self.lower.get(var) {
            Some(&lower) => self.set_bounds(var, lower, upper),
            None => self.set_bounds(var, f64::NEG_INFINITY, upper),
        }
    }

    /// Gives every variable the same bounds, e.g. `(0.0, f64::INFINITY)` for a non-negative LP.
    pub fn set_all_bounds(&mut self, lower: f64, upper: f64) -> &mut Self {
        for var in 0..self.n_vars {
            self.set_bounds(var, lower, upper);
        }
        self
    }

    /// Adds `a.x <= rhs`, one coefficient per variable.
    pub fn add_le(&mut self, coefficients: &[f64], rhs: f64) -> &mut Self {
        self.push_dense(coefficients, rhs, RowKind::LessEqual, 1.0)
    }

    /// Adds `a.x >= rhs` (stored as `-a.x <= -rhs`).
    pub fn add_ge(&mut self, coefficients: &[f64], rhs: f64) -> &mut Self {
        self.push_dense(coefficients, rhs, RowKind::LessEqual, -1.0)
    }

    /// Adds `a.x = rhs`.
    pub fn add_eq(&mut self, coefficients: &[f64], rhs: f64) -> &mut Self {
        self.push_dense(coefficients, rhs, RowKind::Equal, 1.0)
    }

    /// Adds `sum coefficient * x_var <= rhs` from sparse terms; repeated variables add up.
    pub fn add_le_terms(&mut self, terms: &[(usize, f64)], rhs: f64) -> &mut Self {
        self.push_terms(terms, rhs, RowKind::LessEqual, 1.0)
    }

    /// Adds `sum coefficient * x_var >= rhs` from sparse terms (stored negated).
    pub fn add_ge_terms(&mut self, terms: &[(usize, f64)], rhs: f64) -> &mut Self {
        self.push_terms(terms, rhs, RowKind::LessEqual, -1.0)
    }

    /// Adds `sum coefficient * x_var = rhs` from sparse terms.
    pub fn add_eq_terms(&mut self, terms: &[(usize, f64)], rhs: f64) -> &mut Self {
        self.push_terms(terms, rhs, RowKind::Equal, 1.0)
    }

    /// c.x, or NaN when `x` has the wrong length.
    pub fn objective_value(&self, x: &[f64]) -> f64 {
        if x.len() != self.n_vars {
            return f64::NAN;
        }
        dot(&self.objective, x)
    }

    /// Worst constraint or bound violation of `x`, each measured relative to its own scale:
    /// a row's violation is divided by `1 + |b| + sum_j |a_j x_j|`, a bound's by `1 + |bound|`.
    /// 0 for a feasible x; +inf when `x` has the wrong length or holds NaN.
    pub fn max_relative_violation(&self, x: &[f64]) -> f64 {
        if x.len() != self.n_vars || x.iter().any(|v| v.is_nan()) {
            return f64::INFINITY;
        }
        let mut worst = 0.0_f64;
        for (j, &value) in x.iter().enumerate() {
            worst = worst.max((self.lower[j] - value).max(0.0) / (1.0 + self.lower[j].abs()));
            worst = worst.max((value - self.upper[j]).max(0.0) / (1.0 + self.upper[j].abs()));
        }
        // One pass over the flat store (this check runs after every dense solve of the search).
        let n = self.n_vars;
        let rows = (0..self.n_rows()).map(|i| &self.coefficients[i * n..(i + 1) * n]);
        for ((coefficients, &rhs), &kind) in rows.zip(&self.rhs).zip(&self.kinds) {
            let (mut activity, mut magnitude) = (0.0, 0.0);
            for (a, v) in coefficients.iter().zip(x) {
                let term = a * v;
                activity += term;
                magnitude += term.abs();
            }
            let excess = match kind {
                RowKind::LessEqual => (activity - rhs).max(0.0),
                RowKind::Equal => (activity - rhs).abs(),
            };
            worst = worst.max(excess / (1.0 + rhs.abs() + magnitude));
        }
        worst
    }

    /// True when some variable has lower > upper: the LP is infeasible before any row is read.
    pub(crate) fn has_crossed_bounds(&self) -> bool {
        self.lower.iter().zip(&self.upper).any(|(lo, hi)| lo > hi)
    }

    pub(crate) fn kinds(&self) -> &[RowKind] {
        &self.kinds
    }

    pub(crate) fn rhs(&self) -> &[f64] {
        &self.rhs
    }

    fn record(&mut self, defect: LpError) {
        if self.defect.is_none() {
            self.defect = Some(defect);
        }
    }

    fn length_ok(&mut self, what: &'static str, got: usize) -> bool {
        let ok = got == self.n_vars;
        if !ok {
            self.record(LpError::WrongLength {
                what,
                got,
                n_vars: self.n_vars,
            });
        }
        ok
    }

    fn var_ok(&mut self, what: &'static str, var: usize) -> bool {
        let ok = var < self.n_vars;
        if !ok {
            self.record(LpError::VariableOutOfRange {
                what,
                index: var,
                n_vars: self.n_vars,
            });
        }
        ok
    }

    fn all_finite(&mut self, what: &'static str, values: &[f64]) -> bool {
        match values.iter().position(|v| !v.is_finite()) {
            Some(index) => {
                self.record(LpError::NotFinite {
                    what,
                    index,
                    value: values[index],
                });
                false
            }
            None => true,
        }
    }

    fn terms_ok(&mut self, what: &'static str, terms: &[(usize, f64)]) -> bool {
        for &(var, coefficient) in terms {
            if !self.var_ok(what, var) {
                return false;
            }
            if !coefficient.is_finite() {
                self.record(LpError::NotFinite {
                    what,
                    index: var,
                    value: coefficient,
                });
                return false;
            }
        }
        true
    }

    fn bounds_ok(&mut self, var: usize, lower: f64, upper: f64) -> bool {
        // -inf below and +inf above mean "no bound"; the other infinities and NaN mean nothing.
        if lower.is_nan() || lower == f64::INFINITY {
            self.record(LpError::NotFinite {
                what: "lower bound",
                index: var,
                value: lower,
            });
            return false;
        }
        if upper.is_nan() || upper == f64::NEG_INFINITY {
            self.record(LpError::NotFinite {
                what: "upper bound",
                index: var,
                value: upper,
            });
            return false;
        }
        true
    }

    fn rhs_ok(&mut self, rhs: f64) -> bool {
        let ok = rhs.is_finite();
        if !ok {
            self.record(LpError::NotFinite {
                what: "right-hand side",
                index: self.n_rows(),
                value: rhs,
            });
        }
        ok
    }

    fn push_dense(&mut self, coefficients: &[f64], rhs: f64, kind: RowKind, sign: f64) -> &mut Self {
        if self.length_ok("constraint row", coefficients.len())
            && self.all_finite("constraint coefficient", coefficients)
            && self.rhs_ok(rhs)
        {
            self.coefficients.extend(coefficients.iter().map(|a| sign * a));
            self.rhs.push(sign * rhs);
            self.kinds.push(kind);
        }
        self
    }

    fn push_terms(&mut self, terms: &[(usize, f64)], rhs: f64, kind: RowKind, sign: f64) -> &mut Self {
        if self.terms_ok("constraint row", terms) && self.rhs_ok(rhs) {
            let start = self.coefficients.len();
            self.coefficients.resize(start + self.n_vars, 0.0);
            for &(var, coefficient) in terms {
                self.coefficients[start + var] += sign * coefficient;
            }
            self.rhs.push(sign * rhs);
            self.kinds.push(kind);
        }
        self
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests;
