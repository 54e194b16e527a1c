//! The 3-D lift of RGB-D plans against the truth of our rendered scenes: the support plane against
//! the table's, the approach along the table's normal, and the 3-D contacts of every object that
//! matches a part on that part's surface.

use crate::helpers::data_dir;
use crate::scene_eval::{Labels, match_objects, ours_of, plan_rgbd_bytes};
use crate::test_rgbd_scenes::render;
use graspd::geometry::Vec3;
use graspd::geometry::camera::Pinhole;
use graspd::params::PlanParams;

/// Farthest a 3-D contact may lie from its part's surface, m.
const CONTACT_TOLERANCE_M: f64 = 0.003;

/// Smallest IoU with its part of an object whose contacts are measured: below it the object is
/// a piece of a part (a box's side cut from its top) or several, and its outline is not the
/// part's, which the scene-accuracy test counts.
const SEGMENTED_IOU: f64 = 0.8;

/// The renderer's camera.
fn render_camera() -> Pinhole {
    Pinhole {
        fx: render::FX,
        fy: render::FY,
        cx: render::CX,
        cy: render::CY,
    }
}

fn plan(name: &str, params: &PlanParams) -> graspd::database::GraspDatabase {
    let dir = data_dir().join("rgbd_scenes").join(name);
    let read = |file: &str| std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{name}/{file}: {e}"));
    let camera: serde_json::Value = serde_json::from_slice(&read("camera.json")).expect("camera JSON");
    let camera = Pinhole::from_json(&camera).expect("camera");
    plan_rgbd_bytes(name, &read("rgb.png"), &read("depth.png"), camera, params)
}

#[test]
fn on_our_rendered_rgbd_scenes_the_3d_contacts_lie_on_their_parts_within_3_mm() {
    let params = PlanParams {
        max_valid: Some(0),
        best: 5,
        ..PlanParams::default()
    };
    let mut failures = Vec::new();
    for scene in render::scenes() {
        let db = plan(scene.name, &params);
        let geometry = db.scene.as_ref().expect("an RGB-D plan has a scene part");
        let support = geometry.support_plane.expect("the table is fitted");
        let (table_n, table_c) = render::table_plane(&scene);
        let table_n = Vec3::from(table_n);
        let tilt_deg = support.normal.dot(&table_n).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(
            tilt_deg < 1.0,
            "{}: support plane {tilt_deg} deg off (tolerance 1 deg)",
            scene.name
        );
        assert!(
            (support.offset_m - table_c).abs() < 0.003,
            "{}: support offset {} vs {table_c} m (tolerance 3 mm)",
            scene.name,
            support.offset_m
        );
        assert_eq!(geometry.objects.len(), db.objects.len(), "{}", scene.name);
        let labels = Labels::read(&data_dir().join("rgbd_scenes").join(scene.name).join("labels.png"));
        let matches = match_objects(&ours_of(&db).objects, &labels);
        let mut distances = Vec::new();
        for m in matches.iter().filter(|m| m.iou >= SEGMENTED_IOU) {
            let object = &db.objects[m.object];
            for g in &object.grasps.best {
                let approach = g.approach.expect("an approach");
                assert!(
                    approach.dot(&table_n) < -0.95,
                    "{}: the approach {approach:?} does not point into the table (tolerance 18 deg)",
                    scene.name
                );
                for c in g.contacts.iter() {
                    let p = c.point_m.expect("a 3-D contact");
                    distances.push(render::part_distance_m(&scene, m.label as u8, [p.x, p.y, p.z]));
                    let n = c.normal.expect("a 3-D normal");
                    assert!((n.norm() - 1.0).abs() < 1e-9, "unit normal (tolerance 1e-9)");
                    assert!(
                        n.dot(&approach).abs() < 1e-9,
                        "the normal is across the approach (tolerance 1e-9)"
                    );
                }
            }
        }
        // The scene's best are its objects' best, lifted the same way.
        for b in &db.best {
            let own = db.object(b.object).expect("the object of a best grasp");
            assert!(
                own.grasps.best.contains(&b.grasp),
                "{}: scene best lifted as its object's",
                scene.name
            );
        }
        assert!(
            !distances.is_empty(),
            "{}: grasps were planned on matched objects",
            scene.name
        );
        distances.sort_by(f64::total_cmp);
        let (median, max) = (distances[distances.len() / 2], distances[distances.len() - 1]);
        println!(
            "{}: {} of {} objects segmented (IoU >= {SEGMENTED_IOU}), {} contacts on them: distance to \
             their part median {:.2} mm, max {:.2} mm",
            scene.name,
            matches.iter().filter(|m| m.iou >= SEGMENTED_IOU).count(),
            db.objects.len(),
            distances.len(),
            median * 1e3,
            max * 1e3
        );
        if max > CONTACT_TOLERANCE_M {
            failures.push(format!("{}: {:.2} mm", scene.name, max * 1e3));
        }
    }
    assert!(
        failures.is_empty(),
        "3-D contacts off their parts (tolerance 3 mm): {failures:?}"
    );
}

/// The cost benchmark's frame (`cargo bench --bench rgbd_speed`) is what it claims: ten parts, each
/// found and lifted.
#[test]
fn the_rgbd_cost_benchmarks_ten_parts_are_each_found() {
    let scene = render::ten_objects();
    let frame = render::render(&scene);
    let (color, depth) = (frame.color_png(), frame.depth_png());
    let camera = render_camera();
    let params = PlanParams {
        max_valid: Some(0),
        best: 3,
        ..PlanParams::default()
    };
    let db = plan_rgbd_bytes(scene.name, &color, &depth, camera, &params);
    let labels = Labels::from_gray(&frame.labels);
    let matches = match_objects(&ours_of(&db).objects, &labels);
    assert_eq!(labels.instances(), 10);
    assert_eq!(matches.len(), 10, "{} objects planned", db.objects.len());
    assert_eq!(db.objects.len(), 10);
    assert_eq!(db.best.len(), 3);
    assert!(
        db.best
            .iter()
            .all(|b| b.grasp.contacts.iter().all(|c| c.point_m.is_some()))
    );
}

/// `at` on a box standing on a shelf: the shelf's top is the support, the box alone is planned and
/// lifted on it, its height over the shelf and its 3-D contacts on its surface within 3 mm.
#[test]
fn a_box_on_a_shelf_is_lifted_on_the_shelf_s_top_when_at_names_it() {
    let scene = render::shelf();
    let frame = render::render(&scene);
    let labels = Labels::from_gray(&frame.labels);
    let on_box: Vec<u32> = (0..frame.labels.len() as u32)
        .filter(|&i| frame.labels.as_raw()[i as usize] == 1)
        .collect();
    let mean = |f: &dyn Fn(u32) -> u32| on_box.iter().map(|&i| f(i)).sum::<u32>() / on_box.len() as u32;
    let at = graspd::params::Pixel {
        x: mean(&|i| i % render::WIDTH_PX),
        y: mean(&|i| i / render::WIDTH_PX),
    };
    let params = PlanParams {
        max_valid: Some(0),
        best: 5,
        at: Some(at),
        ..PlanParams::default()
    };
    let camera = render_camera();
    let db = plan_rgbd_bytes(
        scene.name,
        &frame.color_png(),
        &frame.depth_png(),
        camera,
        &params,
    );
    let geometry = db.scene.as_ref().expect("a scene part");
    let support = geometry.support_plane.expect("a support plane");
    let (table_n, table_c) = render::table_plane(&scene);
    let table_n = Vec3::from(table_n);
    assert!(
        support.normal.dot(&table_n) > 1f64.to_radians().cos(),
        "{support:?}"
    );
    assert!(
        (support.offset_m - (table_c + 0.12)).abs() < 0.003,
        "support offset {} m, the shelf's top {} m (tolerance 3 mm)",
        support.offset_m,
        table_c + 0.12
    );
    let matches = match_objects(&ours_of(&db).objects, &labels);
    assert_eq!(db.objects.len(), 1, "{:?}", db.warnings);
    assert!(
        matches.len() == 1 && matches[0].label == 1 && matches[0].iou >= SEGMENTED_IOU,
        "{matches:?}"
    );
    let height_m = geometry.objects[0].height_m.expect("a height");
    assert!(
        (height_m - 0.05).abs() < 0.003,
        "{height_m} m over the shelf (tolerance 3 mm)"
    );
    let grasps = &db.objects[0].grasps.best;
    assert!(!grasps.is_empty(), "the box has grasps");
    for g in grasps {
        assert!(g.approach.expect("an approach").dot(&table_n) < -0.95);
        for c in g.contacts.iter() {
            let p = c.point_m.expect("a 3-D contact");
            let d = render::part_distance_m(&scene, 1, [p.x, p.y, p.z]);
            assert!(d < CONTACT_TOLERANCE_M, "a contact {:.2} mm off the box", d * 1e3);
        }
    }
}

/// Two fingers on the rendered table with a metric stroke: every best pair of a segmented part
/// has both contacts on that part's surface within 3 mm, its jaw pose from those contacts, an
/// opening within the stroke in 3-D, and its contact line inside both lifted friction cones
/// (the planner's 3-D check, README "Two fingers", recomputed here from the answer's numbers).
#[test]
fn two_finger_grasps_on_the_rendered_table_lift_to_jaw_poses_on_their_parts() {
    let scene = render::scenes().into_iter().next().expect("the table scene");
    let frame = render::render(&scene);
    let camera = render_camera();
    let params = PlanParams {
        max_valid: None,
        best: 5,
        fingers: 2,
        ..PlanParams::default()
    };
    let max_opening_m = 0.12;
    let parts = graspd::pipeline::RgbdBytes {
        color: &frame.color_png(),
        depth: &frame.depth_png(),
        depth_scale_m: 0.001,
        camera,
        settings: graspd::scene::depth::DepthSettings::default(),
        finger_radius_m: None,
        max_opening_m: Some(max_opening_m),
        background: None,
    };
    let db = graspd::pipeline::plan_rgbd_cancellable(
        parts,
        &params,
        &graspd::decode::DecodeLimits::default(),
        &graspd::cancel::Cancel::default(),
    )
    .expect("plans")
    .expect("not cancelled")
    .database;
    let labels = Labels::from_gray(&frame.labels);
    let matches = match_objects(&ours_of(&db).objects, &labels);
    let mut pairs = 0;
    for m in matches.iter().filter(|m| m.iou >= SEGMENTED_IOU) {
        for g in &db.objects[m.object].grasps.best {
            let [a, b] = g.contacts.as_slice() else {
                panic!("two contacts")
            };
            let (pa, pb) = (a.point_m.expect("3-D"), b.point_m.expect("3-D"));
            for p in [pa, pb] {
                let d = render::part_distance_m(&scene, m.label as u8, [p.x, p.y, p.z]);
                assert!(
                    d < CONTACT_TOLERANCE_M,
                    "a jaw contact {:.2} mm off its part {} ({:?} / {:?}): {:?}",
                    d * 1e3,
                    m.label,
                    a.point,
                    b.point,
                    db.objects[m.object].counts.rejected_by_reason
                );
            }
            let jaws = g.jaws.expect("a jaw pose");
            assert!((jaws.opening_m - (pb - pa).norm()).abs() < 1e-12);
            // Float tolerance only: the stroke is checked on these very points.
            assert!(
                jaws.opening_m <= max_opening_m + 1e-12,
                "{} m against {max_opening_m} m",
                jaws.opening_m
            );
            assert_inside_both_cones(g, params.friction);
            assert!(
                (jaws.center_m - graspd::geometry::Point3::from((pa.coords + pb.coords) * 0.5)).norm()
                    < 1e-12
            );
            assert!((jaws.closing_axis.norm() - 1.0).abs() < 1e-12);
            pairs += 1;
        }
    }
    assert!(pairs >= 5, "only {pairs} best pairs on segmented parts");
    // Every listed pair of every object, segmented or not, holds in 3-D as planned.
    let mut checked = 0;
    for g in db
        .objects
        .iter()
        .flat_map(|o| o.grasps.valid.iter().chain(&o.grasps.best))
    {
        let jaws = g.jaws.expect("a jaw pose");
        assert!(jaws.opening_m <= max_opening_m + 1e-12);
        assert_inside_both_cones(g, params.friction);
        checked += 1;
    }
    assert!(checked >= pairs, "{checked} pairs checked");
}

/// The pair's 3-D contact line inside both lifted friction cones (the planner's 3-D check,
/// recomputed from the answer's numbers), its contacts level (the line square to the approach).
fn assert_inside_both_cones(g: &graspd::grasps::Grasp, mu: f64) {
    let jaws = g.jaws.expect("a jaw pose");
    let half_angle_rad = mu.atan();
    for (contact, line) in [
        (&g.contacts[0], jaws.closing_axis),
        (&g.contacts[1], -jaws.closing_axis),
    ] {
        let normal = contact.normal.expect("a lifted normal");
        let angle_rad = line.dot(&normal).clamp(-1.0, 1.0).acos();
        assert!(
            angle_rad < half_angle_rad,
            "the closing line is {:.1} deg off a contact's normal (cone {:.1} deg)",
            angle_rad.to_degrees(),
            half_angle_rad.to_degrees()
        );
    }
    let approach = g.approach.expect("an approach");
    assert!(
        jaws.closing_axis.dot(&approach).abs() < 1e-9,
        "the jaws close {:.2} deg off level",
        jaws.closing_axis.dot(&approach).asin().to_degrees()
    );
}

/// The depth routes' smallest object by default is two thousandths of the frame (README,
/// `min_area_px`): a peg covering between one and two thousandths of the picture is not an object
/// on the RGB-D route unless `min_area_px` says so; the box beside it is found either way.
#[test]
fn on_the_rgbd_route_a_part_below_two_thousandths_of_the_frame_is_an_object_only_when_min_area_px_says_so() {
    let part = |solid, colour| render::Part {
        solid,
        colour,
        labelled: true,
        base_m: 0.0,
    };
    let scene = render::Scene {
        name: "box_and_peg",
        tilt_deg: 35.0,
        distance_m: 0.8,
        seed: 9,
        parts: vec![
            part(
                render::Solid::Box {
                    x: -0.08,
                    y: 0.0,
                    half: [0.05, 0.04],
                    height: 0.06,
                    yaw: 0.3,
                },
                [0.8, 0.2, 0.15],
            ),
            part(
                render::Solid::Cylinder {
                    x: 0.12,
                    y: 0.02,
                    radius: 0.014,
                    height: 0.035,
                },
                [0.2, 0.3, 0.8],
            ),
        ],
    };
    let frame = render::render(&scene);
    let labels = Labels::from_gray(&frame.labels);
    let frame_px = f64::from(render::WIDTH_PX * render::HEIGHT_PX);
    let peg_px = labels.areas[2] as f64;
    assert!(
        peg_px > 0.0012 * frame_px && peg_px < 0.0018 * frame_px,
        "the peg covers {peg_px} px of {frame_px}: the test needs it between 0.12 and 0.18 %"
    );
    let found = |min_area_px: Option<f64>| {
        let params = PlanParams {
            max_valid: Some(0),
            best: 0,
            min_area_px,
            ..PlanParams::default()
        };
        let db = plan_rgbd_bytes(
            scene.name,
            &frame.color_png(),
            &frame.depth_png(),
            render_camera(),
            &params,
        );
        let mut found: Vec<u16> = match_objects(&ours_of(&db).objects, &labels)
            .iter()
            .map(|m| m.label)
            .collect();
        found.sort_unstable();
        (found, db.objects.len())
    };
    assert_eq!(found(None), (vec![1], 1), "by default only the box");
    assert_eq!(
        found(Some(0.001 * frame_px)),
        (vec![1, 2], 2),
        "with min_area_px at a thousandth, the peg too"
    );
}
