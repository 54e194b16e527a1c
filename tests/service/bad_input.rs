//! Bad input over HTTP, table-driven: every case gets its documented 4xx and problem+json with its
//! code, none a 5xx, and the server keeps serving afterwards.

use crate::helpers::*;
use reqwest::multipart::{Form, Part};
use std::io::{Read, Write};

/// A PNG whose header claims 100,000 x 100,000 pixels (a decompression bomb's header): the signature,
/// then an IHDR chunk with a correct CRC, and nothing else.
fn bomb_png() -> Vec<u8> {
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(b"IHDR");
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
    let mut out = vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    out.extend_from_slice(&13u32.to_be_bytes());
    out.extend_from_slice(&ihdr);
    out.extend_from_slice(&crc32(&ihdr).to_be_bytes());
    out
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

enum Body {
    Raw(&'static str, Vec<u8>),
    None,
    Form(Form),
    /// A multipart body written by hand, with its content type.
    Manual(String, Vec<u8>),
    Json(serde_json::Value),
}

struct Case {
    name: &'static str,
    method: reqwest::Method,
    path: &'static str,
    body: Body,
    status: u16,
    code: &'static str,
}

fn cases() -> Vec<Case> {
    let spoon = spoon_png();
    let truncated = spoon[..spoon.len() / 2].to_vec();
    let small_mask = encode(
        image::DynamicImage::ImageLuma8(image::GrayImage::new(10, 10)),
        image::ImageFormat::Png,
    );
    let square = serde_json::json!([
        {"point": [-1.0, 0.0], "inward_normal": [1.0, 0.0]},
        {"point": [1.0, 0.0], "inward_normal": [-1.0, 0.0]},
        {"point": [0.0, 1.0], "inward_normal": [0.0, -1.0]}
    ]);
    let post = reqwest::Method::POST;
    let case = |name, path, body, status, code| Case {
        name,
        method: reqwest::Method::POST,
        path,
        body,
        status,
        code,
    };
    let png = |bytes: &Vec<u8>| Body::Raw("image/png", bytes.clone());
    let image_part = |bytes: &Vec<u8>| {
        Part::bytes(bytes.clone())
            .file_name("i.png")
            .mime_str("image/png")
            .expect("mime")
    };
    vec![
        case(
            "wrong content type",
            "/v1/plan",
            Body::Raw("text/plain", spoon.clone()),
            415,
            "unsupported_media_type",
        ),
        case(
            "no content type",
            "/v1/plan",
            Body::None,
            415,
            "unsupported_media_type",
        ),
        case(
            "empty body",
            "/v1/plan",
            Body::Raw("image/png", Vec::new()),
            400,
            "empty_image",
        ),
        case(
            "truncated png",
            "/v1/plan",
            png(&truncated),
            422,
            "undecodable_image",
        ),
        case(
            "garbage octets",
            "/v1/plan",
            Body::Raw("application/octet-stream", b"not an image at all".to_vec()),
            422,
            "undecodable_image",
        ),
        case(
            "bomb header",
            "/v1/plan",
            png(&bomb_png()),
            413,
            "image_too_large",
        ),
        case(
            "oversized body",
            "/v1/plan",
            Body::Raw("image/png", vec![0u8; 5 * 1024 * 1024]),
            413,
            "body_too_large",
        ),
        case(
            "png declared as jpeg",
            "/v1/plan",
            Body::Raw("image/jpeg", spoon.clone()),
            415,
            "content_type_mismatch",
        ),
        case(
            "bad multipart",
            "/v1/plan",
            Body::Manual(
                "multipart/form-data; boundary=XYZ".into(),
                b"--XYZ\r\nthis is not a part header\r\n\r\n".to_vec(),
            ),
            400,
            "malformed_multipart",
        ),
        case(
            "multipart without boundary",
            "/v1/plan",
            Body::Manual("multipart/form-data".into(), b"--x\r\n\r\n--x--\r\n".to_vec()),
            400,
            "malformed_multipart",
        ),
        case(
            "unknown part",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .text("colour", "red"),
            ),
            400,
            "unknown_part",
        ),
        case(
            "missing image part",
            "/v1/plan",
            Body::Form(Form::new().text("params", "{}")),
            400,
            "missing_image",
        ),
        case(
            "image part twice",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .part("image", image_part(&spoon)),
            ),
            400,
            "duplicate_part",
        ),
        case(
            "malformed params json",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .text("params", "{friction: 0.5"),
            ),
            400,
            "malformed_params",
        ),
        case(
            "params json not an object",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .text("params", "[0.5]"),
            ),
            400,
            "malformed_params",
        ),
        case(
            "NaN friction",
            "/v1/plan?friction=NaN",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "negative finger radius",
            "/v1/plan?finger_radius_px=-3",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "friction out of range",
            "/v1/plan?friction=1000",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "infinite blur in params",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .text("params", r#"{"blur_sigma": 1e999}"#),
            ),
            400,
            "malformed_params",
        ),
        case(
            "unknown parameter",
            "/v1/plan?colour=red",
            png(&spoon),
            422,
            "unknown_parameter",
        ),
        case(
            "parameter twice",
            "/v1/plan?best=2&best=3",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "parameter in query and params",
            "/v1/plan?best=2",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .text("params", r#"{"best": 3}"#),
            ),
            422,
            "invalid_parameter",
        ),
        case(
            "string where a number goes",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .text("params", r#"{"friction": "lots"}"#),
            ),
            422,
            "invalid_parameter",
        ),
        case(
            "mask of another size",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .part("mask", image_part(&small_mask)),
            ),
            422,
            "mask_size_mismatch",
        ),
        // Issue 14: the scene's parameters and the background part.
        case(
            "at outside the image",
            "/v1/plan?at=256,0",
            png(&spoon),
            422,
            "at_outside_image",
        ),
        case(
            "at in params outside the image",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .text("params", r#"{"at": [0, 256]}"#),
            ),
            422,
            "at_outside_image",
        ),
        case(
            "at with one coordinate",
            "/v1/plan?at=5",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "negative at",
            "/v1/plan?at=-1,4",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "at as a JSON number",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .text("params", r#"{"at": 12}"#),
            ),
            422,
            "invalid_parameter",
        ),
        case(
            "unknown objects value",
            "/v1/plan?objects=some",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "unknown border_objects value",
            "/v1/plan?border_objects=maybe",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "max_objects zero",
            "/v1/plan?max_objects=0",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "background of another size",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .part("background", image_part(&small_mask)),
            ),
            422,
            "background_size_mismatch",
        ),
        case(
            "background part twice",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .part("background", image_part(&spoon))
                    .part("background", image_part(&spoon)),
            ),
            400,
            "duplicate_part",
        ),
        case(
            "background part of text type",
            "/v1/plan",
            Body::Form(Form::new().part("image", image_part(&spoon)).part(
                "background",
                Part::bytes(spoon.clone()).mime_str("text/plain").expect("mime"),
            )),
            415,
            "unsupported_media_type",
        ),
        case(
            "background png declared as jpeg",
            "/v1/plan",
            Body::Form(Form::new().part("image", image_part(&spoon)).part(
                "background",
                Part::bytes(spoon.clone()).mime_str("image/jpeg").expect("mime"),
            )),
            415,
            "content_type_mismatch",
        ),
        case(
            "empty background part",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .part("background", image_part(&Vec::new())),
            ),
            400,
            "empty_image",
        ),
        case(
            "truncated background",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .part("background", image_part(&truncated)),
            ),
            422,
            "undecodable_image",
        ),
        case(
            "background with a bomb header",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .part("background", image_part(&bomb_png())),
            ),
            413,
            "image_too_large",
        ),
        case(
            "truncated mask",
            "/v1/plan",
            Body::Form(
                Form::new()
                    .part("image", image_part(&spoon))
                    .part("mask", image_part(&truncated)),
            ),
            422,
            "undecodable_image",
        ),
        case(
            "image part of text type",
            "/v1/plan",
            Body::Form(Form::new().part(
                "image",
                Part::bytes(spoon.clone()).mime_str("text/plain").expect("mime"),
            )),
            415,
            "unsupported_media_type",
        ),
        case(
            "unknown format",
            "/v1/plan?format=gif",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "max_triplets over the server's",
            "/v1/plan?max_triplets=100000000",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        case(
            "bad roi",
            "/v1/plan?roi=10,10,5,5",
            png(&spoon),
            422,
            "invalid_parameter",
        ),
        // Issue 7 (schemathesis): the `format` values the document lists for the stereo endpoints
        // are the only ones taken.
        case(
            "stereo: format outside the documented enum",
            "/v1/plan/stereo?format=gif",
            Body::Form(Form::new().text("calibration", "{}")),
            422,
            "invalid_parameter",
        ),
        case(
            "disparity: the plan's format value",
            "/v1/disparity?format=json",
            Body::Form(Form::new().text("params", "{}")),
            422,
            "invalid_parameter",
        ),
        case(
            "analyze: not json",
            "/v1/analyze",
            Body::Raw("application/json", b"{\"contacts\": [".to_vec()),
            400,
            "malformed_json",
        ),
        case(
            "analyze: unknown field",
            "/v1/analyze",
            Body::Json(serde_json::json!({"contacts": square, "mu": 0.5, "com": [0, 0], "colour": 1})),
            400,
            "malformed_json",
        ),
        case(
            "analyze: text content type",
            "/v1/analyze",
            Body::Raw("text/plain", b"{}".to_vec()),
            415,
            "unsupported_media_type",
        ),
        case(
            "analyze: one contact",
            "/v1/analyze",
            Body::Json(serde_json::json!({"contacts": [square[0]], "mu": 0.5, "com": [0, 0]})),
            422,
            "invalid_contacts",
        ),
        case(
            "analyze: zero normal",
            "/v1/analyze",
            Body::Json(
                serde_json::json!({"contacts": [square[0], square[1], {"point": [0, 1], "inward_normal": [0, 0]}], "mu": 0.5, "com": [0, 0]}),
            ),
            422,
            "invalid_contacts",
        ),
        case(
            "analyze: negative mu",
            "/v1/analyze",
            Body::Json(serde_json::json!({"contacts": square, "mu": -0.5, "com": [0, 0]})),
            422,
            "invalid_contacts",
        ),
        case(
            "analyze: mu over 1000 (min_friction's search limit)",
            "/v1/analyze",
            Body::Json(serde_json::json!({"contacts": square, "mu": 1000.5, "com": [0, 0]})),
            422,
            "invalid_contacts",
        ),
        case(
            "analyze: zero rho",
            "/v1/analyze",
            Body::Json(serde_json::json!({"contacts": square, "mu": 0.5, "com": [0, 0], "rho": 0.0})),
            422,
            "invalid_contacts",
        ),
        Case {
            name: "GET on plan",
            method: reqwest::Method::GET,
            path: "/v1/plan",
            body: Body::None,
            status: 405,
            code: "method_not_allowed",
        },
        Case {
            name: "unknown endpoint",
            method: post,
            path: "/v2/plan",
            body: Body::None,
            status: 404,
            code: "not_found",
        },
    ]
}

#[tokio::test]
async fn every_bad_request_gets_its_documented_4xx_and_the_server_keeps_serving() {
    let t = start(settings()).await;
    let all = cases();
    assert!(all.len() >= 20, "the table must keep at least 20 cases");
    let mut failures = Vec::new();
    for case in all {
        let mut request = t.client.request(case.method.clone(), t.url(case.path));
        request = match case.body {
            Body::Raw(content_type, bytes) => request.header("content-type", content_type).body(bytes),
            Body::None => request,
            Body::Form(form) => request.multipart(form),
            Body::Manual(content_type, bytes) => request.header("content-type", content_type).body(bytes),
            Body::Json(value) => request.json(&value),
        };
        let response = request.send().await.expect("the server answers");
        let status = response.status().as_u16();
        if status >= 500 {
            failures.push(format!("{}: {status} (a 5xx)", case.name));
            continue;
        }
        let is_problem = response
            .headers()
            .get("content-type")
            .is_some_and(|v| v == "application/problem+json");
        let body: serde_json::Value = response.json().await.unwrap_or_default();
        if status != case.status || body["code"] != case.code || !is_problem {
            failures.push(format!(
                "{}: got {status} {} (problem+json: {is_problem}), expected {} {}",
                case.name, body["code"], case.status, case.code
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "bad-input cases failed:\n{}",
        failures.join("\n")
    );

    let after = t
        .client
        .post(t.url("/v1/plan"))
        .header("content-type", "image/png")
        .body(spoon_png())
        .send()
        .await
        .expect("still serving");
    assert_eq!(after.status(), 200);
    t.shutdown().await;
}

#[tokio::test]
async fn problem_bodies_carry_the_request_id_and_the_numbers() {
    let t = start(settings()).await;
    let response = t
        .client
        .post(t.url("/v1/plan?friction=-1"))
        .header("content-type", "image/png")
        .header("x-request-id", "probe-1")
        .body(spoon_png())
        .send()
        .await
        .expect("answers");
    let body = expect_problem(response, 422, "invalid_parameter").await;
    assert_eq!(body["request_id"], "probe-1");
    assert!(
        body["detail"].as_str().expect("detail").contains("friction"),
        "{body}"
    );
    t.shutdown().await;
}

/// `X-Request-Id`: a sane one (1 to 128 characters of A-Z a-z 0-9 - _ . :) comes back as sent; an
/// empty, long, spaced, punctuated or non-ASCII one, or none, is replaced by a new id of 32 hex
/// digits, on answers and problems alike.
#[tokio::test]
async fn sane_request_ids_come_back_and_others_are_replaced() {
    let t = start(settings()).await;
    let get = |path: &'static str, id: Option<reqwest::header::HeaderValue>| {
        let mut request = t.client.get(t.url(path));
        if let Some(id) = id {
            request = request.header("x-request-id", id);
        }
        request.send()
    };
    let longest = "a".repeat(128);
    let sane = [longest.as_str(), "cell-7:frame_0042.png", "Z"];
    let too_long = "a".repeat(129);
    let insane: [&[u8]; 5] = [b"", too_long.as_bytes(), b"two words", b"semi;colon", b"caf\xe9"];
    let mut new_ids = std::collections::HashSet::new();
    for path in ["/healthz", "/v1/nope"] {
        let answer = |response: reqwest::Response| async move {
            let header = response.headers()["x-request-id"]
                .to_str()
                .expect("ascii")
                .to_string();
            if response.status() == 404 {
                let body = expect_problem(response, 404, "not_found").await;
                assert_eq!(body["request_id"], header.as_str());
            } else {
                assert_eq!(response.status(), 200);
            }
            header
        };
        for id in sane {
            let response = get(path, Some(id.parse().expect("a header value")))
                .await
                .expect("answers");
            assert_eq!(answer(response).await, id, "{path}");
        }
        let mut sent = insane
            .iter()
            .map(|id| Some(reqwest::header::HeaderValue::from_bytes(id).expect("a header value")))
            .collect::<Vec<_>>();
        sent.push(None);
        for id in sent {
            let response = get(path, id.clone()).await.expect("answers");
            let new = answer(response).await;
            assert!(
                new.len() == 32
                    && new
                        .bytes()
                        .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b)),
                "{path}: {id:?} answered with id {new}"
            );
            assert!(new_ids.insert(new), "{path}: a new id repeats");
        }
    }
    t.shutdown().await;
}

/// A chunked body (no Content-Length) that grows past the limit is cut off with 413, over a raw
/// socket because an HTTP client library would send the length.
#[test]
fn chunked_body_over_the_limit_gets_413() {
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let t = runtime.block_on(start(settings()));
    let addr = t.server.addr;
    let answer = std::thread::spawn(move || {
        let mut stream = std::net::TcpStream::connect(addr).expect("connect");
        stream
            .set_read_timeout(Some(std::time::Duration::from_secs(30)))
            .expect("timeout");
        let head = "POST /v1/plan HTTP/1.1\r\nHost: test\r\nContent-Type: image/png\r\n\
                    Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n";
        stream.write_all(head.as_bytes()).expect("head");
        let chunk = vec![b'x'; 1024 * 1024];
        // 5 MiB in 1 MiB chunks against a 4 MiB limit; the server may close early.
        for _ in 0..5 {
            let header = format!("{:x}\r\n", chunk.len());
            if stream.write_all(header.as_bytes()).is_err()
                || stream.write_all(&chunk).is_err()
                || stream.write_all(b"\r\n").is_err()
            {
                break;
            }
        }
        let _ = stream.write_all(b"0\r\n\r\n");
        let mut response = Vec::new();
        let _ = stream.read_to_end(&mut response);
        String::from_utf8_lossy(&response).to_string()
    })
    .join()
    .expect("client thread");
    assert!(
        answer.starts_with("HTTP/1.1 413"),
        "{}",
        &answer[..answer.len().min(300)]
    );
    assert!(answer.contains("body_too_large"), "{answer}");
    runtime.block_on(t.shutdown());
}

/// A body that stops arriving gets 408 once `request_timeout_ms` has passed, instead of holding
/// the connection for ever.
#[test]
fn a_body_that_stops_arriving_gets_408() {
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let t = runtime.block_on(start(graspd::service::settings::Settings {
        request_timeout_ms: 300,
        ..settings()
    }));
    let addr = t.server.addr;
    let answer = std::thread::spawn(move || {
        let mut stream = std::net::TcpStream::connect(addr).expect("connect");
        stream
            .set_read_timeout(Some(std::time::Duration::from_secs(30)))
            .expect("timeout");
        let head = "POST /v1/plan HTTP/1.1\r\nHost: test\r\nContent-Type: image/png\r\n\
                    Content-Length: 100000\r\nConnection: close\r\n\r\n";
        stream.write_all(head.as_bytes()).expect("head");
        stream.write_all(&[0x89, b'P', b'N', b'G']).expect("a few bytes");
        let mut response = Vec::new();
        let _ = stream.read_to_end(&mut response);
        String::from_utf8_lossy(&response).to_string()
    })
    .join()
    .expect("client thread");
    assert!(
        answer.starts_with("HTTP/1.1 408"),
        "{}",
        &answer[..answer.len().min(300)]
    );
    assert!(answer.contains("body_timeout"), "{answer}");
    runtime.block_on(t.shutdown());
}

/// A chunked body whose framing breaks mid-way (a chunk size that is not hex) cannot be read off
/// the connection: 400 `malformed_body`, over a raw socket because a client library frames
/// correctly.
#[test]
fn a_body_with_broken_chunk_framing_gets_400_malformed_body() {
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let t = runtime.block_on(start(settings()));
    let addr = t.server.addr;
    let answer = std::thread::spawn(move || {
        let mut stream = std::net::TcpStream::connect(addr).expect("connect");
        stream
            .set_read_timeout(Some(std::time::Duration::from_secs(30)))
            .expect("timeout");
        let request = "POST /v1/plan HTTP/1.1\r\nHost: test\r\nContent-Type: image/png\r\n\
                       Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n\
                       4\r\nPNG!\r\nzz\r\nnot a chunk\r\n0\r\n\r\n";
        stream.write_all(request.as_bytes()).expect("request");
        let mut response = Vec::new();
        let _ = stream.read_to_end(&mut response);
        String::from_utf8_lossy(&response).to_string()
    })
    .join()
    .expect("client thread");
    assert!(
        answer.starts_with("HTTP/1.1 400"),
        "{}",
        &answer[..answer.len().min(300)]
    );
    assert!(answer.contains("malformed_body"), "{answer}");
    runtime.block_on(t.shutdown());
}

/// The codes of client errors that the table above does not send, and the test that does.
const TESTED_ELSEWHERE: &[(&str, &str)] = &[
    ("missing_part", "stereo::bad_pairs_and_calibrations_get_their_4xx"),
    (
        "invalid_calibration",
        "stereo::bad_pairs_and_calibrations_get_their_4xx",
    ),
    (
        "stereo_size_mismatch",
        "stereo::bad_pairs_and_calibrations_get_their_4xx",
    ),
    ("invalid_camera", "rgbd::bad_rgbd_requests_get_their_4xx"),
    ("invalid_depth", "rgbd::bad_rgbd_requests_get_their_4xx"),
    ("depth_size_mismatch", "rgbd::bad_rgbd_requests_get_their_4xx"),
    (
        "unauthorized",
        "operations::with_keys_configured_only_a_valid_bearer_key_plans_and_the_cell_is_in_the_metrics",
    ),
    ("body_timeout", "bad_input::a_body_that_stops_arriving_gets_408"),
    (
        "malformed_body",
        "bad_input::a_body_with_broken_chunk_framing_gets_400_malformed_body",
    ),
];

/// Every 4xx code the service declares is sent by a case of the bad-input table or by the test
/// named in [`TESTED_ELSEWHERE`]: a new error cannot be added without a request that produces it.
#[test]
fn every_client_error_code_has_a_request_that_produces_it() {
    use graspd::service::problem::CODES;
    let in_table: std::collections::BTreeSet<&str> = cases().iter().map(|c| c.code).collect();
    let mut uncovered = Vec::new();
    for &(code, status, _) in CODES {
        let elsewhere = TESTED_ELSEWHERE.iter().any(|(c, _)| *c == code);
        if (400..500).contains(&status) && !in_table.contains(code) && !elsewhere {
            uncovered.push(code);
        }
        assert!(
            !(in_table.contains(code) && elsewhere),
            "{code} is both in the table and listed as tested elsewhere"
        );
    }
    for (code, _) in TESTED_ELSEWHERE {
        assert!(
            CODES.iter().any(|(c, _, _)| c == code),
            "{code} is listed as tested elsewhere but is not a code"
        );
    }
    assert!(
        uncovered.is_empty(),
        "client error codes no test sends: {uncovered:?}"
    );
}

/// README's error table (section "Errors") lists exactly the codes of `CODES`, each with its status.
#[test]
fn readme_error_table_lists_every_code_with_its_status() {
    use graspd::service::problem::CODES;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
    let readme = std::fs::read_to_string(path).expect("README.md");
    let section = readme
        .split("\n### Errors\n")
        .nth(1)
        .expect("README has a section `### Errors`");
    let section = section.split("\n#").next().unwrap_or(section);
    let documented: std::collections::BTreeMap<String, u16> = section
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let code = cells[1].trim_matches('`').to_string();
            let status = cells[2]
                .parse()
                .unwrap_or_else(|_| panic!("README error row without a status: {l}"));
            (code, status)
        })
        .collect();
    let declared: std::collections::BTreeMap<String, u16> = CODES
        .iter()
        .map(|&(code, status, _)| (code.to_string(), status))
        .collect();
    let missing: Vec<_> = declared
        .iter()
        .filter(|(c, s)| documented.get(*c) != Some(s))
        .collect();
    let extra: Vec<_> = documented
        .iter()
        .filter(|(c, s)| declared.get(*c) != Some(s))
        .collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "README's error table differs from CODES: not (or wrongly) in README {missing:?}; \
         in README but not declared {extra:?}"
    );
}
