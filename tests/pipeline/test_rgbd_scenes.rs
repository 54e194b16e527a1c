//! The committed RGB-D test scenes are what `cargo run --example test_rgbd_scenes` renders now:
//! each file under `tests/data/rgbd_scenes/<name>/` holds exactly its rendering.

#[path = "../../examples/test_rgbd_scenes/render.rs"]
pub mod render;

use crate::helpers::data_dir;

#[test]
fn the_committed_rgbd_scenes_are_the_renderings() {
    for scene in render::scenes() {
        let dir = data_dir().join("rgbd_scenes").join(scene.name);
        let open = |file: &str| {
            image::open(dir.join(file)).unwrap_or_else(|e| {
                panic!(
                    "{}/{file}: {e} (cargo run --example test_rgbd_scenes writes it)",
                    scene.name
                )
            })
        };
        let frame = render::render(&scene);
        assert!(
            open("rgb.png").to_rgb8() == frame.rgb,
            "{}: rgb.png differs",
            scene.name
        );
        assert!(
            open("depth.png").to_luma16() == frame.depth_mm,
            "{}: depth.png differs",
            scene.name
        );
        assert!(
            open("labels.png").to_luma8() == frame.labels,
            "{}: labels.png differs",
            scene.name
        );
        let camera: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("camera.json")).expect("camera.json"))
                .expect("JSON");
        assert_eq!(camera["fx"], render::FX);
        // Every part is labelled and seen.
        let labelled = scene.parts.iter().filter(|p| p.labelled).count();
        let seen = (1..=labelled as u8)
            .filter(|&k| frame.labels.pixels().any(|p| p[0] == k))
            .count();
        assert_eq!(seen, labelled, "{}: every part in view", scene.name);
    }
}
