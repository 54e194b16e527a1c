//! The control loop under faults, in process: real sockets for the service (a stand-in that serves
//! canned stereo databases) and the hand (the sim-hand controller over TCP), the real driver stack.

mod support;

use graspd_agent::hand::controller::{Behaviour, DropMode, SimController};
use graspd_agent::run;
use std::time::Duration;
use support::*;

async fn controller(behaviour: Behaviour) -> SimController {
    SimController::spawn("127.0.0.1:0".parse().expect("addr"), behaviour)
        .await
        .expect("sim-hand")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn checked_grasp_reaches_the_hand_in_the_base_frame() {
    let guard = temp_dir("happy");
    let dir = guard.path();
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), ok_service()).await;
    let hand = controller(Behaviour::default()).await;
    let cfg = TestConfig::new(dir, service.addr, hand.addr());
    let agent = run::start(&cfg.config()).await.expect("start");
    assert!(
        wait_until(Duration::from_secs(10), || !hand.grasps().is_empty()).await,
        "no grasp sent"
    );
    // The hand has the grasp before its ack reaches the agent's journal: stopping in between
    // would leave nothing to check.
    let acked = wait_until(Duration::from_secs(10), || {
        !events(&cfg.journal, "ack").is_empty()
    })
    .await;
    let summary = agent.stop().await.expect("stop");
    assert!(acked, "acks journaled");
    assert!(summary.hand_opened);
    let g = &hand.grasps()[0];
    assert_eq!(
        (g.grasp_id, g.frame_id.as_str()),
        (4, "base"),
        "the best grasp, in the base frame"
    );
    // Camera (x, y, z) -> base (0.40 + x, -y, 0.60 - z): the thumb at camera (-0.03, 0, 0.55).
    let thumb = g.fingers[0].point_m;
    for (got, want) in thumb.iter().zip([0.37, 0.0, 0.05]) {
        assert!((got - want).abs() < 1e-9, "thumb {thumb:?}");
    }
    // Approach +z in the camera is -z in the base; the pre-grasp is 5 cm above the grasp centre.
    assert!((g.approach[2] + 1.0).abs() < 1e-9, "approach {:?}", g.approach);
    assert!(
        (g.pregrasp.position_m[2] - 0.10).abs() < 1e-9,
        "pregrasp {:?}",
        g.pregrasp
    );
    let last = graspd_agent::journal::read_journal(&cfg.journal).expect("journal");
    assert_eq!(last.last().map(|l| l["event"].clone()), Some("stop".into()));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn service_down_at_start_is_retried_until_it_comes_up() {
    let guard = temp_dir("down");
    let dir = guard.path();
    let service_addr = free_port();
    let hand = controller(Behaviour::default()).await;
    let cfg = TestConfig::new(dir, service_addr, hand.addr());
    let agent = run::start(&cfg.config()).await.expect("start without a service");
    tokio::time::sleep(Duration::from_millis(1200)).await;
    let failures = events(&cfg.journal, "plan_failed");
    assert!(
        failures.len() >= 3,
        "retried while down: {} failures",
        failures.len()
    );
    assert!(
        failures
            .iter()
            .all(|f| f["code"] == "unreachable" && f["retryable"] == true)
    );
    // Backoff: never faster than half the initial 50 ms, never slower than the 400 ms cap.
    assert!(
        failures.len() <= 1200 / 25 + 1,
        "{} failures in 1.2 s",
        failures.len()
    );
    assert!(failures.iter().all(|f| {
        f["retry_in_ms"]
            .as_u64()
            .is_some_and(|ms| (25..=400).contains(&ms))
    }));
    assert!(hand.grasps().is_empty());

    let service = fixture_service(service_addr, ok_service()).await;
    assert!(
        wait_until(Duration::from_secs(5), || !hand.grasps().is_empty()).await,
        "recovered"
    );
    agent.stop().await.expect("stop");
    // The grasp is for a frame captured after the outage, not one queued during it.
    let first_served = service.requests()[0].1;
    let failed_frames: Vec<u64> = failures.iter().filter_map(|f| f["frame"].as_u64()).collect();
    assert!(failed_frames.iter().all(|&f| f < first_served));
    assert_eq!(hand.grasps()[0].frame_seq, first_served);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_service_builds_no_backlog_and_plans_the_newest_frame() {
    let guard = temp_dir("slow");
    let dir = guard.path();
    let mut behaviour = ok_service();
    behaviour.delay = Duration::from_millis(400);
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), behaviour).await;
    let hand = controller(Behaviour::default()).await;
    let mut cfg = TestConfig::new(dir, service.addr, hand.addr());
    cfg.rate_hz = 50.0;
    let agent = run::start(&cfg.config()).await.expect("start");
    tokio::time::sleep(Duration::from_millis(2500)).await;
    let summary = agent.stop().await.expect("stop");
    let requests = service.requests();
    // 2.5 s at 400 ms a plan: at most 7 requests although ~125 frames were captured.
    assert!(
        (3..=7).contains(&requests.len()),
        "{} plan requests",
        requests.len()
    );
    assert!(summary.counts.frames_captured >= 80, "{:?}", summary.counts);
    assert!(summary.counts.frames_skipped >= 60, "{:?}", summary.counts);
    // Each plan is for a frame at most ~one period old when sent (50 Hz: 20 ms; tolerance 60 ms).
    for r in events(&cfg.journal, "plan_request") {
        let age = r["frame_age_ms"].as_f64().unwrap_or(f64::MAX);
        assert!(age < 60.0, "frame {} was {age:.1} ms old when sent", r["frame"]);
    }
    let frames: Vec<u64> = requests.iter().map(|r| r.1).collect();
    assert!(
        frames.windows(2).all(|w| w[1] > w[0] + 10),
        "newest frames only: {frames:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hand_that_stops_acking_is_opened_and_gets_nothing_until_it_recovers() {
    let guard = temp_dir("silent");
    let dir = guard.path();
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), ok_service()).await;
    let hand = controller(Behaviour::default()).await;
    let mut cfg = TestConfig::new(dir, service.addr, hand.addr());
    cfg.rate_hz = 10.0;
    let agent = run::start(&cfg.config()).await.expect("start");
    assert!(wait_until(Duration::from_secs(5), || !hand.grasps().is_empty()).await);
    hand.set_behaviour(Behaviour {
        drop: DropMode::All,
        ..Behaviour::default()
    });
    assert!(
        wait_until(Duration::from_secs(5), || !events(&cfg.journal, "watchdog")
            .is_empty())
        .await,
        "watchdog tripped"
    );
    let tripped_at = std::time::Instant::now();
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let during: Vec<_> = hand
        .received()
        .into_iter()
        .filter(|r| r.at > tripped_at)
        .collect();
    let names: std::collections::BTreeSet<&str> = during.iter().map(|r| r.request.command.name()).collect();
    assert!(
        names.iter().all(|n| *n == "ping" || *n == "open"),
        "sent while paused: {names:?}"
    );
    assert!(
        hand.received().iter().any(|r| r.request.command.name() == "open"),
        "the trip opened the hand"
    );
    assert_eq!(agent.status.snapshot().status, "paused");

    let grasps_before = hand.grasps().len();
    hand.set_behaviour(Behaviour::default());
    assert!(
        wait_until(Duration::from_secs(5), || hand.grasps().len() > grasps_before).await,
        "grasps resume after recovery"
    );
    agent.stop().await.expect("stop");
    let dog = events(&cfg.journal, "watchdog");
    assert_eq!(dog[0]["action"], "tripped");
    assert!(dog.iter().any(|d| d["action"] == "recovered"), "{dog:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stale_plan_is_refused_and_the_reason_journaled() {
    let guard = temp_dir("stale");
    let dir = guard.path();
    let mut behaviour = ok_service();
    behaviour.delay = Duration::from_millis(300);
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), behaviour).await;
    let hand = controller(Behaviour::default()).await;
    let mut cfg = TestConfig::new(dir, service.addr, hand.addr());
    cfg.max_plan_age_ms = 100;
    let agent = run::start(&cfg.config()).await.expect("start");
    assert!(
        wait_until(Duration::from_secs(5), || events(&cfg.journal, "decision").len()
            >= 2)
        .await
    );
    agent.stop().await.expect("stop");
    assert!(hand.grasps().is_empty(), "a stale plan never reaches the hand");
    for d in events(&cfg.journal, "decision") {
        assert!(d["chosen"].is_null());
        for c in d["candidates"].as_array().expect("candidates") {
            let failed: Vec<&str> = c["checks"]
                .as_array()
                .expect("checks")
                .iter()
                .filter(|k| k["passed"] == false)
                .filter_map(|k| k["check"].as_str())
                .collect();
            assert_eq!(failed, ["plan_age"], "{c}");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grasp_outside_the_workspace_is_refused_and_the_reason_journaled() {
    let guard = temp_dir("workspace");
    let dir = guard.path();
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), ok_service()).await;
    let hand = controller(Behaviour::default()).await;
    let mut cfg = TestConfig::new(dir, service.addr, hand.addr());
    // The contacts are at base z = 0.05 m: a box topping out at 0.04 m excludes them.
    cfg.workspace_max_m = [0.70, 0.30, 0.04];
    let agent = run::start(&cfg.config()).await.expect("start");
    assert!(
        wait_until(Duration::from_secs(5), || !events(&cfg.journal, "decision")
            .is_empty())
        .await
    );
    agent.stop().await.expect("stop");
    assert!(hand.grasps().is_empty());
    let d = &events(&cfg.journal, "decision")[0];
    let candidates = d["candidates"].as_array().expect("candidates");
    assert_eq!(candidates.len(), 2, "both grasps examined");
    let workspace = candidates[0]["checks"]
        .as_array()
        .expect("checks")
        .iter()
        .find(|k| k["check"] == "workspace")
        .cloned()
        .expect("workspace check");
    assert_eq!(workspace["passed"], false);
    assert!(
        workspace["detail"].as_str().unwrap_or("").contains("contact"),
        "{workspace}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_frame_is_executed_at_most_once() {
    let guard = temp_dir("once");
    let dir = guard.path();
    let service = fixture_service("127.0.0.1:0".parse().expect("addr"), ok_service()).await;
    let hand = controller(Behaviour::default()).await;
    let cfg = TestConfig::new(dir, service.addr, hand.addr());
    let agent = run::start(&cfg.config()).await.expect("start");
    assert!(wait_until(Duration::from_secs(10), || hand.grasps().len() >= 5).await);
    agent.stop().await.expect("stop");
    let frames: Vec<u64> = hand.grasps().iter().map(|g| g.frame_seq).collect();
    assert!(
        frames.windows(2).all(|w| w[1] > w[0]),
        "frames strictly increase: {frames:?}"
    );
}
