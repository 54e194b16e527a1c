//! Scenes of several objects over HTTP (issue 14): `objects=all|largest`, `at`, `max_objects`,
//! `border_objects`, label masks, the `background` part, and the scene's `best`, on a drawn scene
//! whose objects, sizes and centres are known (helpers: three separated shapes and one on the
//! border, bright on a dark table).

use crate::helpers::*;
use reqwest::multipart::Form;
use serde_json::Value;

/// Centroids are compared to the drawn shapes' within this many px: the blur is symmetric, so the
/// segmented shape's centre stays within a fraction of a pixel of the drawn one.
const CENTROID_TOLERANCE_PX: f64 = 1.0;

fn objects(db: &Value) -> &Vec<Value> {
    db["objects"].as_array().expect("an objects list")
}

fn ids(db: &Value) -> Vec<u64> {
    objects(db)
        .iter()
        .map(|o| o["id"].as_u64().expect("an integer id"))
        .collect()
}

fn warning_codes(db: &Value) -> Vec<&str> {
    db["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .filter_map(|w| w["code"].as_str())
        .collect()
}

/// The object's centroid is the shape's, within [`CENTROID_TOLERANCE_PX`].
fn assert_is(object: &Value, shape: Shape, what: &str) {
    let [x, y] = shape.centroid();
    let c = &object["centroid"];
    let (cx, cy) = (c[0].as_f64().expect("x"), c[1].as_f64().expect("y"));
    assert!(
        (cx - x).abs() <= CENTROID_TOLERANCE_PX && (cy - y).abs() <= CENTROID_TOLERANCE_PX,
        "{what}: object {} has its centroid at ({cx}, {cy}), the shape's is ({x}, {y}) (tolerance \
         {CENTROID_TOLERANCE_PX} px)",
        object["id"]
    );
}

/// The problem+json answer of a 422 at the `at` check.
async fn expect_at_outside(request: reqwest::RequestBuilder) {
    let response = request.send().await.expect("answers");
    let body = expect_problem(response, 422, "at_outside_image").await;
    let detail = body["detail"].as_str().expect("detail");
    assert!(
        detail.contains("200x150"),
        "the detail gives the image size: {detail}"
    );
}

#[tokio::test]
async fn objects_all_plans_every_separated_object_largest_first_and_the_border_one_is_background() {
    let t = start(settings()).await;
    let (status, db) = post_png_json(&t, "/v1/plan", scene_png()).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(db["api_version"], "2");
    assert_eq!(db["params"]["objects"], "all");
    assert_eq!(db["params"]["border_objects"], "drop");
    assert_eq!(ids(&db), [0, 1, 2]);
    for (object, shape) in objects(&db).iter().zip(SEPARATED) {
        assert_is(object, shape, "objects=all");
        assert!(
            object.get("label").is_none(),
            "segmented objects carry no label: {object}"
        );
    }
    let areas: Vec<f64> = objects(&db)
        .iter()
        .map(|o| o["area_px"].as_f64().expect("area"))
        .collect();
    assert!(
        areas.windows(2).all(|w| w[0] > w[1]),
        "ids follow the area: {areas:?}"
    );
    let counts = &db["counts"];
    assert_eq!(counts["objects_found"], 3, "{counts}");
    assert_eq!(counts["objects_planned"], 3, "{counts}");
    assert_eq!(counts["border_dropped"], 1, "{counts}");
    let triplets: u64 = objects(&db)
        .iter()
        .map(|o| o["counts"]["triplets"].as_u64().expect("triplets"))
        .sum();
    assert_eq!(counts["triplets"], triplets);
    assert!(
        !warning_codes(&db).contains(&"object_touches_border"),
        "{}",
        db["warnings"]
    );

    // objects=largest: the same object 0, planned the same, and the others only counted.
    let (status, largest) = post_png_json(&t, "/v1/plan?objects=largest", scene_png()).await;
    assert_eq!(status, 200, "{largest}");
    assert_eq!(ids(&largest), [0]);
    assert_eq!(largest["objects"][0], db["objects"][0]);
    assert_eq!(largest["counts"]["objects_found"], 3);
    assert_eq!(largest["counts"]["objects_planned"], 1);
    t.shutdown().await;
}

#[tokio::test]
async fn at_plans_only_the_object_under_the_pixel_with_its_all_objects_id() {
    let t = start(settings()).await;
    let (_, all) = post_png_json(&t, "/v1/plan", scene_png()).await;
    for (id, shape) in SEPARATED.iter().enumerate() {
        let (x, y) = shape.inner_pixel();
        let (status, db) = post_png_json(&t, &format!("/v1/plan?at={x},{y}"), scene_png()).await;
        assert_eq!(status, 200, "at={x},{y}: {db}");
        assert_eq!(ids(&db), [id as u64], "at={x},{y}");
        assert_eq!(
            db["objects"][0], all["objects"][id],
            "at={x},{y}: the same object, planned the same"
        );
        assert_eq!(db["params"]["at"], serde_json::json!([x, y]));
        assert_eq!(db["counts"]["objects_found"], 3);
        // The scene's best is that object's.
        let best = db["best"].as_array().expect("best");
        assert!(best.iter().all(|g| g["object"] == id), "{best:?}");
    }
    // The same through the params part, as a JSON array.
    let (x, y) = DISC.inner_pixel();
    let form = Form::new()
        .part("image", png_part(scene_png(), "scene.png"))
        .text("params", format!(r#"{{"at": [{x}, {y}]}}"#));
    let (status, db) = post_form_json(&t, "/v1/plan", form).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(ids(&db), [1]);
    t.shutdown().await;
}

#[tokio::test]
async fn at_on_the_background_is_200_with_a_warning_and_outside_the_image_is_422() {
    let t = start(settings()).await;
    // The table, and the corner pixel of the border object (background under border_objects=drop).
    for at in ["5,140", "199,149"] {
        let (status, db) = post_png_json(&t, &format!("/v1/plan?at={at}"), scene_png()).await;
        assert_eq!(status, 200, "at={at}: {db}");
        assert!(objects(&db).is_empty(), "at={at}: {}", db["objects"]);
        assert!(db["best"].as_array().expect("best").is_empty());
        assert_eq!(db["counts"]["objects_found"], 3);
        assert_eq!(db["counts"]["objects_planned"], 0);
        assert!(
            warning_codes(&db).contains(&"no_object_at"),
            "at={at}: {}",
            db["warnings"]
        );
    }
    for at in ["200,10", "10,150", "4000000000,0"] {
        expect_at_outside(
            t.client
                .post(t.url(&format!("/v1/plan?at={at}")))
                .header("content-type", "image/png")
                .body(scene_png()),
        )
        .await;
    }
    let form = Form::new()
        .part("image", png_part(scene_png(), "scene.png"))
        .text("params", r#"{"at": "200,149"}"#);
    expect_at_outside(t.client.post(t.url("/v1/plan")).multipart(form)).await;
    t.shutdown().await;
}

#[tokio::test]
async fn max_objects_keeps_the_largest_with_a_warning() {
    let t = start(settings()).await;
    let (_, all) = post_png_json(&t, "/v1/plan", scene_png()).await;
    let (status, db) = post_png_json(&t, "/v1/plan?max_objects=2", scene_png()).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(ids(&db), [0, 1]);
    assert_eq!(db["objects"][0], all["objects"][0]);
    assert_eq!(db["objects"][1], all["objects"][1]);
    assert_eq!(db["counts"]["objects_found"], 3);
    assert_eq!(db["counts"]["objects_planned"], 2);
    let warning = db["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .find(|w| w["code"] == "max_objects_reached")
        .unwrap_or_else(|| panic!("no max_objects_reached warning: {}", db["warnings"]));
    assert!(
        warning["message"].as_str().expect("message").contains('3'),
        "the message gives the number found: {warning}"
    );
    // At the number found, nothing is cut and nothing is said.
    let (_, db) = post_png_json(&t, "/v1/plan?max_objects=3", scene_png()).await;
    assert_eq!(ids(&db), [0, 1, 2]);
    assert!(
        !warning_codes(&db).contains(&"max_objects_reached"),
        "{}",
        db["warnings"]
    );
    t.shutdown().await;
}

#[tokio::test]
async fn border_objects_keep_plans_the_border_object_and_numbers_it_by_area() {
    let t = start(settings()).await;
    let (status, db) = post_png_json(&t, "/v1/plan?border_objects=keep", scene_png()).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(ids(&db), [0, 1, 2, 3]);
    for (object, shape) in objects(&db).iter().zip(ALL_BY_AREA) {
        // The border object's contour follows the image edge there: its pixels are the drawn ones.
        assert_is(object, shape, "border_objects=keep");
    }
    assert_eq!(db["counts"]["objects_found"], 4);
    assert_eq!(db["counts"]["border_dropped"], 0);
    let touching: Vec<&Value> = db["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .filter(|w| w["code"] == "object_touches_border")
        .collect();
    assert_eq!(touching.len(), 1, "{}", db["warnings"]);
    assert_eq!(touching[0]["object"], 1, "the warning names the border object");
    // `at` on it now finds it, under its keep-numbering id.
    let (_, at) = post_png_json(&t, "/v1/plan?border_objects=keep&at=199,149", scene_png()).await;
    assert_eq!(ids(&at), [1]);
    assert_eq!(at["objects"][0], db["objects"][1]);
    // drop, said explicitly, is the default.
    let (_, dropped) = post_png_json(&t, "/v1/plan?border_objects=drop", scene_png()).await;
    assert_eq!(ids(&dropped), [0, 1, 2]);
    assert_eq!(dropped["counts"]["border_dropped"], 1);
    t.shutdown().await;
}

/// The objects of a label mask sent with a flat image (on which segmentation finds nothing):
/// `(label, shape)` by id.
fn labelled(db: &Value) -> Vec<(u64, &Value)> {
    objects(db)
        .iter()
        .map(|o| (o["label"].as_u64().unwrap_or_else(|| panic!("no label: {o}")), o))
        .collect()
}

fn mask_form(mask: Vec<u8>) -> Form {
    Form::new()
        .part(
            "image",
            png_part(flat_png(SCENE_WIDTH, SCENE_HEIGHT, 128), "flat.png"),
        )
        .part("mask", png_part(mask, "labels.png"))
}

#[tokio::test]
async fn a_label_mask_gives_one_object_per_label_with_its_value_and_no_border_rule() {
    let t = start(settings()).await;
    // The flat image alone has no object: everything below comes from the masks.
    let (_, flat) = post_png_json(&t, "/v1/plan", flat_png(SCENE_WIDTH, SCENE_HEIGHT, 128)).await;
    assert!(objects(&flat).is_empty(), "{flat}");

    // 16-bit labels, the border object among them: a client's labels are its own decision.
    let sixteen = label_png_16(&[
        (LARGE_RECT, 1000),
        (DISC, 65535),
        (SMALL_RECT, 2000),
        (BORDER_RECT, 300),
    ]);
    let (status, db) = post_form_json(&t, "/v1/plan", mask_form(sixteen)).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(ids(&db), [0, 1, 2, 3]);
    let got = labelled(&db);
    for ((label, object), (shape, expected)) in got.iter().zip([
        (LARGE_RECT, 1000),
        (BORDER_RECT, 300),
        (DISC, 65535),
        (SMALL_RECT, 2000),
    ]) {
        assert_eq!(*label, expected, "16-bit labels, by area");
        assert_is(object, shape, "16-bit label");
    }
    assert_eq!(db["counts"]["border_dropped"], 0);

    // 8-bit labels, three objects.
    let eight = label_png_8(&[(LARGE_RECT, 10), (DISC, 20), (SMALL_RECT, 30)]);
    let (status, db) = post_form_json(&t, "/v1/plan", mask_form(eight)).await;
    assert_eq!(status, 200, "{db}");
    let labels: Vec<u64> = labelled(&db).iter().map(|(l, _)| *l).collect();
    assert_eq!(labels, [10, 20, 30]);
    for (object, shape) in objects(&db).iter().zip(SEPARATED) {
        assert_is(object, shape, "8-bit label");
    }
    // A labelled object is planned as the same pixels segmented without blur: field for field,
    // bar its label.
    let (_, segmented) = post_png_json(&t, "/v1/plan?blur_sigma=0", scene_png()).await;
    let mut from_label = db["objects"][0].clone();
    from_label.as_object_mut().expect("an object").remove("label");
    assert_eq!(from_label, segmented["objects"][0]);

    // Colour labels: each RGB colour one object, its label the colour as 0xRRGGBB.
    let colour = label_png_rgb(&[
        (LARGE_RECT, [255, 0, 0]),
        (DISC, [0, 255, 0]),
        (SMALL_RECT, [0, 0, 255]),
    ]);
    let (status, db) = post_form_json(&t, "/v1/plan", mask_form(colour)).await;
    assert_eq!(status, 200, "{db}");
    let labels: Vec<u64> = labelled(&db).iter().map(|(l, _)| *l).collect();
    assert_eq!(labels, [0xFF0000, 0x00FF00, 0x0000FF]);
    t.shutdown().await;
}

#[tokio::test]
async fn a_binary_mask_stays_one_object_and_a_label_in_pieces_is_its_largest_with_a_warning() {
    let t = start(settings()).await;
    let one = label_png_8(&[(DISC, 255)]);
    let (status, db) = post_form_json(&t, "/v1/plan", mask_form(one)).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(ids(&db), [0]);
    assert_eq!(db["objects"][0]["label"], 255);
    assert_is(&db["objects"][0], DISC, "binary mask");
    assert!(!warning_codes(&db).contains(&"label_split"), "{}", db["warnings"]);

    // Three separate pieces of one value: one object, the largest piece.
    let pieces = label_png_8(&[(LARGE_RECT, 255), (DISC, 255), (SMALL_RECT, 255)]);
    let (status, db) = post_form_json(&t, "/v1/plan", mask_form(pieces)).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(ids(&db), [0]);
    assert_eq!(db["counts"]["objects_found"], 1);
    assert_is(&db["objects"][0], LARGE_RECT, "a label in pieces");
    let split = db["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .find(|w| w["code"] == "label_split")
        .unwrap_or_else(|| panic!("no label_split warning: {}", db["warnings"]));
    assert!(
        split["message"].as_str().expect("message").contains("255"),
        "the warning names the label: {split}"
    );
    t.shutdown().await;
}

#[tokio::test]
async fn a_background_part_of_the_same_size_is_taken_and_of_another_size_is_422() {
    let t = start(settings()).await;
    let (_, plain) = post_png_json(&t, "/v1/plan", scene_png()).await;
    // The empty table from the same camera: the objects are what differs from it. Whether the
    // objects come from the reference picture or from segmenting the image alone, the three
    // separated ones are found where they were drawn.
    let form = Form::new()
        .part("image", png_part(scene_png(), "scene.png"))
        .part(
            "background",
            png_part(flat_png(SCENE_WIDTH, SCENE_HEIGHT, 30), "empty.png"),
        );
    let (status, db) = post_form_json(&t, "/v1/plan", form).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(db["api_version"], "2");
    assert_eq!(ids(&db), ids(&plain));
    for (object, shape) in objects(&db).iter().zip(SEPARATED) {
        assert_is(object, shape, "with a background");
    }

    for (width, height) in [(SCENE_WIDTH, SCENE_HEIGHT + 1), (100, 75)] {
        let form = Form::new()
            .part("image", png_part(scene_png(), "scene.png"))
            .part("background", png_part(flat_png(width, height, 30), "empty.png"));
        let response = t
            .client
            .post(t.url("/v1/plan"))
            .multipart(form)
            .send()
            .await
            .expect("answers");
        let body = expect_problem(response, 422, "background_size_mismatch").await;
        let detail = body["detail"].as_str().expect("detail");
        assert!(
            detail.contains(&format!("{width}x{height}")) && detail.contains("200x150"),
            "the detail gives both sizes: {detail}"
        );
    }
    t.shutdown().await;
}

/// Each object's `best` with its object id, merged by score (highest first), ties by object id
/// then region ids, the first `k`: what the scene's `best` must be.
fn merged_best(db: &Value, k: usize) -> Vec<Value> {
    let mut all: Vec<(f64, u64, Vec<u64>, Value)> = Vec::new();
    for object in objects(db) {
        let id = object["id"].as_u64().expect("id");
        for grasp in object["grasps"]["best"].as_array().expect("best") {
            let score = grasp["quality"]["score"]
                .as_f64()
                .expect("a best grasp has a score");
            let regions = grasp["regions"]
                .as_array()
                .expect("regions")
                .iter()
                .map(|r| r.as_u64().expect("region id"))
                .collect();
            let mut named = serde_json::Map::new();
            named.insert("object".into(), id.into());
            named.extend(grasp.as_object().expect("a grasp object").clone());
            all.push((score, id, regions, Value::Object(named)));
        }
    }
    all.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    all.into_iter().take(k).map(|(_, _, _, g)| g).collect()
}

#[tokio::test]
async fn the_scene_best_is_the_top_of_every_objects_best_merged_by_score() {
    let t = start(settings()).await;
    for (query, k) in [
        ("best=20", 20),
        ("best=3", 3),
        ("best=20&rank_by=robustness", 20),
        ("best=6&max_valid=0&border_objects=keep", 6),
        // Room for every valid grasp: each object with one contributes.
        ("best=10000&max_valid=0", 10000),
    ] {
        let (status, db) = post_png_json(&t, &format!("/v1/plan?{query}"), scene_png()).await;
        assert_eq!(status, 200, "{query}: {db}");
        let best = db["best"].as_array().expect("best");
        let valid = db["counts"]["valid"].as_u64().expect("valid") as usize;
        assert_eq!(best.len(), k.min(valid), "{query}: min(best, valid) entries");
        assert_eq!(*best, merged_best(&db, k), "{query}");
        // Listed in full, each scene-best grasp is the object's own (field for field, bar `object`).
        for grasp in best {
            let object = &objects(&db)
                .iter()
                .find(|o| o["id"] == grasp["object"])
                .expect("names a planned object");
            let own = object["grasps"]["best"]
                .as_array()
                .expect("best")
                .iter()
                .find(|g| g["id"] == grasp["id"])
                .expect("in its object's best");
            assert_eq!(own["contacts"], grasp["contacts"], "{query}");
        }
        if k >= valid {
            let contributing: std::collections::BTreeSet<u64> =
                best.iter().filter_map(|g| g["object"].as_u64()).collect();
            let with_grasps: std::collections::BTreeSet<u64> = objects(&db)
                .iter()
                .filter(|o| o["counts"]["valid"].as_u64() > Some(0))
                .filter_map(|o| o["id"].as_u64())
                .collect();
            assert_eq!(contributing, with_grasps, "{query}");
            assert!(
                contributing.len() >= 2,
                "{query}: the merge is exercised across objects: {contributing:?}"
            );
        }
    }
    t.shutdown().await;
}

#[tokio::test]
async fn the_overlay_of_a_scene_is_a_png_of_the_image_and_its_legend() {
    let t = start(settings()).await;
    let response = t
        .client
        .post(t.url("/v1/plan?format=png&border_objects=keep"))
        .header("content-type", "image/png")
        .body(scene_png())
        .send()
        .await
        .expect("answers");
    assert_eq!(response.status(), 200);
    assert_eq!(response.headers()["content-type"], "image/png");
    let picture = image::load_from_memory(&response.bytes().await.expect("body")).expect("a PNG");
    assert!(
        picture.width() > SCENE_WIDTH && picture.height() >= SCENE_HEIGHT,
        "{}x{}",
        picture.width(),
        picture.height()
    );
    t.shutdown().await;
}

#[tokio::test]
async fn touching_coins_are_split_unless_split_touching_is_off() {
    let t = start(settings()).await;
    let coins = std::fs::read(data_dir().join("scenes/coins_cloth/rgb.png")).expect("the coin scene");
    // The surface window narrower than the gaps between the coins (the default, half the
    // shorter side, takes the cloth among them for an object).
    let query = "/v1/plan?max_valid=0&best=0&surface_scale_px=60";
    let (status, split) = post_png_json(&t, query, coins.clone()).await;
    assert_eq!(status, 200, "{split}");
    assert_eq!(split["params"]["split_touching"], "on", "on is the default");
    let (status, whole) = post_png_json(&t, &format!("{query}&split_touching=off"), coins).await;
    assert_eq!(status, 200, "{whole}");
    assert_eq!(whole["params"]["split_touching"], "off");
    let (n_split, n_whole) = (objects(&split).len(), objects(&whole).len());
    assert!(
        n_whole < n_split,
        "split_touching=off: {n_whole} objects, the default: {n_split}"
    );
    t.shutdown().await;
}

/// A 240 x 180 grey table (with a little deterministic grain) holding a red box and a blue disc
/// that touch.
fn box_and_can_png() -> Vec<u8> {
    let rgb = image::RgbImage::from_fn(240, 180, |x, y| {
        let (fx, fy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
        let grain = ((x * 7 + y * 13) % 5) as u8;
        if (40.0..110.0).contains(&fx) && (50.0..130.0).contains(&fy) {
            image::Rgb([200 + grain, 40, 35])
        } else if (fx - 140.0).powi(2) + (fy - 90.0).powi(2) <= 30.0 * 30.0 {
            image::Rgb([40, 60 + grain, 190])
        } else {
            image::Rgb([150 + grain, 140, 125])
        }
    });
    encode(image::DynamicImage::ImageRgb8(rgb), image::ImageFormat::Png)
}

#[tokio::test]
async fn touching_parts_of_different_colours_are_two_objects_unless_split_touching_is_off() {
    let t = start(settings()).await;
    let query = "/v1/plan?max_valid=0&best=1";
    let (status, split) = post_png_json(&t, query, box_and_can_png()).await;
    assert_eq!(status, 200, "{split}");
    let (status, whole) = post_png_json(&t, &format!("{query}&split_touching=off"), box_and_can_png()).await;
    assert_eq!(status, 200, "{whole}");
    assert_eq!((objects(&split).len(), objects(&whole).len()), (2, 1));
    // The box (70 x 80 = 5600 px) is the larger part and the disc (pi 30^2 = 2827 px) the
    // other; the cut follows the colour boundary to within a few pixels of its length.
    let areas: Vec<f64> = objects(&split)
        .iter()
        .map(|o| o["area_px"].as_f64().expect("an area"))
        .collect();
    assert!(
        (areas[0] - 5600.0).abs() < 200.0 && (areas[1] - 2827.0).abs() < 200.0,
        "{areas:?}"
    );
    t.shutdown().await;
}
