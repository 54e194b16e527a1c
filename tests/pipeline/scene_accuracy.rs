//! Scene accuracy (issue 14, "Show"): the pipeline's objects and scene-level best grasps against
//! labelled instances, on the project's drawn scenes (targets: precision and recall >= 0.9 and
//! every best grasp on a real object) and on the real scenes of `../shared/data/scenes` (target:
//! clearly above the baseline of `tests/common/scene_eval.rs`, measured in the same run).

use crate::helpers::data_dir;
use crate::scene_eval::{
    Labels, SceneFolder, SceneScore, Totals, baseline_objects, folder_camera, grasp_on_one_object,
    match_objects, plan_scene_folder, rasterise_polygon, scene_folders, score_rgbd_folder, table_header,
    table_row, totals_row,
};
use graspd::params::PlanParams;
use std::path::Path;

/// "Clearly above the baseline": the pooled F1 of objects matched at IoU >= 0.5 at least this much
/// higher than the baseline's.
const CLEAR_MARGIN_F1: f64 = 0.1;

/// The request a cell that reads only `best` sends: the defaults with `max_valid=0`.
fn params() -> PlanParams {
    PlanParams::from_pairs([("max_valid", "0")]).expect("valid parameters")
}

/// Plans every folder (with its background picture when it has one), scores ours and the
/// baseline, prints the side-by-side table (in one piece: the two tests run in parallel) and
/// returns the scores.
fn evaluate(title: &str, folders: &[SceneFolder]) -> Vec<(String, SceneScore, SceneScore)> {
    let params = params();
    let mut rows = Vec::new();
    let (mut ours_total, mut base_total) = (Totals::default(), Totals::default());
    let mut table = format!("{title}\n{}\n", table_header());
    for folder in folders {
        let labels = Labels::read(&folder.dir.join("labels.png"));
        let ours = plan_scene_folder(folder, &params, true);
        let ours = SceneScore::new(&ours.objects, &ours.best, &labels, folder.partial);
        let rgb = image::open(folder.rgb_path())
            .unwrap_or_else(|e| panic!("{}: {e}", folder.name))
            .to_rgb8();
        // The baseline keeps components as large as the pipeline's smallest object.
        let min_area_px = params.min_area_in(rgb.width(), rgb.height(), false) as usize;
        let base = SceneScore::new(&baseline_objects(&rgb, min_area_px), &[], &labels, folder.partial);
        table += &format!("{}\n", table_row(&folder.name, &ours, &base));
        ours_total.add(&ours);
        base_total.add(&base);
        rows.push((folder.name.clone(), ours, base));
    }
    println!("{table}{}", totals_row("all", &ours_total, &base_total));
    rows
}

/// Issue 14's target on our drawn scenes: precision and recall at least this, every best grasp on
/// a real object.
const TARGET: f64 = 0.9;

/// Each drawn scene's (precision, recall) floors: every scene meets the target and holds it, so
/// the best-grasp check covers them all (the desk and ten_objects since the surface model's
/// adoption takes its tolerance from the noise about the plain cell means, with the bump test and
/// the growth: before, the desk's red lighter and ten_objects' grey wrench were adopted as
/// surface). A scene that falls short again may get a floor under the target only with the reason
/// here. The printed table gives the figures.
const FLOORS: &[(&str, f64, f64)] = &[
    ("backlit_plate", TARGET, TARGET),
    ("coins_cloth", TARGET, TARGET),
    ("desk", TARGET, TARGET),
    ("reference_cell", TARGET, TARGET),
    ("ten_objects", TARGET, TARGET),
    ("tote", TARGET, TARGET),
];

#[test]
fn on_our_scenes_precision_and_recall_hold_their_floors_and_best_grasps_are_on_objects() {
    let folders = scene_folders(&data_dir().join("scenes"));
    assert_eq!(folders.len(), 6, "tests/data/scenes holds six scenes");
    let mut failures = Vec::new();
    let mut on_target = 0;
    for (name, ours, _) in evaluate("tests/data/scenes", &folders) {
        let precision = ours.precision().unwrap_or(0.0);
        let &(_, min_precision, min_recall) = FLOORS
            .iter()
            .find(|(n, _, _)| *n == name)
            .unwrap_or_else(|| panic!("{name} has no floor"));
        if precision < min_precision || ours.recall() < min_recall {
            failures.push(format!(
                "{name}: precision {precision:.2}, recall {:.2} (floors {min_precision}, {min_recall})",
                ours.recall()
            ));
        }
        // Where the scene meets the target, the scene's best grasps must lie on its objects.
        if min_precision >= TARGET
            && min_recall >= TARGET
            && (ours.best_grasps == 0 || ours.best_on_object < ours.best_grasps)
        {
            failures.push(format!(
                "{name}: {} of {} best grasps on one object",
                ours.best_on_object, ours.best_grasps
            ));
        }
        on_target += usize::from(precision >= TARGET && ours.recall() >= TARGET);
    }
    println!(
        "{on_target} of {} drawn scenes meet the target of {TARGET}",
        folders.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
#[cfg_attr(
    shared_data_missing,
    ignore = "needs ../shared/data/scenes (after adding it to a clone built without it: touch build.rs)"
)]
fn on_the_shared_real_scenes_our_objects_score_above_the_baseline() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/scenes");
    let folders = scene_folders(&root);
    assert_eq!(folders.len(), 17, "{}: 17 scenes", root.display());
    let rows = evaluate("../shared/data/scenes", &folders);
    let (mut ours, mut base) = (Totals::default(), Totals::default());
    for (_, o, b) in &rows {
        ours.add(o);
        base.add(b);
    }
    println!(
        "pooled F1: ours {:.3}, baseline {:.3} (target: at least +{CLEAR_MARGIN_F1})",
        ours.f1(),
        base.f1()
    );
    assert!(
        ours.f1() >= base.f1() + CLEAR_MARGIN_F1,
        "pooled F1: ours {:.3}, baseline {:.3}: not clearly above (+{CLEAR_MARGIN_F1})",
        ours.f1(),
        base.f1()
    );
}

/// Plans every folder through the RGB-D route and the depth baseline, prints the table and
/// returns the pooled totals (ours, baseline) with each scene's score.
fn evaluate_rgbd(title: &str, folders: &[SceneFolder]) -> (Totals, Totals, Vec<(String, SceneScore)>) {
    let params = params();
    let (mut ours_total, mut base_total) = (Totals::default(), Totals::default());
    let mut rows = Vec::new();
    let mut table = format!("{title}\n{}\n", table_header());
    for folder in folders {
        let camera = folder_camera(folder).unwrap_or_else(|| panic!("{}: no camera.json", folder.name));
        let (ours, base, scene_ms) = score_rgbd_folder(folder, camera, &params);
        table += &format!(
            "{}  scene step {scene_ms:.1} ms\n",
            table_row(&folder.name, &ours, &base)
        );
        ours_total.add(&ours);
        base_total.add(&base);
        rows.push((folder.name.clone(), ours));
    }
    println!("{table}{}", totals_row("all", &ours_total, &base_total));
    (ours_total, base_total, rows)
}

/// The rendered RGB-D scenes' (precision, recall) floors at today's figures, under the target of
/// 0.9 where the route falls short: the table's tall white box comes out with a second piece.
/// The touching group (a can in front of two red boxes, a white box against the can, boxes face
/// to face at one depth) comes apart at its depth jumps and creases (`scene::crease`).
const RGBD_FLOORS: &[(&str, f64, f64)] = &[
    ("table", 0.8, TARGET),
    ("tote", TARGET, TARGET),
    ("touching", TARGET, TARGET),
];

/// The shared depth scenes' pooled (precision, recall) floors at today's figures (issue 15's
/// target is 0.8 and 0.8; the printed table gives the figures).
const SHARED_RGBD_FLOORS: (f64, f64) = (0.82, 0.7);

#[test]
fn on_our_rendered_rgbd_scenes_the_parts_hold_their_floors() {
    let folders = scene_folders(&data_dir().join("rgbd_scenes"));
    assert_eq!(folders.len(), 3, "tests/data/rgbd_scenes holds three scenes");
    let (_, _, rows) = evaluate_rgbd("tests/data/rgbd_scenes, RGB-D route", &folders);
    for (name, score) in &rows {
        let precision = score.precision().unwrap_or(0.0);
        let &(_, min_precision, min_recall) = RGBD_FLOORS
            .iter()
            .find(|(n, _, _)| n == name)
            .unwrap_or_else(|| panic!("{name} has no floor"));
        assert!(
            precision >= min_precision && score.recall() >= min_recall,
            "{name}: precision {precision:.2}, recall {:.2} (floors {min_precision}, {min_recall})",
            score.recall()
        );
    }
}

#[test]
#[cfg_attr(
    shared_data_missing,
    ignore = "needs ../shared/data/scenes (after adding it to a clone built without it: touch build.rs)"
)]
fn on_the_shared_depth_scenes_the_depth_route_scores_above_the_depth_baseline() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/scenes");
    let folders: Vec<SceneFolder> = scene_folders(&root)
        .into_iter()
        .filter(|f| f.dir.join("depth.png").is_file())
        .collect();
    assert_eq!(folders.len(), 16, "{}: 16 scenes with depth", root.display());
    let (ours_total, base_total, _) = evaluate_rgbd("../shared/data/scenes, RGB-D route", &folders);
    println!(
        "pooled F1: ours {:.3}, depth baseline {:.3} (targets: precision and recall >= 0.8)",
        ours_total.f1(),
        base_total.f1()
    );
    assert!(
        ours_total.f1() > base_total.f1(),
        "pooled F1: ours {:.3}, depth baseline {:.3}",
        ours_total.f1(),
        base_total.f1()
    );
    let (min_precision, min_recall) = SHARED_RGBD_FLOORS;
    assert!(
        ours_total.precision() >= min_precision && ours_total.recall() >= min_recall,
        "pooled precision {:.3}, recall {:.3} (floors {min_precision}, {min_recall})",
        ours_total.precision(),
        ours_total.recall()
    );
}

// The evaluation itself, on hand-made inputs.

#[test]
fn a_polygon_covers_the_pixels_whose_centres_are_inside_it() {
    // [2, 7] x [3, 5]: centres 2.5..6.5 by 3.5..4.5, 5 x 2 pixels.
    let pixels = rasterise_polygon(&[[2.0, 3.0], [7.0, 3.0], [7.0, 5.0], [2.0, 5.0]], 10, 8);
    let expected: Vec<u32> = [3, 4]
        .iter()
        .flat_map(|y| (2..7).map(move |x| y * 10 + x))
        .collect();
    assert_eq!(pixels, expected);
    // Clipped to the image, and a triangle's area within its perimeter's pixels of 1/2 base x height.
    let clipped = rasterise_polygon(&[[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]], 10, 8);
    assert_eq!(clipped.len(), 25);
    let triangle = rasterise_polygon(&[[0.0, 0.0], [40.0, 0.0], [0.0, 40.0]], 64, 64);
    assert!(
        (triangle.len() as f64 - 800.0).abs() <= 40.0,
        "{} px",
        triangle.len()
    );
}

/// Two 4 x 4 labels side by side in a 12 x 6 image.
fn two_labels() -> Labels {
    let values = (0..72)
        .map(|i| {
            let (x, y) = (i % 12, i / 12);
            match (x, y) {
                (1..=4, 1..=4) => 1,
                (6..=9, 1..=4) => 2,
                _ => 0,
            }
        })
        .collect();
    Labels::from_values(12, 6, values)
}

fn square(x0: u32, y0: u32, side: u32) -> Vec<u32> {
    (y0..y0 + side)
        .flat_map(|y| (x0..x0 + side).map(move |x| y * 12 + x))
        .collect()
}

#[test]
fn matching_is_one_to_one_at_an_iou_of_one_half() {
    let labels = two_labels();
    // The exact first square, a copy of it, and a 3 x 3 inside the second (IoU 9/16).
    let objects = vec![square(1, 1, 4), square(1, 1, 4), square(6, 1, 3)];
    let matches = match_objects(&objects, &labels);
    assert_eq!(matches.len(), 2);
    assert_eq!((matches[0].object, matches[0].label), (0, 1));
    assert!((matches[0].iou - 1.0).abs() < 1e-12);
    assert_eq!((matches[1].object, matches[1].label), (2, 2));
    assert!((matches[1].iou - 9.0 / 16.0).abs() < 1e-12);
    let score = SceneScore::new(&objects, &[], &labels, false);
    assert!((score.precision().expect("counted") - 2.0 / 3.0).abs() < 1e-12);
    assert!((score.recall() - 1.0).abs() < 1e-12);
    // A partial scene does not count precision; a 2 x 2 (IoU 1/4) matches nothing.
    assert_eq!(SceneScore::new(&objects, &[], &labels, true).precision(), None);
    assert!(match_objects(&[square(1, 1, 2)], &labels).is_empty());
}

#[test]
fn a_grasp_is_on_an_object_only_when_all_three_contacts_touch_one_outline() {
    let outlines = two_labels().outlines();
    // Label 1's outline pixels have centres 1.5..4.5; label 2's 6.5..9.5.
    assert!(grasp_on_one_object(
        &[[1.0, 2.0], [5.0, 3.0], [3.0, 5.0]],
        &outlines
    ));
    // One contact on label 2's outline and two on label 1's: not one object.
    assert!(!grasp_on_one_object(
        &[[1.0, 2.0], [3.0, 5.0], [10.0, 3.0]],
        &outlines
    ));
    // 6 px beyond the outline: too far.
    assert!(!grasp_on_one_object(
        &[[1.0, 2.0], [3.0, 5.0], [3.0, 11.0]],
        &outlines
    ));
}
