//! Golden databases of the project's own test images (`tests/data/images`, drawn by
//! `examples/test_images`), and every test image and every real MPEG-7 silhouette of
//! `../shared/data/silhouettes_mpeg7` (read when present, never copied) planned into a consistent
//! database.
//!
//! `UPDATE_GOLDEN=1 cargo test --test pipeline golden` rewrites tests/data/golden/*.json; review the
//! diff before committing it.

use crate::helpers::data_dir;
use graspd::closure::{Contact, wrench_hull_test};
use graspd::decode::DecodeLimits;
use graspd::geometry::distance_to_segment;
use graspd::params::PlanParams;
use graspd::pipeline::plan_bytes;
use serde_json::Value;
use std::path::{Path, PathBuf};

const GOLDEN: &[&str] = &["hammer", "spoon", "wrench", "bracket_notch", "ring", "l_bracket"];

/// Absolute tolerance on every number of a golden file.
const GOLDEN_TOLERANCE: f64 = 1e-6;

fn plan_file(path: &Path) -> graspd::database::GraspDatabase {
    plan_file_with(path, &PlanParams::default())
}

fn plan_file_with(path: &Path, params: &PlanParams) -> graspd::database::GraspDatabase {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    plan_bytes(&bytes, None, params, &DecodeLimits::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .database
}

/// The database without timings, and with each object's long `valid` and `rejected` lists cut to
/// their first few entries (their lengths stay pinned by `counts`; `best` is kept whole), so that a
/// golden file stays reviewable.
fn golden_view(db: &graspd::database::GraspDatabase) -> Value {
    let mut v = serde_json::to_value(db).expect("a database serialises");
    let top = v.as_object_mut().expect("an object");
    top.remove("timings_ms");
    if let Some(Value::Array(objects)) = top.get_mut("objects") {
        for object in objects {
            for list in ["valid", "rejected"] {
                if let Some(Value::Array(items)) = object.get_mut("grasps").and_then(|g| g.get_mut(list)) {
                    items.truncate(GOLDEN_LIST_HEAD);
                }
            }
        }
    }
    v
}

/// How many entries of `grasps.valid` and `grasps.rejected` a golden file keeps.
const GOLDEN_LIST_HEAD: usize = 3;

/// Structural equality with numbers compared to within `GOLDEN_TOLERANCE`; the first difference.
fn first_difference(path: &str, a: &Value, b: &Value) -> Option<String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64()?, y.as_f64()?);
            ((x - y).abs() > GOLDEN_TOLERANCE).then(|| format!("{path}: {x} != {y}"))
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Some(format!("{path}: length {} != {}", x.len(), y.len()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (x, y))| first_difference(&format!("{path}[{i}]"), x, y))
        }
        (Value::Object(x), Value::Object(y)) => {
            let keys_x: Vec<_> = x.keys().collect();
            let keys_y: Vec<_> = y.keys().collect();
            if keys_x != keys_y {
                return Some(format!("{path}: keys {keys_x:?} != {keys_y:?}"));
            }
            x.iter()
                .find_map(|(k, vx)| first_difference(&format!("{path}.{k}"), vx, &y[k]))
        }
        _ => (a != b).then(|| format!("{path}: {a} != {b}")),
    }
}

#[test]
fn golden_databases_of_the_test_images_are_unchanged() {
    let update = std::env::var_os("UPDATE_GOLDEN").is_some();
    for name in GOLDEN {
        let db = plan_file(&data_dir().join("images").join(format!("{name}.png")));
        let got = golden_view(&db);
        let golden_path = data_dir().join("golden").join(format!("{name}.json"));
        if update {
            let text = serde_json::to_string_pretty(&got).unwrap() + "\n";
            std::fs::write(&golden_path, text).unwrap();
            continue;
        }
        let text = std::fs::read_to_string(&golden_path)
            .unwrap_or_else(|e| panic!("{}: {e} (UPDATE_GOLDEN=1 writes it)", golden_path.display()));
        let expected: Value = serde_json::from_str(&text).unwrap();
        if let Some(diff) = first_difference(name, &got, &expected) {
            panic!("{name} differs from its golden file: {diff}");
        }
    }
}

/// The PNG files of `dir`, sorted by name.
fn png_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_test_image_plans_into_a_consistent_database() {
    let files = png_files(&data_dir().join("images"));
    assert_eq!(files.len(), GOLDEN.len(), "{files:?}");
    for path in files {
        assert_consistent_plan(&path, &PlanParams::default());
    }
}

#[test]
#[cfg_attr(
    shared_data_missing,
    ignore = "needs ../shared/data/silhouettes_mpeg7 (absent at build time; after adding it, touch build.rs)"
)]
fn every_shared_silhouette_plans_into_a_consistent_database() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/silhouettes_mpeg7");
    assert!(
        dir.is_dir(),
        "{} is absent (with CI=true the real-image tests run and fail instead of being ignored)",
        dir.display()
    );
    let files = png_files(&dir);
    assert!(files.len() >= 15, "found {} silhouettes", files.len());
    // Some silhouettes touch the frame: here they are the object, not background.
    let keep = PlanParams::from_pairs([("border_objects", "keep")]).expect("valid");
    for path in files {
        assert_consistent_plan(&path, &keep);
    }
}

/// The plan of one image: at least one object, and for each a closed polygon whose segments join
/// its vertices, regions on their segments, every segment with a region or a reason, and valid
/// grasps that close everywhere in their boxes; the scene's best is the top of the objects' best.
fn assert_consistent_plan(path: &Path, params: &PlanParams) {
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    let db = plan_file_with(path, params);
    assert!(!db.objects.is_empty(), "{name}: no object {:?}", db.warnings);
    for object in &db.objects {
        assert_consistent_object(&format!("{name} object {}", object.id), object, params.friction);
    }
    let mut merged: Vec<(f64, usize, Vec<usize>)> = db
        .objects
        .iter()
        .flat_map(|o| {
            o.grasps
                .valid
                .iter()
                .map(move |g| (g.quality().unwrap().score, o.id, g.regions.clone()))
        })
        .collect();
    merged.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let best: Vec<(f64, usize, Vec<usize>)> = db
        .best
        .iter()
        .map(|b| {
            (
                b.grasp.quality().unwrap().score,
                b.object,
                b.grasp.regions.clone(),
            )
        })
        .collect();
    assert_eq!(best[..], merged[..best.len()], "{name}: the scene's best");
    assert_eq!(best.len(), merged.len().min(params.best), "{name}");
}

fn assert_consistent_object(name: &str, db: &graspd::database::SceneObject, friction: f64) {
    let m = db.segments.len();
    assert!(m >= 3, "{name}: {m} segments");
    assert_eq!(db.contour.vertices.len(), m, "{name}");
    assert_eq!(db.contour.reflex.len(), m, "{name}");
    assert!(!db.regions.is_empty(), "{name}: no grasping region");
    // Each segment joins consecutive vertices; each region lies on its segment (tolerance 1e-6 px).
    for s in &db.segments {
        assert!(s.item.start.distance(db.contour.vertices[s.id]) < 1e-9, "{name}");
        assert!(
            s.item.end.distance(db.contour.vertices[(s.id + 1) % m]) < 1e-9,
            "{name}"
        );
        assert!((s.item.inward_normal.norm() - 1.0).abs() < 1e-9, "{name}");
    }
    for r in &db.regions {
        let seg = &db.segments[r.item.segment].item;
        for end in [r.item.start, r.item.end] {
            assert!(
                distance_to_segment(end, seg.start, seg.end) < 1e-6,
                "{name}: region {} off its segment",
                r.id
            );
        }
        assert!(
            r.item.length_px > 0.0 && r.item.length_px <= seg.length_px - 2.0 * 6.0 + 1e-9,
            "{name}"
        );
    }
    assert_valid_grasps_close_everywhere_in_their_boxes(name, db, friction);
    let excluded_or_with_region = db.excluded_segments.len()
        + (0..m)
            .filter(|i| db.regions.iter().any(|r| r.item.segment == *i))
            .count();
    assert_eq!(
        excluded_or_with_region, m,
        "{name}: every segment has a region or a reason"
    );
}

/// Every valid grasp is force-closure by the exact wrench-hull test at its reported contacts and at
/// random points of its independent box (an independent check of the search's certificates).
fn assert_valid_grasps_close_everywhere_in_their_boxes(
    name: &str,
    db: &graspd::database::SceneObject,
    mu: f64,
) {
    let (com, rho) = (db.features.centroid, db.torque_scale_px);
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for g in &db.grasps.valid {
        let at = |beta: [f64; 3]| -> Vec<Contact> {
            (0..3)
                .map(|i| {
                    let r = &db.regions[g.contacts[i].region].item;
                    let t = (r.end - r.start) / r.length_px;
                    Contact {
                        point: r.start + t * beta[i],
                        inward_normal: r.inward_normal,
                    }
                })
                .collect()
        };
        let reported: Vec<Contact> = g
            .contacts
            .iter()
            .map(|c| Contact {
                point: c.point,
                inward_normal: c.inward_normal,
            })
            .collect();
        assert!(
            wrench_hull_test(&reported, mu, com, rho).unwrap().force_closure,
            "{name}: grasp {} at its contacts",
            g.id
        );
        for _ in 0..4 {
            let beta: [f64; 3] = std::array::from_fn(|i| {
                let [lo, hi] = g.independent_range_px(i).expect("a range");
                lo + (hi - lo) * uniform()
            });
            assert!(
                wrench_hull_test(&at(beta), mu, com, rho).unwrap().force_closure,
                "{name}: grasp {} at {beta:?}",
                g.id
            );
        }
    }
}

#[test]
fn the_fast_database_writer_gives_serde_json_bytes_on_the_test_images() {
    // The service answers through `database_json`; the contract is serde_json's output.
    for name in GOLDEN {
        let mut db = plan_file(&data_dir().join("images").join(format!("{name}.png")));
        db.request_id = Some("golden-check".to_string());
        let fast = graspd::database::database_json(&db, &[]).unwrap();
        let serde = serde_json::to_vec(&db).unwrap();
        assert!(
            fast == serde,
            "{name}: the fast writer's {} bytes differ from serde_json's {}",
            fast.len(),
            serde.len()
        );
    }
}
