//! Every endpoint over a real socket, with the bodies a robot cell or curl would send.

use crate::helpers::*;
use image::ImageFormat;
use reqwest::multipart::{Form, Part};

/// A database of one planned object (the test images hold one) with grasps, in the api_version 2
/// shape: the object's lists under `objects[0]`, the scene's totals and `best` beside them.
fn assert_database(db: &serde_json::Value) {
    assert_eq!(db["api_version"], "2");
    let objects = db["objects"].as_array().expect("objects list");
    assert_eq!(objects.len(), 1, "{}", db["counts"]);
    let object = &objects[0];
    assert_eq!(object["id"], 0);
    assert!(
        db["counts"]["triplets"].as_u64().expect("triplets") > 0,
        "{}",
        db["counts"]
    );
    assert_eq!(db["counts"]["triplets"], object["counts"]["triplets"]);
    assert!(db["counts"]["valid"].as_u64().expect("valid") > 0);
    let valid = object["grasps"]["valid"].as_array().expect("valid list");
    for grasp in valid {
        assert_eq!(grasp["force_closure"], true);
        assert_eq!(grasp["contacts"].as_array().expect("contacts").len(), 3);
    }
    // With one object the scene's best is that object's best, each naming it.
    let best = db["best"].as_array().expect("scene best");
    let object_best = object["grasps"]["best"].as_array().expect("object best");
    assert_eq!(best.len(), object_best.len());
    for (scene, own) in best.iter().zip(object_best) {
        assert_eq!(scene["object"], 0);
        let mut without_object = scene.clone();
        without_object
            .as_object_mut()
            .expect("a grasp is an object")
            .remove("object");
        assert_eq!(&without_object, own);
    }
}

#[tokio::test]
async fn raw_png_body_gives_the_same_database_as_the_library_with_the_request_id_echoed() {
    let t = start(settings()).await;
    let png = spoon_png();
    let response = t
        .client
        .post(t.url("/v1/plan?friction=0.4&best=3"))
        .header("content-type", "image/png")
        .header("x-request-id", "cell-7.frame-0042")
        .body(png.clone())
        .send()
        .await
        .expect("plan answers");
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "application/json");
    assert_eq!(response.headers()["x-request-id"], "cell-7.frame-0042");
    let db: serde_json::Value = response.json().await.expect("JSON");
    assert_database(&db);
    assert_eq!(db["request_id"], "cell-7.frame-0042");
    assert_eq!(db["params"]["friction"], 0.4);
    assert_eq!(db["best"].as_array().expect("best").len(), 3);

    // The service adds nothing but the request id: the grasps are the library's.
    let params =
        graspd::params::PlanParams::from_pairs([("friction", "0.4"), ("best", "3")]).expect("params");
    let local = graspd::pipeline::plan_bytes(&png, None, &params, &graspd::decode::DecodeLimits::default())
        .expect("plans");
    let local = serde_json::to_value(&local.database).expect("JSON");
    assert_eq!(db["objects"], local["objects"]);
    assert_eq!(db["best"], local["best"]);
    assert_eq!(db["counts"], local["counts"]);
    t.shutdown().await;
}

#[tokio::test]
async fn raw_jpeg_body_plans() {
    let t = start(settings()).await;
    let gray = image::load_from_memory(&spoon_png()).expect("decodes").to_luma8();
    let jpeg = encode(image::DynamicImage::ImageLuma8(gray), ImageFormat::Jpeg);
    let response = t
        .client
        .post(t.url("/v1/plan"))
        .header("content-type", "image/jpeg")
        .body(jpeg)
        .send()
        .await
        .expect("plan answers");
    assert_eq!(response.status(), 200);
    let db: serde_json::Value = response.json().await.expect("JSON");
    assert_database(&db);
    assert_eq!(db["image"]["width"], 256);
    t.shutdown().await;
}

#[tokio::test]
async fn multipart_with_params_and_mask_uses_both() {
    let t = start(settings()).await;
    let png = spoon_mask_png();
    // The spoon's mask (non-zero = object) is the segmentation; a flat grey image would plan nothing
    // without it.
    let flat = encode(
        image::DynamicImage::ImageLuma8(image::GrayImage::from_pixel(256, 256, image::Luma([128]))),
        ImageFormat::Png,
    );
    let form = Form::new()
        .part(
            "image",
            Part::bytes(flat)
                .file_name("flat.png")
                .mime_str("image/png")
                .expect("mime"),
        )
        .part("mask", Part::bytes(png).file_name("mask.png"))
        .text(
            "params",
            r#"{"friction": 0.3, "finger_radius_px": 5, "rank_by": "robustness"}"#,
        );
    let response = t
        .client
        .post(t.url("/v1/plan?best=2"))
        .multipart(form)
        .send()
        .await
        .expect("plan answers");
    assert_eq!(response.status(), 200);
    let db: serde_json::Value = response.json().await.expect("JSON");
    assert_database(&db);
    assert_eq!(db["params"]["friction"], 0.3);
    assert_eq!(db["params"]["finger_radius_px"], 5.0);
    assert_eq!(db["params"]["rank_by"], "robustness");
    assert_eq!(db["params"]["best"], 2);
    t.shutdown().await;
}

#[tokio::test]
async fn overlay_is_a_png_of_the_image_and_its_legend_by_accept_or_by_format() {
    let t = start(settings()).await;
    for (path, accept) in [
        ("/v1/plan", "image/png"),
        ("/v1/plan?format=png", "application/json"),
    ] {
        let response = t
            .client
            .post(t.url(path))
            .header("content-type", "image/png")
            .header("accept", accept)
            .body(spoon_png())
            .send()
            .await
            .expect("plan answers");
        assert_eq!(response.status(), 200, "{path}");
        assert_eq!(response.headers()["content-type"], "image/png");
        let bytes = response.bytes().await.expect("body");
        let picture = image::load_from_memory_with_format(&bytes, ImageFormat::Png).expect("a decodable PNG");
        // The image at its size, the legend panel to its right.
        assert!(
            picture.width() > 256 && picture.height() >= 256,
            "{}x{}",
            picture.width(),
            picture.height()
        );
    }
    t.shutdown().await;
}

#[tokio::test]
async fn analyze_gives_the_known_answer_for_the_square() {
    let t = start(settings()).await;
    // docs/method.md section 5: square of side 2 centred at the origin, contacts at the midpoints of
    // left, right and bottom sides, mu = 0.5: force closure with epsilon 1/3 (rho = 1).
    let body = serde_json::json!({
        "contacts": [
            {"point": [-1.0, 0.0], "inward_normal": [1.0, 0.0]},
            {"point": [1.0, 0.0], "inward_normal": [-1.0, 0.0]},
            {"point": [0.0, 1.0], "inward_normal": [0.0, -1.0]}
        ],
        "mu": 0.5,
        "com": [0.0, 0.0],
        "rho": 1.0
    });
    let response = t
        .client
        .post(t.url("/v1/analyze"))
        .json(&body)
        .send()
        .await
        .expect("analyze answers");
    assert_eq!(response.status(), 200);
    let a: serde_json::Value = response.json().await.expect("JSON");
    assert_eq!(a["force_closure"], true);
    let eps = a["epsilon_l1"].as_f64().expect("epsilon");
    assert!((eps - 1.0 / 3.0).abs() < 1e-6, "epsilon {eps} (tolerance 1e-6)");
    assert!(a["focus"].is_array());
    assert!(a["reason"].is_null());

    let mut open = body.clone();
    open["mu"] = serde_json::json!(0.0);
    let a: serde_json::Value = t
        .client
        .post(t.url("/v1/analyze"))
        .json(&open)
        .send()
        .await
        .expect("answers")
        .json()
        .await
        .expect("JSON");
    assert_eq!(a["force_closure"], false);
    assert!(a["reason"].is_string());
    t.shutdown().await;
}

#[tokio::test]
async fn health_readiness_and_metrics_after_traffic() {
    let t = start(settings()).await;
    let health: serde_json::Value = t
        .client
        .get(t.url("/healthz"))
        .send()
        .await
        .expect("ok")
        .json()
        .await
        .expect("JSON");
    assert_eq!(health["status"], "ok");
    assert_eq!(health["plan_slots"], 2);
    let ready = t.client.get(t.url("/readyz")).send().await.expect("ok");
    assert_eq!(ready.status(), 200);

    let plan = t
        .client
        .post(t.url("/v1/plan"))
        .header("content-type", "image/png")
        .body(spoon_png())
        .send()
        .await
        .expect("plan");
    assert_eq!(plan.status(), 200);
    let refused = t
        .client
        .post(t.url("/v1/plan"))
        .header("content-type", "text/plain")
        .body("x")
        .send()
        .await
        .expect("415");
    assert_eq!(refused.status(), 415);

    let response = t.client.get(t.url("/metrics")).send().await.expect("metrics");
    assert_eq!(response.status(), 200);
    assert!(
        response.headers()["content-type"]
            .to_str()
            .expect("ascii")
            .starts_with("text/plain")
    );
    let text = response.text().await.expect("text");
    for needle in [
        r#"graspd_http_requests_total{route="/v1/plan",method="POST",status="200",cell="anonymous"}"#,
        r#"graspd_http_requests_total{route="/v1/plan",method="POST",status="415",cell="anonymous"}"#,
        "graspd_plan_duration_seconds_bucket{cell=\"anonymous\",le=\"0.1\"}",
        "graspd_plan_stage_duration_seconds_bucket{stage=\"mask\"",
        "graspd_plan_stage_duration_seconds_bucket{stage=\"planning\"",
        "graspd_triplets_evaluated_total",
        "graspd_plans_in_flight 0",
        "graspd_plan_slots 2",
    ] {
        assert!(text.contains(needle), "metrics lack {needle}:\n{text}");
    }
    let triplets: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("graspd_triplets_evaluated_total "))
        .and_then(|v| v.trim().parse().ok())
        .expect("a triplet count");
    assert!(
        triplets >= 220.0,
        "the spoon alone has 220 triplets, counted {triplets}"
    );
    t.shutdown().await;
}

#[tokio::test]
async fn docs_page_and_its_assets_are_served_without_internet() {
    let t = start(settings()).await;
    let page = t.client.get(t.url("/docs/")).send().await.expect("docs");
    assert_eq!(page.status(), 200);
    let html = page.text().await.expect("html");
    assert!(html.contains("swagger-ui"), "{html}");
    // Every script and stylesheet comes from this server: no CDN.
    assert!(
        !html.contains("https://"),
        "the docs page loads something from the internet:\n{html}"
    );
    for asset in [
        "/docs/swagger-ui-bundle.js",
        "/docs/swagger-ui.css",
        "/docs/swagger-initializer.js",
    ] {
        let r = t.client.get(t.url(asset)).send().await.expect("asset");
        assert_eq!(r.status(), 200, "{asset}");
        let body = r.text().await.expect("asset text");
        assert!(body.len() > 100, "{asset} is {} bytes", body.len());
        if asset.ends_with("initializer.js") {
            assert!(body.contains("/openapi.json"), "{body}");
        }
    }
    t.shutdown().await;
}

#[tokio::test]
async fn console_is_served_without_a_key_under_a_strict_policy_and_outside_the_document() {
    // With keys configured: the page and its files are open, only its /v1/ calls need a key.
    let t = start(keyed_settings()).await;
    for path in ["/", "/console", "/console/main.js", "/console/console.css"] {
        let r = t.client.get(t.url(path)).send().await.expect("console");
        assert_eq!(r.status(), 200, "{path}");
        let policy = r.headers()["content-security-policy"]
            .to_str()
            .expect("ascii")
            .to_string();
        for directive in [
            "default-src 'self'",
            "connect-src 'self'",
            "script-src 'self'",
            "frame-ancestors 'none'",
        ] {
            assert!(policy.contains(directive), "{path}: {policy}");
        }
        assert_eq!(r.headers()["x-content-type-options"], "nosniff");
        let body = r.text().await.expect("text");
        // Nothing from the internet: every file is this server's (the SVG namespace is a name).
        for other in ["https://", "src=\"http", "href=\"http", "url(http"] {
            assert!(!body.contains(other), "{path} loads from another origin: {other}");
        }
    }
    let html = t
        .client
        .get(t.url("/"))
        .send()
        .await
        .expect("page")
        .text()
        .await
        .expect("html");
    assert!(html.contains("/console/main.js"), "{html}");
    let missing = t
        .client
        .get(t.url("/console/nothing.js"))
        .send()
        .await
        .expect("404");
    expect_problem(missing, 404, "not_found").await;
    let plan = t.client.post(t.url("/v1/plan")).send().await.expect("plan");
    assert_eq!(plan.status(), 401);
    let document = serde_json::to_value(graspd::service::openapi()).expect("document");
    let paths = document["paths"].as_object().expect("paths");
    assert!(
        paths.keys().all(|p| p != "/" && !p.starts_with("/console")),
        "{:?}",
        paths.keys()
    );
    t.shutdown().await;
}
