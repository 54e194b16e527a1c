//! Operating the service: load shedding, API keys, the time limit, graceful shutdown (in process and
//! by SIGTERM to the real binary), and the sample settings file.

use crate::helpers::*;
use graspd::service::settings::Settings;
use std::io::{BufRead, BufReader};
use std::time::{Duration, Instant};

async fn post_png(t: &TestServer, png: Vec<u8>) -> reqwest::Response {
    post_to(t, "/v1/plan", png).await
}

async fn post_slow(t: &TestServer) -> reqwest::Response {
    post_to(t, SLOW_PLAN, slow_png()).await
}

async fn post_to(t: &TestServer, path: &str, png: Vec<u8>) -> reqwest::Response {
    t.client
        .post(t.url(path))
        .header("content-type", "image/png")
        .body(png)
        .send()
        .await
        .expect("the server answers")
}

#[tokio::test]
async fn over_the_limit_requests_get_503_with_retry_after_while_admitted_ones_succeed() {
    let t = start(Settings {
        max_concurrent_plans: 1,
        max_queued_plans: 1,
        queue_timeout_ms: 60_000,
        retry_after_s: 2,
        ..settings()
    })
    .await;
    let t = std::sync::Arc::new(t);
    let first = {
        let t = t.clone();
        tokio::spawn(async move { post_slow(&t).await.status().as_u16() })
    };
    t.wait_for_running(1).await;
    // One more fits in the queue; the rest are shed at once.
    let queued = {
        let t = t.clone();
        tokio::spawn(async move { post_slow(&t).await.status().as_u16() })
    };
    let started = Instant::now();
    loop {
        let health: serde_json::Value = t
            .client
            .get(t.url("/healthz"))
            .send()
            .await
            .expect("ok")
            .json()
            .await
            .expect("JSON");
        if health["plans_queued"] == 1 {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "the second plan never queued"
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    for _ in 0..3 {
        let shed = post_png(&t, spoon_png()).await;
        assert_eq!(shed.headers()["retry-after"], "2");
        expect_problem(shed, 503, "overloaded").await;
    }
    assert_eq!(first.await.expect("join"), 200);
    assert_eq!(queued.await.expect("join"), 200);
    let t = std::sync::Arc::into_inner(t).expect("the tasks are done");
    t.shutdown().await;
}

#[tokio::test]
async fn with_keys_configured_only_a_valid_bearer_key_plans_and_the_cell_is_in_the_metrics() {
    let t = start(keyed_settings()).await;
    let no_key = post_png(&t, spoon_png()).await;
    assert!(
        no_key.headers()["www-authenticate"]
            .to_str()
            .expect("ascii")
            .starts_with("Bearer")
    );
    expect_problem(no_key, 401, "unauthorized").await;
    for bad in [
        "Bearer key-of-cell-a-0123456788",
        "Bearer ",
        "Basic a2V5",
        "key-of-cell-a-0123456789",
    ] {
        let r = t
            .client
            .post(t.url("/v1/plan"))
            .header("content-type", "image/png")
            .header("authorization", bad)
            .body(spoon_png())
            .send()
            .await
            .expect("answers");
        expect_problem(r, 401, "unauthorized").await;
    }
    let ok = t
        .client
        .post(t.url("/v1/plan"))
        .header("content-type", "image/png")
        .bearer_auth("key-of-cell-b-9876543210")
        .body(spoon_png())
        .send()
        .await
        .expect("answers");
    assert_eq!(ok.status(), 200);
    // Probes and metrics need no key.
    assert_eq!(
        t.client.get(t.url("/healthz")).send().await.expect("ok").status(),
        200
    );
    let metrics = t
        .client
        .get(t.url("/metrics"))
        .send()
        .await
        .expect("ok")
        .text()
        .await
        .expect("text");
    assert!(
        metrics.contains(
            r#"graspd_http_requests_total{route="/v1/plan",method="POST",status="200",cell="cell-b"}"#
        ),
        "{metrics}"
    );
    assert!(
        metrics.contains(r#"status="401",cell="unauthenticated""#),
        "{metrics}"
    );
    t.shutdown().await;
}

#[tokio::test]
async fn without_keys_no_authorization_is_needed() {
    let t = start(settings()).await;
    assert_eq!(post_png(&t, spoon_png()).await.status(), 200);
    t.shutdown().await;
}

#[tokio::test]
async fn a_plan_over_the_time_limit_gets_503_and_is_cancelled() {
    let t = start(Settings {
        request_timeout_ms: 50,
        ..settings()
    })
    .await;
    let r = post_slow(&t).await;
    let body = expect_problem(r, 503, "plan_timeout").await;
    assert!(
        body["detail"]
            .as_str()
            .expect("detail")
            .contains("request_timeout_ms = 50")
    );
    // The cancelled plan gives its slot back (bounded wait): it did not run to the end unwatched.
    t.wait_for_running(0).await;
    t.shutdown().await;
}

#[tokio::test]
async fn shutdown_while_plans_are_in_flight_completes_them() {
    let t = start(settings()).await;
    let (client, url) = (t.client.clone(), t.url(SLOW_PLAN));
    let in_flight = tokio::spawn(async move {
        client
            .post(url)
            .header("content-type", "image/png")
            .body(slow_png())
            .send()
            .await
            .expect("the in-flight plan is answered")
    });
    t.wait_for_running(1).await;
    let addr = t.server.addr;
    t.shutdown().await;
    let response = in_flight.await.expect("join");
    assert_eq!(response.status(), 200);
    let png = response.bytes().await.expect("the whole answer");
    let picture = image::load_from_memory(&png).expect("the overlay decodes");
    // The image's 900 px and the legend panel beside them.
    assert!(picture.width() > 900, "{}", picture.width());
    // And the listener is gone.
    assert!(
        std::net::TcpStream::connect(addr).is_err(),
        "still accepting after shutdown"
    );
}

#[tokio::test]
async fn with_a_shutdown_delay_readiness_fails_first_and_new_connections_are_still_served() {
    let t = start(Settings {
        shutdown_delay_ms: 2_000,
        ..settings()
    })
    .await;
    let (addr, base) = (t.server.addr, t.url(""));
    let stopping = tokio::spawn(t.server.shutdown());
    // A client with a fresh connection per request, as a load balancer's health checks and
    // requests arrive.
    let fresh = reqwest::Client::builder()
        .pool_max_idle_per_host(0)
        .timeout(Duration::from_secs(10))
        .build()
        .expect("client");
    let started = Instant::now();
    let mut ready = 200;
    while ready == 200 && started.elapsed() < Duration::from_secs(10) {
        ready = fresh
            .get(format!("{base}/readyz"))
            .send()
            .await
            .expect("readyz answers")
            .status()
            .as_u16();
    }
    assert_eq!(ready, 503, "readiness fails once shutdown begins");
    let health = fresh
        .get(format!("{base}/healthz"))
        .send()
        .await
        .expect("a new connection is still accepted during the delay");
    assert_eq!(health.status(), 200);
    stopping.await.expect("join").expect("the server stops cleanly");
    assert!(
        std::net::TcpStream::connect(addr).is_err(),
        "still accepting after shutdown"
    );
}

#[test]
fn sigterm_to_the_binary_drains_in_flight_plans_and_exits_zero() {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_graspd"));
    command.args(["serve", "--bind", "127.0.0.1:0", "--log-format", "json"]);
    // The server refuses unknown GRASPD_* variables; the test's own environment is not its business.
    for (name, _) in std::env::vars().filter(|(n, _)| n.starts_with("GRASPD_")) {
        command.env_remove(name);
    }
    let mut child = command
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("graspd starts");
    let stderr = child.stderr.take().expect("stderr");
    let mut lines = BufReader::new(stderr).lines();
    let started = Instant::now();
    let addr = loop {
        let line = lines.next().expect("a log line").expect("utf-8");
        let entry: serde_json::Value = serde_json::from_str(&line).expect("JSON log lines");
        if let Some(addr) = entry["addr"].as_str() {
            break addr.to_string();
        }
        assert!(started.elapsed() < Duration::from_secs(20), "no listening line");
    };
    // Keep reading the log so the child never blocks on a full pipe.
    let log = std::thread::spawn(move || lines.map_while(Result::ok).collect::<Vec<_>>());
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let client = reqwest::Client::new();
    let url = format!("http://{addr}");
    runtime.block_on(async {
        let plan = {
            let (client, url) = (client.clone(), url.clone());
            tokio::spawn(async move {
                client
                    .post(format!("{url}{SLOW_PLAN}"))
                    .header("content-type", "image/png")
                    .body(slow_png())
                    .send()
                    .await
                    .expect("answered")
                    .status()
                    .as_u16()
            })
        };
        let waited = Instant::now();
        loop {
            let h: serde_json::Value = client
                .get(format!("{url}/healthz"))
                .send()
                .await
                .expect("ok")
                .json()
                .await
                .expect("JSON");
            if h["plans_running"] == 1 {
                break;
            }
            assert!(
                waited.elapsed() < Duration::from_secs(10),
                "the plan never started"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        let killed = std::process::Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status()
            .expect("kill runs");
        assert!(killed.success());
        assert_eq!(plan.await.expect("join"), 200, "the in-flight plan completes");
    });
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        assert!(Instant::now() < deadline, "graspd did not exit after SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "exit status {status}");
    let log = log.join().expect("log thread");
    let text = log.join("\n");
    assert!(text.contains("shutting down"), "{text}");
    assert!(
        text.contains("\"route\":\"/v1/plan\""),
        "one line per request with its route:\n{text}"
    );
    assert!(
        text.contains("\"planning_ms\""),
        "stage timings in the request line:\n{text}"
    );
}

#[test]
fn the_sample_settings_file_loads_and_sets_what_it_says() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docker/graspd.toml");
    // The container's file bakes in no keys and requires some: alone it refuses to start.
    let e = Settings::load(Some(&path), Vec::new(), &[]).expect_err("no keys, keys required");
    assert!(e.to_string().contains("GRASPD_API_KEYS"), "{e}");
    let keys = vec![(
        "GRASPD_API_KEYS".to_string(),
        "cell-a:0123456789abcdef,cell-b:fedcba9876543210".to_string(),
    )];
    let s = Settings::load(Some(&path), keys, &[]).expect("docker/graspd.toml loads with keys");
    assert_eq!(s.bind.to_string(), "0.0.0.0:8080");
    assert!(s.require_api_keys);
    assert_eq!(s.api_keys.len(), 2);
    assert_eq!(s.api_keys[0].cell, "cell-a");
    assert_ne!(s, Settings::default());
}

/// `graspd_plans_cancelled_total{reason="client_gone"}` as /metrics reports it (0 before the first).
async fn cancelled_client_gone(t: &TestServer) -> u64 {
    let text = t
        .client
        .get(t.url("/metrics"))
        .send()
        .await
        .expect("metrics answers")
        .text()
        .await
        .expect("text");
    text.lines()
        .find(|l| l.starts_with("graspd_plans_cancelled_total") && l.contains("reason=\"client_gone\""))
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|v| v.parse::<f64>().ok())
        .map_or(0, |v| v as u64)
}

#[tokio::test]
async fn a_client_that_hangs_up_cancels_its_plan_and_frees_the_slot() {
    use tokio::io::AsyncWriteExt;
    let t = start(settings()).await;
    let before = cancelled_client_gone(&t).await;
    let body = slow_png();
    let mut stream = tokio::net::TcpStream::connect(t.server.addr)
        .await
        .expect("connects");
    let head = format!(
        "POST {SLOW_PLAN} HTTP/1.1\r\nHost: test\r\nContent-Type: image/png\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes()).await.expect("head");
    stream.write_all(&body).await.expect("body");
    t.wait_for_running(1).await;
    // Hang up mid-plan: the server notices the closed connection, drops the request and raises
    // the plan's cancel flag (a plan left to run would end without counting as cancelled).
    drop(stream);
    t.wait_for_running(0).await;
    // At least this one (tests run in parallel and share the process's metrics recorder).
    assert!(
        cancelled_client_gone(&t).await > before,
        "no plan counted as cancelled"
    );
    t.shutdown().await;
}
