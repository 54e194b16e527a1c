//! Known answers of issue 16 (a rectangle's long sides, a disc's antipodal sides, an equilateral
//! triangle, a U-shape) and the soundness of every verdict against dense grids and the hull test.

use super::sweep::Approach;
use super::*;
use crate::closure::test_shapes::{Rng, random_polygon, regular_polygon};
use crate::closure::{PairGrip, pair_closes, pair_grip};
use crate::search::tests::regions_of;
use crate::test_shapes::ccw_as_displayed;

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

fn settings(mu: f64, com: Point2, rho: f64, finger_radius_px: f64) -> PairSettings {
    PairSettings {
        mu,
        com,
        rho,
        finger_radius_px,
        max_opening_px: None,
        jaw_depth_px: None,
    }
}

/// The region whose inward normal is closest to `normal` and whose start is nearest `near`.
fn region_facing(regions: &[RegionLine], normal: Vec2, near: Point2) -> RegionLine {
    *regions
        .iter()
        .filter(|r| r.normal.dot(normal) > 0.999)
        .min_by(|a, b| a.start.distance(near).total_cmp(&b.start.distance(near)))
        .expect("a region with that normal")
}

/// The wire name of a reason (serde's snake_case).
fn wire_name(reason: PairRejection) -> String {
    serde_json::to_value(reason).unwrap().as_str().unwrap().to_owned()
}

fn valid(outcome: PairOutcome) -> PairPlacement {
    match outcome {
        PairOutcome::Valid(placement) => placement,
        PairOutcome::Rejected(reason) => panic!("rejected: {}", wire_name(reason)),
    }
}

#[test]
fn reasons_have_the_snake_case_wire_names_of_issue_16() {
    let names: Vec<String> = PairRejection::ALL.iter().map(|&r| wire_name(r)).collect();
    let issue = [
        "not_antipodal",
        "no_force_closure",
        "opening_exceeded",
        "fingers_too_close",
        "jaw_collision",
    ];
    assert_eq!(names, issue);
}

/// Every pair of positions drawn from the intervals (corners and random points) pinches, passes
/// the hull test, keeps the distance limits and is reached without collision.
fn assert_intervals_hold(
    rng: &mut Rng,
    a: &RegionLine,
    b: &RegionLine,
    object: &Obstacle,
    s: &PairSettings,
    found: &PairPlacement,
) {
    let [ra, rb] = found.independent_range_px;
    let mut points: Vec<[f64; 2]> = vec![[ra[0], rb[0]], [ra[0], rb[1]], [ra[1], rb[0]], [ra[1], rb[1]]];
    points.extend((0..20).map(|_| [rng.uniform(ra[0], ra[1]), rng.uniform(rb[0], rb[1])]));
    let difference = Difference::new(a, b);
    for [beta_a, beta_b] in points {
        let (beta_a, beta_b) = (beta_a.min(ra[1]), beta_b.min(rb[1]));
        let (ca, cb) = (a.contact(beta_a), b.contact(beta_b));
        assert!(
            crate::closure::pair_pinches(&ca, &cb, s.mu),
            "{beta_a} {beta_b} in {found:?}"
        );
        let hull = wrench_hull_test(&[ca, cb], s.mu, s.com, s.rho).unwrap();
        assert!(hull.force_closure, "hull at {beta_a} {beta_b}: {hull:?}");
        let gap = ca.point.distance(cb.point);
        assert!(
            gap >= 2.0 * s.finger_radius_px - 1e-9 && gap <= s.max_opening_px.unwrap_or(f64::INFINITY) + 1e-9
        );
        let point = [[beta_a, beta_a], [beta_b, beta_b]];
        assert!(
            Approach {
                obstacle: object,
                regions: [a, b],
                difference: &difference,
                finger_radius_px: s.finger_radius_px,
                pad_reach_px: s.pad_reach_px(),
            }
            .is_clear(point),
            "collides at {beta_a} {beta_b}"
        );
    }
}

#[test]
fn a_rectangles_long_sides_give_intervals_as_wide_as_the_friction_cone_allows() {
    let (w, h, fr, mu) = (120.0, 40.0, 5.0, 0.5);
    let rect = vec![p(0.0, 0.0), p(0.0, h), p(w, h), p(w, 0.0)];
    let regions = regions_of(&rect, fr);
    let top = region_facing(&regions, Vec2::new(0.0, 1.0), p(w, 0.0));
    let bottom = region_facing(&regions, Vec2::new(0.0, -1.0), p(0.0, h));
    let (com, rho) = (p(w / 2.0, h / 2.0), (w * w + h * h).sqrt() / 2.0);
    let s = settings(mu, com, rho, fr);
    let object = Obstacle::new(&rect);
    let found = valid(PairSearcher::new().search(&top, &bottom, &object, &s));
    // Facing contacts close for any mu > 0; two intervals of width w each stay inside the cone iff
    // the largest horizontal offset, w, stays below h mu = 20 px.
    assert!(
        (found.min_independent_range_px() - h * mu).abs() < 1e-3,
        "{found:?}"
    );
    assert!(found.opening_px >= h - 1e-9 && found.opening_px <= h * (1.0 + mu * mu).sqrt());
    assert!(
        (found.epsilon_l1
            - wrench_hull_test(
                &[top.contact(found.beta_px[0]), bottom.contact(found.beta_px[1])],
                mu,
                com,
                rho
            )
            .unwrap()
            .epsilon_l1)
            .abs()
            < 1e-15
    );
    assert_intervals_hold(&mut Rng::new(1), &top, &bottom, &object, &s, &found);
    // Any friction closes them, with intervals shrinking with mu.
    for mu in [1e-3, 0.05] {
        let found = valid(PairSearcher::new().search(&top, &bottom, &object, &settings(mu, com, rho, fr)));
        assert!(
            (found.min_independent_range_px() - h * mu).abs() < 1e-3 * h * mu + 1e-4,
            "mu {mu}: {found:?}"
        );
    }
    // Two long sides are the only antipodal pair: a long side with a short side is not.
    let left = region_facing(&regions, Vec2::new(1.0, 0.0), p(0.0, 0.0));
    assert_eq!(
        PairSearcher::new().search(&top, &left, &object, &s),
        PairOutcome::Rejected(PairRejection::NotAntipodal)
    );
}

#[test]
fn a_discs_opposite_sides_close_and_its_sides_a_quarter_turn_apart_do_not() {
    let disc = regular_polygon(64, 10.0, p(300.0, 300.0));
    let regions = regions_of(&disc, 1.0);
    assert_eq!(regions.len(), 64);
    let (com, rho) = (p(300.0, 300.0), disc[0].distance(p(300.0, 300.0)));
    let object = Obstacle::new(&disc);
    let s = settings(0.3, com, rho, 1.0);
    let mut searcher = PairSearcher::new();
    let mut rng = Rng::new(2);
    for k in 0..32 {
        let found = valid(searcher.search(&regions[k], &regions[k + 32], &object, &s));
        assert!(found.min_independent_range_px() > 0.0);
        assert!(found.min_friction < 1e-9, "antipodal: {found:?}");
        assert_intervals_hold(&mut rng, &regions[k], &regions[k + 32], &object, &s, &found);
        let quarter = searcher.search(&regions[k], &regions[k + 16], &object, &s);
        assert_eq!(quarter, PairOutcome::Rejected(PairRejection::NotAntipodal));
    }
}

#[test]
fn an_equilateral_triangle_has_no_antipodal_pair_below_tan_30_degrees() {
    let tri = regular_polygon(3, 100.0, p(200.0, 200.0));
    let regions = regions_of(&tri, 1.0);
    let com = p(200.0, 200.0);
    let rho = tri[0].distance(com);
    let object = Obstacle::new(&tri);
    let tan30 = 30f64.to_radians().tan();
    let mut searcher = PairSearcher::new();
    for (i, j) in [(0, 1), (1, 2), (2, 0)] {
        // The normals are 120 degrees apart: -n_b is 60 degrees from n_a, which two cones of
        // half-angle atan(mu) bridge only when mu > tan 30 degrees.
        let below = searcher.search(
            &regions[i],
            &regions[j],
            &object,
            &settings(tan30 - 1e-6, com, rho, 1.0),
        );
        assert_eq!(below, PairOutcome::Rejected(PairRejection::NotAntipodal));
        let found = valid(searcher.search(
            &regions[i],
            &regions[j],
            &object,
            &settings(tan30 + 0.05, com, rho, 1.0),
        ));
        assert!(
            found.min_friction > tan30 - 1e-9 && found.min_friction < tan30 + 0.05,
            "{found:?}"
        );
    }
}

/// Arms x in [0, 20] and [60, 80], y in [0, 100], joined by the base y in [80, 100] (y down), so the
/// U opens towards the top of the screen.
fn u_shape() -> Vec<Point2> {
    ccw_as_displayed(&[
        p(0.0, 0.0),
        p(0.0, 100.0),
        p(80.0, 100.0),
        p(80.0, 0.0),
        p(60.0, 0.0),
        p(60.0, 80.0),
        p(20.0, 80.0),
        p(20.0, 0.0),
    ])
}

#[test]
fn a_u_shapes_inner_faces_are_rejected_as_jaw_collision() {
    let u = u_shape();
    let regions = regions_of(&u, 5.0);
    let left_inner = region_facing(&regions, Vec2::new(-1.0, 0.0), p(20.0, 40.0));
    let right_inner = region_facing(&regions, Vec2::new(1.0, 0.0), p(60.0, 40.0));
    let left_outer = region_facing(&regions, Vec2::new(1.0, 0.0), p(0.0, 40.0));
    let right_outer = region_facing(&regions, Vec2::new(-1.0, 0.0), p(80.0, 40.0));
    assert!((left_inner.start.x - 20.0).abs() < 1e-9 && (right_inner.start.x - 60.0).abs() < 1e-9);
    let (com, rho) = (p(40.0, 60.0), 80.0);
    let s = settings(0.2, com, rho, 5.0);
    let object = Obstacle::new(&u);
    let mut searcher = PairSearcher::new();
    // The inner faces close only by spreading apart: jaws closing from outside cannot.
    let at_height = |r: &RegionLine, y: f64| r.contact((y - r.start.y) / r.tangent.y);
    let (a, b) = (at_height(&left_inner, 40.0), at_height(&right_inner, 42.0));
    assert_eq!(pair_grip(&a, &b, 0.2), Some(PairGrip::Spread));
    assert_eq!(
        searcher.search(&left_inner, &right_inner, &object, &s),
        PairOutcome::Rejected(PairRejection::JawCollision)
    );
    // A left arm's two faces pinch, but the finger on the inner face would come through the right
    // arm: the sweep rejects it.
    assert!(pair_closes(
        &at_height(&left_outer, 30.0),
        &at_height(&left_inner, 31.0),
        0.2
    ));
    assert_eq!(
        searcher.search(&left_outer, &left_inner, &object, &s),
        PairOutcome::Rejected(PairRejection::JawCollision)
    );
    assert_eq!(
        searcher.search(&right_inner, &right_outer, &object, &s),
        PairOutcome::Rejected(PairRejection::JawCollision)
    );
    // The same arm alone is a bar: both faces reachable, a valid grasp.
    let bar = vec![p(0.0, 0.0), p(0.0, 100.0), p(20.0, 100.0), p(20.0, 0.0)];
    let found = valid(searcher.search(&left_outer, &left_inner, &Obstacle::new(&bar), &s));
    assert_intervals_hold(
        &mut Rng::new(3),
        &left_outer,
        &left_inner,
        &Obstacle::new(&bar),
        &s,
        &found,
    );
    // Across the whole U from outside: valid, and every interval placement is clear.
    let found = valid(searcher.search(&left_outer, &right_outer, &object, &s));
    assert_intervals_hold(&mut Rng::new(4), &left_outer, &right_outer, &object, &s, &found);
}

/// A bar's long faces with a second bar beside one of them: a gap narrower than the open jaw's
/// travel plus the pad blocks the closing (`jaw_collision`); a wider gap does not, and neither
/// does a neighbour lying along the bar's end, off the closing lines.
#[test]
fn a_neighbour_beside_the_face_blocks_the_jaw_and_one_farther_away_does_not() {
    let (w, h, fr) = (100.0, 30.0, 3.0);
    let bar = vec![p(0.0, 0.0), p(0.0, h), p(w, h), p(w, 0.0)];
    let regions = regions_of(&bar, fr);
    let top = region_facing(&regions, Vec2::new(0.0, 1.0), p(w, 0.0));
    let bottom = region_facing(&regions, Vec2::new(0.0, -1.0), p(0.0, h));
    let s = settings(0.5, p(50.0, 15.0), 52.2, fr);
    let beside = |gap: f64| {
        vec![
            p(0.0, h + gap),
            p(0.0, h + gap + 20.0),
            p(w, h + gap + 20.0),
            p(w, h + gap),
        ]
    };
    let mut searcher = PairSearcher::new();
    // Finger b's centre comes down OPEN_JAW_TRAVEL radii below its contact's centre, fr outside
    // the face: the disc reaches fr (1 + OPEN_JAW_TRAVEL) + fr below the face.
    let reach_px = fr * (2.0 + OPEN_JAW_TRAVEL);
    let near = beside(reach_px - 1.0);
    let object = Obstacle::new(&bar).with_neighbours([near.as_slice()]);
    assert_eq!(
        searcher.search(&top, &bottom, &object, &s),
        PairOutcome::Rejected(PairRejection::JawCollision)
    );
    let far = beside(reach_px + 1.0);
    let object = Obstacle::new(&bar).with_neighbours([far.as_slice()]);
    let found = valid(searcher.search(&top, &bottom, &object, &s));
    assert_intervals_hold(&mut Rng::new(6), &top, &bottom, &object, &s, &found);
    // A neighbour past the bar's end, 2 px away: the long faces' closing lines do not pass it.
    let end = vec![p(w + 2.0, 0.0), p(w + 2.0, h), p(w + 40.0, h), p(w + 40.0, 0.0)];
    let object = Obstacle::new(&bar).with_neighbours([end.as_slice()]);
    let found = valid(searcher.search(&top, &bottom, &object, &s));
    assert_intervals_hold(&mut Rng::new(7), &top, &bottom, &object, &s, &found);
    let alone = valid(searcher.search(&top, &bottom, &Obstacle::new(&bar), &s));
    assert_eq!(found, alone, "the neighbour changes nothing");
}

#[test]
fn the_limits_on_the_contact_distance_reject_with_their_own_reasons() {
    let (w, h) = (120.0, 40.0);
    let rect = vec![p(0.0, 0.0), p(0.0, h), p(w, h), p(w, 0.0)];
    let regions = regions_of(&rect, 5.0);
    let top = region_facing(&regions, Vec2::new(0.0, 1.0), p(w, 0.0));
    let bottom = region_facing(&regions, Vec2::new(0.0, -1.0), p(0.0, h));
    let object = Obstacle::new(&rect);
    let mut s = settings(0.5, p(60.0, 20.0), 63.3, 5.0);
    s.max_opening_px = Some(39.0);
    assert_eq!(
        PairSearcher::new().search(&top, &bottom, &object, &s),
        PairOutcome::Rejected(PairRejection::OpeningExceeded)
    );
    s.max_opening_px = Some(41.0);
    let found = valid(PairSearcher::new().search(&top, &bottom, &object, &s));
    assert!(found.opening_px <= 41.0);
    assert_intervals_hold(&mut Rng::new(5), &top, &bottom, &object, &s, &found);
    s.max_opening_px = None;
    s.finger_radius_px = 25.0;
    assert_eq!(
        PairSearcher::new().search(&top, &bottom, &Obstacle::new(&[]), &s),
        PairOutcome::Rejected(PairRejection::FingersTooClose)
    );
}

/// A random region: a segment somewhere in a 200 px square with a random side for its normal.
fn random_region(rng: &mut Rng) -> RegionLine {
    let angle = rng.uniform(0.0, std::f64::consts::TAU);
    let tangent = Vec2::new(angle.cos(), angle.sin());
    let side = if rng.below(2) == 0 { 1.0 } else { -1.0 };
    RegionLine {
        start: p(rng.uniform(0.0, 200.0), rng.uniform(0.0, 200.0)),
        tangent,
        length_px: rng.uniform(2.0, 120.0),
        normal: tangent.inward_normal_of_ccw_tangent() * side,
    }
}

#[test]
fn every_verdict_on_random_pairs_of_segments_agrees_with_a_dense_grid_and_the_hull() {
    let mut rng = Rng::new(0x7061_6972_7321);
    let mut searcher = PairSearcher::new();
    let mut counts = std::collections::BTreeMap::new();
    let steps = 24;
    let none = Obstacle::new(&[]);
    for trial in 0..2_000 {
        let (a, b) = (random_region(&mut rng), random_region(&mut rng));
        let ends = [a.start, a.at(a.length_px), b.start, b.at(b.length_px)];
        let com = ends.iter().fold(Vec2::default(), |s, &e| s + e) / 4.0;
        let rho = ends.iter().fold(1.0, |r: f64, e| r.max(e.distance(com)));
        let mut s = settings(rng.uniform(0.05, 1.2), com, rho, rng.uniform(0.0, 8.0));
        if rng.below(2) == 0 {
            s.max_opening_px = Some(rng.uniform(10.0, 200.0));
        }
        let outcome = searcher.search(&a, &b, &none, &s);
        let key = match outcome {
            PairOutcome::Valid(_) => "valid".to_owned(),
            PairOutcome::Rejected(r) => wire_name(r),
        };
        *counts.entry(key.clone()).or_insert(0usize) += 1;
        // The grid's placements: how each one closes, if it clearly does (hull epsilon >= 0.01).
        let grid = (0..=steps).flat_map(|i| (0..=steps).map(move |j| (i, j)));
        let closing: Vec<(PairGrip, f64)> = grid
            .filter_map(|(i, j)| {
                let (ca, cb) = (
                    a.contact(a.length_px * i as f64 / steps as f64),
                    b.contact(b.length_px * j as f64 / steps as f64),
                );
                let grip = pair_grip(&ca, &cb, s.mu)?;
                let eps = wrench_hull_test(&[ca, cb], s.mu, com, rho).unwrap().epsilon_l1;
                (eps >= 0.01).then_some((grip, ca.point.distance(cb.point)))
            })
            .collect();
        let pinch_gaps = || {
            closing
                .iter()
                .filter(|(g, _)| *g == PairGrip::Pinch)
                .map(|&(_, gap)| gap)
        };
        let context = format!("trial {trial}: {a:?} {b:?} {s:?}");
        match outcome {
            PairOutcome::Valid(found) => assert_intervals_hold(&mut rng, &a, &b, &none, &s, &found),
            PairOutcome::Rejected(PairRejection::NotAntipodal | PairRejection::NoForceClosure) => {
                assert!(closing.is_empty(), "{key} but the grid closes: {context}");
            }
            PairOutcome::Rejected(PairRejection::JawCollision) => {
                // With no obstacle only a spread grip collides.
                assert!(pinch_gaps().next().is_none(), "{context}");
            }
            PairOutcome::Rejected(PairRejection::FingersTooClose) => {
                assert!(
                    pinch_gaps().all(|gap| gap < 2.0 * s.finger_radius_px),
                    "{context}"
                );
            }
            PairOutcome::Rejected(PairRejection::OpeningExceeded) => {
                let max = s.max_opening_px.unwrap();
                assert!(
                    pinch_gaps().all(|gap| gap > max || gap < 2.0 * s.finger_radius_px),
                    "{context}"
                );
            }
        }
    }
    eprintln!("{counts:?}");
    for key in ["valid", "not_antipodal", "no_force_closure"] {
        assert!(counts.get(key).copied().unwrap_or(0) >= 100, "{key}: {counts:?}");
    }
    // Fingers too close is rare on random segments (and tested on its own).
    for (key, least) in [
        ("jaw_collision", 20),
        ("opening_exceeded", 20),
        ("fingers_too_close", 1),
    ] {
        assert!(
            counts.get(key).copied().unwrap_or(0) >= least,
            "{key}: {counts:?}"
        );
    }
}

/// Completeness of the closing check: no placement of a 48 x 48 grid over both regions pinches
/// (inside the search's narrowed cone), keeps the distance limits and reaches its contacts with
/// paths clearing the object by twice [`REACH_RESOLUTION_PX`] (plus 1e-6 px).
fn assert_no_clear_placement_on_a_grid(a: &RegionLine, b: &RegionLine, object: &Obstacle, s: &PairSettings) {
    let steps = 48;
    let difference = Difference::new(a, b);
    let narrowed_mu = (s.mu.atan() - 2.0 * PAIR_ANGLE_MARGIN_RAD).tan();
    let margin_px = 2.0 * REACH_RESOLUTION_PX + 1e-6;
    for i in 0..=steps {
        for j in 0..=steps {
            let beta = [
                a.length_px * i as f64 / steps as f64,
                b.length_px * j as f64 / steps as f64,
            ];
            let (ca, cb) = (a.contact(beta[0]), b.contact(beta[1]));
            let gap = ca.point.distance(cb.point);
            let keeps = gap >= 2.0 * s.finger_radius_px && gap <= s.max_opening_px.unwrap_or(f64::INFINITY);
            if !keeps || !crate::closure::pair_pinches(&ca, &cb, narrowed_mu) {
                continue;
            }
            let point = [[beta[0], beta[0]], [beta[1], beta[1]]];
            let clear = Approach {
                obstacle: object,
                regions: [a, b],
                difference: &difference,
                finger_radius_px: s.finger_radius_px,
                pad_reach_px: s.pad_reach_px() + margin_px,
            }
            .is_clear(point);
            assert!(!clear, "jaw_collision, but {beta:?} is clear: {a:?} {b:?} {s:?}");
        }
    }
}

/// Searches every pair of `regions`, checks each valid pair's intervals and each `jaw_collision`
/// on the grid, and returns how many of each there were.
fn check_every_pair(
    rng: &mut Rng,
    searcher: &mut PairSearcher,
    regions: &[RegionLine],
    object: &Obstacle,
    s: &PairSettings,
) -> (usize, usize) {
    let (mut valid_pairs, mut collisions) = (0, 0);
    for i in 0..regions.len() {
        for j in i + 1..regions.len() {
            match searcher.search(&regions[i], &regions[j], object, s) {
                PairOutcome::Valid(found) => {
                    valid_pairs += 1;
                    assert_intervals_hold(rng, &regions[i], &regions[j], object, s, &found);
                }
                PairOutcome::Rejected(PairRejection::JawCollision) => {
                    collisions += 1;
                    assert_no_clear_placement_on_a_grid(&regions[i], &regions[j], object, s);
                }
                PairOutcome::Rejected(_) => {}
            }
        }
    }
    (valid_pairs, collisions)
}

#[test]
fn every_valid_pair_of_random_polygons_holds_on_its_intervals_with_the_object_in_the_way() {
    let mut rng = Rng::new(0x6a61_7773);
    let mut searcher = PairSearcher::new();
    let (mut valid_pairs, mut collisions) = (0, 0);
    for _ in 0..300 {
        let poly = random_polygon(&mut rng);
        let fr = rng.uniform(0.5, 4.0);
        let regions = regions_of(&poly, fr);
        let com = crate::closure::test_shapes::centroid(&poly);
        let rho = crate::closure::test_shapes::torque_scale(&poly, com);
        let mut s = settings(rng.uniform(0.1, 1.0), com, rho, fr);
        if rng.below(3) == 0 {
            s.jaw_depth_px = Some(rng.uniform(fr, 4.0 * fr));
        }
        // Half the trials with a neighbour close by (touching or overlapping at times: the
        // verdicts' soundness and completeness do not depend on where it is).
        let neighbour: Vec<Point2> = if rng.below(2) == 0 {
            let other = random_polygon(&mut rng);
            let (c, o) = (
                crate::closure::test_shapes::centroid(&other),
                crate::closure::test_shapes::centroid(&poly),
            );
            let reach = |q: &[Point2], at: Point2| q.iter().fold(0.0, |r: f64, v| r.max(v.distance(at)));
            let angle = rng.uniform(0.0, std::f64::consts::TAU);
            let offset = Vec2::new(angle.cos(), angle.sin())
                * (reach(&poly, o) + reach(&other, c))
                * rng.uniform(0.6, 1.1);
            other.iter().map(|&v| v - c + o + offset).collect()
        } else {
            Vec::new()
        };
        let object = Obstacle::new(&poly).with_neighbours([neighbour.as_slice()]);
        let (valid, collided) = check_every_pair(&mut rng, &mut searcher, &regions, &object, &s);
        valid_pairs += valid;
        collisions += collided;
    }
    eprintln!("{valid_pairs} valid pairs, {collisions} jaw collisions");
    assert!(
        valid_pairs >= 200 && collisions >= 5,
        "{valid_pairs} valid, {collisions} collisions"
    );
}

/// A star of `n` sides about (300, 300), radii alternating `radii`, ccw as displayed.
fn star(n: usize, radii: [f64; 2]) -> Vec<Point2> {
    (0..n)
        .map(|i| {
            let a = -(i as f64) * std::f64::consts::TAU / n as f64;
            p(300.0, 300.0) + Vec2::new(a.cos(), a.sin()) * radii[i % 2]
        })
        .collect()
}

#[test]
fn a_stars_spikes_block_the_jaws_wherever_the_search_says_and_nowhere_else() {
    // The benchmark's star (BENCHMARKS.md, "Parallel jaws"): each spike's faces and those of
    // its neighbours pinch, but the open jaws come down through the notches beside them. Its
    // verdicts lean on every blocked proof (near, across a side, across a spike's two sides).
    let mut rng = Rng::new(0x7374_6172);
    for (n, counts) in [(40, (100, 20)), (80, (160, 320))] {
        let poly = star(n, [200.0, 140.0]);
        let regions = regions_of(&poly, 6.0);
        assert_eq!(regions.len(), n);
        let com = poly.iter().fold(Point2::default(), |c, &v| c + v) / n as f64;
        let rho = poly.iter().fold(0.0, |r: f64, v| r.max(v.distance(com)));
        let s = settings(0.5, com, rho, 6.0);
        let object = Obstacle::new(&poly);
        assert_eq!(
            check_every_pair(&mut rng, &mut PairSearcher::new(), &regions, &object, &s),
            counts,
            "{n} sides: (valid, jaw_collision)"
        );
    }
}

#[test]
fn existence_agrees_with_dense_sampling_of_both_regions() {
    // Sampling finds a pinch wherever the search's exact polygon is non-empty and wide, and none
    // where it is empty (up to the narrowed cone's band).
    let mut rng = Rng::new(0x6578_6973);
    let (mut both, mut neither) = (0, 0);
    for trial in 0..2_000 {
        let (a, b) = (random_region(&mut rng), random_region(&mut rng));
        let mu = rng.uniform(0.05, 1.2);
        let difference = Difference::new(&a, &b);
        let whole = Placements::rectangle(Vec2::default(), Vec2::new(a.length_px, b.length_px));
        let exact = DirectionCone::pinch(a.normal, b.normal, mu.atan() - PAIR_ANGLE_MARGIN_RAD)
            .map(|c| whole.in_cone(&difference, &c.half_planes))
            .is_some_and(|q| !q.vertices().is_empty());
        let steps = 60;
        let sampled = (0..=steps).any(|i| {
            (0..=steps).any(|j| {
                let (ca, cb) = (
                    a.contact(a.length_px * i as f64 / steps as f64),
                    b.contact(b.length_px * j as f64 / steps as f64),
                );
                crate::closure::pair_pinches(&ca, &cb, mu)
            })
        });
        // A grid point that pinches lies in the polygon; the polygon can be too thin to hold one.
        assert!(
            !sampled || exact,
            "trial {trial}: sampled a pinch, exact polygon empty"
        );
        if sampled {
            both += 1;
        } else if !exact {
            neither += 1;
        }
    }
    assert!(both >= 100 && neither >= 100, "{both} {neither}");
}

#[test]
fn verdicts_and_interval_widths_do_not_change_under_rigid_motions() {
    use crate::closure::test_shapes::rotate;
    let mut rng = Rng::new(0x72_6967_6964);
    let u = u_shape();
    let reference: Vec<(PairOutcome, f64)> = {
        let regions = regions_of(&u, 5.0);
        let s = settings(0.3, p(40.0, 60.0), 80.0, 5.0);
        let object = Obstacle::new(&u);
        let mut searcher = PairSearcher::new();
        (0..regions.len())
            .flat_map(|i| (i + 1..regions.len()).map(move |j| (i, j)))
            .map(|(i, j)| {
                let o = searcher.search(&regions[i], &regions[j], &object, &s);
                let width = match o {
                    PairOutcome::Valid(f) => f.min_independent_range_px(),
                    PairOutcome::Rejected(_) => 0.0,
                };
                (o, width)
            })
            .collect()
    };
    assert!(reference.iter().any(|(o, _)| matches!(o, PairOutcome::Valid(_))));
    for _ in 0..50 {
        let angle = rng.uniform(0.0, std::f64::consts::TAU);
        let shift = Vec2::new(rng.uniform(-300.0, 300.0), rng.uniform(-300.0, 300.0));
        let moved: Vec<Point2> = u.iter().map(|&v| rotate(v, angle) + shift).collect();
        let regions = regions_of(&moved, 5.0);
        let s = settings(0.3, rotate(p(40.0, 60.0), angle) + shift, 80.0, 5.0);
        let object = Obstacle::new(&moved);
        let mut searcher = PairSearcher::new();
        let pairs = (0..regions.len()).flat_map(|i| (i + 1..regions.len()).map(move |j| (i, j)));
        for ((i, j), (expected, width)) in pairs.zip(&reference) {
            match (searcher.search(&regions[i], &regions[j], &object, &s), expected) {
                (PairOutcome::Valid(f), PairOutcome::Valid(_)) => {
                    // 1e-6 relative, and 1e-3 px: a box grown about a placement the refinement
                    // found where the clear set is a sliver can end where rounding decides.
                    assert!(
                        (f.min_independent_range_px() - width).abs() < 1e-6 * width.max(1.0) + 1e-3,
                        "{i} {j} at {angle}: {} against {width}",
                        f.min_independent_range_px()
                    );
                }
                (got, expected) => assert_eq!(got, *expected, "regions {i} {j} at {angle} rad"),
            }
        }
    }
}
