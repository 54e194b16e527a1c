//! Agreement of the dense simplex with clarabel on random and hand-made LPs, and the builder's
//! conventions.

use super::*;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

#[test]
fn ge_rows_are_stored_negated_and_repeated_terms_add_up() {
    let mut lp = Lp::new(3);
    lp.add_ge(&[1.0, -2.0, 0.0], 4.0)
        .add_le_terms(&[(2, 1.0), (0, 0.5), (2, 2.0)], 1.0);
    let ge = lp.row(0).expect("two rows");
    assert_eq!(
        (ge.coefficients, ge.kind, ge.rhs),
        (&[-1.0, 2.0, -0.0][..], RowKind::LessEqual, -4.0)
    );
    assert_eq!(lp.row(1).expect("two rows").coefficients, &[0.5, 0.0, 3.0]);
    assert!(lp.row(2).is_none());
}

#[test]
fn new_variables_are_free_and_reset_forgets_everything() {
    let mut lp = Lp::new(2);
    assert_eq!(
        (lp.lower(), lp.upper()),
        (&[f64::NEG_INFINITY; 2][..], &[f64::INFINITY; 2][..])
    );
    lp.maximise(&[1.0, 1.0])
        .set_lower(0, 1.0)
        .set_upper(0, 2.0)
        .add_eq(&[1.0, 1.0], 1.0);
    assert_eq!((lp.lower()[0], lp.upper()[0]), (1.0, 2.0));
    lp.add_le(&[1.0], 0.0);
    lp.reset(3);
    assert_eq!((lp.n_vars(), lp.n_rows(), lp.check()), (3, 0, Ok(())));
    assert_eq!(lp.objective(), &[0.0; 3]);
}

#[test]
fn relative_violation_measures_rows_and_bounds_on_their_own_scale() {
    let mut lp = Lp::new(2);
    lp.set_bounds(0, 0.0, 1.0)
        .add_le(&[1.0, 1.0], 2.0)
        .add_eq(&[1.0, -1.0], 0.0);
    assert_eq!(lp.max_relative_violation(&[1.0, 1.0]), 0.0);
    // Row 1 misses by 1 at scale 1 + |0| + 1 + 0 = 2; bound 0 misses by 0.5 at scale 1 + 1.
    let tolerance = 1e-15;
    assert!((lp.max_relative_violation(&[1.0, 0.0]) - 0.5).abs() <= tolerance);
    assert!((lp.max_relative_violation(&[-0.5, -0.5]) - 0.5).abs() <= tolerance);
    assert_eq!(lp.max_relative_violation(&[1.0]), f64::INFINITY);
}

// ---- agreement between the dense simplex and clarabel on random LPs ----

/// Objectives agree to this, relative to 1 + |objective| (clarabel stops at gap 1e-8).
const AGREEMENT_TOLERANCE: f64 = 1e-6;
/// The dense solution meets every row and bound to this ([`Lp::max_relative_violation`]).
const DENSE_FEASIBILITY: f64 = 1e-9;
/// Clarabel's interior-point solution meets them to this.
const REFERENCE_FEASIBILITY: f64 = 1e-6;

/// An LP as plain data, so that generators can add rows and columns before it is built.
#[derive(Debug, Clone)]
struct Spec {
    objective: Vec<f64>,
    bounds: Vec<(f64, f64)>,
    rows: Vec<(Vec<f64>, RowKind, f64)>,
}

impl Spec {
    fn build(&self) -> Lp {
        let mut lp = Lp::new(self.objective.len());
        lp.maximise(&self.objective);
        for (var, &(lower, upper)) in self.bounds.iter().enumerate() {
            lp.set_bounds(var, lower, upper);
        }
        for (coefficients, kind, rhs) in &self.rows {
            match kind {
                RowKind::LessEqual => lp.add_le(coefficients, *rhs),
                RowKind::Equal => lp.add_eq(coefficients, *rhs),
            };
        }
        lp
    }
}

/// Mostly continuous, sometimes small integers (ties, degenerate vertices), sometimes zero.
fn coefficient() -> impl Strategy<Value = f64> {
    prop_oneof![5 => -1.0..1.0_f64, 2 => (-2i32..=2).prop_map(f64::from), 1 => Just(0.0)]
}

/// Slack of a row at the known point: often 0, so rows pass through it and ties pile up.
fn slack() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 3 => 0.01..1.5_f64]
}

/// A feasible, bounded LP of 5-12 variables and 5-30 rows (plus bounding rows), built around a
/// known point x0: equalities hold at x0 (some repeat an earlier one, scaled), inequalities
/// hold with a random slack, and every variable without both bounds gets a row on each open
/// side, so the objective cannot grow without limit.
fn feasible_spec() -> impl Strategy<Value = (Spec, Vec<f64>)> {
    (5usize..=12, 5usize..=30).prop_flat_map(|(n, m)| {
        (
            vec(-5.0..5.0_f64, n),
            vec((0u8..8, 0.1..3.0_f64, 0.1..3.0_f64), n),
            vec((vec(coefficient(), n), 0u8..12, slack()), m),
            vec(coefficient(), n),
        )
            .prop_map(|(x0, bound_choices, row_choices, objective)| {
                let n = x0.len();
                let mut bounds = Vec::with_capacity(n);
                for (j, &(choice, below, above)) in bound_choices.iter().enumerate() {
                    bounds.push(match choice {
                        0 => (f64::NEG_INFINITY, f64::INFINITY),
                        1 => (x0[j] - below, f64::INFINITY),
                        2 => (f64::NEG_INFINITY, x0[j] + above),
                        3 => (x0[j] - below, x0[j] - below),
                        _ => (x0[j] - below, x0[j] + above),
                    });
                }
                // A fixed variable's x0 moves onto its value so that x0 stays feasible.
                let x0: Vec<f64> = x0
                    .iter()
                    .zip(&bounds)
                    .map(|(&v, &(lo, hi))| if lo == hi { lo } else { v })
                    .collect();
                let mut rows: Vec<(Vec<f64>, RowKind, f64)> = Vec::new();
                let mut n_eq = 0;
                for (coefficients, choice, slack) in row_choices {
                    let activity = dot(&coefficients, &x0);
                    let last_eq = rows.iter().rev().find(|row| row.1 == RowKind::Equal).cloned();
                    match (choice, last_eq) {
                        (0 | 1, _) if n_eq < 4 => {
                            n_eq += 1;
                            rows.push((coefficients, RowKind::Equal, activity));
                        }
                        (2, Some((a, _, b))) => {
                            let scale = -1.5;
                            rows.push((a.iter().map(|v| scale * v).collect(), RowKind::Equal, scale * b));
                        }
                        _ => rows.push((coefficients, RowKind::LessEqual, activity + slack)),
                    }
                }
                let boxed: Vec<bool> = bounds
                    .iter()
                    .map(|(lo, hi)| lo.is_finite() && hi.is_finite())
                    .collect();
                for j in 0..n {
                    for (side, open) in [
                        (1.0, bounds[j].1.is_infinite()),
                        (-1.0, bounds[j].0.is_infinite()),
                    ] {
                        if !open {
                            continue;
                        }
                        // side * x_j plus a little of boxed variables, so the row is not a bound.
                        let noise = &rows[j % rows.len()].0;
                        let mut a: Vec<f64> = (0..n)
                            .map(|k| if boxed[k] { 0.3 * noise[k] } else { 0.0 })
                            .collect();
                        a[j] = side;
                        let rhs = dot(&a, &x0) + 1.0;
                        rows.push((a, RowKind::LessEqual, rhs));
                    }
                }
                (
                    Spec {
                        objective,
                        bounds,
                        rows,
                    },
                    x0,
                )
            })
    })
}

/// A feasible spec plus one row that contradicts a non-negative combination of its `<=` rows and
/// any combination of its `=` rows (a Farkas certificate by construction), by a clear margin.
fn infeasible_spec() -> impl Strategy<Value = Spec> {
    (feasible_spec(), vec(-2.0..2.0_f64, 40), 0.05..1.0_f64).prop_map(|((mut spec, _), weights, margin)| {
        let n = spec.objective.len();
        let mut combined = vec![0.0; n];
        let mut combined_rhs = 0.0;
        for ((coefficients, kind, rhs), &weight) in spec.rows.iter().zip(&weights).take(6) {
            let weight = match kind {
                RowKind::LessEqual => weight.abs(),
                RowKind::Equal => weight,
            };
            for (c, a) in combined.iter_mut().zip(coefficients) {
                *c += weight * a;
            }
            combined_rhs += weight * rhs;
        }
        // Every feasible x has combined.x <= combined_rhs; demand combined.x >= combined_rhs + margin.
        let margin = margin * (1.0 + combined_rhs.abs());
        spec.rows.push((
            combined.iter().map(|c| -c).collect(),
            RowKind::LessEqual,
            -combined_rhs - margin,
        ));
        spec
    })
}

/// A feasible spec plus a column u >= 0 that only relaxes `<=` rows (coefficient <= 0), misses
/// every `=` row, and raises the objective: x0 + s e_u is feasible for all s >= 0.
fn unbounded_spec() -> impl Strategy<Value = Spec> {
    (feasible_spec(), vec(0.0..1.0_f64, 60), 0.1..1.0_f64).prop_map(|((mut spec, _), column, gain)| {
        spec.objective.push(gain);
        spec.bounds.push((0.0, f64::INFINITY));
        for ((coefficients, kind, _), &entry) in spec.rows.iter_mut().zip(column.iter().cycle()) {
            coefficients.push(match kind {
                RowKind::LessEqual => -entry,
                RowKind::Equal => 0.0,
            });
        }
        spec
    })
}

/// Shape (a): multipliers a_i, b_i >= 0 of six friction edges, Z_i in [0, l_i (a_i + b_i)] and t;
/// force balance (2 rows), torque balance and sum(a + b) = 1; maximise t with a_i, b_i >= t.
/// Feasible by construction: the last edge and the last Z coefficient close the balances at a
/// random positive point.
fn friction_edge_spec() -> impl Strategy<Value = (Spec, Vec<f64>)> {
    (
        vec(0.2..1.0_f64, 6),
        vec(0.0..1.0_f64, 3),
        vec(0.0..std::f64::consts::TAU, 5),
        vec(-1.0..1.0_f64, 8),
        vec(0.5..3.0_f64, 3),
    )
        .prop_map(|(weights, z_fraction, angles, torque, lengths)| {
            let (a, b, z, t) = (0, 3, 6, 9);
            let total: f64 = weights.iter().sum();
            let point: Vec<f64> = weights.iter().map(|w| w / total).collect();
            let z_point: Vec<f64> = (0..3)
                .map(|i| (0.05 + 0.9 * z_fraction[i]) * lengths[i] * (point[i] + point[3 + i]))
                .collect();
            let mut force_x = vec![0.0; 10];
            let mut force_y = vec![0.0; 10];
            for (k, angle) in angles.iter().enumerate() {
                force_x[k] = angle.cos();
                force_y[k] = angle.sin();
            }
            let (rest_x, rest_y) = (dot(&force_x, &point), dot(&force_y, &point));
            force_x[5] = -rest_x / point[5];
            force_y[5] = -rest_y / point[5];
            let mut torque_row = vec![0.0; 10];
            torque_row[..6].copy_from_slice(&torque[..6]);
            torque_row[z] = torque[6];
            torque_row[z + 1] = torque[7];
            let rest = dot(&torque_row[..6], &point) + torque[6] * z_point[0] + torque[7] * z_point[1];
            torque_row[z + 2] = -rest / z_point[2];

            let mut rows = vec![
                (force_x, RowKind::Equal, 0.0),
                (force_y, RowKind::Equal, 0.0),
                (torque_row, RowKind::Equal, 0.0),
            ];
            let mut normalise = vec![0.0; 10];
            normalise[..6].fill(1.0);
            rows.push((normalise, RowKind::Equal, 1.0));
            for i in 0..3 {
                let mut cap = vec![0.0; 10];
                cap[z + i] = 1.0;
                cap[a + i] = -lengths[i];
                cap[b + i] = -lengths[i];
                rows.push((cap, RowKind::LessEqual, 0.0));
            }
            for var in 0..6 {
                let mut at_least_t = vec![0.0; 10];
                at_least_t[var] = -1.0;
                at_least_t[t] = 1.0;
                rows.push((at_least_t, RowKind::LessEqual, 0.0));
            }
            let mut bounds = vec![(0.0, f64::INFINITY); 9];
            bounds.push((f64::NEG_INFINITY, f64::INFINITY));
            let mut objective = vec![0.0; 10];
            objective[t] = 1.0;
            let mut x0 = point.clone();
            x0.extend(&z_point);
            x0.push(point.iter().copied().fold(f64::INFINITY, f64::min));
            (
                Spec {
                    objective,
                    bounds,
                    rows,
                },
                x0,
            )
        })
}

/// Shape (b): a point p in a box and inside a random polygon through a known p0, three finger
/// intervals lo_i <= hi_i - w held between p-dependent lines, width w >= 0; maximise w.
fn finger_interval_spec() -> impl Strategy<Value = (Spec, Vec<f64>)> {
    (
        vec(-3.0..3.0_f64, 2),
        vec((-2.0..2.0_f64, 0.5..3.0_f64), 3),
        vec((vec(-1.0..1.0_f64, 4), slack(), slack()), 3),
        vec((vec(-1.0..1.0_f64, 2), slack()), 2..10),
    )
        .prop_map(|(p0, intervals, lines, polygon)| {
            let (px, py, lo, hi, w) = (0, 1, 2, 5, 8);
            let w0 = 0.5
                * intervals
                    .iter()
                    .map(|&(_, gap)| gap)
                    .fold(f64::INFINITY, f64::min);
            let mut rows = Vec::new();
            for (i, ((start, gap), (line, below, above))) in intervals.iter().zip(&lines).enumerate() {
                let mut width = vec![0.0; 9];
                width[w] = 1.0;
                width[lo + i] = 1.0;
                width[hi + i] = -1.0;
                rows.push((width, RowKind::LessEqual, 0.0));
                // lo_i >= g.p + h and hi_i <= u.p + k, with h and k placed around the known point.
                let mut floor = vec![0.0; 9];
                floor[px] = line[0];
                floor[py] = line[1];
                floor[lo + i] = -1.0;
                rows.push((
                    floor,
                    RowKind::LessEqual,
                    line[0] * p0[0] + line[1] * p0[1] + below - start,
                ));
                let mut ceiling = vec![0.0; 9];
                ceiling[px] = -line[2];
                ceiling[py] = -line[3];
                ceiling[hi + i] = 1.0;
                rows.push((
                    ceiling,
                    RowKind::LessEqual,
                    start + gap - line[2] * p0[0] - line[3] * p0[1] + above,
                ));
            }
            for (edge, room) in &polygon {
                let mut side = vec![0.0; 9];
                side[px] = edge[0];
                side[py] = edge[1];
                rows.push((side, RowKind::LessEqual, edge[0] * p0[0] + edge[1] * p0[1] + room));
            }
            let mut tie = vec![0.0; 9];
            tie[lo] = 1.0;
            tie[lo + 1] = -1.0;
            rows.push((tie, RowKind::Equal, intervals[0].0 - intervals[1].0));
            let mut bounds = vec![(f64::NEG_INFINITY, f64::INFINITY); 9];
            bounds[px] = (p0[0] - 2.0, p0[0] + 2.0);
            bounds[py] = (p0[1] - 2.0, p0[1] + 2.0);
            bounds[w] = (0.0, f64::INFINITY);
            let mut objective = vec![0.0; 9];
            objective[w] = 1.0;
            let mut x0 = vec![p0[0], p0[1]];
            x0.extend(intervals.iter().map(|&(start, _)| start));
            x0.extend(intervals.iter().map(|&(start, gap)| start + gap));
            x0.push(w0);
            (
                Spec {
                    objective,
                    bounds,
                    rows,
                },
                x0,
            )
        })
}

/// Both solvers' verdicts, checked for agreement; returns the common status.
fn check_agreement(lp: &Lp) -> Result<LpStatus, TestCaseError> {
    let dense = solve_dense(lp).map_err(|e| TestCaseError::fail(format!("dense: {e}")))?;
    check_agreement_of(lp, dense)
}

/// As [`check_agreement`], for a dense outcome obtained some other way.
fn check_agreement_of(lp: &Lp, dense: LpOutcome) -> Result<LpStatus, TestCaseError> {
    let reference = solve_clarabel(lp).map_err(|e| TestCaseError::fail(format!("clarabel: {e}")))?;
    match (&dense, &reference) {
        (
            LpOutcome::Optimal { x, objective },
            LpOutcome::Optimal {
                x: reference_x,
                objective: reference_objective,
            },
        ) => {
            let violation = lp.max_relative_violation(x);
            prop_assert!(violation <= DENSE_FEASIBILITY, "dense violation {violation:e}");
            let reference_violation = lp.max_relative_violation(reference_x);
            prop_assert!(
                reference_violation <= REFERENCE_FEASIBILITY,
                "clarabel violation {reference_violation:e}"
            );
            let gap = (objective - reference_objective).abs();
            prop_assert!(
                gap <= AGREEMENT_TOLERANCE * (1.0 + objective.abs()),
                "dense {objective} vs clarabel {reference_objective}"
            );
        }
        (LpOutcome::Infeasible, LpOutcome::Infeasible) | (LpOutcome::Unbounded, LpOutcome::Unbounded) => {}
        _ => prop_assert!(false, "dense {dense:?} vs clarabel {reference:?}"),
    }
    Ok(dense.status())
}

fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config(2000, 0x6c70_0001))]
    #[test]
    fn dense_and_clarabel_agree_on_random_feasible_bounded_lps((spec, x0) in feasible_spec()) {
        let lp = spec.build();
        prop_assert!(lp.max_relative_violation(&x0) <= 1e-12, "the generator's point is feasible");
        let status = check_agreement(&lp)?;
        prop_assert!(matches!(status, LpStatus::Optimal { .. }), "{status:?}");
    }
}

proptest! {
    #![proptest_config(config(1000, 0x6c70_0002))]
    #[test]
    fn dense_and_clarabel_agree_that_contradicted_lps_are_infeasible(spec in infeasible_spec()) {
        prop_assert_eq!(check_agreement(&spec.build())?, LpStatus::Infeasible);
    }
}

proptest! {
    #![proptest_config(config(500, 0x6c70_0003))]
    #[test]
    fn dense_and_clarabel_agree_that_lps_with_an_improving_ray_are_unbounded(spec in unbounded_spec()) {
        prop_assert_eq!(check_agreement(&spec.build())?, LpStatus::Unbounded);
    }
}

proptest! {
    #![proptest_config(config(1000, 0x6c70_0004))]
    #[test]
    fn dense_and_clarabel_agree_on_friction_edge_lps((spec, x0) in friction_edge_spec()) {
        let lp = spec.build();
        prop_assert!(lp.max_relative_violation(&x0) <= 1e-12, "the generator's point is feasible");
        let status = check_agreement(&lp)?;
        prop_assert!(matches!(status, LpStatus::Optimal { objective } if objective > 0.0), "{status:?}");
    }
}

proptest! {
    #![proptest_config(config(1000, 0x6c70_0005))]
    #[test]
    fn dense_and_clarabel_agree_on_finger_interval_lps((spec, x0) in finger_interval_spec()) {
        let lp = spec.build();
        prop_assert!(lp.max_relative_violation(&x0) <= 1e-12, "the generator's point is feasible");
        let status = check_agreement(&lp)?;
        prop_assert!(matches!(status, LpStatus::Optimal { objective } if objective >= 0.0), "{status:?}");
    }
}

proptest! {
    #![proptest_config(config(1000, 0x6c70_0006))]
    #[test]
    fn a_warm_resolve_after_new_bounds_and_objective_agrees_with_clarabel(
        (spec, _x0) in feasible_spec(),
        objective in vec(coefficient(), 12),
        moves in vec((0u8..4, 0.0..1.5_f64), 12),
    ) {
        let mut solver = DenseSolver::new();
        let first = solver.solve(&spec.build());
        prop_assert!(matches!(first, Ok(LpStatus::Optimal { .. })), "{first:?}");
        // New objective, and each finite bound kept, moved in or out, or dropped: the old
        // basis may stay optimal, need phase 2, or stop being feasible (a cold solve then).
        let mut changed = spec.clone();
        for (j, (c, bounds)) in changed.objective.iter_mut().zip(changed.bounds.iter_mut()).enumerate() {
            *c = objective[j];
            let (kind, by) = moves[j];
            let (lower, upper) = *bounds;
            *bounds = match kind {
                0 => (lower, upper),
                1 => (lower - by, upper + by),
                2 if lower < upper => (lower + 0.5 * by.min(upper - lower), upper),
                _ => (lower, if upper.is_finite() { f64::INFINITY } else { upper }),
            };
        }
        let lp = changed.build();
        let warm = match solver.resolve(&lp) {
            Ok(LpStatus::Optimal { objective }) => LpOutcome::Optimal { x: solver.x().to_vec(), objective },
            Ok(LpStatus::Infeasible) => LpOutcome::Infeasible,
            Ok(LpStatus::Unbounded) => LpOutcome::Unbounded,
            Err(e) => return Err(TestCaseError::fail(format!("dense resolve: {e}"))),
        };
        check_agreement_of(&lp, warm)?;
    }
}
