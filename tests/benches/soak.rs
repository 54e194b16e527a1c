//! Soak test of the release server on loopback: 16 clients for 5 minutes sending a fixed
//! mix of valid requests (PNG plans of the tests/data silhouettes, raw and multipart, JSON and
//! overlay) and invalid ones (wrong content type, truncated image, bad parameter, unknown route,
//! empty body, wrong method, malformed multipart), while the server's VmRSS is sampled every second.
//!
//! `cargo bench --bench soak` (SOAK_SECONDS and SOAK_CLIENTS override 300 and 16). It passes when
//! every valid request got its 200 with the right content type, every invalid one its documented
//! 4xx as problem+json, no answer was a 5xx or a transport error, and the RSS at the end is within
//! 10 % of the RSS after the first minute (a fifth of the run when it is shorter than 5 minutes).

mod server;

use server::{peak_rss_mib, percentile, rss_mib, start_server, stop_server};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Largest allowed change of RSS from the end of the first minute to the end of the run.
const RSS_DRIFT_LIMIT: f64 = 0.10;

/// What a request is, what it sends, and what it must get back.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    PlanPng,
    PlanMultipart,
    Overlay,
    WrongContentType,
    TruncatedImage,
    BadParameter,
    UnknownRoute,
    EmptyBody,
    WrongMethod,
    MalformedMultipart,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::PlanPng => "plan, raw PNG, JSON",
            Kind::PlanMultipart => "plan, multipart + params, JSON",
            Kind::Overlay => "plan, raw PNG, overlay PNG",
            Kind::WrongContentType => "wrong content type",
            Kind::TruncatedImage => "truncated PNG",
            Kind::BadParameter => "bad parameter (friction=-1)",
            Kind::UnknownRoute => "unknown route",
            Kind::EmptyBody => "empty body",
            Kind::WrongMethod => "GET on /v1/plan",
            Kind::MalformedMultipart => "malformed multipart",
        }
    }

    /// The status and content type the answer must have.
    fn expected(self) -> (u16, &'static str) {
        match self {
            Kind::PlanPng | Kind::PlanMultipart => (200, "application/json"),
            Kind::Overlay => (200, "image/png"),
            Kind::WrongContentType => (415, "application/problem+json"),
            Kind::TruncatedImage | Kind::BadParameter => (422, "application/problem+json"),
            Kind::UnknownRoute => (404, "application/problem+json"),
            Kind::EmptyBody | Kind::MalformedMultipart => (400, "application/problem+json"),
            Kind::WrongMethod => (405, "application/problem+json"),
        }
    }

    fn valid(self) -> bool {
        self.expected().0 == 200
    }
}

/// Each client cycles through this list (13 valid, 7 invalid), starting at its own offset.
const MIX: &[Kind] = &[
    Kind::PlanPng,
    Kind::PlanPng,
    Kind::WrongContentType,
    Kind::PlanMultipart,
    Kind::Overlay,
    Kind::TruncatedImage,
    Kind::PlanPng,
    Kind::BadParameter,
    Kind::PlanMultipart,
    Kind::PlanPng,
    Kind::UnknownRoute,
    Kind::Overlay,
    Kind::EmptyBody,
    Kind::PlanPng,
    Kind::WrongMethod,
    Kind::PlanMultipart,
    Kind::MalformedMultipart,
    Kind::PlanPng,
    Kind::PlanPng,
    Kind::Overlay,
];

/// Status 0 stands for "no answer" (a transport error or a timeout).
const NO_ANSWER: u16 = 0;

#[derive(Default)]
struct Tally {
    /// Answers by request kind and status.
    by_kind: BTreeMap<(Kind, u16), usize>,
    /// Answers whose status or content type was not the expected one, with what came back.
    wrong: BTreeMap<(Kind, u16, String), usize>,
    /// Latencies of the valid requests, ms.
    valid_ms: Vec<f64>,
}

impl Tally {
    fn merge(&mut self, other: Tally) {
        for (k, n) in other.by_kind {
            *self.by_kind.entry(k).or_default() += n;
        }
        for (k, n) in other.wrong {
            *self.wrong.entry(k).or_default() += n;
        }
        self.valid_ms.extend(other.valid_ms);
    }
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn silhouettes() -> Vec<Arc<Vec<u8>>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/images");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/data/images")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| Arc::new(std::fs::read(p).expect("silhouette")))
        .collect()
}

async fn send(client: &reqwest::Client, base: &str, kind: Kind, png: &[u8]) -> (u16, String, Vec<u8>) {
    let plan = format!("{base}/v1/plan");
    let request = match kind {
        Kind::PlanPng => client
            .post(&plan)
            .header("content-type", "image/png")
            .body(png.to_vec()),
        Kind::PlanMultipart => {
            let image = reqwest::multipart::Part::bytes(png.to_vec())
                .file_name("object.png")
                .mime_str("image/png")
                .expect("mime");
            let form = reqwest::multipart::Form::new().part("image", image).text(
                "params",
                r#"{"finger_radius_px": 5, "best": 3, "max_rejected": 20}"#,
            );
            client.post(&plan).multipart(form)
        }
        Kind::Overlay => client
            .post(format!("{plan}?format=png"))
            .header("content-type", "image/png")
            .body(png.to_vec()),
        Kind::WrongContentType => client
            .post(&plan)
            .header("content-type", "text/plain")
            .body(png.to_vec()),
        Kind::TruncatedImage => client
            .post(&plan)
            .header("content-type", "image/png")
            .body(png[..png.len() / 2].to_vec()),
        Kind::BadParameter => client
            .post(format!("{plan}?friction=-1"))
            .header("content-type", "image/png")
            .body(png.to_vec()),
        Kind::UnknownRoute => client
            .post(format!("{base}/v1/nope"))
            .header("content-type", "image/png")
            .body(png.to_vec()),
        Kind::EmptyBody => client
            .post(&plan)
            .header("content-type", "image/png")
            .body(Vec::new()),
        Kind::WrongMethod => client.get(&plan),
        Kind::MalformedMultipart => client
            .post(&plan)
            .header("content-type", "multipart/form-data; boundary=XYZ")
            .body(b"--XYZ\r\nthis is not a part header\r\n\r\n".to_vec()),
    };
    let Ok(response) = request.send().await else {
        return (NO_ANSWER, String::new(), Vec::new());
    };
    let status = response.status().as_u16();
    let content_type = response
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_string();
    match response.bytes().await {
        Ok(body) => (status, content_type, body.to_vec()),
        Err(_) => (NO_ANSWER, content_type, Vec::new()),
    }
}

/// Whether an answer is the one `kind` must get (status, content type, a body of that type).
fn answer_is_right(kind: Kind, status: u16, content_type: &str, body: &[u8]) -> bool {
    let (want_status, want_type) = kind.expected();
    let body_fits = match want_type {
        "image/png" => body.starts_with(b"\x89PNG\r\n\x1a\n"),
        _ => body.first() == Some(&b'{'),
    };
    status == want_status && content_type == want_type && body_fits
}

async fn client_loop(
    client: reqwest::Client,
    base: Arc<String>,
    images: Arc<Vec<Arc<Vec<u8>>>>,
    id: usize,
    deadline: Instant,
) -> Tally {
    let mut tally = Tally::default();
    let mut n = id;
    while Instant::now() < deadline {
        let kind = MIX[n % MIX.len()];
        let png = &images[(n / MIX.len() + id) % images.len()];
        n += 1;
        let started = Instant::now();
        let (status, content_type, body) = send(&client, &base, kind, png).await;
        let ms = started.elapsed().as_secs_f64() * 1e3;
        *tally.by_kind.entry((kind, status)).or_default() += 1;
        if !answer_is_right(kind, status, &content_type, &body) {
            *tally.wrong.entry((kind, status, content_type)).or_default() += 1;
        } else if kind.valid() {
            tally.valid_ms.push(ms);
        }
    }
    tally
}

fn main() {
    // `cargo bench` passes --bench; this harness takes no options.
    let seconds = env_number("SOAK_SECONDS", 300).max(10);
    let clients = env_number("SOAK_CLIENTS", 16).max(1) as usize;
    let baseline_s = (seconds as f64 / 5.0).min(60.0);
    let images = Arc::new(silhouettes());
    assert!(!images.is_empty(), "no PNGs in tests/data/images");

    let (server, addr) = start_server();
    let pid = server.id();
    let base = Arc::new(format!("http://{addr}"));
    println!(
        "soak: {clients} clients for {seconds} s against graspd (pid {pid}) at {base}; {} silhouettes; \
         mix of {} valid and {} invalid kinds",
        images.len(),
        MIX.iter().filter(|k| k.valid()).count(),
        MIX.iter().filter(|k| !k.valid()).count()
    );

    // VmRSS every second, from the start of the load to its end.
    let stop = Arc::new(AtomicBool::new(false));
    let sampler = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let started = Instant::now();
            let mut samples = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                if let Some(mib) = rss_mib(pid) {
                    samples.push((started.elapsed().as_secs_f64(), mib));
                }
                std::thread::sleep(Duration::from_secs(1));
            }
            if let Some(mib) = rss_mib(pid) {
                samples.push((started.elapsed().as_secs_f64(), mib));
            }
            samples
        })
    };

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let started = Instant::now();
    let deadline = started + Duration::from_secs(seconds);
    let tally = runtime.block_on(async {
        let client = reqwest::Client::builder()
            .pool_max_idle_per_host(clients)
            .timeout(Duration::from_secs(60))
            .build()
            .expect("client");
        let tasks: Vec<_> = (0..clients)
            .map(|id| {
                tokio::spawn(client_loop(
                    client.clone(),
                    base.clone(),
                    images.clone(),
                    id,
                    deadline,
                ))
            })
            .collect();
        let mut tally = Tally::default();
        for task in tasks {
            tally.merge(task.await.expect("client task"));
        }
        tally
    });
    let elapsed = started.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    let samples = sampler.join().expect("sampler");
    let peak = peak_rss_mib(pid);
    stop_server(server);

    let mut requests_by_kind: BTreeMap<Kind, usize> = BTreeMap::new();
    let mut by_status: BTreeMap<u16, usize> = BTreeMap::new();
    for (&(kind, status), &n) in &tally.by_kind {
        *requests_by_kind.entry(kind).or_default() += n;
        *by_status.entry(status).or_default() += n;
    }
    let total: usize = requests_by_kind.values().sum();
    let valid: usize = requests_by_kind
        .iter()
        .filter(|(k, _)| k.valid())
        .map(|(_, n)| n)
        .sum();
    let valid_errors: usize = tally
        .wrong
        .iter()
        .filter(|((k, _, _), _)| k.valid())
        .map(|(_, n)| n)
        .sum();
    let server_errors: usize = by_status.range(500..).map(|(_, n)| n).sum();
    let no_answer = by_status.get(&NO_ANSWER).copied().unwrap_or(0);
    let wrong_total: usize = tally.wrong.values().sum();

    println!("\n| request | sent | answers (status: count) |");
    println!("|---|---|---|");
    for (&kind, &n) in &requests_by_kind {
        let answers: Vec<String> = tally
            .by_kind
            .iter()
            .filter(|((k, _), _)| *k == kind)
            .map(|((_, s), c)| format!("{s}: {c}"))
            .collect();
        println!("| {} | {n} | {} |", kind.name(), answers.join(", "));
    }
    let statuses: Vec<String> = by_status.iter().map(|(s, n)| format!("{s}: {n}")).collect();
    println!("\nall answers by status: {}", statuses.join(", "));
    let mut latencies = tally.valid_ms.clone();
    latencies.sort_by(f64::total_cmp);
    println!(
        "requests: {total} in {elapsed:.1} s = {:.1} req/s; valid {valid} ({:.1} plans/s, p50 {:.1} ms, \
         p99 {:.1} ms); invalid {}",
        total as f64 / elapsed,
        valid as f64 / elapsed,
        percentile(&latencies, 50.0),
        percentile(&latencies, 99.0),
        total - valid
    );
    println!(
        "errors on valid requests: {valid_errors}; 5xx: {server_errors}; no answer: {no_answer}; \
         any unexpected answer: {wrong_total}"
    );
    for ((kind, status, content_type), n) in &tally.wrong {
        println!("  unexpected: {} -> {status} {content_type:?} x{n}", kind.name());
    }

    let at = |t: f64| {
        samples
            .iter()
            .find(|(s, _)| *s >= t)
            .or(samples.last())
            .map(|&(_, m)| m)
    };
    let first = samples.first().map(|&(_, m)| m);
    let baseline = at(baseline_s);
    let end = samples.last().map(|&(_, m)| m);
    let sampled_peak = samples.iter().map(|&(_, m)| m).fold(f64::NAN, f64::max);
    let drift = baseline.zip(end).map(|(b, e)| (e - b) / b);
    let show = |m: Option<f64>| m.map_or("-".to_string(), |m| format!("{m:.1} MiB"));
    println!(
        "server RSS (VmRSS, {} samples, 1 per s): start {}, after {baseline_s:.0} s {}, end {}, \
         sampled peak {sampled_peak:.1} MiB, VmHWM {}; end vs after {baseline_s:.0} s: {}",
        samples.len(),
        show(first),
        show(baseline),
        show(end),
        show(peak),
        drift.map_or("-".to_string(), |d| format!("{:+.1} %", d * 100.0))
    );

    // The trend, not only the two samples the criterion compares: RSS per minute of the run.
    let minutes = (elapsed / 60.0).ceil() as usize;
    for minute in 0..minutes {
        let (lo, hi) = (minute as f64 * 60.0, (minute + 1) as f64 * 60.0);
        let mut in_minute: Vec<f64> = samples
            .iter()
            .filter(|(t, _)| *t >= lo && *t < hi)
            .map(|&(_, m)| m)
            .collect();
        in_minute.sort_by(f64::total_cmp);
        if let (Some(min), Some(max)) = (in_minute.first(), in_minute.last()) {
            println!(
                "  RSS minute {}: min {min:.1}, median {:.1}, max {max:.1} MiB",
                minute + 1,
                percentile(&in_minute, 50.0)
            );
        }
    }

    let mut failures = Vec::new();
    if valid_errors > 0 {
        failures.push(format!("{valid_errors} valid requests did not get their 200"));
    }
    if server_errors > 0 {
        failures.push(format!("{server_errors} answers were 5xx"));
    }
    if wrong_total > valid_errors {
        failures.push(format!(
            "{} invalid requests did not get their documented 4xx",
            wrong_total - valid_errors
        ));
    }
    match drift {
        Some(d) if d.abs() <= RSS_DRIFT_LIMIT => {}
        Some(d) => failures.push(format!(
            "RSS moved {:+.1} % after the first {baseline_s:.0} s (limit {:.0} %)",
            d * 100.0,
            RSS_DRIFT_LIMIT * 100.0
        )),
        None => failures.push("no RSS samples (no /proc?)".to_string()),
    }
    assert!(failures.is_empty(), "soak failed: {}", failures.join("; "));
    println!("soak passed");
}
