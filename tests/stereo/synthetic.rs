//! The synthetic scene of `scene.rs` planned in 3-D: depth, plane, contacts against the truth.

use crate::scene::{CAL, Scene};
use graspd::cancel::Cancel;
use graspd::params::PlanParams;
use graspd::pipeline::plan_stereo_gray;
use graspd::stereo::StereoParams;
use image::{GrayImage, Luma};

#[test]
fn a_tilted_textured_rectangle_is_lifted_to_its_true_plane_depth_and_contacts() {
    let scene = Scene::new();
    let (left, right) = (scene.render(0.0), scene.render(CAL.baseline_m));
    let mut stereo = StereoParams::default();
    stereo.disparity.num_disparities = 96;
    let params = PlanParams::default();
    let (db, map) = plan_stereo_gray(&left, &right, &CAL, &params, &stereo, &Cancel::default())
        .unwrap()
        .expect("not cancelled");
    let info = &db.stereo;
    assert!(map.valid_count() > 0);
    // The service writes this database with the fast writer: serde_json's bytes, stereo fields included.
    let fast = graspd::database::database_json(&db.database, &[("stereo", &db.stereo)]).unwrap();
    assert!(
        fast == serde_json::to_vec(&db).unwrap(),
        "fast writer differs from serde_json"
    );
    let plane = info.plane.expect("plane fitted");
    let angle_deg = plane
        .normal
        .dot(&scene.normal)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    println!(
        "coverage {:.1} %, plane normal off by {angle_deg:.3} deg, rms {:.2} mm, depth {:?} m",
        100.0 * info.coverage,
        plane.rms_m * 1e3,
        info.depth_m
    );
    assert!(angle_deg < 2.0, "normal {angle_deg} deg off (tolerance 2 deg)");
    assert_eq!(db.database.objects.len(), 1, "stereo plans one object");
    let object = &db.database.objects[0];
    let centroid = object.features.centroid;
    let true_depth = scene.true_point(centroid.x, centroid.y).z;
    let depth = info.depth_m.unwrap();
    assert!(
        (depth - true_depth).abs() < 0.01 * true_depth,
        "depth {depth} vs {true_depth} (tolerance 1 %)"
    );
    assert!(!object.grasps.best.is_empty(), "the rectangle has grasps");
    assert_eq!(db.database.best.len(), object.grasps.best.len());
    let scene_best = db.database.best.iter().map(|b| &b.grasp);
    for g in object.grasps.best.iter().chain(scene_best) {
        let approach = g.approach.unwrap();
        assert!(
            approach.dot(&scene.normal) < -0.99,
            "approach points into the surface"
        );
        for c in g.contacts.iter() {
            let truth = scene.true_point(c.point.x, c.point.y);
            let err_m = (c.point_m.unwrap() - truth).norm();
            assert!(
                err_m < 0.002,
                "contact {:?}: {err_m} m off (tolerance 2 mm)",
                c.point
            );
            let n = c.normal.unwrap();
            assert!(
                n.dot(&plane.normal).abs() < 1e-9,
                "lifted normal lies in the plane (tolerance 1e-9)"
            );
        }
    }
    let json = serde_json::to_value(&db).unwrap();
    assert!(json["stereo"]["plane"]["normal"].is_array());
    assert!(json["objects"][0]["grasps"]["best"][0]["contacts"][0]["point_m"].is_array());
    assert!(json["best"][0]["contacts"][0]["point_m"].is_array());
}

#[test]
fn a_metric_finger_radius_is_planned_in_pixels_at_the_object_depth() {
    let scene = Scene::new();
    let (left, right) = (scene.render(0.0), scene.render(CAL.baseline_m));
    let mut stereo = StereoParams::default();
    stereo.disparity.num_disparities = 96;
    stereo.finger_radius_m = Some(0.005);
    let (db, _) = plan_stereo_gray(
        &left,
        &right,
        &CAL,
        &PlanParams::default(),
        &stereo,
        &Cancel::default(),
    )
    .unwrap()
    .unwrap();
    let mpp = db.stereo.metres_per_px.unwrap();
    assert!((db.stereo.finger_radius_px - 0.005 / mpp).abs() < 1e-9);
    // The request's radius is echoed; each object carries the one it was planned with.
    assert_eq!(
        db.database.params.finger_radius_px,
        PlanParams::default().finger_radius_px
    );
    let scene = db.database.scene.as_ref().expect("a scene part");
    assert_eq!(scene.objects[0].finger_radius_px, db.stereo.finger_radius_px);
    assert_ne!(
        scene.objects[0].finger_radius_px,
        PlanParams::default().finger_radius_px
    );
}

#[test]
fn a_pair_without_depth_plans_nothing_and_says_so() {
    let mut left = GrayImage::new(120, 80);
    for y in 20..60 {
        for x in 30..90 {
            left.put_pixel(x, y, Luma([200]));
        }
    }
    let mut stereo = StereoParams::default();
    stereo.disparity.num_disparities = 16;
    let (db, _) = plan_stereo_gray(
        &left,
        &left.clone(),
        &CAL,
        &PlanParams::default(),
        &stereo,
        &Cancel::default(),
    )
    .unwrap()
    .unwrap();
    // Identical images: every disparity is 0, at infinity for doffs = 0, so no pixel has a depth
    // and nothing stands on a surface.
    assert!(db.stereo.plane.is_none());
    assert!(
        db.database.warnings.iter().any(|w| w.code == "no_depth"),
        "{:?}",
        db.database.warnings
    );
    assert!(db.database.objects.is_empty() && db.database.best.is_empty());
    let scene = db.database.scene.as_ref().expect("a scene part");
    assert!(scene.support_plane.is_none() && scene.objects.is_empty());
}
