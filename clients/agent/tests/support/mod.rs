//! Shared test fixtures: a stand-in planning service on a real socket (canned stereo databases of
//! api_version "2", a settable delay, a settable outage), replay frames, configs, and polling
//! helpers.

#![allow(dead_code)]

use axum::Router;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use graspd_agent::camera::pngs::encode_gray8;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What the stand-in service does with a plan request.
#[derive(Clone, Debug)]
pub struct ServiceBehaviour {
    pub delay: Duration,
    pub unavailable: bool,
    /// The database returned (its `request_id` is replaced per request).
    pub database: serde_json::Value,
}

#[derive(Debug)]
pub struct FixtureState {
    pub behaviour: Mutex<ServiceBehaviour>,
    /// (arrival, frame seq from the agent's x-request-id) of every plan request.
    pub requests: Mutex<Vec<(Instant, u64)>>,
}

pub struct FixtureService {
    pub addr: SocketAddr,
    pub state: Arc<FixtureState>,
    task: tokio::task::JoinHandle<()>,
}

impl Drop for FixtureService {
    fn drop(&mut self) {
        self.task.abort();
    }
}

impl FixtureService {
    pub fn requests(&self) -> Vec<(Instant, u64)> {
        self.state.requests.lock().map(|r| r.clone()).unwrap_or_default()
    }
    pub fn set(&self, f: impl FnOnce(&mut ServiceBehaviour)) {
        if let Ok(mut b) = self.state.behaviour.lock() {
            f(&mut b);
        }
    }
}

fn frame_of(headers: &HeaderMap) -> u64 {
    headers
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.rsplit('-').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(u64::MAX)
}

async fn plan(
    State(state): State<Arc<FixtureState>>,
    headers: HeaderMap,
    _body: axum::body::Bytes,
) -> Response {
    let n = {
        let mut r = state.requests.lock().expect("lock");
        r.push((Instant::now(), frame_of(&headers)));
        r.len()
    };
    let behaviour = state.behaviour.lock().expect("lock").clone();
    tokio::time::sleep(behaviour.delay).await;
    if behaviour.unavailable {
        return (
            StatusCode::SERVICE_UNAVAILABLE,
            [("retry-after", "0"), ("content-type", "application/problem+json")],
            r#"{"type":"about:blank","title":"overloaded","status":503,"code":"overloaded","detail":"busy"}"#,
        )
            .into_response();
    }
    let mut db = behaviour.database;
    db["request_id"] = serde_json::Value::from(format!("fixture-{n}"));
    axum::Json(db).into_response()
}

/// Serve on `addr` (port 0 picks one).
pub async fn fixture_service(addr: SocketAddr, behaviour: ServiceBehaviour) -> FixtureService {
    let state = Arc::new(FixtureState {
        behaviour: Mutex::new(behaviour),
        requests: Mutex::new(Vec::new()),
    });
    let app = Router::new()
        .route("/v1/plan/stereo", post(plan))
        .route("/healthz", get(|| async { r#"{"status":"ok"}"# }))
        .with_state(state.clone());
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .expect("bind fixture service");
    let addr = listener.local_addr().expect("addr");
    let task = tokio::spawn(async move {
        let _ = axum::serve(listener, app).await;
    });
    FixtureService { addr, state, task }
}

/// A stereo database in the camera frame: a triangle grasp of an object 0.55 m in front of the camera,
/// plus a second, lower-quality grasp. With [`HAND_EYE`] its contacts land at base z = 0.05 m.
pub fn canned_database() -> serde_json::Value {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let contact = |x: f64, y: f64, n: [f64; 3]| {
        serde_json::json!({"region": 0, "point": [320.0 + x * 1000.0, 240.0 + y * 1000.0],
                           "inward_normal": [n[0], n[1]], "beta_px": 1.0, "independent_range_px": [0.0, 8.0],
                           "point_m": [x, y, 0.55], "normal": n, "future_field": true})
    };
    let grasp = |id: u64, eps: f64| {
        serde_json::json!({"object": 0, "id": id, "regions": [0, 1, 2], "force_closure": true,
            "contacts": [contact(-0.03, 0.0, [1.0, 0.0, 0.0]), contact(0.03, -0.02, [-s, s, 0.0]),
                         contact(0.03, 0.02, [-s, -s, 0.0])],
            "focus": [320.0, 240.0], "approach": [0.0, 0.0, 1.0],
            "quality": {"epsilon_l1": eps, "min_independent_range_px": 8.0, "min_friction": 0.2, "score": eps}})
    };
    serde_json::json!({"api_version": "2", "request_id": "x", "image": {"width": 8, "height": 8},
        "objects": [{"id": 0, "area_px": 36.0, "centroid": [4.0, 4.0], "bbox": [1, 1, 7, 7],
                     "contour": {"vertices": [[1, 1], [1, 7], [7, 7], [7, 1]], "reflex": [false, false, false, false]},
                     "grasps": {"valid": [], "best": [grasp(4, 0.3), grasp(9, 0.1)], "rejected": []}}],
        "best": [grasp(4, 0.3), grasp(9, 0.1)],
        "stereo": {"depth_m": 0.55}})
}

pub const HAND_EYE: &str = "translation_m = [0.40, 0.0, 0.60]\nrpy_rad = [3.141592653589793, 0.0, 0.0]";

pub fn ok_service() -> ServiceBehaviour {
    ServiceBehaviour {
        delay: Duration::ZERO,
        unavailable: false,
        database: canned_database(),
    }
}

pub fn temp_dir(name: &str) -> tempfile::TempDir {
    // Removed when the test's guard drops, so test runs do not pile folders up in /tmp.
    tempfile::Builder::new()
        .prefix(&format!("agent-it-{name}-"))
        .tempdir()
        .expect("temp dir")
}

/// A replay folder with one small pair.
pub fn replay_frames(dir: &Path) -> PathBuf {
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).expect("frames dir");
    let pixels: Vec<u8> = (0..64u32).map(|i| (i * 3 % 251) as u8).collect();
    let png = encode_gray8(8, 8, &pixels).expect("png");
    std::fs::write(frames.join("0001_left.png"), &png).expect("write");
    std::fs::write(frames.join("0001_right.png"), &png).expect("write");
    frames
}

/// The knobs the tests turn; everything else is fixed.
pub struct TestConfig {
    pub service_url: String,
    pub hand_addr: String,
    pub frames: PathBuf,
    pub journal: PathBuf,
    pub rate_hz: f64,
    pub max_plan_age_ms: u64,
    pub workspace_max_m: [f64; 3],
    pub ack_timeout_ms: u64,
    pub heartbeat_interval_ms: u64,
    pub heartbeat_timeout_ms: u64,
    pub status_listen: Option<String>,
}

impl TestConfig {
    pub fn new(dir: &Path, service: SocketAddr, hand: SocketAddr) -> Self {
        Self {
            service_url: format!("http://{service}"),
            hand_addr: hand.to_string(),
            frames: replay_frames(dir),
            journal: dir.join("journal.jsonl"),
            rate_hz: 20.0,
            max_plan_age_ms: 2000,
            workspace_max_m: [0.70, 0.30, 0.30],
            ack_timeout_ms: 2000,
            heartbeat_interval_ms: 50,
            heartbeat_timeout_ms: 200,
            status_listen: None,
        }
    }

    pub fn toml(&self) -> String {
        let [wx, wy, wz] = self.workspace_max_m;
        let status = self
            .status_listen
            .as_ref()
            .map(|l| format!("[status]\nlisten = \"{l}\"\n"))
            .unwrap_or_default();
        format!(
            r#"
[service]
url = "{url}"
request_timeout_ms = 5000
connect_timeout_ms = 300
initial_backoff_ms = 50
max_backoff_ms = 400
params = {{ friction = 0.5 }}

[calibration]
fx = 700.0
fy = 700.0
cx = 320.0
cy = 240.0
baseline_m = 0.06

[camera]
kind = "replay"
folder = "{frames}"
rate_hz = {rate}

[hand_eye.base_from_camera]
{hand_eye}

[hand]
driver = {{ kind = "tcp", address = "{hand}" }}
max_aperture_m = 0.14
standoff_m = 0.05
ack_timeout_ms = {ack}
heartbeat_interval_ms = {hb}
heartbeat_timeout_ms = {hbt}
recover_after_heartbeats = 3

[safety]
min_epsilon = 0.01
min_independent_range_px = 2.0
max_plan_age_ms = {age}
workspace_min_m = [0.10, -0.30, -0.02]
workspace_max_m = [{wx}, {wy}, {wz}]

[journal]
path = "{journal}"

{status}
[log]
filter = "info"
"#,
            url = self.service_url,
            frames = self.frames.display(),
            rate = self.rate_hz,
            hand_eye = HAND_EYE,
            hand = self.hand_addr,
            ack = self.ack_timeout_ms,
            hb = self.heartbeat_interval_ms,
            hbt = self.heartbeat_timeout_ms,
            age = self.max_plan_age_ms,
            journal = self.journal.display(),
        )
    }

    pub fn config(&self) -> graspd_agent::config::AgentConfig {
        graspd_agent::config::AgentConfig::parse(&self.toml()).expect("test config")
    }

    pub fn write(&self, dir: &Path) -> PathBuf {
        let path = dir.join("agent.toml");
        std::fs::write(&path, self.toml()).expect("write config");
        path
    }
}

/// Poll `f` every 10 ms until it holds or `limit` passes; returns whether it held.
pub async fn wait_until(limit: Duration, mut f: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if f() {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    f()
}

/// Journal lines of one event.
pub fn events(journal: &Path, event: &str) -> Vec<serde_json::Value> {
    graspd_agent::journal::read_journal(journal)
        .unwrap_or_default()
        .into_iter()
        .filter(|l| l["event"] == event)
        .collect()
}

/// A port nothing listens on (bound and released).
pub fn free_port() -> SocketAddr {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("addr")
}
