//! Scene accuracy, ours against the baseline, measured in the same run: `cargo bench --bench scenes`
//! (or `cargo test --bench scenes`: the same table from the test build, no release build needed).
//!
//! For each scene set (the drawn scenes of `tests/data/scenes`, and `../shared/data/scenes` when it
//! is there) a table per scene: our objects matched / labelled, precision, recall and mean IoU at
//! IoU >= 0.5, the share of scene-level best grasps on one labelled object, then the baseline's
//! object count, precision, recall and mean IoU (`tests/common/scene_eval.rs` defines all of them).
//! The fixed cells of the drawn set are planned twice: with their `background.png` (`+bg`) and
//! without. Requests are the defaults with `max_valid=0`, as a cell that reads only `best` sends.
//! The shared scenes with depth are also planned through the RGB-D route, beside the depth
//! baseline (a RANSAC plane, 12 mm above it, depth edges cut, components).
//! The RGB-D rows end with the scene step's time (the database's `timings_ms.mask`); the rest is
//! an accuracy benchmark (speed is `pipeline` and `service_load`'s).

#[path = "../common/scene_eval.rs"]
mod scene_eval;

use graspd::params::PlanParams;
use scene_eval::{
    Labels, SceneFolder, SceneScore, Totals, baseline_objects, folder_camera, plan_scene_folder,
    scene_folders, score_rgbd_folder, table_header, table_row, totals_row,
};
use std::path::{Path, PathBuf};

fn run(title: &str, folders: &[SceneFolder], params: &PlanParams) {
    println!("\n{title}\n{}", table_header());
    let (mut ours_total, mut base_total) = (Totals::default(), Totals::default());
    for folder in folders {
        let labels = Labels::read(&folder.dir.join("labels.png"));
        let rgb = image::open(folder.rgb_path())
            .unwrap_or_else(|e| panic!("{}: {e}", folder.name))
            .to_rgb8();
        let base = SceneScore::new(
            &baseline_objects(
                &rgb,
                params.min_area_in(rgb.width(), rgb.height(), false) as usize,
            ),
            &[],
            &labels,
            folder.partial,
        );
        let with_background: &[bool] = if folder.background_path().is_some() {
            &[true, false]
        } else {
            &[false]
        };
        for &background in with_background {
            let planned = plan_scene_folder(folder, params, background);
            let ours = SceneScore::new(&planned.objects, &planned.best, &labels, folder.partial);
            let name = if background {
                format!("{} +bg", folder.name)
            } else {
                folder.name.clone()
            };
            println!("{}", table_row(&name, &ours, &base));
            // The totals count each scene once: with its background when it has one.
            if background || with_background.len() == 1 {
                ours_total.add(&ours);
                base_total.add(&base);
            }
        }
    }
    println!("{}", totals_row("all", &ours_total, &base_total));
}

/// The RGB-D route on the folders with a `depth.png` and a camera, beside the depth baseline.
fn run_rgbd(title: &str, folders: &[SceneFolder], params: &PlanParams) {
    println!("\n{title}\n{}", table_header());
    let (mut ours_total, mut base_total) = (Totals::default(), Totals::default());
    for folder in folders {
        let Some(camera) = folder_camera(folder).filter(|_| folder.dir.join("depth.png").is_file()) else {
            continue;
        };
        let (ours, base, scene_ms) = score_rgbd_folder(folder, camera, params);
        println!(
            "{}  scene step {scene_ms:.1} ms",
            table_row(&folder.name, &ours, &base)
        );
        ours_total.add(&ours);
        base_total.add(&base);
    }
    println!("{}", totals_row("all", &ours_total, &base_total));
}

fn main() {
    // `cargo bench` passes `--bench`; there is nothing to filter.
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let params = PlanParams::from_pairs([("max_valid", "0")]).expect("valid parameters");
    run(
        "tests/data/scenes (drawn)",
        &scene_folders(&manifest.join("tests/data/scenes")),
        &params,
    );
    let shared = manifest.join("../shared/data/scenes");
    if Path::new(&shared).is_dir() {
        run(
            "../shared/data/scenes (real, colour images)",
            &scene_folders(&shared),
            &params,
        );
        run_rgbd(
            "../shared/data/scenes (real, RGB-D route; baseline: plane + 12 mm + depth edges)",
            &scene_folders(&shared),
            &params,
        );
    } else {
        println!("\n{}: absent, skipped", shared.display());
    }
}
