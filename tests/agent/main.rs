//! The agent against the real graspd server on a random loopback port: a rendered stereo
//! pair of a known plate at a known pose, the agent with a replay source, the sim-hand over TCP.
//! The service and safety faults, against the same real server, are in `faults`.

mod faults;

use graspd::service::settings::Settings;
use graspd_agent::config::AgentConfig;
use graspd_agent::hand::controller::{Behaviour, SimController};
use graspd_agent::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use image::{GrayImage, ImageFormat, Luma};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The scene, in the rectified left camera's optical frame (m): a plate parallel to the image plane.
const FX: f64 = 700.0;
const CX: f64 = 160.0;
const CY: f64 = 120.0;
const BASELINE_M: f64 = 0.03;
const PLATE_Z_M: f64 = 0.50;
const TABLE_Z_M: f64 = 0.60;
/// Plate corners (x0, y0, x1, y1) in the camera frame, m: 60 mm x 40 mm.
const PLATE_M: [f64; 4] = [-0.02, -0.025, 0.04, 0.015];
const WIDTH: u32 = 320;
const HEIGHT: u32 = 240;

/// Camera 0.6 m above the base, looking down: base_from_camera = translation (0.4, 0, 0.6), roll pi.
fn base_from_camera() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.40, 0.0, 0.60),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
    )
}

/// Deterministic texture so block matching has something to match.
fn texture(x: i64, y: i64) -> u8 {
    let mut h =
        (x as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (y as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
    h ^= h >> 29;
    h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    (h >> 56) as u8
}

fn inside_plate_px(u: f64, v: f64) -> bool {
    let [x0, y0, x1, y1] = PLATE_M;
    let (u0, u1) = (CX + FX * x0 / PLATE_Z_M, CX + FX * x1 / PLATE_Z_M);
    let (v0, v1) = (CY + FX * y0 / PLATE_Z_M, CY + FX * y1 / PLATE_Z_M);
    (u0..u1).contains(&u) && (v0..v1).contains(&v)
}

/// Left and right views: a dark textured plate in front of a light textured table. A right-image
/// pixel u sees left-image coordinate u + d, with d = fx B / Z for whichever surface is in front.
fn render_pair() -> (GrayImage, GrayImage) {
    let d_plate = FX * BASELINE_M / PLATE_Z_M;
    let d_table = FX * BASELINE_M / TABLE_Z_M;
    let shade = |u_left: f64, v: f64| -> u8 {
        let (xi, yi) = (u_left.floor() as i64, v.floor() as i64);
        if inside_plate_px(u_left, v) {
            30 + texture(xi, yi) / 8
        } else {
            170 + texture(xi + 100_000, yi) / 4
        }
    };
    let left = GrayImage::from_fn(WIDTH, HEIGHT, |i, j| {
        let (u, v) = (i as f64 + 0.5, j as f64 + 0.5);
        Luma([shade(u, v)])
    });
    let right = GrayImage::from_fn(WIDTH, HEIGHT, |i, j| {
        let (u, v) = (i as f64 + 0.5, j as f64 + 0.5);
        let on_plate = u + d_plate;
        if inside_plate_px(on_plate, v) {
            Luma([shade(on_plate, v)])
        } else {
            Luma([shade(u + d_table, v)])
        }
    });
    (left, right)
}

fn write_frames(dir: &Path) -> PathBuf {
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).expect("frames dir");
    let (left, right) = render_pair();
    left.save_with_format(frames.join("0001_left.png"), ImageFormat::Png)
        .expect("left");
    right
        .save_with_format(frames.join("0001_right.png"), ImageFormat::Png)
        .expect("right");
    frames
}

fn temp_dir(name: &str) -> tempfile::TempDir {
    // Removed when the test's guard drops, so test runs do not pile folders up in /tmp.
    tempfile::Builder::new()
        .prefix(&format!("graspd-agent-e2e-{name}-"))
        .tempdir()
        .expect("temp dir")
}

/// What a test varies in the agent's config; `Knobs::default()` is the healthy end-to-end setup.
struct Knobs {
    /// The replay source's rate, Hz.
    rate_hz: f64,
    /// The inside of the `[service] params` inline table.
    params: String,
    /// `[service] api_key`, when the server has cell keys.
    api_key: Option<String>,
    max_plan_age_ms: u64,
    workspace_max_m: [f64; 3],
}

impl Default for Knobs {
    fn default() -> Self {
        Self {
            rate_hz: 2.0,
            params: "friction = 0.5, finger_radius_m = 0.004".to_string(),
            api_key: None,
            max_plan_age_ms: 60_000,
            workspace_max_m: [0.70, 0.30, 0.30],
        }
    }
}

fn config(dir: &Path, service: std::net::SocketAddr, hand: std::net::SocketAddr) -> AgentConfig {
    config_with(dir, service, hand, &Knobs::default())
}

fn config_with(
    dir: &Path,
    service: std::net::SocketAddr,
    hand: std::net::SocketAddr,
    knobs: &Knobs,
) -> AgentConfig {
    let api_key = knobs
        .api_key
        .as_ref()
        .map_or_else(String::new, |k| format!("api_key = \"{k}\""));
    let [wx, wy, wz] = knobs.workspace_max_m;
    let text = format!(
        r#"
[service]
url = "http://{service}"
{api_key}
request_timeout_ms = 60000
initial_backoff_ms = 50
max_backoff_ms = 500
params = {{ {params} }}
[calibration]
fx = {FX}
fy = {FX}
cx = {CX}
cy = {CY}
baseline_m = {BASELINE_M}
doffs_px = 0.0
[camera]
kind = "replay"
folder = "{frames}"
rate_hz = {rate_hz:?}
[hand_eye.base_from_camera]
translation_m = [0.40, 0.0, 0.60]
rpy_rad = [3.141592653589793, 0.0, 0.0]
[hand]
driver = {{ kind = "tcp", address = "{hand}" }}
max_aperture_m = 0.14
standoff_m = 0.05
[safety]
max_plan_age_ms = {max_plan_age_ms}
workspace_min_m = [0.10, -0.30, -0.02]
workspace_max_m = [{wx:?}, {wy:?}, {wz:?}]
[journal]
path = "{journal}"
"#,
        params = knobs.params,
        rate_hz = knobs.rate_hz,
        max_plan_age_ms = knobs.max_plan_age_ms,
        frames = write_frames(dir).display(),
        journal = dir.join("journal.jsonl").display(),
    );
    AgentConfig::parse(&text).expect("e2e config")
}

async fn server() -> graspd::service::RunningServer {
    let settings = Settings {
        bind: "127.0.0.1:0".parse().expect("addr"),
        ..Settings::default()
    };
    graspd::service::spawn(settings)
        .await
        .expect("graspd on a random port")
}

fn events(journal: &Path, event: &str) -> Vec<serde_json::Value> {
    graspd_agent::journal::read_journal(journal)
        .unwrap_or_default()
        .into_iter()
        .filter(|l| l["event"] == event)
        .collect()
}

/// Distance (m) of a camera-frame point from the plate's rim (the rectangle's boundary at PLATE_Z_M).
fn distance_from_plate_rim_m(p: &Point3<f64>) -> f64 {
    let [x0, y0, x1, y1] = PLATE_M;
    let dx = (p.x - x0).abs().min((p.x - x1).abs());
    let dy = (p.y - y0).abs().min((p.y - y1).abs());
    let inside_x = (x0..=x1).contains(&p.x);
    let inside_y = (y0..=y1).contains(&p.y);
    let in_plane = match (inside_x, inside_y) {
        (true, true) => dx.min(dy),
        (true, false) => dy,
        (false, true) => dx,
        (false, false) => (dx * dx + dy * dy).sqrt(),
    };
    (in_plane * in_plane + (p.z - PLATE_Z_M).powi(2)).sqrt()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hand_receives_the_best_checked_grasp_within_2_mm_of_the_plate_rim_in_the_base_frame() {
    let guard = temp_dir("plate");
    let dir = guard.path();
    let server = server().await;
    let hand = SimController::spawn("127.0.0.1:0".parse().expect("addr"), Behaviour::default())
        .await
        .expect("sim-hand");
    let cfg = config(dir, server.addr, hand.addr());
    let agent = graspd_agent::run::start(&cfg).await.expect("agent");
    let start = Instant::now();
    while hand.grasps().is_empty() && start.elapsed() < Duration::from_secs(60) {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    agent.stop().await.expect("stop");
    server.shutdown().await.expect("server stops");
    let decisions = events(&cfg.journal.path, "decision");
    let grasps = hand.grasps();
    let g = grasps
        .first()
        .unwrap_or_else(|| panic!("no grasp reached the hand; decisions: {decisions:?}"));
    assert_eq!(g.frame_id, "base");
    // The best grasp: the chosen one is the first candidate examined (best[0]) and passed.
    let d = decisions
        .iter()
        .find(|d| d["frame"] == g.frame_seq)
        .expect("decision of the frame");
    assert_eq!(d["candidates"][0]["grasp_id"], g.grasp_id, "{d}");
    let camera_from_base = base_from_camera().inverse();
    for f in &g.fingers {
        let in_camera = camera_from_base * Point3::from(f.point_m);
        let off_m = distance_from_plate_rim_m(&in_camera);
        eprintln!(
            "{:?}: base {:?}, {:.3} mm from the rim",
            f.finger,
            f.point_m,
            off_m * 1e3
        );
        assert!(
            off_m < 0.002,
            "{:?} at {in_camera:?} is {:.2} mm off the plate rim",
            f.finger,
            off_m * 1e3
        );
    }
    // The plate's top faces the camera: the approach in the base is straight down (tolerance 5 deg).
    assert!(
        g.approach[2] < -(5.0f64.to_radians().cos()),
        "approach {:?}",
        g.approach
    );
}

/// `check` reaches the real server and the hand, and every plan the agent asks for is answered and
/// journaled as a decision (no failures, no retries against a healthy server).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn check_passes_and_every_plan_of_the_real_server_is_journaled_as_a_decision() {
    let guard = temp_dir("contract");
    let dir = guard.path();
    let server = server().await;
    let hand = SimController::spawn("127.0.0.1:0".parse().expect("addr"), Behaviour::default())
        .await
        .expect("sim-hand");
    let cfg = config(dir, server.addr, hand.addr());
    let report = graspd_agent::check::check(&cfg).await;
    assert!(report.iter().all(|p| p.passed()), "{report:?}");

    let agent = graspd_agent::run::start(&cfg).await.expect("agent");
    let journal = cfg.journal.path.clone();
    let start = Instant::now();
    while events(&journal, "decision").len() < 2 && start.elapsed() < Duration::from_secs(60) {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    agent.stop().await.expect("stop");
    server.shutdown().await.expect("server stops");
    assert!(
        events(&journal, "plan_failed").is_empty(),
        "{:?}",
        events(&journal, "plan_failed")
    );
    let decisions = events(&journal, "decision");
    assert!(decisions.len() >= 2, "{decisions:?}");
    assert!(
        decisions
            .iter()
            .all(|d| d["plan_id"].as_str().is_some_and(|id| !id.is_empty()))
    );
}
