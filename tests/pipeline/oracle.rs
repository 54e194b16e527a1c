//! No missed valid grasp: on random drawn polygons, a dense grid of finger placements inside each
//! rejected triplet's three regions finds none with epsilon >= 0.01 (the completeness
//! promise), judged by the exact wrench-hull test alone, independently of the search.

use crate::helpers::{data_dir, draw_polygon, p, plan_png};
use graspd::closure::{Contact, wrench_hull_test};
use graspd::database::SceneObject;
use graspd::decode::DecodeLimits;
use graspd::geometry::Point2;
use graspd::grasps::Grasp;
use graspd::params::PlanParams;
use graspd::pipeline::plan_bytes;
use graspd::search::Rejection;
use proptest::prelude::*;

/// Placements per region on the grid (so GRID^3 per triplet).
const GRID: usize = 13;

/// A star-shaped polygon stretched to `width` x `height` (elongated objects give many triplets
/// whose forces balance but whose torques cannot: the cases where the LP, not a prune, decides).
fn stretched_star(radii: &[f64], width: f64, height: f64, centre: Point2) -> Vec<Point2> {
    let k = radii.len() as f64;
    radii
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let a = i as f64 * std::f64::consts::TAU / k;
            p(centre.x + width * r * a.cos(), centre.y + height * r * a.sin())
        })
        .collect()
}

/// The largest epsilon on a GRID^3 grid of placements over the triplet's regions.
fn best_epsilon_on_grid(db: &SceneObject, friction: f64, g: &Grasp) -> f64 {
    let object = &db;
    let (com, rho, mu) = (object.features.centroid, object.torque_scale_px, friction);
    let regions: Vec<_> = g.regions.iter().map(|&r| &db.regions[r].item).collect();
    let mut best: f64 = 0.0;
    for a in 0..GRID {
        for b in 0..GRID {
            for c in 0..GRID {
                let contacts: Vec<Contact> = [a, b, c]
                    .iter()
                    .zip(&regions)
                    .map(|(&k, r)| Contact {
                        point: r.start + (r.end - r.start) * (k as f64 / (GRID - 1) as f64),
                        inward_normal: r.inward_normal,
                    })
                    .collect();
                best = best.max(wrench_hull_test(&contacts, mu, com, rho).unwrap().epsilon_l1);
            }
        }
    }
    best
}

/// Checks every `no_force_closure` rejection of `db`; returns how many were checked.
fn check_rejections(db: &SceneObject, friction: f64) -> Result<usize, TestCaseError> {
    prop_assert_eq!(
        db.grasps.rejected.len(),
        db.counts.rejected,
        "all rejections listed"
    );
    let mut checked = 0;
    for g in db
        .grasps
        .rejected
        .iter()
        .filter(|g| g.reason() == Some(Rejection::NoForceClosure))
    {
        let best = best_epsilon_on_grid(db, friction, g);
        prop_assert!(
            best < 0.01,
            "triplet {:?} rejected, but the grid finds epsilon {}",
            g.regions,
            best
        );
        checked += 1;
    }
    Ok(checked)
}

#[test]
fn rejected_triplets_of_real_silhouettes_hide_no_placement_with_epsilon_of_a_hundredth() {
    let mut checked = 0;
    for name in ["spoon.png", "wrench.png"] {
        let bytes = std::fs::read(data_dir().join("images").join(name)).unwrap();
        let params = PlanParams::from_pairs([("max_rejected", "1000000")]).unwrap();
        let db = crate::helpers::only_object(
            plan_bytes(&bytes, None, &params, &DecodeLimits::default())
                .unwrap()
                .database,
        );
        checked += check_rejections(&db, params.friction).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    assert!(checked >= 100, "only {checked} LP rejections to check");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    #[test]
    fn no_rejected_triplet_of_a_random_polygon_hides_a_placement_with_epsilon_of_a_hundredth(
        radii in prop::collection::vec(0.35f64..1.0, 6..10),
        mu in 0.05f64..0.6,
        aspect in 0.25f64..1.0,
    ) {
        let image = draw_polygon(240, 240, &stretched_star(&radii, 110.0, 110.0 * aspect, p(120.0, 120.0)));
        let mu_text = format!("{mu}");
        let db = plan_png(&image, &[("friction", &mu_text), ("finger_radius_px", "3"), ("max_rejected", "1000000")]);
        check_rejections(&db, mu)?;
    }
}
