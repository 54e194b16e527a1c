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
