use super::box_lp::{ConeRows, box_lp};
use super::*;
use crate::closure::{certificate_holds, wrench_hull_test};
use crate::cones::cone_edges;
use crate::lp::{LpStatus, solve_clarabel};
use proptest::prelude::*;

/// Regions on the sides of a ccw-as-displayed polygon, keeping `margin` px off each corner.
pub(super) fn regions_of(polygon: &[Point2], margin: f64) -> Vec<RegionLine> {
    let n = polygon.len();
    (0..n)
        .filter_map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            let t = (b - a).normalized()?;
            let length = a.distance(b) - 2.0 * margin;
            (length > 0.0).then(|| RegionLine {
                start: a + t * margin,
                tangent: t,
                length_px: length,
                normal: t.inward_normal_of_ccw_tangent(),
            })
        })
        .collect()
}

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

/// Counter-clockwise as displayed (y down): top-left, bottom-left, bottom-right, top-right.
fn square(side: f64) -> Vec<Point2> {
    vec![p(0.0, 0.0), p(0.0, side), p(side, side), p(side, 0.0)]
}

fn settings(mu: f64, com: Point2, rho: f64) -> SearchSettings {
    SearchSettings {
        mu,
        com,
        rho,
        finger_radius_px: 1.0,
        max_hand_span_px: None,
        solver: Solver::Dense,
        prunes: Prunes::On,
    }
}

fn exact(regions: &[RegionLine; 3], beta: [f64; 3], s: &SearchSettings) -> crate::closure::HullTest {
    wrench_hull_test(&regions_at(regions, beta), s.mu, s.com, s.rho).expect("valid input")
}

#[test]
fn three_sides_of_a_square_are_valid_and_certified_over_their_whole_box() {
    let regions = regions_of(&square(100.0), 5.0);
    let s = settings(0.5, p(50.0, 50.0), 50.0 * 2f64.sqrt());
    let triplet = [regions[0], regions[1], regions[2]];
    let Outcome::Valid(placement) = Searcher::new().search(&triplet, &s) else {
        panic!("left, bottom, right close")
    };
    assert!(exact(&triplet, placement.beta_px, &s).force_closure);
    assert!(placement.epsilon_l1 > 0.0);
    for (i, range) in placement.independent_range_px.iter().enumerate() {
        assert!(range[0] <= placement.beta_px[i] && placement.beta_px[i] <= range[1]);
        assert!(range[1] - range[0] > 1.0, "a real range, not a point: {range:?}");
    }
    // Every corner of the box is force-closure by the exact test too.
    for corner in 0..8 {
        let beta = std::array::from_fn(|i| placement.independent_range_px[i][(corner >> i) & 1]);
        assert!(exact(&triplet, beta, &s).force_closure, "corner {corner}");
    }
}

#[test]
fn a_triangle_closes_at_its_midpoints_for_any_friction() {
    let side = 100.0;
    let h = side * 3f64.sqrt() / 2.0;
    // y down: apex at the top, ccw as displayed.
    let triangle = vec![p(50.0, 0.0), p(0.0, h), p(side, h)];
    let com = p(50.0, 2.0 * h / 3.0);
    let regions = regions_of(&triangle, 1.0);
    let triplet = [regions[0], regions[1], regions[2]];
    for mu in [0.02, 0.3, 2.0] {
        let s = settings(mu, com, 2.0 * h / 3.0);
        assert!(
            matches!(Searcher::new().search(&triplet, &s), Outcome::Valid(_)),
            "mu = {mu}"
        );
    }
}

#[test]
fn the_centre_of_a_unit_triangle_certifies_at_least_the_middle_two_mu_inradius_of_each_edge() {
    // docs/method.md section 5: side 1, mu = 0.5, the centre certifies the middle 2 mu r = 0.288675 of
    // every edge; the box LP may only do better (scaled to side 100; tolerance 1e-6 relative).
    let side = 100.0;
    let h = side * 3f64.sqrt() / 2.0;
    let triangle = vec![p(50.0, 0.0), p(0.0, h), p(side, h)];
    let regions = regions_of(&triangle, 0.0);
    let triplet = [regions[0], regions[1], regions[2]];
    let s = settings(0.5, p(50.0, 2.0 * h / 3.0), 2.0 * h / 3.0);
    let Outcome::Valid(placement) = Searcher::new().search(&triplet, &s) else {
        panic!("midpoints close")
    };
    let inradius = h / 3.0;
    assert!(
        placement.min_independent_range_px() >= 2.0 * 0.5 * inradius * (1.0 - 1e-6),
        "{placement:?}"
    );
}

#[test]
fn three_fingers_pushing_one_way_cannot_balance() {
    // Bottom, left and a chamfer between them (all push up and right).
    let shape = vec![
        p(0.0, 0.0),
        p(0.0, 80.0),
        p(20.0, 100.0),
        p(100.0, 100.0),
        p(100.0, 0.0),
    ];
    let regions = regions_of(&shape, 2.0);
    let s = settings(0.3, p(50.0, 50.0), 71.0);
    let triplet = [regions[0], regions[1], regions[2]];
    assert_eq!(
        Searcher::new().search(&triplet, &s),
        Outcome::Rejected(Rejection::NormalsCannotBalance)
    );
    // Without the prune the LP reaches the same verdict on its own.
    let no_prune = SearchSettings {
        prunes: Prunes::Off,
        ..s
    };
    assert_eq!(
        Searcher::new().search(&triplet, &no_prune),
        Outcome::Rejected(Rejection::NoForceClosure)
    );
}

#[test]
fn a_hand_span_smaller_than_the_object_is_reported_as_such() {
    let regions = regions_of(&square(100.0), 5.0);
    let s = SearchSettings {
        max_hand_span_px: Some(40.0),
        ..settings(0.5, p(50.0, 50.0), 70.7)
    };
    let triplet = [regions[0], regions[1], regions[2]];
    assert_eq!(
        Searcher::new().search(&triplet, &s),
        Outcome::Rejected(Rejection::HandSpanExceeded)
    );
    let roomy = SearchSettings {
        max_hand_span_px: Some(200.0),
        ..s
    };
    assert!(matches!(
        Searcher::new().search(&triplet, &roomy),
        Outcome::Valid(_)
    ));
}

/// A random star-shaped polygon, ccw as displayed.
fn star(radii: &[f64], scale: f64) -> Vec<Point2> {
    let k = radii.len() as f64;
    // Decreasing angle is counter-clockwise as displayed with y down.
    radii
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let a = -(i as f64) * std::f64::consts::TAU / k;
            p(200.0 + scale * r * a.cos(), 200.0 + scale * r * a.sin())
        })
        .collect()
}

fn centroid(poly: &[Point2]) -> Point2 {
    let n = poly.len();
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p0, p1) = (poly[i], poly[(i + 1) % n]);
        let w = p0.cross(p1);
        a += w;
        cx += (p0.x + p1.x) * w;
        cy += (p0.y + p1.y) * w;
    }
    p(cx / (3.0 * a), cy / (3.0 * a))
}

/// Every triplet of a random polygon's regions.
fn triplets(poly: &[Point2], margin: f64) -> (Vec<[RegionLine; 3]>, Point2, f64) {
    let regions = regions_of(poly, margin);
    let com = centroid(poly);
    let rho = poly.iter().map(|v| v.distance(com)).fold(0.0, f64::max);
    let m = regions.len();
    let mut out = Vec::new();
    for a in 0..m {
        for b in a + 1..m {
            for c in b + 1..m {
                out.push([regions[a], regions[b], regions[c]]);
            }
        }
    }
    (out, com, rho)
}

/// Largest epsilon over a grid of `steps`^3 placements (the independent oracle).
fn best_epsilon_on_grid(triplet: &[RegionLine; 3], s: &SearchSettings, steps: usize) -> f64 {
    let mut best: f64 = 0.0;
    for i in 0..steps {
        for j in 0..steps {
            for k in 0..steps {
                let f = |n: usize, r: &RegionLine| r.length_px * n as f64 / (steps - 1) as f64;
                let beta = [f(i, &triplet[0]), f(j, &triplet[1]), f(k, &triplet[2])];
                best = best.max(exact(triplet, beta, s).epsilon_l1);
            }
        }
    }
    best
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    /// No false valid: reported contacts and random points of the box pass the exact test.
    /// No missed valid: a dense grid finds no placement with epsilon >= 0.01 in a rejected triplet.
    #[test]
    fn the_search_agrees_with_the_exact_test_and_a_dense_grid(
        radii in prop::collection::vec(0.5f64..1.0, 4..8),
        mu in 0.1f64..1.0,
        seed in 0u64..1000,
    ) {
        let poly = star(&radii, 100.0);
        let (all, com, rho) = triplets(&poly, 2.0);
        let s = settings(mu, com, rho);
        let mut searcher = Searcher::new();
        let mut state = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let mut uniform = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for triplet in &all {
            match searcher.search(triplet, &s) {
                Outcome::Valid(placement) => {
                    prop_assert!(exact(triplet, placement.beta_px, &s).force_closure);
                    for _ in 0..16 {
                        let beta = std::array::from_fn(|i| {
                            let [lo, hi] = placement.independent_range_px[i];
                            lo + (hi - lo) * uniform()
                        });
                        prop_assert!(exact(triplet, beta, &s).force_closure, "box point {beta:?} of {placement:?}");
                    }
                }
                Outcome::Rejected(reason) => {
                    // Normals that cannot balance fail everywhere; the LP's verdicts get the grid.
                    let steps = if reason == Rejection::NoForceClosure { 17 } else { 5 };
                    let best = best_epsilon_on_grid(triplet, &s, steps);
                    prop_assert!(best < 0.01, "rejected ({reason:?}) but the grid finds epsilon {best}");
                }
            }
        }
    }

    /// The hot path and the reference solver reach the same verdicts.
    #[test]
    fn dense_and_clarabel_searches_agree(
        radii in prop::collection::vec(0.5f64..1.0, 4..9),
        mu in 0.05f64..1.2,
    ) {
        let poly = star(&radii, 100.0);
        let (all, com, rho) = triplets(&poly, 2.0);
        let dense = settings(mu, com, rho);
        let reference = SearchSettings { solver: Solver::Clarabel, prunes: Prunes::Off, ..dense };
        for triplet in &all {
            let a = Searcher::new().search(triplet, &dense);
            let b = Searcher::new().search(triplet, &reference);
            prop_assert_eq!(matches!(a, Outcome::Valid(_)), matches!(b, Outcome::Valid(_)), "{:?} vs {:?}", a, b);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, .. ProptestConfig::default() })]

    /// The reduced existence LP (Z eliminated) returns forces in equilibrium at the placement it
    /// reports: zero net force and zero torque (tolerance 1e-9 of the unit multiplier sum), each
    /// force strictly inside its cone; and its lines of action give a certificate in all but
    /// near-parallel cases.
    #[test]
    fn the_existence_placement_balances_its_forces_and_they_certify_it(
        radii in prop::collection::vec(0.5f64..1.0, 4..8),
        mu in 0.1f64..1.0,
    ) {
        let poly = star(&radii, 100.0);
        let (all, com, rho) = triplets(&poly, 2.0);
        let s = settings(mu, com, rho);
        let mut searcher = Searcher::new();
        let (mut found, mut certified) = (0usize, 0usize);
        for triplet in &all {
            let Some(e) = searcher.existence(triplet, &s) else { continue };
            found += 1;
            let contacts = regions_at(triplet, e.beta_px);
            let net = e.forces.iter().fold(Vec2::new(0.0, 0.0), |a, f| a + *f);
            let torque: f64 = (0..3).map(|i| ((contacts[i].point - com) / rho).cross(e.forces[i])).sum();
            prop_assert!(net.norm() < 1e-9 && torque.abs() < 1e-9, "net {net:?}, torque {torque}");
            for (i, f) in e.forces.iter().enumerate() {
                let [g_plus, g_minus] = cone_edges(triplet[i].normal, mu);
                prop_assert!(g_minus.cross(*f) > 0.0 && f.cross(g_plus) > 0.0, "force {i} outside its cone");
            }
            if let Some(cert) = certificate_of_forces(&contacts, &e.forces, mu) {
                certified += 1;
                prop_assert!(certificate_holds(&cert, &contacts, mu));
            }
        }
        prop_assert!(certified * 10 >= found * 9, "{certified} of {found} placements certified by their forces");
    }
}

/// Agreement of two exact (dense simplex) box-LP optima, relative to 1 + |objective|: both sit on a
/// vertex, so they differ by rounding only.
const BOX_LP_EXACT_TOL: f64 = 1e-9;

/// Agreement of a clarabel optimum with an exact one, relative to 1 + |objective|: clarabel reports
/// AlmostSolved (which counts as optimal) at its reduced accuracy, gap and residuals about 5e-5, and
/// such a stop was seen 6e-6 off the vertex (CI stop 10, kept in proptest-regressions).
const BOX_LP_CLARABEL_TOL: f64 = 1e-4;

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    /// Asking each cone row only at the interval end where it binds leaves the box LP's optimum
    /// where asking it at both ends puts it (clarabel on both forms), and the hot-path dense simplex
    /// on the reduced form reaches that optimum too: with the anchor of step 2 and its signs, and
    /// without an anchor for all eight sign cases. Cases where clarabel itself fails are skipped,
    /// at most one per ten compared.
    #[test]
    fn the_box_lp_asked_at_binding_ends_only_keeps_the_optimum_of_both_ends(
        radii in prop::collection::vec(0.5f64..1.0, 4..8),
        mu in 0.1f64..1.0,
    ) {
        let poly = star(&radii, 100.0);
        let (all, com, rho) = triplets(&poly, 2.0);
        let s = settings(mu, com, rho);
        let mut searcher = Searcher::new();
        let (mut lp, mut dense) = (Lp::default(), DenseSolver::default());
        let limits = PairLimits::none();
        let (mut compared, mut skipped) = (0, 0);
        for triplet in &all {
            let Some(found) = searcher.existence(triplet, &s) else { continue };
            let contacts = regions_at(triplet, found.beta_px);
            let cert = certificate_of_forces(&contacts, &found.forces, mu)
                .or_else(|| find_certificate(&contacts, mu));
            let Some(cert) = cert else { continue };
            let anchor = Anchor { beta_px: found.beta_px, contacts, orientation: cert.orientation };
            let cases = std::iter::once((cert.signs, Some(&anchor))).chain(all_signs().map(|g| (g, None)));
            for (signs, anchor) in cases {
                box_lp(&mut lp, triplet, &s, signs, anchor, &limits, ConeRows::BothEnds);
                let full = solve_clarabel(&lp).map(|o| o.status());
                let full_exact = dense.solve(&lp);
                box_lp(&mut lp, triplet, &s, signs, anchor, &limits, ConeRows::BindingEnd);
                let reduced = solve_clarabel(&lp).map(|o| o.status());
                let hot = dense.solve(&lp);
                match (full, reduced) {
                    (Ok(LpStatus::Optimal { objective: a }), Ok(LpStatus::Optimal { objective: b })) => {
                        let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * (1.0 + x.abs());
                        prop_assert!(close(a, b, BOX_LP_CLARABEL_TOL), "clarabel: both ends {a}, binding end {b}");
                        // A dense breakdown (Err) goes to clarabel in the search, so only a verdict can disagree.
                        if let Ok(status) = hot {
                            let LpStatus::Optimal { objective: c } = status else {
                                return Err(TestCaseError::fail(format!("dense {status:?}, clarabel optimum {a}")));
                            };
                            prop_assert!(close(a, c, BOX_LP_CLARABEL_TOL), "clarabel {a}, dense {c}");
                            // The exact claim: both forms share their optimal vertex.
                            if let Ok(LpStatus::Optimal { objective: d }) = full_exact {
                                prop_assert!(close(d, c, BOX_LP_EXACT_TOL), "dense: both ends {d}, binding end {c}");
                            }
                        }
                        compared += 1;
                    }
                    (Ok(a), Ok(b)) => {
                        prop_assert_eq!(a, b);
                        prop_assert!(!matches!(hot, Ok(LpStatus::Optimal { .. })), "dense {:?}, clarabel {:?}", hot, a);
                    }
                    // Clarabel can stall on an infeasible form (InsufficientProgress): no reference then.
                    _ => skipped += 1,
                }
            }
        }
        prop_assert!(compared > 0 && skipped * 10 <= compared, "{compared} optima compared, {skipped} skipped");
    }
}
