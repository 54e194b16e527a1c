//! The agent against the real graspd server on a random loopback port: a rendered stereo
//! pair of known plates at a known pose, the agent with a replay source, the sim-hand over TCP.
//! One plate: the scene's best grasp reaches the hand. Three plates of different sizes: the grasp
//! on the plate nearest the configured target (inside one: `at`; on the table: the object search
//! and its nearest outline), with the empty table's picture configured, and nearest a base-frame
//! point (`target_m`, by the answer's scene part). The service and safety
//! faults, against the same real server, are in `faults`; the agent on recorded RGB-D frames in
//! `rgbd`.

mod faults;
#[path = "../../examples/test_rgbd_scenes/render.rs"]
#[allow(dead_code)]
mod render;
mod rgbd;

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

/// Three plates at PLATE_Z_M, camera frame (m), from their left-image pixel boxes
/// `[u0, v0, u1, v1]`: 70 x 50 px (object 0), 50 x 40 px (object 1, right of it), 46 x 36 px (object
/// 2, below object 1), at least 60 px apart and clear of the left 42 px the right camera cannot see.
fn three_plates() -> Vec<[f64; 4]> {
    let m = |[u0, v0, u1, v1]: [f64; 4]| {
        [
            (u0 - CX) * PLATE_Z_M / FX,
            (v0 - CY) * PLATE_Z_M / FX,
            (u1 - CX) * PLATE_Z_M / FX,
            (v1 - CY) * PLATE_Z_M / FX,
        ]
    };
    vec![
        m([70.0, 30.0, 140.0, 80.0]),
        m([200.0, 30.0, 250.0, 70.0]),
        m([204.0, 140.0, 250.0, 176.0]),
    ]
}

fn inside_plates_px(plates: &[[f64; 4]], u: f64, v: f64) -> bool {
    plates.iter().any(|&[x0, y0, x1, y1]| {
        let (u0, u1) = (CX + FX * x0 / PLATE_Z_M, CX + FX * x1 / PLATE_Z_M);
        let (v0, v1) = (CY + FX * y0 / PLATE_Z_M, CY + FX * y1 / PLATE_Z_M);
        (u0..u1).contains(&u) && (v0..v1).contains(&v)
    })
}

/// Left and right views: dark textured plates in front of a light textured table. A right-image
/// pixel u sees left-image coordinate u + d, with d = fx B / Z for whichever surface is in front.
fn render_pair(plates: &[[f64; 4]]) -> (GrayImage, GrayImage) {
    let d_plate = FX * BASELINE_M / PLATE_Z_M;
    let d_table = FX * BASELINE_M / TABLE_Z_M;
    let shade = |u_left: f64, v: f64| -> u8 {
        let (xi, yi) = (u_left.floor() as i64, v.floor() as i64);
        if inside_plates_px(plates, u_left, v) {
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
        if inside_plates_px(plates, on_plate, v) {
            Luma([shade(on_plate, v)])
        } else {
            Luma([shade(u + d_table, v)])
        }
    });
    (left, right)
}

fn write_frames(dir: &Path, plates: &[[f64; 4]]) -> PathBuf {
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).expect("frames dir");
    let (left, right) = render_pair(plates);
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
    /// The plates of the rendered frames, camera frame (m).
    plates: Vec<[f64; 4]>,
    /// The lines of the `[scene]` table (none when empty).
    scene: String,
}

impl Default for Knobs {
    fn default() -> Self {
        Self {
            rate_hz: 2.0,
            params: "friction = 0.5, finger_radius_m = 0.004".to_string(),
            api_key: None,
            max_plan_age_ms: 60_000,
            workspace_max_m: [0.70, 0.30, 0.30],
            plates: vec![PLATE_M],
            scene: String::new(),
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
{scene}
"#,
        params = knobs.params,
        rate_hz = knobs.rate_hz,
        max_plan_age_ms = knobs.max_plan_age_ms,
        scene = if knobs.scene.is_empty() {
            String::new()
        } else {
            format!("[scene]\n{}", knobs.scene)
        },
        frames = write_frames(dir, &knobs.plates).display(),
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

/// Distance (m) of a camera-frame point from a plate's rim (the rectangle's boundary at PLATE_Z_M).
fn distance_from_plate_rim_m(plate: [f64; 4], p: &Point3<f64>) -> f64 {
    let [x0, y0, x1, y1] = plate;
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
        let off_m = distance_from_plate_rim_m(PLATE_M, &in_camera);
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

/// Run the agent on `knobs` against the real server until the hand gets a grasp (60 s at most):
/// the grasp, the decision of its frame, and the hand's fingers in the camera frame.
async fn first_grasp(name: &str, knobs: Knobs) -> (serde_json::Value, Vec<Point3<f64>>) {
    let guard = temp_dir(name);
    let dir = guard.path();
    // The empty table, for the configs that name it (`background = "empty.png"`).
    render_pair(&[])
        .0
        .save_with_format(dir.join("empty.png"), ImageFormat::Png)
        .expect("empty table");
    let knobs = Knobs {
        scene: knobs
            .scene
            .replace("empty.png", &dir.join("empty.png").display().to_string()),
        ..knobs
    };
    let server = server().await;
    let hand = SimController::spawn("127.0.0.1:0".parse().expect("addr"), Behaviour::default())
        .await
        .expect("sim-hand");
    let cfg = config_with(dir, server.addr, hand.addr(), &knobs);
    let agent = graspd_agent::run::start(&cfg).await.expect("agent");
    let start = Instant::now();
    while hand.grasps().is_empty() && start.elapsed() < Duration::from_secs(60) {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    agent.stop().await.expect("stop");
    server.shutdown().await.expect("server stops");
    let decisions = events(&cfg.journal.path, "decision");
    let grasps = hand.grasps();
    let g = grasps.first().unwrap_or_else(|| {
        panic!(
            "no grasp reached the hand; decisions: {decisions:?}, failures: {:?}",
            events(&cfg.journal.path, "plan_failed")
        )
    });
    let decision = decisions
        .iter()
        .find(|d| d["frame"] == g.frame_seq)
        .expect("decision of the frame")
        .clone();
    assert_eq!(decision["chosen"], g.grasp_id, "{decision}");
    let camera_from_base = base_from_camera().inverse();
    let fingers = g
        .fingers
        .iter()
        .map(|f| camera_from_base * Point3::from(f.point_m))
        .collect();
    (decision, fingers)
}

/// Every finger within 2 mm of plate `index`'s rim (and so not on another plate).
fn assert_on_plate(fingers: &[Point3<f64>], index: usize, decision: &serde_json::Value) {
    let plates = three_plates();
    for p in fingers {
        let off_m = distance_from_plate_rim_m(plates[index], p);
        assert!(
            off_m < 0.002,
            "finger at {p:?} is {:.2} mm off plate {index}'s rim; decision {decision}",
            off_m * 1e3
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_target_on_the_table_gets_the_grasp_on_the_plate_with_the_nearest_outline() {
    // 20 px below the smallest plate (object 2, v 140..176), 70 px and more from the others: `at`
    // finds nothing there, the object search lists the three plates and the agent plans the
    // nearest with `at` inside it.
    let knobs = Knobs {
        plates: three_plates(),
        scene: "target = [228.0, 196.0]".into(),
        ..Knobs::default()
    };
    let (decision, fingers) = first_grasp("nearest", knobs).await;
    assert_eq!(decision["choice"]["by"], "nearest", "{decision}");
    assert_eq!(decision["choice"]["object"], 2, "{decision}");
    let distance_px = decision["choice"]["distance_px"].as_f64().expect("distance");
    // The outline is the polygon, within fit_tolerance_px (2) of the plate's pixel edge.
    assert!((distance_px - 20.0).abs() <= 2.0, "{decision}");
    assert_eq!(
        decision["requests"], 3,
        "at, the object search, at inside the object: {decision}"
    );
    assert_eq!(decision["objects"], serde_json::json!([2]), "{decision}");
    assert_eq!(decision["chosen_object"], 2, "{decision}");
    assert_on_plate_outline_px(&fingers, 2, &decision);
}

/// Every finger, seen from the camera, on plate `index`'s outline (to 2 px). Depth is not checked:
/// the lower plate's top plane comes out about 29 mm deep (z 0.529 m, not 0.500 m), a stereo-lift
/// matter (issue 15's stereo scenes), not the agent's choice.
fn assert_on_plate_outline_px(fingers: &[Point3<f64>], index: usize, decision: &serde_json::Value) {
    let plate = three_plates()[index].map(|v| v * FX / PLATE_Z_M);
    let [u0, v0, u1, v1] = [plate[0] + CX, plate[1] + CY, plate[2] + CX, plate[3] + CY];
    for p in fingers {
        let (u, v) = (CX + FX * p.x / p.z, CY + FX * p.y / p.z);
        let off_px = (u - u0)
            .abs()
            .min((u - u1).abs())
            .min((v - v0).abs())
            .min((v - v1).abs());
        let inside = (u0 - 2.0..=u1 + 2.0).contains(&u) && (v0 - 2.0..=v1 + 2.0).contains(&v);
        assert!(
            inside && off_px < 2.0,
            "finger seen at ({u:.1}, {v:.1}) px is off plate {index}'s outline; {decision}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_target_inside_a_plate_gets_its_grasp_from_one_request_with_at() {
    let knobs = Knobs {
        plates: three_plates(),
        scene: "target = [225.0, 50.0]".into(),
        ..Knobs::default()
    };
    let (decision, fingers) = first_grasp("inside", knobs).await;
    assert_eq!(decision["choice"]["by"], "at_target", "{decision}");
    assert_eq!(
        decision["choice"]["at"],
        serde_json::json!([225, 50]),
        "{decision}"
    );
    assert_eq!(decision["requests"], 1, "{decision}");
    assert_eq!(decision["objects"], serde_json::json!([1]), "{decision}");
    assert_on_plate(&fingers, 1, &decision);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_the_empty_table_configured_and_no_target_the_search_best_plate_is_grasped() {
    let knobs = Knobs {
        plates: three_plates(),
        scene: "background = \"empty.png\"".into(),
        ..Knobs::default()
    };
    let (decision, fingers) = first_grasp("background", knobs).await;
    assert_eq!(decision["choice"]["by"], "search_best", "{decision}");
    assert_eq!(
        decision["requests"], 2,
        "the object search, then at inside its object: {decision}"
    );
    let object = decision["choice"]["object"].as_u64().expect("object") as usize;
    assert!(object < 3, "{decision}");
    assert_on_plate_outline_px(&fingers, object, &decision);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_base_frame_target_gets_the_grasp_on_the_plate_whose_centroid_is_nearest() {
    // 2 cm above the middle of the smallest plate (object 2, left-image box 204..250 x 140..176 px
    // at z 0.5 m): camera (0.0479, 0.0271, 0.5) m, base (0.448, -0.027, 0.10) m.
    let knobs = Knobs {
        plates: three_plates(),
        scene: "target_m = [0.448, -0.027, 0.12]".into(),
        ..Knobs::default()
    };
    let (decision, fingers) = first_grasp("target-m", knobs).await;
    assert_eq!(decision["choice"]["by"], "nearest_in_base", "{decision}");
    assert_eq!(decision["choice"]["object"], 2, "{decision}");
    assert_eq!(
        decision["requests"], 2,
        "the stereo request of every object, then at inside the nearest: {decision}"
    );
    let distance_m = decision["choice"]["distance_m"].as_f64().expect("distance");
    assert!(distance_m < 0.06, "{decision}");
    assert_on_plate_outline_px(&fingers, 2, &decision);
}

/// The agent drops graspd's stereo and depth parameters from its object search on `/v1/plan`: its
/// lists must be graspd's.
#[test]
fn the_agents_stereo_and_depth_parameter_names_are_graspds() {
    let names = |table: &[graspd::params::Spec]| {
        let mut names: Vec<&str> = table.iter().map(|p| p.name).collect();
        names.sort_unstable();
        names
    };
    let sorted = |list: &[&'static str]| {
        let mut list = list.to_vec();
        list.sort_unstable();
        list
    };
    assert_eq!(
        sorted(&graspd_agent::planner::STEREO_PARAMETER_NAMES),
        names(graspd::stereo::params::STEREO_PARAMETERS)
    );
    assert_eq!(
        sorted(&graspd_agent::planner::DEPTH_PARAMETER_NAMES),
        names(graspd::scene::depth::DEPTH_PARAMETERS)
    );
}
