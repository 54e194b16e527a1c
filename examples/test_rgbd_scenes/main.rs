//! Writes the project's own rendered RGB-D scenes (ray-cast by [`render`]):
//! `cargo run --example test_rgbd_scenes`.
//!
//! For each scene, `tests/data/rgbd_scenes/<name>/`: `rgb.png` (8-bit RGB, 640 x 480), `depth.png`
//! (16-bit grey, millimetres, 0 = no data, registered to rgb), `labels.png` (8-bit grey, 0 =
//! background, k = the k-th part's visible pixels) and `camera.json` (fx, fy, cx, cy).

// The truth queries (distances to parts, the table's plane) serve the tests, not this writer.
#[allow(dead_code)]
mod render;

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/rgbd_scenes");
    for scene in render::scenes() {
        let dir = root.join(scene.name);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let frame = render::render(&scene);
        frame.rgb.save(dir.join("rgb.png")).expect("rgb.png");
        frame.depth_mm.save(dir.join("depth.png")).expect("depth.png");
        frame.labels.save(dir.join("labels.png")).expect("labels.png");
        let camera =
            serde_json::json!({"fx": render::FX, "fy": render::FY, "cx": render::CX, "cy": render::CY});
        std::fs::write(
            dir.join("camera.json"),
            serde_json::to_string_pretty(&camera).expect("JSON") + "\n",
        )
        .expect("camera.json");
        println!(
            "{}: {} labelled parts",
            scene.name,
            scene.parts.iter().filter(|p| p.labelled).count()
        );
    }
}
