//! The release server as a child process for the loopback benchmarks (`service_load`, `soak`):
//! started on 127.0.0.1:0 with a queue that never sheds, and read from /proc while it runs.

// Each benchmark uses the part it needs.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

/// Start `graspd serve` (this build's binary) on an ephemeral loopback port; returns the child and
/// the address it logged. The caller's `GRASPD_*` variables are dropped, and the queue is long
/// enough for every client: the benchmarks measure the server, not its shedding.
pub fn start_server() -> (Child, String) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_graspd"));
    command.args(["serve", "--bind", "127.0.0.1:0", "--log-format", "json"]);
    for (name, _) in std::env::vars().filter(|(n, _)| n.starts_with("GRASPD_")) {
        command.env_remove(name);
    }
    command.env("GRASPD_MAX_QUEUED_PLANS", "64");
    command.env("GRASPD_QUEUE_TIMEOUT_MS", "60000");
    let mut child = command
        .stderr(Stdio::piped())
        .spawn()
        .expect("graspd serve starts");
    let stderr = child.stderr.take().expect("stderr");
    let mut lines = BufReader::new(stderr).lines();
    let addr = loop {
        let line = lines.next().expect("the server logs").expect("utf-8");
        let entry: serde_json::Value = serde_json::from_str(&line).expect("JSON log");
        if let Some(a) = entry["addr"].as_str() {
            break a.to_string();
        }
    };
    // One log line per request keeps coming; drain it so the server never blocks on the pipe.
    std::thread::spawn(move || for _ in lines.map_while(Result::ok) {});
    (child, addr)
}

/// A one-thread runtime and a client with a 60 s timeout: what the one-request-at-a-time
/// benchmarks drive the server with.
pub fn sequential_client() -> (tokio::runtime::Runtime, reqwest::Client) {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let client = reqwest::Client::builder()
        .timeout(std::time::Duration::from_secs(60))
        .build()
        .expect("client");
    (runtime, client)
}

/// Stop the server with SIGTERM (it drains) and reap it.
pub fn stop_server(mut server: Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status();
    let _ = server.wait();
}

/// User + system CPU seconds of a process so far (`/proc/<pid>/stat`, fields 14 and 15).
pub fn cpu_seconds(pid: &str) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) may hold spaces; count fields after its closing parenthesis.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    // USER_HZ is 100 on Linux for every architecture this runs on.
    Some(ticks / 100.0)
}

/// A `/proc/<pid>/status` memory line in MiB: `VmRSS` (now) or `VmHWM` (peak).
pub fn status_mib(pid: u32, field: &str) -> Option<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix(field)?.strip_prefix(':'))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}

/// The server's resident memory now, MiB.
pub fn rss_mib(pid: u32) -> Option<f64> {
    status_mib(pid, "VmRSS")
}

/// The server's peak resident memory so far, MiB.
pub fn peak_rss_mib(pid: u32) -> Option<f64> {
    status_mib(pid, "VmHWM")
}

/// The value at percentile `p` (0-100) of `sorted`, by nearest rank; NaN when empty.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[rank.min(sorted.len() - 1)]
}
