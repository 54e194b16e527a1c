//! Tiny dense linear programs: maximise c . x subject to A x <= b, x free, starting from a known
//! feasible point, by the tableau simplex method with Bland's rule. Sizes are fixed at compile time
//! ([`MAX_ROWS`] x [`MAX_VARS`]) so that solving allocates nothing.
//!
//! With the start x0 feasible, y = x - x0 satisfies A y <= b - A x0 >= 0, so y = 0 with all slacks
//! basic is a feasible basis and no phase one is needed. The structural variables are free: one
//! with a positive reduced cost enters after flipping its sign (y_j -> -y_j), and once basic it never
//! leaves (it has no bound to leave at), so the rows it holds are skipped in the ratio test. Bland's
//! rule (smallest eligible index entering and leaving) cannot cycle, which matters here: the
//! certificate LPs start at a point where several constraints are tight.

/// Most constraint rows.
pub(crate) const MAX_ROWS: usize = 16;
/// Most variables.
pub(crate) const MAX_VARS: usize = 4;

const COLS: usize = MAX_VARS + MAX_ROWS + 1;
const PIVOT_TOL: f64 = 1e-12;
const MAX_PIVOTS: usize = 200;

/// maximise `objective . x` subject to `rows[i] . x <= rhs[i]` for the first `row_count` rows, over
/// the first `var_count` variables.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SmallLp {
    pub row_count: usize,
    pub var_count: usize,
    pub rows: [[f64; MAX_VARS]; MAX_ROWS],
    pub rhs: [f64; MAX_ROWS],
    pub objective: [f64; MAX_VARS],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum SmallLpOutcome {
    Optimal {
        x: [f64; MAX_VARS],
        value: f64,
    },
    Unbounded,
    /// The sizes are over the compile-time maxima, or the pivot limit was hit (numerical trouble).
    Failed,
}

impl SmallLp {
    /// Solves from `start`, which must satisfy every row (violations from rounding are ignored).
    pub fn maximise_from(&self, start: &[f64; MAX_VARS]) -> SmallLpOutcome {
        let (m, n) = (self.row_count, self.var_count);
        if m > MAX_ROWS || n > MAX_VARS {
            return SmallLpOutcome::Failed;
        }
        let rhs_col = n + m;
        let mut t = [[0.0f64; COLS]; MAX_ROWS + 1];
        let mut basis = [0usize; MAX_ROWS];
        // +1 or -1: the tableau's column j holds sign[j] * y_j.
        let mut sign = [1.0f64; MAX_VARS];
        let mut is_basic = [false; MAX_VARS];
        for i in 0..m {
            let row = &self.rows[i];
            let slack_at_start = self.rhs[i] - (0..n).map(|j| row[j] * start[j]).sum::<f64>();
            t[i][..n].copy_from_slice(&row[..n]);
            t[i][n + i] = 1.0;
            t[i][rhs_col] = slack_at_start.max(0.0);
            basis[i] = n + i;
        }
        for (cell, c) in t[m][..n].iter_mut().zip(&self.objective[..n]) {
            *cell = -c;
        }
        for _ in 0..MAX_PIVOTS {
            let mut enter = None;
            for j in 0..rhs_col {
                let r = t[m][j];
                if r < -PIVOT_TOL {
                    enter = Some(j);
                    break;
                }
                if j < n && !is_basic[j] && r > PIVOT_TOL {
                    // A free variable may move either way: flip it so that increasing helps.
                    sign[j] = -sign[j];
                    for row in t[..=m].iter_mut() {
                        row[j] = -row[j];
                    }
                    enter = Some(j);
                    break;
                }
            }
            let Some(enter) = enter else {
                let mut x = *start;
                for i in 0..m {
                    let v = basis[i];
                    if v < n {
                        x[v] += sign[v] * t[i][rhs_col];
                    }
                }
                let value = (0..n).map(|j| self.objective[j] * x[j]).sum();
                return SmallLpOutcome::Optimal { x, value };
            };
            let mut leave: Option<(usize, f64)> = None;
            for i in 0..m {
                let a = t[i][enter];
                if a > PIVOT_TOL && basis[i] >= n {
                    let ratio = t[i][rhs_col] / a;
                    let better = match leave {
                        None => true,
                        Some((l, r)) => ratio < r || (ratio == r && basis[i] < basis[l]),
                    };
                    if better {
                        leave = Some((i, ratio));
                    }
                }
            }
            let Some((pivot_row, _)) = leave else {
                return SmallLpOutcome::Unbounded;
            };
            pivot(&mut t, m, rhs_col, pivot_row, enter);
            basis[pivot_row] = enter;
            if enter < n {
                is_basic[enter] = true;
            }
        }
        SmallLpOutcome::Failed
    }
}

fn pivot(t: &mut [[f64; COLS]; MAX_ROWS + 1], m: usize, rhs_col: usize, row: usize, col: usize) {
    let inv = 1.0 / t[row][col];
    for v in t[row][..=rhs_col].iter_mut() {
        *v *= inv;
    }
    t[row][col] = 1.0;
    let pivot_row = t[row];
    for (i, r) in t[..=m].iter_mut().enumerate() {
        if i == row {
            continue;
        }
        let f = r[col];
        if f != 0.0 {
            for (v, p) in r[..=rhs_col].iter_mut().zip(&pivot_row[..=rhs_col]) {
                *v -= f * p;
            }
            r[col] = 0.0;
        }
    }
    // Keep right-hand sides feasible against rounding.
    for r in t[..m].iter_mut() {
        if r[rhs_col] < 0.0 && r[rhs_col] > -1e-13 {
            r[rhs_col] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lp(rows: &[[f64; 2]], rhs: &[f64], objective: [f64; 2]) -> SmallLp {
        let mut p = SmallLp {
            row_count: rows.len(),
            var_count: 2,
            rows: [[0.0; MAX_VARS]; MAX_ROWS],
            rhs: [0.0; MAX_ROWS],
            objective: [objective[0], objective[1], 0.0, 0.0],
        };
        for (i, (r, &b)) in rows.iter().zip(rhs).enumerate() {
            p.rows[i][..2].copy_from_slice(r);
            p.rhs[i] = b;
        }
        p
    }

    #[test]
    fn a_triangle_lp_reaches_its_best_vertex_from_an_interior_start() {
        // x >= 0, y >= 0, x + 2y <= 4, 3x + y <= 6: max x + y at (8/5, 6/5), value 14/5.
        let p = lp(
            &[[-1.0, 0.0], [0.0, -1.0], [1.0, 2.0], [3.0, 1.0]],
            &[0.0, 0.0, 4.0, 6.0],
            [1.0, 1.0],
        );
        match p.maximise_from(&[0.5, 0.5, 0.0, 0.0]) {
            SmallLpOutcome::Optimal { x, value } => {
                assert!((x[0] - 1.6).abs() < 1e-12 && (x[1] - 1.2).abs() < 1e-12, "{x:?}");
                assert!((value - 2.8).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn free_variables_may_go_negative_and_degenerate_starts_do_not_cycle() {
        // Start on a vertex where three constraints are tight; optimum at (-2, -1).
        let p = lp(
            &[[1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [-1.0, 0.0], [0.0, -1.0]],
            &[0.0, 0.0, 0.0, 2.0, 1.0],
            [-1.0, -3.0],
        );
        match p.maximise_from(&[0.0, 0.0, 0.0, 0.0]) {
            SmallLpOutcome::Optimal { x, value } => {
                assert!((x[0] + 2.0).abs() < 1e-12 && (x[1] + 1.0).abs() < 1e-12, "{x:?}");
                assert!((value - 5.0).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn an_open_direction_is_reported_unbounded() {
        let p = lp(&[[-1.0, 0.0], [0.0, -1.0]], &[0.0, 0.0], [1.0, 0.0]);
        assert_eq!(p.maximise_from(&[1.0, 1.0, 0.0, 0.0]), SmallLpOutcome::Unbounded);
    }
}
