//! Two-finger plans (`fingers=2`) through the public entry point: known answers on drawn shapes
//! (a rectangle's opposite sides, a U-shape's inner faces) and, on every test silhouette, each
//! valid pair checked by a second method: the exact wrench-hull test at its contacts and the pinch
//! test at placements spread over its certified intervals (corners included).

use crate::helpers::{data_dir, draw_polygon, only_object, p, plan_png};
use graspd::closure::{Contact, pair_pinches, wrench_hull_test};
use graspd::database::SceneObject;
use graspd::decode::DecodeLimits;
use graspd::grasps::Grasp;
use graspd::params::PlanParams;
use graspd::pipeline::plan_bytes;
use graspd::search::Rejection;

const TWO: [(&str, &str); 2] = [("fingers", "2"), ("max_rejected", "100000")];

fn contacts(g: &Grasp) -> Vec<Contact> {
    g.contacts
        .iter()
        .map(|c| Contact {
            point: c.point,
            inward_normal: c.inward_normal,
        })
        .collect()
}

/// The contact `finger` of `g` moved to `beta_px` along its region.
fn moved(object: &SceneObject, g: &Grasp, finger: usize, beta_px: f64) -> Contact {
    let region = &object.regions[g.regions[finger]].item;
    let t = (region.end - region.start) / region.length_px;
    Contact {
        point: region.start + t * beta_px,
        inward_normal: region.inward_normal,
    }
}

#[test]
fn a_rectangle_is_pinched_across_its_opposite_sides_and_not_across_neighbouring_ones() {
    let image = draw_polygon(
        200,
        160,
        &[p(50.0, 40.0), p(150.0, 40.0), p(150.0, 120.0), p(50.0, 120.0)],
    );
    let object = plan_png(&image, &TWO);
    assert_eq!(object.regions.len(), 4);
    assert_eq!((object.counts.pairs, object.counts.triplets), (6, 0));
    assert_eq!((object.counts.valid, object.counts.rejected), (2, 4));
    // Neighbouring sides are 90 degrees apart, beyond 2 atan(0.5) = 53 degrees.
    assert_eq!(
        object.counts.rejected_by_reason.get(&Rejection::NotAntipodal),
        Some(&4)
    );
    for g in &object.grasps.valid {
        let [a, b] = g.contacts.as_slice() else {
            panic!("two contacts")
        };
        assert!(
            a.inward_normal.dot(b.inward_normal) < -1.0 + 1e-9,
            "opposite sides"
        );
        // Straight across: the contact line along both normals (tolerance 1e-6 px).
        let d = b.point - a.point;
        assert!(
            d.cross(a.inward_normal).abs() < 1e-6 * d.norm(),
            "{:?} {:?}",
            a.point,
            b.point
        );
        assert_eq!(g.focus(), Some((a.point + b.point) * 0.5));
        let q = g.quality().expect("quality");
        assert!(q.min_friction.expect("min friction") < 1e-9);
        assert!(q.min_independent_range_px > 0.0);
    }
}

#[test]
fn a_stroke_narrower_than_the_rectangle_rejects_its_pinches_as_opening_exceeded() {
    let image = draw_polygon(
        200,
        160,
        &[p(50.0, 40.0), p(150.0, 40.0), p(150.0, 120.0), p(50.0, 120.0)],
    );
    // 80 px across the long sides, 100 px across the short ones.
    let plan = |stroke: &str| plan_png(&image, &[TWO[0], TWO[1], ("max_opening_px", stroke)]);
    let narrow = plan("79");
    assert_eq!(narrow.counts.valid, 0);
    assert_eq!(
        narrow.counts.rejected_by_reason.get(&Rejection::OpeningExceeded),
        Some(&2)
    );
    let between = plan("90");
    assert_eq!(
        between.counts.valid, 1,
        "only the 80 px pinch fits a 90 px stroke"
    );
    let g = &between.grasps.valid[0];
    assert!((g.contacts[0].point.distance(g.contacts[1].point) - 80.0).abs() < 1.0);
    assert_eq!(
        between.counts.rejected_by_reason.get(&Rejection::OpeningExceeded),
        Some(&1)
    );
}

#[test]
fn a_bar_thinner_than_two_finger_radii_has_its_faces_too_close_for_the_pads() {
    // 10 px thick, fr = 6 px: the pads need 12 px between the contacts.
    let image = draw_polygon(
        200,
        60,
        &[p(20.0, 25.0), p(180.0, 25.0), p(180.0, 35.0), p(20.0, 35.0)],
    );
    let bar = plan_png(&image, &TWO);
    assert_eq!(
        (bar.regions.len(), bar.counts.pairs),
        (2, 1),
        "the long faces only"
    );
    assert_eq!(bar.counts.valid, 0);
    assert_eq!(
        bar.counts.rejected_by_reason.get(&Rejection::FingersTooClose),
        Some(&1)
    );
    let thin = plan_png(&image, &[TWO[0], TWO[1], ("finger_radius_px", "4")]);
    // 8 px pads fit across the 10 px, and the 10 px ends become regions pinched along the bar.
    assert_eq!((thin.regions.len(), thin.counts.valid), (4, 2));
    assert!(
        !thin
            .counts
            .rejected_by_reason
            .contains_key(&Rejection::FingersTooClose)
    );
}

#[test]
fn a_pad_wider_than_a_notch_cannot_reach_the_notch_s_bottom() {
    // A plate with a notch 20 px high and 30 px deep in its right side.
    let image = draw_polygon(
        200,
        160,
        &[
            p(40.0, 30.0),
            p(160.0, 30.0),
            p(160.0, 70.0),
            p(130.0, 70.0),
            p(130.0, 90.0),
            p(160.0, 90.0),
            p(160.0, 130.0),
            p(40.0, 130.0),
        ],
    );
    let pair_of = |object: &SceneObject| {
        let face = |x: f64, nx: f64| {
            object
                .regions
                .iter()
                .find(|r| (r.item.start.x - x).abs() < 1.5 && r.item.inward_normal.x * nx > 0.99)
                .map(|r| r.id)
                .unwrap_or_else(|| panic!("a region on x = {x}"))
        };
        let (left, notch) = (face(40.0, 1.0), face(130.0, -1.0));
        vec![left.min(notch), left.max(notch)]
    };
    // The 12 px tip passes the notch's 20 px mouth: the left side pinches against its bottom.
    let tip = plan_png(&image, &TWO);
    let pair = pair_of(&tip);
    assert!(
        tip.grasps.valid.iter().any(|g| g.regions == pair),
        "the notch's bottom is reached"
    );
    // A pad reaching 12 px each side of its contact (24 px) meets the notch's walls.
    let pad = plan_png(&image, &[TWO[0], TWO[1], ("jaw_depth_px", "12")]);
    let rejected = pad.grasps.rejected.iter().find(|g| g.regions == pair_of(&pad));
    assert_eq!(rejected.and_then(Grasp::reason), Some(Rejection::JawCollision));
    // The outer sides stay reachable.
    assert!(pad.counts.valid > 0);
}

#[test]
fn the_inner_faces_of_a_u_shape_close_only_by_spreading_and_are_rejected_as_jaw_collision() {
    // A U open upwards: arms 40 px thick, a slot 40 px wide and 70 px deep.
    let image = draw_polygon(
        200,
        160,
        &[
            p(40.0, 30.0),
            p(80.0, 30.0),
            p(80.0, 100.0),
            p(120.0, 100.0),
            p(120.0, 30.0),
            p(160.0, 30.0),
            p(160.0, 130.0),
            p(40.0, 130.0),
        ],
    );
    let object = plan_png(&image, &TWO);
    // The slot's two faces: inward normals pointing away from each other along x.
    let face = |x: f64, nx: f64| {
        object
            .regions
            .iter()
            .find(|r| {
                let r = &r.item;
                (r.start.x - x).abs() < 1.5 && (r.end.x - x).abs() < 1.5 && r.inward_normal.x * nx > 0.99
            })
            .map(|r| r.id)
            .unwrap_or_else(|| panic!("a region on x = {x}"))
    };
    let (left, right) = (face(80.0, -1.0), face(120.0, 1.0));
    let pair = [left.min(right), left.max(right)];
    let rejected = object
        .grasps
        .rejected
        .iter()
        .find(|g| g.regions == pair)
        .expect("the slot's faces are rejected");
    assert_eq!(rejected.reason(), Some(Rejection::JawCollision));
    assert!(object.grasps.valid.iter().all(|g| g.regions != pair));
    // The hull test agrees that the two faces close, by spreading: the jaws, not the friction,
    // rule them out.
    let spread = [
        Contact {
            point: p(80.0, 60.0),
            inward_normal: p(-1.0, 0.0),
        },
        Contact {
            point: p(120.0, 60.0),
            inward_normal: p(1.0, 0.0),
        },
    ];
    let com = object.features.centroid;
    assert!(
        wrench_hull_test(&spread, 0.5, com, object.torque_scale_px)
            .unwrap()
            .force_closure
    );
    // The outer sides pinch across the whole U from outside.
    assert!(object.counts.valid > 0);
}

/// Placements in a pair's box of intervals, as fractions of each interval: a 25-point Latin
/// square (every 25th of each interval used once, the second finger's in a shuffled order), the
/// corners and the centre.
fn box_fractions() -> Vec<[f64; 2]> {
    let mut fractions: Vec<[f64; 2]> = (0..25)
        .map(|k| [(k as f64 + 0.5) / 25.0, ((7 * k) % 25) as f64 / 25.0 + 0.02])
        .collect();
    fractions.extend([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0], [0.5, 0.5]]);
    fractions
}

/// Every valid pair of every test silhouette: the hull test closes its contacts with the epsilon
/// it reports (tolerance 1e-9), and 30 placements spread over its intervals all pinch.
#[test]
fn every_valid_pair_of_the_test_silhouettes_closes_at_its_contacts_and_across_its_intervals() {
    let fractions = box_fractions();
    let mut checked = 0;
    let mut names: Vec<_> = std::fs::read_dir(data_dir().join("images"))
        .expect("tests/data/images")
        .map(|e| e.expect("entry").path())
        .collect();
    names.sort();
    for path in names {
        let bytes = std::fs::read(&path).expect("test image");
        let params = PlanParams::from_pairs(TWO).expect("valid");
        let db = plan_bytes(&bytes, None, &params, &DecodeLimits::default())
            .expect("plans")
            .database;
        let mu = params.friction;
        for object in &db.objects {
            let (com, rho) = (object.features.centroid, object.torque_scale_px);
            for g in &object.grasps.valid {
                let at = contacts(g);
                let hull = wrench_hull_test(&at, mu, com, rho).expect("hull test");
                let epsilon = g.quality().expect("quality").epsilon_l1;
                assert!(hull.force_closure, "{}: pair {:?}", path.display(), g.regions);
                assert!(
                    (hull.epsilon_l1 - epsilon).abs() < 1e-9,
                    "{} vs {epsilon}",
                    hull.epsilon_l1
                );
                assert!(pair_pinches(&at[0], &at[1], mu));
                for f in &fractions {
                    let placed: Vec<Contact> = (0..2)
                        .map(|finger| {
                            let [lo, hi] = g.independent_range_px(finger).expect("a range");
                            moved(object, g, finger, lo + (hi - lo) * f[finger])
                        })
                        .collect();
                    assert!(
                        pair_pinches(&placed[0], &placed[1], mu),
                        "{}: pair {:?} opens inside its intervals",
                        path.display(),
                        g.regions
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(
        checked >= 20,
        "only {checked} valid pairs across the test silhouettes"
    );
    println!("{checked} valid pairs checked at their contacts and 30 placements each");
}

#[test]
fn three_fingers_stay_the_default_and_the_plan_of_a_hammer_with_two_is_deterministic() {
    let bytes = std::fs::read(data_dir().join("images").join("hammer.png")).expect("test image");
    let plan = |pairs: &[(&str, &str)]| {
        let params = PlanParams::from_pairs(pairs.iter().copied()).expect("valid");
        only_object(
            plan_bytes(&bytes, None, &params, &DecodeLimits::default())
                .expect("plans")
                .database,
        )
    };
    let three = plan(&[]);
    assert!(three.counts.triplets > 0 && three.counts.pairs == 0);
    assert!(three.grasps.valid.iter().all(|g| g.contacts.len() == 3));
    let two = plan(&TWO);
    assert_eq!(two, plan(&TWO));
    assert!(two.counts.pairs > 0 && two.counts.triplets == 0);
    assert!(
        two.grasps
            .valid
            .iter()
            .chain(&two.grasps.rejected)
            .all(|g| g.contacts.len() == 2)
    );
}
