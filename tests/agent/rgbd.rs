//! The agent on recorded RGB-D frames against the real graspd server: the committed rendered
//! scenes of `tests/data/rgbd_scenes` (`cargo run --example test_rgbd_scenes`) replayed by an
//! `rgbd_replay` camera, planned on `/v1/plan/rgbd`, the grasp sent to the sim-hand over TCP,
//! journaled and acknowledged; and a base-frame `target_m` that picks its object from the answer's
//! scene part.
//!
//! The robot base is the table's frame of the `table` scene (examples/test_rgbd_scenes/render.rs):
//! origin where the optical axis meets the table, x along the image's x, y away from the camera,
//! z up; the camera looks at it from 0.9 m along an axis tilted 50 deg from the table's normal.

use super::{events, server, temp_dir};
use graspd_agent::config::AgentConfig;
use graspd_agent::hand::controller::{Behaviour, SimController};
use graspd_agent::hand::protocol::{GraspCommand, ParallelGraspCommand};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const TABLE_TILT_DEG: f64 = 50.0;
const TABLE_DISTANCE_M: f64 = 0.9;

fn rgbd_scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rgbd_scenes")
}

/// base_from_camera of the table scene as `quaternion_xyzw` and `translation_m`: the inverse of
/// camera_from_table, whose columns are the table's x, y, up in the camera frame and whose
/// translation is (0, 0, distance).
fn table_pose() -> ([f64; 4], [f64; 3]) {
    use graspd_agent::nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
    let t = TABLE_TILT_DEG.to_radians();
    let columns = Matrix3::from_columns(&[
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, -t.cos(), t.sin()),
        Vector3::new(0.0, -t.sin(), -t.cos()),
    ]);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(columns));
    let camera_from_table = Isometry3::from_parts(Translation3::new(0.0, 0.0, TABLE_DISTANCE_M), rotation);
    let base_from_camera = camera_from_table.inverse();
    let q = base_from_camera.rotation.into_inner().coords;
    let p = base_from_camera.translation.vector;
    ([q.x, q.y, q.z, q.w], [p.x, p.y, p.z])
}

fn rgbd_config(
    dir: &Path,
    frames: &Path,
    service: std::net::SocketAddr,
    hand: std::net::SocketAddr,
    hand_geometry: &str,
    scene: &str,
) -> AgentConfig {
    let (q, t) = table_pose();
    let text = format!(
        r#"
[service]
url = "http://{service}"
request_timeout_ms = 60000
initial_backoff_ms = 50
max_backoff_ms = 500
params = {{ friction = 0.5, best = 3 }}
[camera]
kind = "rgbd_replay"
folder = "{frames}"
rate_hz = 4.0
[hand_eye.base_from_camera]
translation_m = {t:?}
quaternion_xyzw = {q:?}
[hand]
driver = {{ kind = "tcp", address = "{hand}" }}
{hand_geometry}
standoff_m = 0.05
[safety]
max_plan_age_ms = 60000
workspace_min_m = [-1.0, -1.0, -1.0]
workspace_max_m = [1.0, 1.0, 1.0]
[journal]
path = "{journal}"
{scene}
"#,
        frames = frames.display(),
        journal = dir.join("journal.jsonl").display(),
    );
    AgentConfig::parse(&text).expect("rgbd e2e config")
}

/// The three-finger hand of these tests.
const THREE_FINGER: &str = "max_aperture_m = 0.20";

/// Run the agent until the journal has `count` lines of `event` (60 s at most); the grasps the
/// hand received and the journal's path (in the returned folder).
async fn run_until_journaled(
    name: &str,
    frames: &Path,
    scene: &str,
    event: &str,
    count: usize,
) -> (Vec<GraspCommand>, PathBuf, tempfile::TempDir) {
    let (grasps, _, journal, guard) = run_hand_until_journaled(
        name,
        frames,
        THREE_FINGER,
        Behaviour::default(),
        scene,
        event,
        count,
    )
    .await;
    (grasps, journal, guard)
}

/// [`run_until_journaled`] with these `[hand]` geometry lines and sim-hand behaviour; the
/// three-finger and the parallel grasps the hand received.
async fn run_hand_until_journaled(
    name: &str,
    frames: &Path,
    hand_geometry: &str,
    behaviour: Behaviour,
    scene: &str,
    event: &str,
    count: usize,
) -> (
    Vec<GraspCommand>,
    Vec<ParallelGraspCommand>,
    PathBuf,
    tempfile::TempDir,
) {
    let guard = temp_dir(name);
    let dir = guard.path().to_path_buf();
    let server = server().await;
    let hand = SimController::spawn("127.0.0.1:0".parse().expect("addr"), behaviour)
        .await
        .expect("sim-hand");
    let cfg = rgbd_config(&dir, frames, server.addr, hand.addr(), hand_geometry, scene);
    let agent = graspd_agent::run::start(&cfg).await.expect("agent");
    let journal = cfg.journal.path.clone();
    let start = Instant::now();
    while events(&journal, event).len() < count && start.elapsed() < Duration::from_secs(60) {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    agent.stop().await.expect("stop");
    server.shutdown().await.expect("server stops");
    (hand.grasps(), hand.parallel_grasps(), journal, guard)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_committed_rgbd_scene_is_planned_on_the_rgbd_route_and_its_candidates_journaled() {
    let (_, journal, _guard) = run_until_journaled("rgbd-route", &rgbd_scenes(), "", "decision", 3).await;
    assert!(
        events(&journal, "plan_failed").is_empty(),
        "{:?}",
        events(&journal, "plan_failed")
    );
    let requests = events(&journal, "plan_request");
    let decisions = events(&journal, "decision");
    assert!(decisions.len() >= 3, "{decisions:?}");
    for decision in &decisions {
        let origin = requests
            .iter()
            .find(|r| r["frame"] == decision["frame"])
            .and_then(|r| r["origin"].as_str())
            .expect("the decision's frame was requested");
        // Each scene's parts (at least two each) planned, the scene's best examined as candidates,
        // each naming a planned object.
        let objects = decision["objects"].as_array().expect("objects");
        assert!(objects.len() >= 2, "{origin}: {decision}");
        let candidates = decision["candidates"].as_array().expect("candidates");
        assert!(!candidates.is_empty(), "{origin}: {decision}");
        assert!(
            candidates.iter().all(|c| objects.contains(&c["object"])),
            "{origin}: {decision}"
        );
        assert_eq!(decision["choice"]["by"], "scene_best", "{decision}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_committed_rgbd_scene_is_planned_on_the_rgbd_route_and_its_grasp_acknowledged() {
    let (grasps, journal, _guard) = run_until_journaled("rgbd-scenes", &rgbd_scenes(), "", "ack", 3).await;
    let decisions = events(&journal, "decision");
    let acks = events(&journal, "ack");
    assert!(
        events(&journal, "plan_failed").is_empty(),
        "{:?}",
        events(&journal, "plan_failed")
    );
    assert!(
        acks.len() >= 3,
        "{} grasps acknowledged; decisions: {decisions:?}",
        acks.len()
    );
    // The three scenes, each from its subfolder's rgb.png + depth.png + camera.json.
    let requests = events(&journal, "plan_request");
    let mut origins: Vec<&str> = requests.iter().filter_map(|r| r["origin"].as_str()).collect();
    origins.sort_unstable();
    origins.dedup();
    assert_eq!(
        origins,
        ["table/rgb.png", "tote/rgb.png", "touching/rgb.png"],
        "{requests:?}"
    );
    for ack in &acks {
        let frame = &ack["frame"];
        let command = events(&journal, "command")
            .into_iter()
            .find(|c| &c["frame"] == frame && c["grasp_id"] == ack["grasp_id"])
            .unwrap_or_else(|| panic!("no command before the ack {ack}"));
        let decision = decisions
            .iter()
            .find(|d| &d["frame"] == frame)
            .expect("decision of the frame");
        assert_eq!(decision["choice"]["by"], "scene_best", "{decision}");
        assert_eq!(decision["requests"], 1, "{decision}");
        assert_eq!(command["object"], decision["chosen_object"], "{decision}");
    }
    assert!(
        grasps
            .iter()
            .all(|g| g.frame_id == "base" && g.fingers.len() == 3)
    );
}

/// A box of the table scene (examples/test_rgbd_scenes/render.rs), table frame (m).
struct Part {
    name: &'static str,
    centre: [f64; 2],
    half: [f64; 2],
    height_m: f64,
    yaw_rad: f64,
}

const TALL_WHITE_BOX: Part = Part {
    name: "tall white box",
    centre: [0.17, 0.1],
    half: [0.03, 0.03],
    height_m: 0.09,
    yaw_rad: 0.0,
};
const RED_BOX: Part = Part {
    name: "red box",
    centre: [-0.18, 0.05],
    half: [0.05, 0.035],
    height_m: 0.06,
    yaw_rad: 0.3,
};

impl Part {
    /// Whether a table-frame point lies in the box grown by `margin_m` on every side.
    fn holds(&self, p: [f64; 3], margin_m: f64) -> bool {
        let (c, s) = (self.yaw_rad.cos(), self.yaw_rad.sin());
        let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
        u.abs() <= self.half[0] + margin_m
            && v.abs() <= self.half[1] + margin_m
            && (-margin_m..=self.height_m + margin_m).contains(&p[2])
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn target_m_grasps_the_part_whose_centroid_is_nearest_the_base_point() {
    let frames = rgbd_scenes().join("table");
    for part in [TALL_WHITE_BOX, RED_BOX] {
        let name = part.name;
        let [x, y] = part.centre;
        // A point 2 cm above the part's top, in the base (table) frame.
        let scene = format!("[scene]\ntarget_m = [{x:?}, {y:?}, {:?}]", part.height_m + 0.02);
        let (grasps, journal, _guard) = run_until_journaled(
            &format!("rgbd-target-{}", name.replace(' ', "-")),
            &frames,
            &scene,
            "ack",
            1,
        )
        .await;
        let decisions = events(&journal, "decision");
        let g = grasps.first().unwrap_or_else(|| {
            panic!(
                "{name}: no grasp reached the hand; decisions {decisions:?}, failures {:?}",
                events(&journal, "plan_failed")
            )
        });
        let decision = decisions
            .iter()
            .find(|d| d["frame"] == g.frame_seq)
            .expect("decision of the frame");
        assert_eq!(decision["choice"]["by"], "nearest_in_base", "{decision}");
        assert_eq!(decision["requests"], 2, "{decision}");
        let object = &decision["choice"]["object"];
        assert_eq!(&decision["chosen_object"], object, "{decision}");
        assert_eq!(decision["objects"], serde_json::json!([object]), "{decision}");
        // The centroid of the part's visible points lies within 6 cm of the target, 2 cm above
        // the part's top (measured: 2.1 cm for the white box, 4.0 cm for the red one).
        let distance_m = decision["choice"]["distance_m"].as_f64().expect("distance");
        eprintln!("{name}: object {object}, centroid {distance_m:.4} m from target_m");
        assert!(distance_m < 0.06, "{name}: {decision}");
        // Every finger on that part: inside its box grown by 5 mm.
        for f in &g.fingers {
            assert!(
                part.holds(f.point_m, 0.005),
                "{name}: finger {:?} at {:?} is not on the part; {decision}",
                f.finger,
                f.point_m
            );
        }
    }
}

/// A fixed cell: the empty scene's depth holds the red box (a fixture). With `target_m` over the
/// red box the agent grasps another part, never the fixture.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_the_empty_scenes_depth_a_fixture_under_the_target_is_never_grasped() {
    let scene = crate::render::scenes()
        .into_iter()
        .next()
        .expect("the table scene");
    assert_eq!(scene.name, "table");
    let fixture = crate::render::Scene {
        parts: scene.parts[..1].to_vec(),
        ..crate::render::scenes()
            .into_iter()
            .next()
            .expect("the table scene")
    };
    let guard = temp_dir("rgbd-empty-depth");
    let empty_depth = guard.path().join("empty-depth.png");
    crate::render::render(&fixture)
        .depth_mm
        .save(&empty_depth)
        .expect("empty-depth.png");
    let [x, y] = RED_BOX.centre;
    let scene_toml = format!(
        "[scene]\ntarget_m = [{x:?}, {y:?}, {:?}]\nbackground = \"{}\"",
        RED_BOX.height_m + 0.02,
        empty_depth.display()
    );
    let (grasps, journal, _run) = run_until_journaled(
        "rgbd-fixture",
        &rgbd_scenes().join("table"),
        &scene_toml,
        "ack",
        1,
    )
    .await;
    let decisions = events(&journal, "decision");
    let g = grasps.first().unwrap_or_else(|| {
        panic!(
            "no grasp reached the hand; decisions {decisions:?}, failures {:?}",
            events(&journal, "plan_failed")
        )
    });
    for f in &g.fingers {
        assert!(
            !RED_BOX.holds(f.point_m, 0.005),
            "finger {:?} at {:?} is on the fixture; {decisions:?}",
            f.finger,
            f.point_m
        );
    }
    drop(guard);
}

/// The parallel gripper of these tests: 12 cm stroke, 1 cm clearance per jaw (the service asked
/// for contacts at most 10 cm apart).
const PARALLEL: &str = "kind = \"parallel\"\nmax_opening_m = 0.12\nclearance_m = 0.01";
const STROKE_M: f64 = 0.12;

/// A parallel hand over the table scene: the service plans pairs (`fingers = 2`), the sim-hand
/// (told the same stroke) receives a parallel grasp whose jaws lie on the part under `target_m`,
/// against the renderer's boxes, opening less than the stroke with room for both clearances.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_parallel_hand_closes_its_jaws_on_the_part_under_target_m() {
    let frames = rgbd_scenes().join("table");
    for part in [TALL_WHITE_BOX, RED_BOX] {
        let name = part.name;
        let [x, y] = part.centre;
        let scene = format!("[scene]\ntarget_m = [{x:?}, {y:?}, {:?}]", part.height_m + 0.02);
        let behaviour = Behaviour {
            max_opening_m: Some(STROKE_M),
            ..Behaviour::default()
        };
        let (three, pairs, journal, _guard) = run_hand_until_journaled(
            &format!("rgbd-parallel-{}", name.replace(' ', "-")),
            &frames,
            PARALLEL,
            behaviour,
            &scene,
            "ack",
            1,
        )
        .await;
        let decisions = events(&journal, "decision");
        assert!(
            three.is_empty(),
            "{name}: a three-finger grasp reached a parallel hand"
        );
        let g = pairs.first().unwrap_or_else(|| {
            panic!(
                "{name}: no parallel grasp reached the hand; decisions {decisions:?}, failures {:?}, hand errors {:?}",
                events(&journal, "plan_failed"),
                events(&journal, "hand_error")
            )
        });
        let requests = events(&journal, "plan_request");
        let decision = decisions
            .iter()
            .find(|d| d["frame"] == g.frame_seq)
            .expect("decision of the frame");
        assert_eq!(decision["choice"]["by"], "nearest_in_base", "{decision}");
        // Every candidate was a pair: no `gripper` refusal.
        for c in decision["candidates"].as_array().expect("candidates") {
            let checks = c["checks"].as_array().expect("checks");
            let gripper = checks
                .iter()
                .find(|k| k["check"] == "gripper")
                .expect("gripper check");
            assert_eq!(gripper["passed"], true, "{name}: {c}");
        }
        let [a, b] = [g.jaws[0].point_m, g.jaws[1].point_m];
        let opening = (0..3).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt();
        eprintln!(
            "{name}: jaws at {a:.4?} and {b:.4?}, opening {:.4} m (before {:.4} m), {} candidates, {} requests",
            g.opening_after_m,
            g.opening_before_m,
            decision["candidates"].as_array().map_or(0, Vec::len),
            requests.len()
        );
        for jaw in &g.jaws {
            assert!(
                part.holds(jaw.point_m, 0.005),
                "{name}: jaw at {:?} is not on the part; {decision}",
                jaw.point_m
            );
        }
        // The jaws close to the contacts' separation across the approach (their plates close
        // horizontally whatever the contacts' heights): the line without its part along it.
        let along = (0..3).map(|i| (b[i] - a[i]) * g.approach[i]).sum::<f64>();
        let across = (0..3)
            .map(|i| (b[i] - a[i] - along * g.approach[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!((across - g.opening_after_m).abs() < 1e-9, "{name}: {g:?}");
        assert!(g.opening_after_m <= opening + 1e-12);
        // The box is held across two opposite sides: the jaws close to at least that side's
        // width and at most its width over the cosine of the friction cone's half-angle (a line
        // slanted within the cones, mu = 0.5), within 5 mm.
        let slant = 0.5f64.atan().cos();
        assert!(
            part.half.iter().any(|h| {
                g.opening_after_m > 2.0 * h - 0.005 && g.opening_after_m < 2.0 * h / slant + 0.005
            }),
            "{name}: {g:?}"
        );
        assert!(g.opening_after_m + 0.02 <= STROKE_M + 1e-12, "{name}: {g:?}");
        assert!(
            (g.opening_before_m - (g.opening_after_m + 0.02)).abs() < 1e-9,
            "{name}: {g:?}"
        );
        // The closing axis is unit, from jaw 0 to jaw 1; the pose sits at their midpoint.
        for i in 0..3 {
            assert!(
                (g.closing_axis[i] - (b[i] - a[i]) / opening).abs() < 1e-9,
                "{name}: {g:?}"
            );
            assert!(
                (g.grasp_pose.position_m[i] - (a[i] + b[i]) / 2.0).abs() < 1e-9,
                "{name}: {g:?}"
            );
        }
        assert_eq!(g.frame_id, "base");
    }
}

/// The agent's stroke is wider than the controller's: the sim-hand, the second party, refuses the
/// parallel grasp the agent checked against its own (wrong) stroke, and the agent journals it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_sim_hand_refuses_a_parallel_grasp_wider_than_its_stroke() {
    let [x, y] = TALL_WHITE_BOX.centre;
    let scene = format!(
        "[scene]\ntarget_m = [{x:?}, {y:?}, {:?}]",
        TALL_WHITE_BOX.height_m + 0.02
    );
    let behaviour = Behaviour {
        // The white box is 6 cm wide: 6 + 2 x 1 cm clearance > 5 cm.
        max_opening_m: Some(0.05),
        ..Behaviour::default()
    };
    let (_, pairs, journal, _guard) = run_hand_until_journaled(
        "rgbd-parallel-stroke",
        &rgbd_scenes().join("table"),
        PARALLEL,
        behaviour,
        &scene,
        "hand_error",
        1,
    )
    .await;
    let errors = events(&journal, "hand_error");
    let error = errors
        .first()
        .unwrap_or_else(|| panic!("no hand error; decisions {:?}", events(&journal, "decision")));
    assert_eq!(error["code"], "refused", "{error}");
    let detail = error["detail"].as_str().unwrap_or_default();
    assert!(detail.contains("exceeds the stroke 0.0500 m"), "{error}");
    assert!(!pairs.is_empty() && pairs.iter().all(|g| g.opening_before_m > 0.05));
    assert!(events(&journal, "ack").is_empty());
}
