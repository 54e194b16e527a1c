//! The grasp part of the database, through the public entry point: known answers on drawn shapes,
//! the database's own promises (sorting, best, limits, determinism), and friction monotonicity.

use crate::helpers::{data_dir, draw_polygon, only_object, p, plan_png, png_bytes};
use graspd::database::SceneObject;
use graspd::decode::DecodeLimits;
use graspd::params::PlanParams;
use graspd::pipeline::plan_bytes;
use std::collections::BTreeSet;

fn rectangle() -> image::GrayImage {
    draw_polygon(
        200,
        160,
        &[p(50.0, 40.0), p(150.0, 40.0), p(150.0, 120.0), p(50.0, 120.0)],
    )
}

fn plan_file(name: &str, pairs: &[(&str, &str)]) -> SceneObject {
    let bytes = std::fs::read(data_dir().join("images").join(name)).expect("test image");
    let params = PlanParams::from_pairs(pairs.iter().copied()).expect("valid parameters");
    only_object(
        plan_bytes(&bytes, None, &params, &DecodeLimits::default())
            .expect("plans")
            .database,
    )
}

#[test]
fn every_triplet_of_a_rectangle_closes_and_each_grasp_carries_its_cones() {
    let db = plan_png(&rectangle(), &[]);
    assert_eq!(db.counts.triplets, 4);
    assert_eq!(
        (db.counts.valid, db.counts.rejected),
        (4, 0),
        "{:?}",
        db.counts.rejected_by_reason
    );
    let mu: f64 = 0.5;
    for g in &db.grasps.valid {
        assert!(g.is_valid() && g.reason().is_none() && g.focus().is_some());
        let q = g.quality().expect("valid grasps have a quality");
        assert!(q.epsilon_l1 > 0.0 && q.score == q.epsilon_l1);
        assert!(q.min_friction.is_some_and(|m| m <= mu));
        let cone_length = db.features.major_axis_px / 5.0;
        for (finger, c) in g.contacts.iter().enumerate() {
            assert!((c.cone.half_angle_rad - mu.atan()).abs() < 1e-12);
            assert_eq!(c.cone.apex, c.point);
            for edge in [c.cone.left, c.cone.right] {
                assert!((edge.distance(c.point) - cone_length).abs() < 1e-9);
                // Each edge leans atan(mu) off the inward normal (tolerance 1e-9 rad).
                let angle = ((edge - c.point).dot(c.inward_normal) / cone_length)
                    .clamp(-1.0, 1.0)
                    .acos();
                assert!((angle - mu.atan()).abs() < 1e-9);
            }
            let [lo, hi] = g
                .independent_range_px(finger)
                .expect("valid contacts have a range");
            assert!(lo <= c.beta_px && c.beta_px <= hi);
        }
    }
}

#[test]
fn valid_is_sorted_by_score_and_best_is_its_head() {
    let db = plan_file("spoon.png", &[("best", "7")]);
    let scores: Vec<f64> = db
        .grasps
        .valid
        .iter()
        .map(|g| g.quality().unwrap().score)
        .collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "sorted descending");
    assert_eq!(db.grasps.best.len(), 7);
    assert_eq!(db.grasps.best[..], db.grasps.valid[..7]);
    assert_eq!(db.counts.valid + db.counts.rejected, db.counts.triplets);
    assert_eq!(
        db.counts.rejected_by_reason.values().sum::<usize>(),
        db.counts.rejected
    );
    let ids: BTreeSet<usize> = db
        .grasps
        .valid
        .iter()
        .chain(&db.grasps.rejected)
        .map(|g| g.id)
        .collect();
    assert_eq!(
        ids.len(),
        db.grasps.valid.len() + db.grasps.rejected.len(),
        "ids are unique"
    );

    let robust = plan_file("spoon.png", &[("rank_by", "robustness")]);
    let ranges: Vec<f64> = robust
        .grasps
        .valid
        .iter()
        .map(|g| g.quality().unwrap().min_independent_range_px)
        .collect();
    assert!(
        ranges.windows(2).all(|w| w[0] >= w[1]),
        "sorted by the narrowest range"
    );
}

#[test]
fn rejected_triplets_are_listed_up_to_max_rejected_and_always_counted() {
    let all = plan_file("spoon.png", &[]);
    let none = plan_file("spoon.png", &[("max_rejected", "0")]);
    assert!(all.counts.rejected > 0);
    assert!(none.grasps.rejected.is_empty() && none.counts.rejected_listed == 0);
    assert_eq!(none.counts.rejected, all.counts.rejected);
    for g in &all.grasps.rejected {
        assert!(!g.is_valid() && g.reason().is_some() && g.quality().is_none() && g.focus().is_none());
        // Contacts of rejected triplets sit at their regions' midpoints.
        for c in g.contacts.iter() {
            let length = all.regions[c.region].item.length_px;
            assert!((c.beta_px - 0.5 * length).abs() < 1e-9);
        }
    }
}

#[test]
fn valid_grasps_are_listed_up_to_max_valid_best_first_and_always_counted() {
    let all = plan_file("spoon.png", &[]);
    assert!(all.counts.valid > 3, "the spoon has more than three valid grasps");
    assert_eq!(all.counts.valid_listed, all.counts.valid);
    assert_eq!(all.grasps.valid.len(), all.counts.valid);
    for (listed, name) in [(3, "three"), (0, "none")] {
        let some = plan_file("spoon.png", &[("max_valid", &listed.to_string())]);
        assert_eq!(
            some.counts.valid, all.counts.valid,
            "{name}: every valid grasp still counted"
        );
        assert_eq!(some.counts.valid_listed, listed, "{name}");
        // The listed ones are the first of the full list (same order, same grasps), and best is whole.
        assert_eq!(some.grasps.valid[..], all.grasps.valid[..listed], "{name}");
        assert_eq!(some.grasps.best, all.grasps.best, "{name}");
    }
}

#[test]
fn the_triplet_guard_keeps_the_longest_regions_and_warns() {
    let bytes = std::fs::read(data_dir().join("images/wrench.png")).expect("test image");
    let params = PlanParams::from_pairs([("max_triplets", "1000")]).expect("valid parameters");
    let scene = plan_bytes(&bytes, None, &params, &DecodeLimits::default())
        .expect("plans")
        .database;
    let warnings = scene.warnings.clone();
    let db = only_object(scene);
    assert!(db.counts.triplets <= 1000 && db.counts.triplets > 0);
    assert!(
        warnings
            .iter()
            .any(|w| w.code == "max_triplets_reached" && w.object == Some(db.id)),
        "{warnings:?}"
    );
    let used: BTreeSet<usize> = db
        .grasps
        .valid
        .iter()
        .chain(&db.grasps.rejected)
        .flat_map(|g| g.regions.iter().copied())
        .collect();
    let shortest_used = used
        .iter()
        .map(|&r| db.regions[r].item.length_px)
        .fold(f64::INFINITY, f64::min);
    let longest_unused = (0..db.regions.len())
        .filter(|r| !used.contains(r))
        .map(|r| db.regions[r].item.length_px)
        .fold(0.0, f64::max);
    assert!(
        longest_unused <= shortest_used,
        "unused {longest_unused} vs used {shortest_used}"
    );
}

#[test]
fn more_friction_never_loses_a_valid_triplet() {
    let image = png_bytes(&draw_polygon(
        220,
        200,
        &[
            p(30.0, 40.0),
            p(120.0, 20.0),
            p(190.0, 70.0),
            p(170.0, 170.0),
            p(90.0, 150.0),
            p(40.0, 180.0),
        ],
    ));
    let valid_at = |mu: &str| -> BTreeSet<Vec<usize>> {
        let params = PlanParams::from_pairs([("friction", mu)]).unwrap();
        let db = plan_bytes(&image, None, &params, &DecodeLimits::default())
            .unwrap()
            .database;
        only_object(db)
            .grasps
            .valid
            .iter()
            .map(|g| g.regions.clone())
            .collect()
    };
    let (low, high) = (valid_at("0.15"), valid_at("0.6"));
    assert!(
        !low.is_empty() && low.len() < high.len(),
        "{} vs {}",
        low.len(),
        high.len()
    );
    assert!(low.is_subset(&high));
}

#[test]
fn the_database_does_not_depend_on_the_thread_count() {
    let bytes = std::fs::read(data_dir().join("images/wrench.png")).unwrap();
    let plan_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut db = pool.install(|| {
            plan_bytes(&bytes, None, &PlanParams::default(), &DecodeLimits::default())
                .unwrap()
                .database
        });
        db.timings_ms = Default::default();
        serde_json::to_string(&db).unwrap()
    };
    assert_eq!(plan_with(1), plan_with(3));
}
