//! The stereo endpoints over a real socket: a rendered pair with a known answer in, 3-D contacts
//! out; the disparity PNG against the library's; bad calibrations and pairs refused with 4xx.

use crate::helpers::*;
use crate::scene::{CAL, Scene};
use graspd::cancel::Cancel;
use graspd::geometry::Point3;
use graspd::params::PlanParams;
use graspd::stereo::StereoParams;
use image::{DynamicImage, ImageFormat};
use reqwest::multipart::{Form, Part};

fn png(image: &image::GrayImage) -> Vec<u8> {
    encode(DynamicImage::ImageLuma8(image.clone()), ImageFormat::Png)
}

fn calibration_json() -> String {
    serde_json::json!({
        "fx": CAL.fx, "fy": CAL.fy, "cx": CAL.cx, "cy": CAL.cy,
        "baseline_m": CAL.baseline_m, "doffs_px": CAL.doffs_px
    })
    .to_string()
}

/// The same calibration as a Middlebury calib.txt (baseline in millimetres).
fn calibration_middlebury() -> String {
    format!(
        "cam0=[{f} 0 {cx}; 0 {f} {cy}; 0 0 1]\ncam1=[{f} 0 {cx}; 0 {f} {cy}; 0 0 1]\ndoffs=0\n\
         baseline={b}\nwidth=320\nheight=240\nndisp=96\n",
        f = CAL.fx,
        cx = CAL.cx,
        cy = CAL.cy,
        b = CAL.baseline_m * 1000.0
    )
}

fn pair_form(left: &[u8], right: &[u8], calibration: &str) -> Form {
    Form::new()
        .part(
            "left",
            Part::bytes(left.to_vec()).mime_str("image/png").expect("mime"),
        )
        .part(
            "right",
            Part::bytes(right.to_vec()).mime_str("image/png").expect("mime"),
        )
        .text("calibration", calibration.to_string())
}

#[tokio::test]
async fn a_rendered_pair_gives_contacts_within_2_mm_of_the_truth_over_http() {
    let t = start(settings()).await;
    let scene = Scene::new();
    let (left, right) = (scene.render(0.0), scene.render(CAL.baseline_m));
    for calibration in [calibration_json(), calibration_middlebury()] {
        let form =
            pair_form(&png(&left), &png(&right), &calibration).text("params", r#"{"num_disparities": 96}"#);
        let response = t
            .client
            .post(t.url("/v1/plan/stereo"))
            .header("x-request-id", "stereo-1")
            .multipart(form)
            .send()
            .await
            .expect("answers");
        assert_eq!(response.status(), 200);
        let db: serde_json::Value = response.json().await.expect("JSON");
        assert_eq!(db["request_id"], "stereo-1");
        let depth = db["stereo"]["depth_m"].as_f64().expect("a depth");
        // Stereo plans one object (the largest), in the planar shape.
        let objects = db["objects"].as_array().expect("objects");
        assert_eq!(objects.len(), 1, "{}", db["counts"]);
        assert_eq!(db["counts"]["objects_planned"], 1);
        let centroid = &objects[0]["centroid"];
        let truth = scene.true_point(centroid[0].as_f64().expect("x"), centroid[1].as_f64().expect("y"));
        assert!(
            (depth - truth.z).abs() < 0.01 * truth.z,
            "depth {depth} vs {} (1 %)",
            truth.z
        );
        let best = db["best"].as_array().expect("best");
        assert!(!best.is_empty());
        let object_best = objects[0]["grasps"]["best"]
            .as_array()
            .expect("the object's best");
        assert_eq!(best.len(), object_best.len());
        for grasp in best.iter().chain(object_best) {
            let approach = grasp["approach"].as_array().expect("approach");
            assert_eq!(approach.len(), 3);
            for c in grasp["contacts"].as_array().expect("contacts") {
                let (u, v) = (
                    c["point"][0].as_f64().expect("u"),
                    c["point"][1].as_f64().expect("v"),
                );
                let p: Vec<f64> = c["point_m"]
                    .as_array()
                    .expect("point_m")
                    .iter()
                    .filter_map(|x| x.as_f64())
                    .collect();
                let err = (Point3::new(p[0], p[1], p[2]) - scene.true_point(u, v)).norm();
                assert!(err < 0.002, "contact ({u}, {v}) is {err} m off (tolerance 2 mm)");
            }
        }
        // The service adds nothing to the library's answer but the request id.
        let mut stereo = StereoParams::default();
        stereo.disparity.num_disparities = 96;
        let (local, _) = graspd::pipeline::plan_stereo_gray(
            &left,
            &right,
            &CAL,
            &PlanParams::default(),
            &stereo,
            &Cancel::default(),
        )
        .expect("plans")
        .expect("not cancelled");
        let local = serde_json::to_value(&local).expect("JSON");
        assert_eq!(db["objects"], local["objects"]);
        assert_eq!(db["best"], local["best"]);
        assert_eq!(db["stereo"]["plane"], local["stereo"]["plane"]);
    }
    t.shutdown().await;
}

#[tokio::test]
async fn the_disparity_png_has_the_image_size_and_the_library_values() {
    let t = start(settings()).await;
    let scene = Scene::new();
    let (left, right) = (scene.render(0.0), scene.render(CAL.baseline_m));
    let form = Form::new()
        .part(
            "left",
            Part::bytes(png(&left)).mime_str("image/png").expect("mime"),
        )
        .part(
            "right",
            Part::bytes(png(&right)).mime_str("image/png").expect("mime"),
        )
        .text("params", r#"{"num_disparities": 96}"#);
    let response = t
        .client
        .post(t.url("/v1/disparity"))
        .multipart(form)
        .send()
        .await
        .expect("answers");
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "image/png");
    let bytes = response.bytes().await.expect("body");
    let served = image::load_from_memory(&bytes).expect("a PNG").to_luma16();
    assert_eq!(served.dimensions(), (320, 240));
    let mut stereo = StereoParams::default();
    stereo.disparity.num_disparities = 96;
    let local = graspd::pipeline::disparity_bytes(
        &png(&left),
        &png(&right),
        &stereo,
        &graspd::decode::DecodeLimits::default(),
    )
    .expect("disparity");
    let local = image::load_from_memory(&local.to_png16())
        .expect("a PNG")
        .to_luma16();
    assert!(served == local, "the served disparity differs from the library's");
    // Disparity is about f B / Z = 500 * 0.1 / 0.7 = 71 px on the object: value 71 * 256.
    let centre = f64::from(served.get_pixel(160, 120)[0]) / 256.0;
    assert!((centre - 71.4).abs() < 3.0, "disparity at the centre {centre} px");

    let form = Form::new()
        .part(
            "left",
            Part::bytes(png(&left)).mime_str("image/png").expect("mime"),
        )
        .part(
            "right",
            Part::bytes(png(&right)).mime_str("image/png").expect("mime"),
        );
    let response = t
        .client
        .post(t.url("/v1/disparity?format=color"))
        .multipart(form)
        .send()
        .await
        .expect("answers");
    assert_eq!(response.status(), 200);
    let picture = image::load_from_memory(&response.bytes().await.expect("body")).expect("a PNG");
    assert!(picture.width() >= 320 && picture.height() >= 240);
    t.shutdown().await;
}

#[tokio::test]
async fn bad_pairs_and_calibrations_get_their_4xx() {
    let t = start(settings()).await;
    let scene = Scene::new();
    let (left, right) = (png(&scene.render(0.0)), png(&scene.render(CAL.baseline_m)));
    let small = png(&image::GrayImage::new(100, 80));
    let negative = calibration_json().replace("\"baseline_m\":0.1", "\"baseline_m\":-0.1");
    assert!(negative.contains("-0.1"), "{negative}");
    let cases: Vec<(&str, &str, Form, u16, &str)> = vec![
        (
            "pair of two sizes",
            "/v1/plan/stereo",
            pair_form(&left, &small, &calibration_json()),
            422,
            "stereo_size_mismatch",
        ),
        (
            "negative baseline",
            "/v1/plan/stereo",
            pair_form(&left, &right, &negative),
            422,
            "invalid_calibration",
        ),
        (
            "calibration neither JSON nor calib.txt",
            "/v1/plan/stereo",
            pair_form(&left, &right, "focal length about 500"),
            422,
            "invalid_calibration",
        ),
        (
            "unknown calibration field",
            "/v1/plan/stereo",
            pair_form(
                &left,
                &right,
                r#"{"fx":500,"fy":500,"cx":160,"cy":120,"baseline_m":0.1,"skew":0}"#,
            ),
            422,
            "invalid_calibration",
        ),
        (
            "missing right",
            "/v1/plan/stereo",
            Form::new()
                .part("left", Part::bytes(left.clone()))
                .text("calibration", calibration_json()),
            400,
            "missing_part",
        ),
        (
            "missing calibration",
            "/v1/plan/stereo",
            Form::new()
                .part("left", Part::bytes(left.clone()))
                .part("right", Part::bytes(right.clone())),
            400,
            "missing_part",
        ),
        (
            "unknown part",
            "/v1/plan/stereo",
            pair_form(&left, &right, &calibration_json()).text("depth", "1"),
            400,
            "unknown_part",
        ),
        (
            "bad stereo parameter",
            "/v1/plan/stereo",
            pair_form(&left, &right, &calibration_json()).text("params", r#"{"num_disparities": -4}"#),
            422,
            "invalid_parameter",
        ),
        (
            "at outside the left image",
            "/v1/plan/stereo",
            pair_form(&left, &right, &calibration_json()).text("params", r#"{"at": [320, 0]}"#),
            422,
            "at_outside_image",
        ),
        (
            "a background part (planar plans only)",
            "/v1/plan/stereo",
            pair_form(&left, &right, &calibration_json()).part("background", Part::bytes(left.clone())),
            400,
            "unknown_part",
        ),
        (
            "disparity: at is a planning parameter",
            "/v1/disparity",
            Form::new()
                .part("left", Part::bytes(left.clone()))
                .part("right", Part::bytes(right.clone()))
                .text("params", r#"{"at": [10, 10]}"#),
            422,
            "unknown_parameter",
        ),
        (
            "disparity: pair of two sizes",
            "/v1/disparity",
            Form::new()
                .part("left", Part::bytes(left.clone()))
                .part("right", Part::bytes(small.clone())),
            422,
            "stereo_size_mismatch",
        ),
        (
            "disparity: planar parameter",
            "/v1/disparity",
            Form::new()
                .part("left", Part::bytes(left.clone()))
                .part("right", Part::bytes(right.clone()))
                .text("params", r#"{"friction": 0.5}"#),
            422,
            "unknown_parameter",
        ),
    ];
    for (name, path, form, status, code) in cases {
        let response = t
            .client
            .post(t.url(path))
            .multipart(form)
            .send()
            .await
            .expect("answers");
        assert_eq!(response.status().as_u16(), status, "{name}");
        expect_problem(response, status, code).await;
    }
    let raw = t
        .client
        .post(t.url("/v1/plan/stereo"))
        .header("content-type", "image/png")
        .body(left.clone())
        .send()
        .await
        .expect("answers");
    expect_problem(raw, 415, "unsupported_media_type").await;
    let bad_format = t
        .client
        .post(t.url("/v1/disparity?format=jpeg"))
        .multipart(
            Form::new()
                .part("left", Part::bytes(left.clone()))
                .part("right", Part::bytes(right.clone())),
        )
        .send()
        .await
        .expect("answers");
    expect_problem(bad_format, 422, "invalid_parameter").await;
    t.shutdown().await;
}

#[tokio::test]
async fn the_stereo_overlay_comes_with_format_png_or_accept_image_png() {
    let t = start(settings()).await;
    let scene = Scene::new();
    let rendered = scene.render(0.0);
    let size = rendered.dimensions();
    let (left, right) = (png(&rendered), png(&scene.render(CAL.baseline_m)));
    let post = |path: &'static str, accept: &'static str| {
        t.client
            .post(t.url(path))
            .header("accept", accept)
            .multipart(pair_form(&left, &right, &calibration_json()))
            .send()
    };
    let mut pictures = Vec::new();
    for (path, accept) in [
        ("/v1/plan/stereo?format=png", "*/*"),
        ("/v1/plan/stereo", "image/png"),
        ("/v1/plan/stereo", "image/png;q=0.9, application/json;q=0.8"),
    ] {
        let response = post(path, accept).await.expect("answers");
        assert_eq!(response.status(), 200, "{path} with Accept {accept}");
        assert_eq!(
            response.headers()["content-type"],
            "image/png",
            "{path} with Accept {accept}"
        );
        pictures.push(response.bytes().await.expect("body"));
    }
    let picture = image::load_from_memory(&pictures[0]).expect("the overlay decodes");
    // The left image at its size, the legend panel to its right.
    assert!(
        picture.width() > size.0 && picture.height() >= size.1,
        "{:?} for a {size:?} image",
        (picture.width(), picture.height())
    );
    assert!(
        pictures.iter().all(|p| *p == pictures[0]),
        "the same picture however it is asked for"
    );
    // JSON when Accept prefers it, and ?format=json over an Accept for PNG.
    for (path, accept) in [
        ("/v1/plan/stereo", "application/json, image/png"),
        ("/v1/plan/stereo?format=json", "image/png"),
    ] {
        let response = post(path, accept).await.expect("answers");
        assert_eq!(
            response.headers()["content-type"],
            "application/json",
            "{path} with Accept {accept}"
        );
    }
    t.shutdown().await;
}

/// Stereo plans every object standing on the support plane, or the one under `at` (issue 14), in
/// the planar shape with the scene part.
#[tokio::test]
async fn stereo_at_plans_the_object_under_the_pixel_or_warns_when_there_is_none() {
    let t = start(settings()).await;
    let scene = Scene::new();
    let (left, right) = (png(&scene.render(0.0)), png(&scene.render(CAL.baseline_m)));
    let plan = |params: &'static str| {
        let form = pair_form(&left, &right, &calibration_json()).text("params", params);
        post_form_json(&t, "/v1/plan/stereo", form)
    };
    let (status, largest) = plan(r#"{"num_disparities": 96}"#).await;
    assert_eq!(status, 200, "{largest}");
    let (status, at) = plan(r#"{"num_disparities": 96, "at": [160, 120]}"#).await;
    assert_eq!(status, 200, "{at}");
    assert_eq!(at["objects"].as_array().expect("objects").len(), 1);
    assert_eq!(at["objects"][0]["id"], largest["objects"][0]["id"]);
    assert_eq!(at["objects"][0]["centroid"], largest["objects"][0]["centroid"]);
    assert_eq!(at["stereo"]["plane"], largest["stereo"]["plane"]);

    let (status, none) = plan(r#"{"num_disparities": 96, "at": [3, 3]}"#).await;
    assert_eq!(status, 200, "{none}");
    assert!(none["objects"].as_array().expect("objects").is_empty(), "{none}");
    assert!(none["best"].as_array().expect("best").is_empty());
    let codes: Vec<&str> = none["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .filter_map(|w| w["code"].as_str())
        .collect();
    assert!(codes.contains(&"no_object_at"), "{codes:?}");
    assert!(none["stereo"]["plane"].is_null());
    assert!(none["scene"]["support_plane"]["normal"].is_array(), "{none}");
    assert!(
        none["scene"]["objects"]
            .as_array()
            .expect("scene objects")
            .is_empty()
    );
    assert_eq!(at["scene"]["objects"][0]["id"], at["objects"][0]["id"]);
    t.shutdown().await;
}
