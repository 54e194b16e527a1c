//! The `graspd-agent` binary: signals, a crash, `check` and `sim-hand`.

mod support;

use graspd_agent::config::Gripper;
use graspd_agent::hand::Hand;
use graspd_agent::hand::controller::{Behaviour, HandState, SimController};
use graspd_agent::hand::link::LineHand;
use graspd_agent::planner::Plan;
use graspd_agent::safety::{self, SafetyLimits};
use nalgebra::{Isometry3, Point3};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;
use support::*;

const BIN: &str = env!("CARGO_BIN_EXE_graspd-agent");

fn signal(pid: u32, name: &str) {
    let status = Command::new("kill")
        .args([&format!("-{name}"), &pid.to_string()])
        .status()
        .expect("kill");
    assert!(status.success(), "kill -{name} {pid}");
}

/// Wait for a child without blocking the runtime; None if it outlives `limit`.
async fn wait_exit(child: &mut std::process::Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let start = std::time::Instant::now();
    while start.elapsed() < limit {
        if let Ok(Some(status)) = child.try_wait() {
            return Some(status);
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    None
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_mid_grasp_opens_the_hand_finishes_the_journal_and_exits_zero() {
    let guard = temp_dir("sigterm");
    let dir = guard.path();
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), ok_service()).await;
    // A 10 s motion: the signal arrives while the grasp is executing.
    let hand = SimController::spawn(
        "127.0.0.1:0".parse().expect("addr"),
        Behaviour {
            grasp_delay: Duration::from_secs(10),
            ..Behaviour::default()
        },
    )
    .await
    .expect("sim-hand");
    let mut cfg = TestConfig::new(dir, service.addr, hand.addr());
    cfg.ack_timeout_ms = 20_000;
    let config = cfg.write(dir);
    let mut child = Command::new(BIN)
        .args(["run", "--config"])
        .arg(&config)
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn agent");
    assert!(
        wait_until(Duration::from_secs(10), || !hand.grasps().is_empty()).await,
        "grasp started"
    );
    assert!(matches!(hand.state(), HandState::Moving { .. }));
    signal(child.id(), "TERM");
    let status = wait_exit(&mut child, Duration::from_secs(5)).await;
    if status.is_none() {
        let _ = child.kill();
    }
    let status = status.expect("exited within 5 s of SIGTERM");
    assert!(status.success(), "exit status {status:?}");
    assert_eq!(hand.state(), HandState::Open, "the hand was opened");
    let received = hand.received();
    let names: Vec<&str> = received.iter().map(|r| r.request.command.name()).collect();
    let grasp_at = names.iter().position(|n| *n == "grasp").expect("grasp");
    assert!(
        names[grasp_at..].contains(&"open"),
        "open after the grasp: {names:?}"
    );
    let journal = graspd_agent::journal::read_journal(&cfg.journal).expect("journal");
    let last = journal.last().expect("lines");
    assert_eq!(
        (last["event"].as_str(), last["hand_opened"].as_bool()),
        (Some("stop"), Some(true))
    );
    assert!(
        events(&cfg.journal, "hand_error")
            .iter()
            .any(|e| e["code"] == "interrupted")
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigint_when_idle_exits_zero() {
    let guard = temp_dir("sigint");
    let dir = guard.path();
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), ok_service()).await;
    let hand = SimController::spawn("127.0.0.1:0".parse().expect("addr"), Behaviour::default())
        .await
        .expect("sim-hand");
    let cfg = TestConfig::new(dir, service.addr, hand.addr());
    let config = cfg.write(dir);
    let mut child = Command::new(BIN)
        .args(["run", "--config"])
        .arg(&config)
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    assert!(wait_until(Duration::from_secs(10), || !hand.grasps().is_empty()).await);
    signal(child.id(), "INT");
    let status = wait_exit(&mut child, Duration::from_secs(5))
        .await
        .expect("exited");
    assert!(status.success(), "{status:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_killed_agent_leaves_every_sent_command_in_the_journal() {
    let guard = temp_dir("crash");
    let dir = guard.path();
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), ok_service()).await;
    let hand = SimController::spawn("127.0.0.1:0".parse().expect("addr"), Behaviour::default())
        .await
        .expect("sim-hand");
    let cfg = TestConfig::new(dir, service.addr, hand.addr());
    let config = cfg.write(dir);
    let mut child = Command::new(BIN)
        .args(["run", "--config"])
        .arg(&config)
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    assert!(wait_until(Duration::from_secs(10), || hand.grasps().len() >= 4).await);
    signal(child.id(), "KILL");
    let _ = wait_exit(&mut child, Duration::from_secs(5)).await;
    // Write-ahead + fsync per line: whatever the hand received is in the journal, crash or not.
    let journaled: Vec<u64> = events(&cfg.journal, "command")
        .iter()
        .filter_map(|c| c["frame"].as_u64())
        .collect();
    for g in hand.grasps() {
        assert!(
            journaled.contains(&g.frame_seq),
            "frame {} reached the hand but not the journal",
            g.frame_seq
        );
    }
    assert!(events(&cfg.journal, "stop").is_empty(), "killed, so no stop line");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn check_reports_each_piece_and_fails_when_the_hand_is_missing() {
    let guard = temp_dir("check");
    let dir = guard.path();
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), ok_service()).await;
    let hand = SimController::spawn("127.0.0.1:0".parse().expect("addr"), Behaviour::default())
        .await
        .expect("sim-hand");
    let cfg = TestConfig::new(dir, service.addr, hand.addr());
    let config = cfg.write(dir);
    let out = tokio::task::spawn_blocking(move || {
        Command::new(BIN)
            .args(["check", "--config"])
            .arg(&config)
            .output()
    })
    .await
    .expect("join")
    .expect("run check");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{text}");
    for piece in ["config", "camera", "service", "hand"] {
        assert!(
            text.lines().any(|l| l.starts_with("ok") && l.contains(piece)),
            "{piece} in {text}"
        );
    }

    let mut cfg = TestConfig::new(dir, service.addr, free_port());
    cfg.journal = dir.join("journal2.jsonl");
    let config = cfg.write(dir);
    let out = tokio::task::spawn_blocking(move || {
        Command::new(BIN)
            .args(["check", "--config"])
            .arg(&config)
            .output()
    })
    .await
    .expect("join")
    .expect("run check");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.lines().any(|l| l.starts_with("FAIL") && l.contains("hand")),
        "{text}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn config_with_an_unknown_key_is_refused_by_run() {
    let guard = temp_dir("badkey");
    let dir = guard.path();
    let cfg = TestConfig::new(dir, free_port(), free_port());
    let path = dir.join("bad.toml");
    std::fs::write(&path, format!("{}\n[camera_extra]\nx = 1\n", cfg.toml())).expect("write");
    let out = Command::new(BIN)
        .args(["run", "--config"])
        .arg(&path)
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("camera_extra"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sim_hand_subcommand_plays_a_controller_that_can_refuse() {
    let mut child = Command::new(BIN)
        .args(["sim-hand", "--listen", "127.0.0.1:0", "--refuse"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn sim-hand");
    let stdout = child.stdout.take().expect("stdout");
    let line = tokio::task::spawn_blocking(move || {
        let mut line = String::new();
        BufReader::new(stdout).read_line(&mut line).map(|_| line)
    })
    .await
    .expect("join")
    .expect("read");
    let addr = line.trim().rsplit(' ').next().expect("address").to_string();
    let hand = LineHand::tcp(addr, Duration::from_secs(2), 0.12);
    hand.heartbeat().await.expect("ping acknowledged");
    hand.open().await.expect("open acknowledged");
    let plan = Plan {
        plan_id: "p".into(),
        frame_seq: 1,
        database: serde_json::from_value(canned_database()).expect("database"),
        choice: graspd_agent::planner::Choice::SceneBest,
        requests: 1,
        latency: Duration::ZERO,
    };
    let limits = SafetyLimits {
        min_epsilon: 0.0,
        min_independent_range_px: 0.0,
        max_plan_age: Duration::from_secs(5),
        workspace_min_m: Point3::new(-2.0, -2.0, -2.0),
        workspace_max_m: Point3::new(2.0, 2.0, 2.0),
        gripper: Gripper::ThreeFinger { max_aperture_m: 0.2 },
        standoff_m: 0.05,
        base_from_camera: Isometry3::identity(),
    };
    let now = std::time::Instant::now();
    let grasp = safety::select(&plan, now, &limits, now)
        .chosen
        .expect("checked grasp");
    let err = hand.grasp(&grasp).await.expect_err("--refuse");
    assert!(err.to_string().contains("refuse"), "{err}");
    signal(child.id(), "TERM");
    let status = wait_exit(&mut child, Duration::from_secs(5))
        .await
        .expect("exited");
    assert!(status.success());
}
