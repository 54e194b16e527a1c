//! The OpenAPI document: committed copy in sync with the code, served as is, and true to the JSON the
//! server actually sends (every field of a real database and problem is declared, with its type).

use crate::helpers::*;
use graspd::service::settings::Settings;
use serde_json::Value;

fn committed() -> Value {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("openapi/openapi.json");
    let text = std::fs::read_to_string(&path).expect("openapi/openapi.json is committed");
    serde_json::from_str(&text).expect("the committed document is JSON")
}

fn generated() -> Value {
    serde_json::to_value(graspd::service::openapi()).expect("the document serialises")
}

#[test]
fn committed_openapi_matches_the_code() {
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("openapi/openapi.json");
        let text = graspd::service::openapi().to_pretty_json().expect("serialises");
        std::fs::write(path, text + "\n").expect("write openapi/openapi.json");
    }
    assert!(
        committed() == generated(),
        "openapi/openapi.json differs from the code: run `cargo run -- openapi > openapi/openapi.json` \
         (or UPDATE_OPENAPI=1 cargo test committed_openapi) and commit it"
    );
}

#[test]
fn the_document_is_openapi_3_1_and_documents_every_route_and_error() {
    let doc = generated();
    assert_eq!(doc["openapi"], "3.1.0");
    for (path, method) in [
        ("/v1/plan", "post"),
        ("/v1/analyze", "post"),
        ("/v1/plan/stereo", "post"),
        ("/v1/disparity", "post"),
        ("/healthz", "get"),
        ("/readyz", "get"),
        ("/metrics", "get"),
    ] {
        assert!(
            doc["paths"][path][method].is_object(),
            "{method} {path} is not documented"
        );
    }
    let plan = &doc["paths"]["/v1/plan"]["post"];
    for status in ["200", "400", "401", "413", "415", "422", "503"] {
        assert!(plan["responses"][status].is_object(), "/v1/plan lacks {status}");
    }
    let names: Vec<&str> = plan["parameters"]
        .as_array()
        .expect("query parameters")
        .iter()
        .filter_map(|p| p["name"].as_str())
        .collect();
    for spec in graspd::params::PARAMETERS {
        let name = spec.name;
        assert!(names.contains(&name), "query parameter {name} is not documented");
    }
    assert!(names.contains(&"format"));
    let content = &plan["requestBody"]["content"];
    for media in ["image/png", "image/jpeg", "multipart/form-data"] {
        assert!(
            content[media].is_object(),
            "request body {media} is not documented"
        );
    }
}

#[tokio::test]
async fn served_document_is_the_committed_one() {
    let t = start(settings()).await;
    let served: Value = t
        .client
        .get(t.url("/openapi.json"))
        .send()
        .await
        .expect("spec")
        .json()
        .await
        .expect("JSON");
    assert!(
        served == committed(),
        "/openapi.json differs from openapi/openapi.json"
    );
    t.shutdown().await;
}

#[tokio::test]
async fn real_responses_conform_to_their_schemas() {
    let t = start(settings()).await;
    let doc = generated();
    let db: Value = t
        .client
        .post(t.url("/v1/plan?max_rejected=5"))
        .header("content-type", "image/png")
        .body(spoon_png())
        .send()
        .await
        .expect("plan")
        .json()
        .await
        .expect("JSON");
    let mut errors = Vec::new();
    check(&doc, &schema_ref("GraspDatabase"), &db, "$", &mut errors);

    // A database with no object (empty lists, a warning) is a valid database too.
    let black = encode(
        image::DynamicImage::ImageLuma8(image::GrayImage::new(64, 64)),
        image::ImageFormat::Png,
    );
    let empty: Value = t
        .client
        .post(t.url("/v1/plan"))
        .header("content-type", "image/png")
        .body(black)
        .send()
        .await
        .expect("plan")
        .json()
        .await
        .expect("JSON");
    assert!(
        empty["objects"].as_array().is_some_and(Vec::is_empty) && empty["warnings"][0]["code"].is_string(),
        "{empty}"
    );
    check(&doc, &schema_ref("GraspDatabase"), &empty, "$empty", &mut errors);

    // Several objects, a warning naming one of them, and objects with client labels.
    let (_, scene) = post_png_json(&t, "/v1/plan?border_objects=keep&best=8", scene_png()).await;
    assert!(
        scene["objects"].as_array().is_some_and(|o| o.len() == 4)
            && scene["warnings"]
                .as_array()
                .is_some_and(|w| w.iter().any(|w| w["object"].is_u64())),
        "{scene}"
    );
    check(&doc, &schema_ref("GraspDatabase"), &scene, "$scene", &mut errors);
    let form = reqwest::multipart::Form::new()
        .part(
            "image",
            png_part(flat_png(SCENE_WIDTH, SCENE_HEIGHT, 128), "flat.png"),
        )
        .part(
            "mask",
            png_part(label_png_16(&[(LARGE_RECT, 7), (DISC, 9000)]), "labels.png"),
        );
    let (_, labelled) = post_form_json(&t, "/v1/plan", form).await;
    assert!(labelled["objects"][1]["label"].is_u64(), "{labelled}");
    check(
        &doc,
        &schema_ref("GraspDatabase"),
        &labelled,
        "$labelled",
        &mut errors,
    );

    let problem: Value = t
        .client
        .post(t.url("/v1/plan"))
        .header("content-type", "image/png")
        .body(Vec::new())
        .send()
        .await
        .expect("problem")
        .json()
        .await
        .expect("JSON");
    check(&doc, &schema_ref("Problem"), &problem, "$problem", &mut errors);

    let analysis: Value = t
        .client
        .post(t.url("/v1/analyze"))
        .json(&serde_json::json!({
            "contacts": [
                {"point": [-1.0, 0.0], "inward_normal": [1.0, 0.0]},
                {"point": [1.0, 0.0], "inward_normal": [-1.0, 0.0]},
                {"point": [0.0, 1.0], "inward_normal": [0.0, -1.0]}
            ],
            "mu": 0.5, "com": [0.0, 0.0]
        }))
        .send()
        .await
        .expect("analyze")
        .json()
        .await
        .expect("JSON");
    check(&doc, &schema_ref("Analysis"), &analysis, "$analysis", &mut errors);

    // The stereo database: the planar fields, the 3-D ones and the `stereo` part.
    let scene = crate::scene::Scene::new();
    let pair = |x: f64| {
        encode(
            image::DynamicImage::ImageLuma8(scene.render(x)),
            image::ImageFormat::Png,
        )
    };
    let cal = crate::scene::CAL;
    let form = reqwest::multipart::Form::new()
        .part("left", reqwest::multipart::Part::bytes(pair(0.0)))
        .part("right", reqwest::multipart::Part::bytes(pair(cal.baseline_m)))
        .text(
            "calibration",
            serde_json::json!({"fx": cal.fx, "fy": cal.fy, "cx": cal.cx, "cy": cal.cy, "baseline_m": cal.baseline_m})
                .to_string(),
        )
        .text("params", r#"{"num_disparities": 96, "max_rejected": 3}"#);
    let stereo: Value = t
        .client
        .post(t.url("/v1/plan/stereo"))
        .multipart(form)
        .send()
        .await
        .expect("stereo plan")
        .json()
        .await
        .expect("JSON");
    assert!(
        stereo["objects"][0]["grasps"]["best"][0]["contacts"][0]["point_m"].is_array()
            && stereo["best"][0]["contacts"][0]["point_m"].is_array(),
        "{}",
        stereo["stereo"]
    );
    check(
        &doc,
        &schema_ref("StereoDatabase"),
        &stereo,
        "$stereo",
        &mut errors,
    );
    assert!(
        errors.is_empty(),
        "responses differ from the schema:\n{}",
        errors.join("\n")
    );
    t.shutdown().await;
}

/// See: issue 7 (schemathesis). utoipa documents a `Vec<u8>` as an array of integers, which makes
/// generated clients send JSON-like lists as images and leave out empty parts: every image body,
/// image part and PNG answer is a binary string.
#[test]
fn image_bodies_parts_and_png_answers_are_documented_as_binary_strings() {
    let doc = generated();
    let is_binary = |schema: &Value| {
        let schema = resolve(&doc, schema);
        schema["type"] == "string" && schema["format"] == "binary"
    };
    let mut wrong = Vec::new();
    for (path, item) in doc["paths"].as_object().expect("paths") {
        let Some(op) = item["post"].as_object() else {
            continue;
        };
        let bodies = op["requestBody"]["content"]
            .as_object()
            .cloned()
            .unwrap_or_default();
        for (media, content) in &bodies {
            if (media.starts_with("image/") || media == "application/octet-stream")
                && !is_binary(&content["schema"])
            {
                wrong.push(format!("{path} request body {media}"));
            }
        }
        for (status, response) in op["responses"].as_object().expect("responses") {
            if let Some(png) = response["content"].get("image/png")
                && !is_binary(&png["schema"])
            {
                wrong.push(format!("{path} {status} image/png answer"));
            }
        }
    }
    for (form, parts) in [
        ("PlanForm", &["image", "mask", "background"][..]),
        ("StereoForm", &["left", "right"][..]),
        ("DisparityForm", &["left", "right"][..]),
    ] {
        for part in parts {
            let schema = &doc["components"]["schemas"][form]["properties"][part];
            // An optional part is `oneOf: [binary, null]`.
            let fits = is_binary(schema)
                || schema["oneOf"]
                    .as_array()
                    .is_some_and(|options| options.iter().any(is_binary));
            if !fits {
                wrong.push(format!("{form}.{part}: {schema}"));
            }
        }
    }
    assert!(wrong.is_empty(), "not binary strings: {wrong:#?}");
}

/// See: issue 7 (schemathesis), for `/v1/plan/stereo` and `/v1/disparity`. Each endpoint's `format` enum is what the server takes: every listed value gets past the query
/// check (the empty form is refused for its parts instead), and nothing else does.
#[tokio::test]
async fn every_format_parameter_lists_exactly_the_values_the_server_takes() {
    let t = start(settings()).await;
    let doc = generated();
    let mut checked = 0;
    for path in ["/v1/plan", "/v1/plan/stereo", "/v1/disparity"] {
        let parameters = doc["paths"][path]["post"]["parameters"]
            .as_array()
            .expect("parameters");
        let format = parameters
            .iter()
            .find(|p| p["name"] == "format")
            .unwrap_or_else(|| panic!("{path} documents no format parameter"));
        let values: Vec<&str> = format["schema"]["enum"]
            .as_array()
            .unwrap_or_else(|| panic!("{path}: format has no enum"))
            .iter()
            .filter_map(Value::as_str)
            .collect();
        assert!(values.len() >= 2, "{path}: {values:?}");
        for value in values.iter().copied().chain(["gif", ""]) {
            let response = t
                .client
                .post(t.url(&format!("{path}?format={value}")))
                .multipart(reqwest::multipart::Form::new().text("params", "{}"))
                .send()
                .await
                .expect("answers");
            let status = response.status().as_u16();
            let body: Value = response.json().await.expect("a problem body");
            let refused_for_format =
                status == 422 && body["detail"].as_str().is_some_and(|d| d.contains("format"));
            assert_eq!(
                refused_for_format,
                !values.contains(&value),
                "{path}?format={value}: {status} {body}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 12);
    t.shutdown().await;
}

/// See: issue 7 (schemathesis). `/v1/analyze`'s schema bounds are the enforced ones, at both ends: mu up
/// to `MAX_ANALYZE_FRICTION` (min_friction's search limit), 3 to `MAX_CONTACTS` contacts.
#[tokio::test]
async fn analyze_bounds_in_the_document_are_the_ones_the_server_enforces() {
    use graspd::analyze::MAX_ANALYZE_FRICTION as MAX_FRICTION;
    use graspd::closure::MAX_CONTACTS;
    let doc = generated();
    let request = &doc["components"]["schemas"]["AnalyzeRequest"]["properties"];
    assert_eq!(request["mu"]["minimum"].as_f64(), Some(0.0));
    assert_eq!(request["mu"]["maximum"].as_f64(), Some(MAX_FRICTION));
    assert_eq!(request["contacts"]["minItems"].as_u64(), Some(2));
    assert_eq!(
        request["contacts"]["maxItems"].as_u64(),
        Some(MAX_CONTACTS as u64)
    );
    assert_eq!(request["rho"]["exclusiveMinimum"].as_f64(), Some(0.0));

    let t = start(settings()).await;
    // Fingers on a regular polygon about the origin, pointing at it.
    let ring = |n: usize| -> Vec<Value> {
        (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                serde_json::json!({"point": [a.cos(), a.sin()], "inward_normal": [-a.cos(), -a.sin()]})
            })
            .collect()
    };
    for (contacts, mu, status) in [
        (3, MAX_FRICTION, 200),
        (3, MAX_FRICTION * 1.000_001, 422),
        (3, 0.0, 200),
        (MAX_CONTACTS, 0.5, 200),
        (MAX_CONTACTS + 1, 0.5, 422),
        (2, 0.5, 200),
        (1, 0.5, 422),
    ] {
        let response = t
            .client
            .post(t.url("/v1/analyze"))
            .json(&serde_json::json!({"contacts": ring(contacts), "mu": mu, "com": [0.0, 0.0]}))
            .send()
            .await
            .expect("answers");
        assert_eq!(
            response.status().as_u16(),
            status,
            "{contacts} contacts at mu = {mu}: {}",
            response.text().await.unwrap_or_default()
        );
    }
    t.shutdown().await;
}

fn schema_ref(name: &str) -> Value {
    serde_json::json!({ "$ref": format!("#/components/schemas/{name}") })
}

/// A small JSON Schema check, strict where it matters for a contract: every key the server sends
/// must be declared, every required key must be there, and every value must have a declared type.
fn check(doc: &Value, schema: &Value, value: &Value, path: &str, errors: &mut Vec<String>) {
    if let Some(r) = schema["$ref"].as_str() {
        let name = r.trim_start_matches("#/components/schemas/");
        let target = &doc["components"]["schemas"][name];
        if target.is_null() {
            errors.push(format!("{path}: dangling $ref {r}"));
        } else {
            check(doc, target, value, path, errors);
        }
        return;
    }
    if let Some(all) = schema["allOf"].as_array() {
        // Flattened structs: the keys of all parts together.
        let mut merged = serde_json::Map::new();
        let mut required = Vec::new();
        for part in all {
            let part = resolve(doc, part);
            if let Some(props) = part["properties"].as_object() {
                merged.extend(props.clone());
            }
            if let Some(r) = part["required"].as_array() {
                required.extend(r.clone());
            }
        }
        let combined = serde_json::json!({"type": "object", "properties": merged, "required": required});
        check(doc, &combined, value, path, errors);
        return;
    }
    for key in ["oneOf", "anyOf"] {
        if let Some(options) = schema[key].as_array() {
            let fits = options.iter().any(|o| {
                let mut e = Vec::new();
                check(doc, o, value, path, &mut e);
                e.is_empty()
            });
            if !fits {
                errors.push(format!("{path}: {value} fits none of {key} {schema}"));
            }
            return;
        }
    }
    if let Some(options) = schema["enum"].as_array()
        && !options.contains(value)
    {
        errors.push(format!("{path}: {value} is not one of {options:?}"));
    }
    let types: Vec<&str> = match &schema["type"] {
        Value::String(t) => vec![t.as_str()],
        Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    };
    if types.is_empty() {
        return;
    }
    let actual = match value {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(n) if n.is_u64() || n.is_i64() => "integer",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    };
    let fits = types.contains(&actual) || (actual == "integer" && types.contains(&"number"));
    if !fits {
        errors.push(format!("{path}: {actual} where the schema says {types:?}"));
        return;
    }
    match value {
        Value::Object(map) => {
            let props = schema["properties"].as_object();
            let additional = &schema["additionalProperties"];
            for (k, v) in map {
                match props.and_then(|p| p.get(k)) {
                    Some(s) => check(doc, s, v, &format!("{path}.{k}"), errors),
                    None if additional.is_object() => {
                        check(doc, additional, v, &format!("{path}.{k}"), errors)
                    }
                    None => errors.push(format!("{path}.{k}: sent but not declared")),
                }
            }
            for r in schema["required"].as_array().into_iter().flatten() {
                if let Some(r) = r.as_str()
                    && !map.contains_key(r)
                {
                    errors.push(format!("{path}.{r}: required but not sent"));
                }
            }
        }
        Value::Array(items) => {
            if let Some(n) = schema["minItems"].as_u64()
                && (items.len() as u64) < n
            {
                errors.push(format!("{path}: {} items, fewer than {n}", items.len()));
            }
            if let Some(n) = schema["maxItems"].as_u64()
                && (items.len() as u64) > n
            {
                errors.push(format!("{path}: {} items, more than {n}", items.len()));
            }
            if !schema["items"].is_null() {
                for (i, item) in items.iter().enumerate() {
                    check(doc, &schema["items"], item, &format!("{path}[{i}]"), errors);
                }
            }
        }
        _ => {}
    }
}

fn resolve<'a>(doc: &'a Value, schema: &'a Value) -> &'a Value {
    match schema["$ref"].as_str() {
        Some(r) => &doc["components"]["schemas"][r.trim_start_matches("#/components/schemas/")],
        None => schema,
    }
}

/// `x-graspd-value` (the console's form is made from it) says what the server takes: each number's
/// and integer's bounds, open or closed, and each choice, sent in the query string of `/v1/plan`.
#[tokio::test]
async fn every_documented_value_range_is_the_one_the_server_enforces() {
    let doc = generated();
    // A server's `max_triplets` setting is the ceiling of the parameter (1,000,000 by default):
    // here it is the table's own bound, so that every bound checked is the document's.
    let t = start(Settings {
        max_triplets: 100_000_000,
        ..settings()
    })
    .await;
    let png = polygon_png(6, 64);
    let status = |name: String, value: String| {
        let (t, png) = (&t, png.clone());
        async move {
            let response = t
                .client
                // Names and values are plain: letters, digits, `_`, `-` and `.`.
                .post(t.url(&format!("/v1/plan?{name}={value}&max_valid=0")))
                .header("content-type", "image/png")
                .body(png)
                .send()
                .await
                .expect("answers");
            response.status().as_u16()
        }
    };
    let parameters = doc["paths"]["/v1/plan"]["post"]["parameters"]
        .as_array()
        .expect("parameters");
    let mut checked = 0;
    for p in parameters {
        let (name, value) = (p["name"].as_str().expect("name"), &p["x-graspd-value"]);
        if value.is_null() || name == "max_valid" {
            continue;
        }
        let mut cases: Vec<(String, bool)> = Vec::new();
        if let Some(choices) = value["enum"].as_array() {
            for c in choices {
                cases.push((c.to_string().trim_matches('"').to_string(), true));
            }
            cases.push(("not-one-of-them".to_string(), false));
        } else if let (Some(lo), Some(hi)) = (value["minimum"].as_f64(), value["maximum"].as_f64()) {
            let integer = value["type"] == "integer";
            let step = if integer { 1.0 } else { hi.abs().max(1.0) * 1e-6 };
            let open = |key: &str| value[key].as_bool().unwrap_or(false);
            cases.push((lo.to_string(), !open("exclusiveMinimum")));
            cases.push((hi.to_string(), !open("exclusiveMaximum")));
            cases.push(((lo - step).to_string(), false));
            cases.push(((hi + step).to_string(), false));
        }
        for (text, taken) in cases {
            let got = status(name.to_string(), text.clone()).await;
            assert_eq!(got != 422, taken, "{name}={text}: {got}, documented {value}");
            checked += 1;
        }
    }
    assert!(checked > 50, "only {checked} values checked");
    t.shutdown().await;
}
