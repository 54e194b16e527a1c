//! The process's Prometheus recorder: histogram buckets in seconds, the description of every metric
//! the service records, and the upkeep that folds histogram samples into their buckets.
//!
//! The `metrics` facade is global, so there is one recorder per process, installed by the first
//! `AppState::new`; the front door and the operations handlers record into it.

use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};
use std::sync::OnceLock;
use std::time::Duration;

/// How often histogram samples are folded into their buckets when nobody scrapes `/metrics`.
pub const METRICS_UPKEEP: Duration = Duration::from_secs(5);

/// The Prometheus exporter keeps every histogram sample (24 bytes, eight per plan) until it is
/// drained, which only a scrape of `/metrics` or this upkeep does: without it a server that nobody
/// scrapes grows with every plan for as long as it runs (BENCHMARKS.md, "Soak").
pub(super) async fn upkeep(handle: PrometheusHandle) {
    let mut tick = tokio::time::interval(METRICS_UPKEEP);
    loop {
        tick.tick().await;
        handle.run_upkeep();
    }
}

/// The one metrics recorder of the process.
pub(super) fn handle() -> &'static PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE.get_or_init(|| {
        let seconds = [
            0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
        ];
        let recorder = PrometheusBuilder::new()
            .set_buckets_for_metric(Matcher::Suffix("_seconds".into()), &seconds)
            .map(|b| b.build_recorder());
        match recorder {
            Ok(recorder) => {
                let handle = recorder.handle();
                // Fails only if another recorder is installed, and then ours just stays empty.
                let _ = metrics::set_global_recorder(recorder);
                describe();
                handle
            }
            // Unreachable with a non-empty bucket list; an empty handle keeps /metrics answering.
            Err(_) => PrometheusBuilder::new().build_recorder().handle(),
        }
    })
}

fn describe() {
    metrics::describe_counter!(
        "graspd_http_requests_total",
        "HTTP requests by route, method, status and cell"
    );
    metrics::describe_histogram!(
        "graspd_http_request_duration_seconds",
        metrics::Unit::Seconds,
        "Time from request to response, by route"
    );
    metrics::describe_histogram!(
        "graspd_plan_duration_seconds",
        metrics::Unit::Seconds,
        "Whole plans (decode to database), by cell"
    );
    metrics::describe_histogram!(
        "graspd_plan_stage_duration_seconds",
        metrics::Unit::Seconds,
        "Pipeline stages of each plan, by stage"
    );
    metrics::describe_counter!(
        "graspd_triplets_evaluated_total",
        "Triplets of grasping regions searched"
    );
    metrics::describe_counter!("graspd_grasps_valid_total", "Force-closure grasps found");
    metrics::describe_counter!(
        "graspd_plans_cancelled_total",
        "Plans stopped early, by reason: timeout (request_timeout_ms) or client_gone"
    );
    metrics::describe_gauge!("graspd_plans_in_flight", "Plans running now");
    metrics::describe_gauge!("graspd_plans_queued", "Plans waiting for a slot now");
    metrics::describe_gauge!("graspd_plan_slots", "Plans that may run at once");
}
