//! Loopback load test of the release server: 1, 4 and 16 concurrent clients POSTing a 640x480 PNG,
//! against the library called directly in the same run.
//!
//! `cargo bench --bench service_load` starts the real `graspd serve` binary (release) on
//! 127.0.0.1:0, and for each client count sends requests over keep-alive connections until
//! `REQUESTS_PER_CLIENT` each are answered or `SECONDS_PER_LEVEL` pass. It prints throughput,
//! p50/p95/p99 latency, errors and the server's peak RSS (VmHWM). The baseline is
//! `pipeline::plan_bytes` on the same PNG from as many threads as the server has plan slots, so
//! "overhead" = library throughput / service throughput - 1 is what HTTP, JSON, admission and the
//! logs cost. The load generator shares the machine's cores with the server, so that figure
//! includes the clients' own work (on 2 cores, not small); the CPU figure does not: the server's
//! CPU seconds per answered request (from /proc) against the library's CPU seconds per plan.
//! Both answer forms run: the full database, and `max_valid=0` (what a cell reading only `best`
//! asks for).

mod images;
mod server;

use graspd::decode::DecodeLimits;
use graspd::params::PlanParams;
use graspd::pipeline::plan_bytes;
use server::{cpu_seconds, peak_rss_mib, percentile, start_server, stop_server};
use std::sync::Arc;
use std::time::{Duration, Instant};

const CLIENTS: &[usize] = &[1, 4, 16];
const REQUESTS_PER_CLIENT: usize = 25;
const SECONDS_PER_LEVEL: f64 = 20.0;

struct Level {
    clients: usize,
    answered: usize,
    errors: usize,
    seconds: f64,
    latencies_ms: Vec<f64>,
}

/// Plans per second from `threads` threads calling the library, each for `per_thread` plans.
fn library_throughput(png: &[u8], params: &PlanParams, threads: usize, per_thread: usize) -> (f64, Vec<f64>) {
    let limits = DecodeLimits::default();
    let started = Instant::now();
    let latencies: Vec<f64> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    (0..per_thread)
                        .map(|_| {
                            let t = Instant::now();
                            let plan = plan_bytes(png, None, params, &limits).expect("the input plans");
                            std::hint::black_box(plan.database.counts.valid);
                            t.elapsed().as_secs_f64() * 1e3
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("library thread"))
            .collect()
    });
    let seconds = started.elapsed().as_secs_f64();
    ((threads * per_thread) as f64 / seconds, latencies)
}

async fn run_level(url: Arc<String>, png: Arc<Vec<u8>>, clients: usize) -> Level {
    run_requests(url, png, clients, REQUESTS_PER_CLIENT).await
}

async fn run_requests(url: Arc<String>, png: Arc<Vec<u8>>, clients: usize, per_client: usize) -> Level {
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(clients)
        .timeout(Duration::from_secs(60))
        .build()
        .expect("client");
    let deadline = Instant::now() + Duration::from_secs_f64(SECONDS_PER_LEVEL);
    let started = Instant::now();
    let tasks: Vec<_> = (0..clients)
        .map(|_| {
            let (client, url, png) = (client.clone(), url.clone(), png.clone());
            tokio::spawn(async move {
                let mut latencies = Vec::new();
                let mut errors = 0;
                for _ in 0..per_client {
                    if Instant::now() > deadline {
                        break;
                    }
                    let t = Instant::now();
                    let answer = client
                        .post(url.as_str())
                        .header("content-type", "image/png")
                        .body(png.as_ref().clone())
                        .send()
                        .await;
                    match answer {
                        Ok(r) if r.status().is_success() => match r.bytes().await {
                            Ok(body) if !body.is_empty() => latencies.push(t.elapsed().as_secs_f64() * 1e3),
                            _ => errors += 1,
                        },
                        _ => errors += 1,
                    }
                }
                (latencies, errors)
            })
        })
        .collect();
    let mut level = Level {
        clients,
        answered: 0,
        errors: 0,
        seconds: 0.0,
        latencies_ms: Vec::new(),
    };
    for task in tasks {
        let (latencies, errors) = task.await.expect("client task");
        level.answered += latencies.len();
        level.errors += errors;
        level.latencies_ms.extend(latencies);
    }
    level.seconds = started.elapsed().as_secs_f64();
    level.latencies_ms.sort_by(f64::total_cmp);
    level
}

/// Rounds of the paired CPU measurement at 16 clients: each round measures the library (all plan
/// slots busy, `PAIRED_PLANS` plans per thread) and then the server (16 clients,
/// `PAIRED_REQUESTS` requests each) back to back, so that both see the same machine. This
/// machine's speed drifts by 10-30 % over tens of seconds, which a single baseline measured before
/// a 20 s load run cannot cancel; the median of the rounds' ratios can.
const PAIRED_ROUNDS: usize = 7;
const PAIRED_PLANS: usize = 12;
const PAIRED_REQUESTS: usize = 3;

/// One paired round: library CPU per plan and server CPU per answered request, seconds.
fn paired_round(
    runtime: &tokio::runtime::Runtime,
    url: &Arc<String>,
    png: &Arc<Vec<u8>>,
    form: &Form,
    slots: usize,
    pid: &str,
) -> Option<(f64, f64)> {
    let before = cpu_seconds("self")?;
    library_throughput(png, &form.params, slots, PAIRED_PLANS);
    let library = (cpu_seconds("self")? - before) / (slots * PAIRED_PLANS) as f64;
    let before = cpu_seconds(pid)?;
    let level = runtime.block_on(run_requests(url.clone(), png.clone(), 16, PAIRED_REQUESTS));
    let server = (cpu_seconds(pid)? - before) / level.answered.max(1) as f64;
    Some((library, server))
}

/// One answer form under test: the query it adds and the parameters the library gets for it.
struct Form {
    label: &'static str,
    query: &'static str,
    params: PlanParams,
}

fn main() {
    // `cargo bench` passes --bench; this harness takes no options.
    let png = images::png(&images::test_image_on_canvas("hammer", 640, 480));
    let slots = std::thread::available_parallelism().map_or(1, |n| n.get());
    // The contract's full database (every valid grasp), and the compact answer of a cell that
    // reads only `best` (`max_valid=0`): the same plan, a body a hundred times smaller.
    let forms = [
        Form {
            label: "full database",
            query: "",
            params: PlanParams::default(),
        },
        Form {
            label: "max_valid=0",
            query: "?max_valid=0",
            params: PlanParams {
                max_valid: Some(0),
                ..PlanParams::default()
            },
        },
    ];
    let (server, addr) = start_server();
    let pid = server.id().to_string();
    let png = Arc::new(png);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    for form in &forms {
        let probe = plan_bytes(&png, None, &form.params, &DecodeLimits::default()).expect("plans");
        let json_bytes = serde_json::to_vec(&probe.database).map_or(0, |v| v.len());
        let time_ms = |f: &dyn Fn() -> usize| {
            let t = Instant::now();
            for _ in 0..20 {
                std::hint::black_box(f());
            }
            t.elapsed().as_secs_f64() * 1e3 / 20.0
        };
        // The service writes databases with `database_json` (serde_json's bytes, faster).
        let json_ms =
            time_ms(&|| graspd::database::database_json(&probe.database, &[]).map_or(0, |v| v.len()));
        let serde_ms = time_ms(&|| serde_json::to_vec(&probe.database).map_or(0, |v| v.len()));
        // Regions and listed grasps are per object; the scene counts the rest.
        let objects = &probe.database.objects;
        let regions: usize = objects.iter().map(|o| o.counts.regions).sum();
        let valid_listed: usize = objects.iter().map(|o| o.counts.valid_listed).sum();
        println!(
            "\n## {}\ninput: the test image hammer.png (640x480), PNG {} bytes; {} object(s), {regions} regions, {} triplets, {} valid ({valid_listed} listed); JSON {} bytes, written in {json_ms:.2} ms (serde_json::to_vec {serde_ms:.2} ms)",
            form.label,
            png.len(),
            objects.len(),
            probe.database.counts.triplets,
            probe.database.counts.valid,
            json_bytes
        );

        // Warm up, then the library baselines: one thread (latency) and `slots` threads (throughput).
        library_throughput(&png, &form.params, 1, 3);
        let (lib_one, mut lib_latencies) = library_throughput(&png, &form.params, 1, 30);
        lib_latencies.sort_by(f64::total_cmp);
        let cpu_before = cpu_seconds("self");
        let (lib_all, _) = library_throughput(&png, &form.params, slots, 30);
        let lib_cpu_per_plan = cpu_seconds("self")
            .zip(cpu_before)
            .map(|(a, b)| (a - b) / (slots * 30) as f64);
        println!(
            "library: 1 thread {lib_one:.1} plans/s (p50 {:.2} ms); {slots} threads {lib_all:.1} plans/s",
            percentile(&lib_latencies, 50.0)
        );

        let url = Arc::new(format!("http://{addr}/v1/plan{}", form.query));
        // Warm-up requests (connections, allocator).
        runtime.block_on(async {
            let client = reqwest::Client::new();
            for _ in 0..3 {
                let _ = client
                    .post(url.as_str())
                    .header("content-type", "image/png")
                    .body(png.as_ref().clone())
                    .send()
                    .await
                    .and_then(|r| r.error_for_status());
            }
        });
        let levels: Vec<(Level, Option<f64>)> = CLIENTS
            .iter()
            .map(|&clients| {
                let before = cpu_seconds(&pid);
                let level = runtime.block_on(run_level(url.clone(), png.clone(), clients));
                let per_request = cpu_seconds(&pid)
                    .zip(before)
                    .map(|(a, b)| (a - b) / level.answered.max(1) as f64);
                (level, per_request)
            })
            .collect();

        // Paired rounds at 16 clients (see PAIRED_ROUNDS).
        let mut ratios = Vec::new();
        println!("\npaired rounds at 16 clients (library CPU/plan ms, server CPU/request ms, overhead):");
        for round in 0..PAIRED_ROUNDS {
            if let Some((library, server)) = paired_round(&runtime, &url, &png, form, slots, &pid) {
                println!(
                    "  round {}: {:.2} ms, {:.2} ms, {:+.1} %",
                    round + 1,
                    library * 1e3,
                    server * 1e3,
                    (server / library - 1.0) * 100.0
                );
                ratios.push(server / library);
            }
        }
        if !ratios.is_empty() {
            ratios.sort_by(f64::total_cmp);
            println!(
                "paired CPU overhead at 16 clients: median {:+.1} % (range {:+.1} % to {:+.1} %, {} rounds)",
                (ratios[ratios.len() / 2] - 1.0) * 100.0,
                (ratios[0] - 1.0) * 100.0,
                (ratios[ratios.len() - 1] - 1.0) * 100.0,
                ratios.len()
            );
        }
        if let Some(cpu) = lib_cpu_per_plan {
            println!("library CPU per plan: {:.2} ms", cpu * 1e3);
        }
        println!(
            "\n| clients | requests | errors | plans/s | p50 ms | p95 ms | p99 ms | throughput overhead | server CPU/request ms | CPU overhead |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|");
        for (l, server_cpu) in &levels {
            let throughput = l.answered as f64 / l.seconds;
            // One client is compared with one library thread; more with all plan slots busy.
            let baseline = if l.clients == 1 { lib_one } else { lib_all };
            let (cpu_ms, cpu_overhead) = match (server_cpu, lib_cpu_per_plan) {
                (Some(s), Some(l)) => (
                    format!("{:.2}", s * 1e3),
                    format!("{:+.1} %", (s / l - 1.0) * 100.0),
                ),
                _ => ("-".into(), "-".into()),
            };
            println!(
                "| {} | {} | {} | {:.1} | {:.2} | {:.2} | {:.2} | {:+.1} % | {cpu_ms} | {cpu_overhead} |",
                l.clients,
                l.answered,
                l.errors,
                throughput,
                percentile(&l.latencies_ms, 50.0),
                percentile(&l.latencies_ms, 95.0),
                percentile(&l.latencies_ms, 99.0),
                (baseline / throughput - 1.0) * 100.0
            );
        }
    }
    let rss = peak_rss_mib(server.id());
    stop_server(server);
    match rss {
        Some(mib) => println!("\nserver peak RSS (VmHWM): {mib:.1} MiB"),
        None => println!("\nserver peak RSS: not available (no /proc)"),
    }
}
