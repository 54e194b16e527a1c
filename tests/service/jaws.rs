//! Two fingers over HTTP (issue 16): `fingers=2` on `/v1/plan` (the JSON and the overlay picture),
//! its bounds, and `/v1/analyze` with two contacts, on a real socket.

use crate::helpers::*;

fn bracket_png() -> Vec<u8> {
    std::fs::read(data_dir().join("images").join("bracket_notch.png")).expect("the test image")
}

#[tokio::test]
async fn fingers_2_plans_pairs_with_two_contacts_and_draws_the_jaws() {
    let t = start(settings()).await;
    let (status, db) = post_png_json(&t, "/v1/plan?fingers=2&max_valid=0&best=3", bracket_png()).await;
    assert_eq!(status, 200, "{db}");
    assert_eq!(db["params"]["fingers"], 2);
    assert_eq!(db["counts"]["triplets"], 0);
    let regions = db["objects"][0]["regions"].as_array().expect("regions").len() as u64;
    assert_eq!(db["counts"]["pairs"].as_u64(), Some(regions * (regions - 1) / 2));
    let best = db["best"].as_array().expect("best");
    assert_eq!(best.len(), 3);
    for g in best {
        assert_eq!(g["contacts"].as_array().map(Vec::len), Some(2), "{g}");
        assert_eq!(g["regions"].as_array().map(Vec::len), Some(2));
        assert!(g["quality"]["epsilon_l1"].as_f64().expect("epsilon") > 0.0);
        assert!(g.get("jaws").is_none(), "a jaw pose only in 3-D");
    }
    let reasons = db["objects"][0]["counts"]["rejected_by_reason"]
        .as_object()
        .expect("reasons");
    assert!(reasons.contains_key("not_antipodal"), "{reasons:?}");
    let response = t
        .client
        .post(t.url("/v1/plan?fingers=2&best=3&format=png"))
        .header("content-type", "image/png")
        .body(bracket_png())
        .send()
        .await
        .expect("answers");
    assert_eq!(response.status().as_u16(), 200);
    let png = response.bytes().await.expect("a body");
    let picture = image::load_from_memory(&png).expect("a PNG");
    assert!(picture.width() > 300, "the picture with its legend");
    for bad in ["1", "4", "two"] {
        let response = t
            .client
            .post(t.url(&format!("/v1/plan?fingers={bad}")))
            .header("content-type", "image/png")
            .body(bracket_png())
            .send()
            .await
            .expect("answers");
        expect_problem(response, 422, "invalid_parameter").await;
    }
    t.shutdown().await;
}

#[tokio::test]
async fn analyze_judges_two_contacts_and_refuses_one() {
    let t = start(settings()).await;
    let post = |body: serde_json::Value| t.client.post(t.url("/v1/analyze")).json(&body).send();
    let facing = serde_json::json!({"contacts": [
        {"point": [0, -1], "inward_normal": [0, 1]}, {"point": [0, 1], "inward_normal": [0, -1]}
    ], "mu": 0.3, "com": [0, 0]});
    let response = post(facing).await.expect("answers");
    assert_eq!(response.status().as_u16(), 200);
    let a: serde_json::Value = response.json().await.expect("JSON");
    assert_eq!(a["force_closure"], true);
    assert_eq!(a["focus"], serde_json::json!([0.0, 0.0]));
    let crossed = serde_json::json!({"contacts": [
        {"point": [0, -1], "inward_normal": [0, 1]}, {"point": [2, 0], "inward_normal": [-1, 0]}
    ], "mu": 0.5, "com": [0, 0]});
    let a: serde_json::Value = post(crossed).await.expect("answers").json().await.expect("JSON");
    assert_eq!(
        (a["force_closure"].clone(), a["reason"].clone()),
        (false.into(), "not_antipodal".into())
    );
    let one = serde_json::json!({"contacts": [{"point": [0, -1], "inward_normal": [0, 1]}], "mu": 0.5, "com": [0, 0]});
    expect_problem(post(one).await.expect("answers"), 422, "invalid_contacts").await;
    t.shutdown().await;
}
