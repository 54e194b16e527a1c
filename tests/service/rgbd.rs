//! `/v1/plan/rgbd` on a real socket: the rendered RGB-D scenes of `tests/data/rgbd_scenes` (made
//! by `cargo run --example test_rgbd_scenes`) planned end to end, and every refusal with its code.

use crate::helpers::*;
use crate::render;
use reqwest::multipart::Form;

fn scene_file(scene: &str, file: &str) -> Vec<u8> {
    let path = data_dir().join("rgbd_scenes").join(scene).join(file);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn rgbd_form(color: &[u8], depth: &[u8], camera: &str) -> Form {
    Form::new()
        .part("color", png_part(color.to_vec(), "rgb.png"))
        .part("depth", png_part(depth.to_vec(), "depth.png"))
        .text("camera", camera.to_string())
}

#[tokio::test]
async fn the_parts_of_a_rendered_table_are_planned_from_colour_and_depth() {
    let t = start(settings()).await;
    let camera = String::from_utf8(scene_file("table", "camera.json")).expect("UTF-8");
    let form = rgbd_form(
        &scene_file("table", "rgb.png"),
        &scene_file("table", "depth.png"),
        &camera,
    )
    .text("params", r#"{"max_valid": 0, "best": 3, "min_height_m": 0.012}"#);
    let (status, db) = post_form_json(&t, "/v1/plan/rgbd", form).await;
    assert_eq!(status, 200, "{db}");
    // Five parts stand on the table (the test of scene accuracy matches them to the labels).
    let objects = db["objects"].as_array().expect("objects");
    assert!(
        (5..=6).contains(&objects.len()),
        "{} objects: {:?}",
        objects.len(),
        db["warnings"]
    );
    assert_eq!(db["best"].as_array().expect("best").len(), 3);
    assert_eq!(db["params"]["max_valid"], 0);
    t.shutdown().await;
}

/// A fixture (the table scene's red box) in the empty scene's depth as in the frame: it drops out,
/// every other part stays.
#[tokio::test]
async fn what_the_empty_scene_holds_is_not_an_object() {
    let t = start(settings()).await;
    let scene = render::scenes().into_iter().next().expect("the table scene");
    assert_eq!(scene.name, "table");
    let fixture_only = render::Scene {
        parts: scene.parts[..1].to_vec(),
        ..render::scenes().into_iter().next().expect("the table scene")
    };
    let frame = render::render(&scene);
    let empty = render::render(&fixture_only);
    let color = frame.color_png();
    let camera = String::from_utf8(scene_file("table", "camera.json")).expect("UTF-8");
    let params = r#"{"max_valid": 0, "best": 3}"#;
    let plan = |background: Option<Vec<u8>>| {
        let mut form = rgbd_form(&color, &frame.depth_png(), &camera).text("params", params);
        if let Some(b) = background {
            form = form.part("background", png_part(b, "empty.png"));
        }
        post_form_json(&t, "/v1/plan/rgbd", form)
    };
    let (status, alone) = plan(None).await;
    assert_eq!(status, 200, "{alone}");
    let (status, against) = plan(Some(empty.depth_png())).await;
    assert_eq!(status, 200, "{against}");
    // Label 1 is the fixture: no object of the answer against the empty scene has its centroid on it.
    let on_fixture = |db: &serde_json::Value| {
        db["objects"]
            .as_array()
            .expect("objects")
            .iter()
            .filter(|o| {
                let c = &o["centroid"];
                let (x, y) = (c[0].as_f64().unwrap() as u32, c[1].as_f64().unwrap() as u32);
                frame.labels.get_pixel(x, y)[0] == 1
            })
            .count()
    };
    assert_eq!(
        on_fixture(&alone),
        1,
        "the red box is an object without the empty scene"
    );
    assert_eq!(on_fixture(&against), 0, "and none against it");
    let count = |db: &serde_json::Value| db["objects"].as_array().expect("objects").len();
    assert_eq!(count(&against), count(&alone) - 1, "every other part stays");
    t.shutdown().await;
}

/// `at` on a box standing on a shelf: the shelf's top is the support plane, and the box is planned
/// alone on it with its own height over the shelf; without `at` the support is the table.
#[tokio::test]
async fn with_at_the_plane_under_the_part_there_is_the_support() {
    let t = start(settings()).await;
    let scene = render::shelf();
    let frame = render::render(&scene);
    let camera = String::from_utf8(scene_file("table", "camera.json")).expect("UTF-8");
    let (normal, table_offset_m) = render::table_plane(&scene);
    // The red box's pixels (label 1) and their mean.
    let on_box: Vec<(u32, u32)> = frame
        .labels
        .enumerate_pixels()
        .filter(|(_, _, l)| l[0] == 1)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(on_box.len() > 1000, "{} px of the box in view", on_box.len());
    let mean = |f: fn(&(u32, u32)) -> u32| on_box.iter().map(f).sum::<u32>() / on_box.len() as u32;
    let (x, y) = (mean(|p| p.0), mean(|p| p.1));
    let plan = |params: String| {
        let form = rgbd_form(&frame.color_png(), &frame.depth_png(), &camera).text("params", params);
        post_form_json(&t, "/v1/plan/rgbd", form)
    };
    let (status, db) = plan(format!(r#"{{"max_valid": 0, "best": 3, "at": "{x},{y}"}}"#)).await;
    assert_eq!(status, 200, "{db}");
    let support = &db["scene"]["support_plane"];
    let n: Vec<f64> = (0..3)
        .map(|k| support["normal"][k].as_f64().expect("normal"))
        .collect();
    let cos = (0..3).map(|k| n[k] * normal[k]).sum::<f64>();
    // Parallel to the table within 1 degree, 12 cm nearer the camera within 5 mm.
    assert!(cos > 1f64.to_radians().cos(), "normal {n:?} against {normal:?}");
    let offset_m = support["offset_m"].as_f64().expect("offset");
    assert!(
        (offset_m - (table_offset_m + 0.12)).abs() < 0.005,
        "support offset {offset_m} m, the shelf's top is at {}",
        table_offset_m + 0.12
    );
    let objects = db["objects"].as_array().expect("objects");
    assert_eq!(
        objects.len(),
        1,
        "only the object at the pixel: {:?}",
        db["warnings"]
    );
    let c = &objects[0]["centroid"];
    let (cx, cy) = (c[0].as_f64().expect("x") as u32, c[1].as_f64().expect("y") as u32);
    assert_eq!(frame.labels.get_pixel(cx, cy)[0], 1, "the object is the red box");
    let height_m = db["scene"]["objects"][0]["height_m"].as_f64().expect("height");
    assert!(
        (height_m - 0.05).abs() < 0.005,
        "the box stands {height_m} m over the shelf"
    );
    assert!(
        !db["best"].as_array().expect("best").is_empty(),
        "the box has grasps"
    );
    // Without `at` the table carries everything, the shelf included.
    let (status, db) = plan(r#"{"max_valid": 0, "best": 3}"#.to_string()).await;
    assert_eq!(status, 200, "{db}");
    let offset_m = db["scene"]["support_plane"]["offset_m"].as_f64().expect("offset");
    assert!(
        (offset_m - table_offset_m).abs() < 0.005,
        "support offset {offset_m} m"
    );
    t.shutdown().await;
}

#[tokio::test]
async fn bad_rgbd_requests_get_their_4xx() {
    let t = start(settings()).await;
    let color = scene_file("table", "rgb.png");
    let depth = scene_file("table", "depth.png");
    let camera = String::from_utf8(scene_file("table", "camera.json")).expect("UTF-8");
    let small_depth = encode(
        image::DynamicImage::ImageLuma16(image::ImageBuffer::from_pixel(100, 80, image::Luma([900u16]))),
        image::ImageFormat::Png,
    );
    let cases: Vec<(&str, Form, u16, &str)> = vec![
        (
            "depth of another size",
            rgbd_form(&color, &small_depth, &camera),
            422,
            "depth_size_mismatch",
        ),
        (
            "8-bit depth",
            rgbd_form(&color, &flat_png(640, 480, 90), &camera),
            422,
            "invalid_depth",
        ),
        (
            "colour as depth",
            rgbd_form(&color, &color, &camera),
            422,
            "invalid_depth",
        ),
        (
            "camera not JSON",
            rgbd_form(&color, &depth, "fx 525"),
            422,
            "invalid_camera",
        ),
        (
            "camera without cy",
            rgbd_form(&color, &depth, r#"{"fx": 525, "fy": 525, "cx": 319.5}"#),
            422,
            "invalid_camera",
        ),
        (
            "negative focal length",
            rgbd_form(
                &color,
                &depth,
                r#"{"fx": -525, "fy": 525, "cx": 319.5, "cy": 239.5}"#,
            ),
            422,
            "invalid_camera",
        ),
        (
            "missing depth",
            Form::new()
                .part("color", png_part(color.clone(), "rgb.png"))
                .text("camera", camera.clone()),
            400,
            "missing_part",
        ),
        (
            "missing camera",
            Form::new()
                .part("color", png_part(color.clone(), "rgb.png"))
                .part("depth", png_part(depth.clone(), "depth.png")),
            400,
            "missing_part",
        ),
        (
            "max height under min height",
            rgbd_form(&color, &depth, &camera)
                .text("params", r#"{"min_height_m": 0.2, "max_height_m": 0.1}"#),
            422,
            "invalid_parameter",
        ),
        (
            "empty scene's depth of another size",
            rgbd_form(&color, &depth, &camera).part("background", png_part(small_depth.clone(), "empty.png")),
            422,
            "background_size_mismatch",
        ),
        (
            "empty scene's depth in 8 bits",
            rgbd_form(&color, &depth, &camera)
                .part("background", png_part(flat_png(640, 480, 90), "empty.png")),
            422,
            "invalid_depth",
        ),
        (
            "unknown part",
            rgbd_form(&color, &depth, &camera).text("left", "1"),
            400,
            "unknown_part",
        ),
    ];
    for (name, form, status, code) in cases {
        let response = t
            .client
            .post(t.url("/v1/plan/rgbd"))
            .multipart(form)
            .send()
            .await
            .expect("answers");
        assert_eq!(response.status().as_u16(), status, "{name}");
        expect_problem(response, status, code).await;
    }
    // A depth image without data plans nothing, with a warning, and is no error.
    let empty = encode(
        image::DynamicImage::ImageLuma16(image::ImageBuffer::from_pixel(640, 480, image::Luma([0u16]))),
        image::ImageFormat::Png,
    );
    let (status, db) = post_form_json(&t, "/v1/plan/rgbd", rgbd_form(&color, &empty, &camera)).await;
    assert_eq!(status, 200, "{db}");
    assert!(db["objects"].as_array().expect("objects").is_empty());
    let codes: Vec<&str> = db["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .filter_map(|w| w["code"].as_str())
        .collect();
    assert!(codes.contains(&"no_depth"), "{codes:?}");
    t.shutdown().await;
}
