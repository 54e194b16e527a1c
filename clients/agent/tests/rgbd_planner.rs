//! The planning client on an RGB-D frame against a stand-in `/v1/plan/rgbd` on a real socket that
//! records each request: the colour, depth and camera parts with `depth_scale_m`, and the choice of
//! `target_m` from the answer's scene part (the interior pixel of the planned object, or the
//! projected centroid of one the answer did not plan), and the clear failure without a scene part.
//! The real server's side is in the root crate's tests/agent/rgbd.rs.

use axum::Router;
use axum::extract::State;
use axum::routing::post;
use graspd_agent::camera::rgbd_replay::RgbdReplaySource;
use graspd_agent::camera::{Frame, FrameSource, pngs};
use graspd_agent::config::{Gripper, SceneConfig, ServiceConfig};
use graspd_agent::nalgebra::Isometry3;
use graspd_agent::planner::{Choice, GraspdClient, PlanError};
use serde_json::{Value, json};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

#[derive(Default)]
struct Recorded {
    bodies: Mutex<Vec<String>>,
    /// The answer to a request without `at`.
    scene_answer: Mutex<Value>,
}

fn rectangle(id: u64, [x0, y0, x1, y1]: [u32; 4]) -> Value {
    let [a, b, c, d] = [x0, y0, x1, y1].map(f64::from);
    json!({"id": id, "bbox": [x0, y0, x1, y1], "centroid": [(a + c) / 2.0, (b + d) / 2.0],
           "contour": {"vertices": [[a, b], [a, d], [c, d], [c, b]]}})
}

/// Two planned objects; the scene part lists a third the answer did not plan.
fn scene_answer() -> Value {
    json!({"api_version": "2", "objects": [rectangle(0, [0, 0, 20, 20]), rectangle(1, [30, 10, 60, 40])],
           "best": [],
           "scene": {"camera": {"fx": 50.0, "fy": 50.0, "cx": 32.0, "cy": 24.0},
                     "objects": [{"id": 0, "centroid_m": [-0.2, -0.2, 1.0]},
                                 {"id": 1, "centroid_m": [0.2, 0.0, 1.0]},
                                 {"id": 2, "centroid_m": [0.1, 0.1, 0.5]},
                                 {"id": 3, "centroid_m": null}]}})
}

async fn rgbd(State(state): State<Arc<Recorded>>, body: axum::body::Bytes) -> axum::Json<Value> {
    let text = String::from_utf8_lossy(&body).to_string();
    let with_at = text.contains("\"at\":");
    state.bodies.lock().expect("lock").push(text);
    if with_at {
        axum::Json(json!({"api_version": "2", "objects": [rectangle(1, [30, 10, 60, 40])], "best": []}))
    } else {
        axum::Json(state.scene_answer.lock().expect("lock").clone())
    }
}

async fn stand_in() -> (SocketAddr, Arc<Recorded>) {
    let state = Arc::new(Recorded::default());
    *state.scene_answer.lock().expect("lock") = scene_answer();
    let app = Router::new()
        .route("/v1/plan/rgbd", post(rgbd))
        .with_state(state.clone());
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.expect("bind");
    let addr = listener.local_addr().expect("addr");
    tokio::spawn(async move {
        let _ = axum::serve(listener, app).await;
    });
    (addr, state)
}

async fn rgbd_frame(dir: &std::path::Path) -> Frame {
    let mut depth = Vec::new();
    let mut encoder = png::Encoder::new(&mut depth, 64, 48);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Sixteen);
    let mut writer = encoder.write_header().expect("header");
    writer.write_image_data(&vec![4; 64 * 48 * 2]).expect("data");
    writer.finish().expect("finish");
    std::fs::write(dir.join("f_depth.png"), depth).expect("write");
    std::fs::write(
        dir.join("f_color.png"),
        pngs::encode_gray8(64, 48, &[90; 64 * 48]).expect("png"),
    )
    .expect("write");
    std::fs::write(
        dir.join("camera.json"),
        r#"{"fx": 50, "fy": 50, "cx": 32, "cy": 24}"#,
    )
    .expect("write");
    let mut source = RgbdReplaySource::open(dir, None, 0.0001, 1000.0).expect("open");
    source.next_frame().await.expect("frame")
}

fn client(addr: SocketAddr, target_m: [f64; 3]) -> GraspdClient {
    let service = ServiceConfig {
        url: format!("http://{addr}"),
        api_key: None,
        api_key_env: None,
        request_timeout_ms: 5000,
        connect_timeout_ms: 1000,
        initial_backoff_ms: 10,
        max_backoff_ms: 100,
        params: toml::Table::new(),
    };
    let scene = SceneConfig {
        target_m: Some(target_m),
        ..SceneConfig::default()
    };
    let hand = Gripper::ThreeFinger { max_aperture_m: 0.2 };
    GraspdClient::new(&service, None, &scene, &Isometry3::identity(), &hand, None).expect("client")
}

#[tokio::test]
async fn target_m_plans_the_nearest_planned_object_at_a_pixel_inside_its_outline() {
    let dir = tempfile::tempdir().expect("temp dir");
    let frame = rgbd_frame(dir.path()).await;
    let (addr, state) = stand_in().await;
    let plan = client(addr, [0.25, 0.0, 1.0]).plan(&frame).await.expect("plan");
    let Choice::NearestInBase {
        object,
        distance_m,
        at,
    } = plan.choice
    else {
        panic!("{:?}", plan.choice);
    };
    assert_eq!(object, 1);
    assert!((distance_m - 0.05).abs() < 1e-12, "{distance_m}");
    assert!((30..60).contains(&at[0]) && (10..40).contains(&at[1]), "{at:?}");
    assert_eq!(plan.requests, 2);
    let bodies = state.bodies.lock().expect("lock").clone();
    assert_eq!(bodies.len(), 2);
    for body in &bodies {
        for part in [
            "name=\"color\"",
            "name=\"depth\"",
            "name=\"camera\"",
            "name=\"params\"",
        ] {
            assert!(body.contains(part), "{part} missing");
        }
        assert!(
            body.contains("\"depth_scale_m\":0.0001"),
            "the camera's scale is sent"
        );
        assert!(
            body.contains(r#"{"fx": 50, "fy": 50, "cx": 32, "cy": 24}"#),
            "camera.json as it is"
        );
    }
    assert!(!bodies[0].contains("\"at\":"));
    assert!(
        bodies[1].contains(&format!("\"at\":[{},{}]", at[0], at[1])),
        "{}",
        bodies[1]
    );
}

#[tokio::test]
async fn an_object_the_answer_did_not_plan_is_asked_for_at_its_projected_centroid() {
    let dir = tempfile::tempdir().expect("temp dir");
    let frame = rgbd_frame(dir.path()).await;
    let (addr, _state) = stand_in().await;
    let plan = client(addr, [0.1, 0.1, 0.45]).plan(&frame).await.expect("plan");
    // Object 2: u = 50 * 0.1 / 0.5 + 32 = 42, v = 50 * 0.1 / 0.5 + 24 = 34; 5 cm away (to 1e-12 m).
    let Choice::NearestInBase {
        object,
        distance_m,
        at,
    } = plan.choice
    else {
        panic!("{:?}", plan.choice);
    };
    assert_eq!((object, at), (2, [42, 34]));
    assert!((distance_m - 0.05).abs() < 1e-12, "{distance_m}");
}

#[tokio::test]
async fn an_answer_without_a_scene_part_fails_clearly_and_one_without_centroids_has_no_object() {
    let dir = tempfile::tempdir().expect("temp dir");
    let frame = rgbd_frame(dir.path()).await;
    let (addr, state) = stand_in().await;
    state
        .scene_answer
        .lock()
        .expect("lock")
        .as_object_mut()
        .expect("object")
        .remove("scene");
    let err = client(addr, [0.0, 0.0, 1.0])
        .plan(&frame)
        .await
        .expect_err("no scene part");
    assert!(matches!(err, PlanError::Undecodable { .. }), "{err:?}");
    assert!(err.to_string().contains("no `scene` part"), "{err}");
    assert!(!err.is_retryable());
    *state.scene_answer.lock().expect("lock") =
        json!({"api_version": "2", "objects": [], "best": [], "scene": {"objects": [{"id": 0}]}});
    let plan = client(addr, [0.0, 0.0, 1.0]).plan(&frame).await.expect("plan");
    assert_eq!((plan.choice, plan.requests), (Choice::NoObject, 1));
}
