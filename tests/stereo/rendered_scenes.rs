//! Rendered multi-object stereo pairs (the RGB-D scenes' parts, textured, seen by a rectified pair
//! `STEREO_BASELINE_M` apart) planned end to end: every part found by the depth of the disparity,
//! and the 3-D contacts of the well-segmented parts on their part's surface: the median within
//! 2 mm, nine in ten within the depth of one disparity pixel at the scene's distance, Z^2 / (f B)
//! (8 to 13 mm here). The rest are printed: where a part's wall meets the table, or one part
//! stands against another, the matcher smooths the depth across the boundary (up to 37 mm off on
//! the touching boxes).

use crate::render;
use crate::scene_eval::{Labels, match_objects, ours_of};
use graspd::cancel::Cancel;
use graspd::params::PlanParams;
use graspd::pipeline::plan_stereo_gray;
use graspd::stereo::{Calibration, StereoParams};

/// Largest median distance of the 3-D contacts from their part's surface, m.
const MEDIAN_TOLERANCE_M: f64 = 0.002;

/// Smallest IoU with its part of an object whose contacts are measured (as for RGB-D).
const SEGMENTED_IOU: f64 = 0.8;

pub fn calibration() -> Calibration {
    Calibration {
        fx: render::FX,
        fy: render::FY,
        cx: render::CX,
        cy: render::CY,
        baseline_m: render::STEREO_BASELINE_M,
        doffs_px: 0.0,
    }
}

#[test]
fn rendered_stereo_scenes_find_every_part_and_lift_contacts_onto_them() {
    let params = PlanParams {
        max_valid: Some(0),
        best: 5,
        ..PlanParams::default()
    };
    let mut stereo = StereoParams::default();
    stereo.disparity.num_disparities = 128;
    let mut failures = Vec::new();
    for scene in render::scenes() {
        let (left, right) = render::render_stereo(&scene);
        let (db, _) = plan_stereo_gray(
            &left,
            &right,
            &calibration(),
            &params,
            &stereo,
            &Cancel::default(),
        )
        .expect("plannable")
        .expect("not cancelled");
        let db = db.database;
        let frame = render::render(&scene);
        let labels = Labels::from_gray(&frame.labels);
        let matches = match_objects(&ours_of(&db).objects, &labels);
        let geometry = db.scene.as_ref().expect("a scene part");
        let mut distances = Vec::new();
        for m in matches.iter().filter(|m| m.iou >= SEGMENTED_IOU) {
            for g in &db.objects[m.object].grasps.best {
                for c in g.contacts.iter() {
                    let p = c.point_m.expect("a 3-D contact");
                    distances.push(render::part_distance_m(&scene, m.label as u8, [p.x, p.y, p.z]));
                }
            }
        }
        distances.sort_by(f64::total_cmp);
        let max = distances.last().copied().unwrap_or(f64::NAN);
        let median = distances.get(distances.len() / 2).copied().unwrap_or(f64::NAN);
        let p90 = distances
            .get(distances.len() * 9 / 10)
            .copied()
            .unwrap_or(f64::NAN);
        println!(
            "{}: {} objects, {} of {} parts found (IoU >= 0.5), {} segmented (IoU >= {SEGMENTED_IOU}); \
             {} contacts on them: median {:.2} mm, 90th percentile {:.2} mm, max {:.2} mm; support plane {:?}",
            scene.name,
            db.objects.len(),
            matches.len(),
            labels.instances(),
            matches.iter().filter(|m| m.iou >= SEGMENTED_IOU).count(),
            distances.len(),
            median * 1e3,
            p90 * 1e3,
            max * 1e3,
            geometry.support_plane.map(|p| p.normal)
        );
        if matches.len() < labels.instances() {
            failures.push(format!(
                "{}: {} of {} parts found",
                scene.name,
                matches.len(),
                labels.instances()
            ));
        }
        let one_pixel_m = scene.distance_m * scene.distance_m / (render::FX * render::STEREO_BASELINE_M);
        if !(median <= MEDIAN_TOLERANCE_M && p90 <= one_pixel_m) {
            failures.push(format!(
                "{}: contacts median {:.2} mm, 90th percentile {:.2} mm off (tolerances 2 mm, {:.1} mm)",
                scene.name,
                median * 1e3,
                p90 * 1e3,
                one_pixel_m * 1e3
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
