//! The service and safety faults against the real graspd server (no stand-in): a service
//! that is down when the agent starts, a service slower than the camera, a plan too old to act on,
//! and grasps outside the workspace box. Same rendered plate, replay source and TCP sim-hand as the
//! end-to-end test; only the agent's config knobs and the server's settings change.

use super::{Knobs, config_with, events, temp_dir};
use graspd::service::settings::{ApiKey, Settings};
use graspd_agent::hand::controller::{Behaviour, SimController};
use graspd_agent::journal::unix_ms;
use serde_json::Value;
use std::net::SocketAddr;
use std::time::{Duration, Instant, SystemTime};

async fn sim_hand() -> SimController {
    SimController::spawn("127.0.0.1:0".parse().expect("addr"), Behaviour::default())
        .await
        .expect("sim-hand")
}

async fn server_with(settings: Settings) -> graspd::service::RunningServer {
    graspd::service::spawn(settings).await.expect("graspd")
}

fn random_port_settings() -> Settings {
    Settings {
        bind: "127.0.0.1:0".parse().expect("addr"),
        ..Settings::default()
    }
}

/// A loopback port nobody listens on (bound, read, released).
fn free_port() -> SocketAddr {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    listener.local_addr().expect("addr")
}

/// Poll `done` every 50 ms until it holds or `limit` passes; whether it held.
async fn wait_until(limit: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    loop {
        if done() {
            return true;
        }
        if start.elapsed() >= limit {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// The names of the checks a journaled candidate failed.
fn failed_checks(candidate: &Value) -> Vec<String> {
    candidate["checks"]
        .as_array()
        .map(|checks| {
            checks
                .iter()
                .filter(|k| k["passed"] == false)
                .filter_map(|k| k["check"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default()
}

fn check_named<'a>(candidate: &'a Value, name: &str) -> Option<&'a Value> {
    candidate["checks"]
        .as_array()?
        .iter()
        .find(|k| k["check"] == name)
}

/// The sum of `graspd_http_requests_total` over the series whose labels include every `labels` pair.
async fn requests_counted(server: SocketAddr, labels: &[(&str, &str)]) -> f64 {
    let text = reqwest::get(format!("http://{server}/metrics"))
        .await
        .expect("GET /metrics")
        .text()
        .await
        .expect("metrics text");
    text.lines()
        .filter(|l| l.starts_with("graspd_http_requests_total{"))
        .filter(|l| labels.iter().all(|(k, v)| l.contains(&format!("{k}=\"{v}\""))))
        .filter_map(|l| l.rsplit(' ').next()?.parse::<f64>().ok())
        .sum()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_real_service_down_at_start_is_retried_until_it_comes_up() {
    let guard = temp_dir("real-down");
    let dir = guard.path();
    let service_addr = free_port();
    let hand = sim_hand().await;
    let rate_hz = 10.0;
    let knobs = Knobs {
        rate_hz,
        ..Knobs::default()
    };
    let cfg = config_with(dir, service_addr, hand.addr(), &knobs);
    let journal = cfg.journal.path.clone();
    let agent = graspd_agent::run::start(&cfg)
        .await
        .expect("the agent starts without a service");
    assert!(
        wait_until(Duration::from_secs(20), || events(&journal, "plan_failed").len()
            >= 2)
        .await,
        "two failed attempts while the service is down: {:?}",
        events(&journal, "plan_failed")
    );
    let failures = events(&journal, "plan_failed");
    assert!(
        failures
            .iter()
            .all(|f| f["code"] == "unreachable" && f["retryable"] == true),
        "{failures:?}"
    );
    assert!(hand.grasps().is_empty(), "no plan, no grasp");

    let before_up_unix_ms = unix_ms(SystemTime::now());
    let server = server_with(Settings {
        bind: service_addr,
        ..Settings::default()
    })
    .await;
    let grasped = wait_until(Duration::from_secs(30), || !hand.grasps().is_empty()).await;
    let counts = agent.status.snapshot();
    agent.stop().await.expect("stop");
    server.shutdown().await.expect("server stops");
    let grasps = hand.grasps();
    assert!(
        grasped,
        "no grasp within 30 s of the service coming up; decisions: {:?}",
        events(&journal, "decision")
    );

    // One agent throughout: one `start` line, and the handle's own counts saw both phases.
    assert_eq!(events(&journal, "start").len(), 1, "the agent was restarted");
    assert!(counts.plans_failed >= 2 && counts.plans_ok >= 1, "{counts:?}");
    // The grasp is for a frame newer than every frame that failed, and that frame was the newest
    // one when the successful attempt began: the attempt started once the port was listening, so
    // the frame was captured at most one frame period (+ 400 ms scheduling margin on a loaded
    // machine) before the server came up. A frame from the outage would be older than that.
    let g = &grasps[0];
    let failures = events(&journal, "plan_failed");
    let failed_frames: Vec<u64> = failures.iter().filter_map(|f| f["frame"].as_u64()).collect();
    assert!(
        failed_frames.iter().all(|&f| f < g.frame_seq),
        "grasped frame {} vs failed {failed_frames:?}",
        g.frame_seq
    );
    let request = events(&journal, "plan_request")
        .into_iter()
        .find(|r| r["frame"] == g.frame_seq)
        .expect("the grasped frame's plan request");
    let captured_unix_ms = request["captured_unix_ms"].as_u64().expect("capture time");
    let period_ms = (1e3 / rate_hz) as u64;
    eprintln!(
        "{} failures, then frame {} captured {} ms after the server came up",
        failures.len(),
        g.frame_seq,
        captured_unix_ms as i64 - before_up_unix_ms as i64
    );
    assert!(
        captured_unix_ms + period_ms + 400 >= before_up_unix_ms,
        "frame {} captured at {captured_unix_ms} ms, server up at {before_up_unix_ms} ms",
        g.frame_seq
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_real_service_being_slow_builds_no_backlog() {
    let guard = temp_dir("real-slow");
    let dir = guard.path();
    // The metrics recorder is process-wide, shared with the other tests' servers: a cell key of
    // this test's own labels the requests it counts.
    let cell = "slow-cell";
    let server = server_with(Settings {
        max_concurrent_plans: 1,
        api_keys: vec![ApiKey {
            cell: cell.to_string(),
            key: "slow-cell-key".to_string(),
        }],
        ..random_port_settings()
    })
    .await;
    let hand = sim_hand().await;
    // 100 Hz: even a fast machine's plan (tens of ms) spans several frame periods.
    let rate_hz = 100.0;
    let period_ms = 1e3 / rate_hz;
    let knobs = Knobs {
        rate_hz,
        // A wider disparity search (default 64) makes each plan slower, so several frames arrive
        // during it; 128 still leaves the plate (its left edge at u = 132 px) matchable.
        params: "friction = 0.5, finger_radius_m = 0.004, num_disparities = 128".to_string(),
        api_key: Some("slow-cell-key".to_string()),
        ..Knobs::default()
    };
    let cfg = config_with(dir, server.addr, hand.addr(), &knobs);
    let journal = cfg.journal.path.clone();
    let started = Instant::now();
    let agent = graspd_agent::run::start(&cfg).await.expect("agent");
    tokio::time::sleep(Duration::from_secs(3)).await;
    let summary = agent.stop().await.expect("stop");
    let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
    let answered = requests_counted(
        server.addr,
        &[("route", "/v1/plan/stereo"), ("status", "200"), ("cell", cell)],
    )
    .await;
    let all_stereo = requests_counted(server.addr, &[("route", "/v1/plan/stereo"), ("cell", cell)]).await;
    server.shutdown().await.expect("server stops");

    let counts = summary.counts;
    let failures = events(&journal, "plan_failed");
    assert!(failures.is_empty(), "nothing shed or failed: {failures:?}");
    let decisions = events(&journal, "decision");
    let latencies_ms: Vec<f64> = decisions
        .iter()
        .filter_map(|d| d["latency_ms"].as_f64())
        .collect();
    assert!(latencies_ms.len() >= 2, "plans in 3 s: {decisions:?}");
    let shortest_ms = latencies_ms.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!(
        "{} plans in {elapsed_ms:.0} ms, shortest {shortest_ms:.1} ms; server answered {answered}; {counts:?}",
        latencies_ms.len()
    );
    // The premise: a plan spans at least two frame periods, else there is nothing to skip.
    assert!(
        shortest_ms >= 2.0 * period_ms,
        "plans take {shortest_ms:.1} ms, under two {period_ms} ms frame periods: make them slower"
    );
    // No backlog: one plan at a time, so the server answered no more than fit back to back. The
    // plan the stop interrupted may still have been answered after the journal's last decision.
    assert!(
        answered <= elapsed_ms / shortest_ms + 1.0,
        "{answered} answered in {elapsed_ms:.0} ms at >= {shortest_ms:.1} ms each"
    );
    let journaled = decisions.len() as f64;
    assert!(
        (journaled..=journaled + 1.0).contains(&answered) && answered == all_stereo,
        "server answered {answered} (of {all_stereo}), agent journaled {journaled}"
    );
    // Latest frame wins: most frames were replaced in the slot before they could be planned.
    assert!(
        counts.frames_skipped * 2 >= counts.frames_captured && counts.frames_skipped >= 10,
        "{counts:?}"
    );
    let requests = events(&journal, "plan_request");
    let planned: Vec<u64> = requests.iter().filter_map(|r| r["frame"].as_u64()).collect();
    assert!(
        planned.windows(2).all(|w| w[1] > w[0]),
        "frames planned in capture order: {planned:?}"
    );
    let skipped_in_journal: u64 = planned.windows(2).map(|w| w[1] - w[0] - 1).sum();
    assert_eq!(skipped_in_journal, counts.frames_skipped, "{planned:?}");
    // Each plan was made on a frame no older than one plan plus one frame period when sent.
    for r in &requests {
        let age_ms = r["frame_age_ms"].as_f64().unwrap_or(f64::INFINITY);
        assert!(
            age_ms <= shortest_ms + period_ms,
            "frame {} was {age_ms:.1} ms old when sent (limit {:.1} ms)",
            r["frame"],
            shortest_ms + period_ms
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_real_plan_older_than_max_plan_age_is_refused_and_journaled_with_its_age() {
    let guard = temp_dir("real-stale");
    let dir = guard.path();
    let server = server_with(random_port_settings()).await;
    let hand = sim_hand().await;
    // A real stereo plan takes milliseconds at the very least: 1 ms makes every plan stale.
    let knobs = Knobs {
        max_plan_age_ms: 1,
        ..Knobs::default()
    };
    let cfg = config_with(dir, server.addr, hand.addr(), &knobs);
    let journal = cfg.journal.path.clone();
    let agent = graspd_agent::run::start(&cfg).await.expect("agent");
    let decided = wait_until(Duration::from_secs(60), || {
        events(&journal, "decision").len() >= 2
    })
    .await;
    let summary = agent.stop().await.expect("stop");
    server.shutdown().await.expect("server stops");
    let decisions = events(&journal, "decision");
    assert!(decided, "two decisions: {decisions:?}");
    assert!(hand.grasps().is_empty(), "a stale plan never reaches the hand");
    assert!(summary.counts.plans_refused >= 2, "{:?}", summary.counts);
    for d in &decisions {
        assert!(d["chosen"].is_null(), "{d}");
        let candidates = d["candidates"].as_array().expect("candidates");
        assert!(!candidates.is_empty(), "the real plan has grasps: {d}");
        for c in candidates {
            let age = check_named(c, "plan_age").expect("plan_age check");
            assert_eq!(age["passed"], false, "{c}");
            assert!(
                age["value"].as_f64() > age["limit"].as_f64(),
                "the journal states the age over the limit: {age}"
            );
        }
        // The age alone refused the best grasp: it passed everything else.
        assert_eq!(failed_checks(&candidates[0]), ["plan_age"], "{d}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn real_grasps_outside_the_workspace_box_are_refused_and_journaled_naming_the_contact() {
    let guard = temp_dir("real-workspace");
    let dir = guard.path();
    let server = server_with(random_port_settings()).await;
    let hand = sim_hand().await;
    // The plate's top is 0.10 m above the base (camera at 0.60 m, plate 0.50 m in front of it): a
    // box topping out at 0.05 m excludes every contact.
    let knobs = Knobs {
        workspace_max_m: [0.70, 0.30, 0.05],
        ..Knobs::default()
    };
    let cfg = config_with(dir, server.addr, hand.addr(), &knobs);
    let journal = cfg.journal.path.clone();
    let agent = graspd_agent::run::start(&cfg).await.expect("agent");
    let decided = wait_until(Duration::from_secs(60), || {
        !events(&journal, "decision").is_empty()
    })
    .await;
    let summary = agent.stop().await.expect("stop");
    server.shutdown().await.expect("server stops");
    let decisions = events(&journal, "decision");
    assert!(decided, "a decision: {decisions:?}");
    assert!(
        hand.grasps().is_empty(),
        "nothing outside the box reaches the hand"
    );
    assert!(summary.counts.plans_refused >= 1, "{:?}", summary.counts);
    for d in &decisions {
        assert!(d["chosen"].is_null(), "{d}");
        let candidates = d["candidates"].as_array().expect("candidates");
        assert!(!candidates.is_empty(), "the real plan has grasps: {d}");
        for c in candidates {
            let workspace = check_named(c, "workspace").expect("workspace check");
            assert_eq!(workspace["passed"], false, "{c}");
            assert!(
                workspace["detail"]
                    .as_str()
                    .is_some_and(|t| t.contains("outside the workspace box: contact")),
                "{workspace}"
            );
        }
        assert_eq!(failed_checks(&candidates[0]), ["workspace"], "{d}");
    }
}
