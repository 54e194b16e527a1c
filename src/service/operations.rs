//! `GET /healthz`, `GET /readyz` and `GET /metrics`: liveness, readiness (503 `shutting_down` once
//! the server drains) and the Prometheus text exposition, with the admission gauges set at scrape.

use super::problem::{ApiError, Problem};
use super::state::AppState;
use axum::extract::State;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use utoipa::ToSchema;

/// Liveness and readiness answers.
#[derive(Serialize, ToSchema)]
pub struct Health {
    /// `ok` (liveness) or `ready` (readiness).
    pub status: &'static str,
    pub version: &'static str,
    /// Plans running now.
    pub plans_running: usize,
    /// Plans waiting for a slot now.
    pub plans_queued: usize,
    /// Plans that may run at once.
    pub plan_slots: usize,
}

fn health(state: &AppState, status: &'static str) -> axum::Json<Health> {
    axum::Json(Health {
        status,
        version: env!("CARGO_PKG_VERSION"),
        plans_running: state.admission.running(),
        plans_queued: state.admission.queued(),
        plan_slots: state.admission.capacity(),
    })
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = Health)))]
pub(super) async fn healthz(State(state): State<Arc<AppState>>) -> axum::Json<Health> {
    health(&state, "ok")
}

/// Readiness: 200 while the server takes plans, 503 once it is shutting down.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, description = "Taking plans", body = Health),
        (status = 503, description = "Shutting down (`shutting_down`)", body = Problem, content_type = "application/problem+json")
    ))]
pub(super) async fn readyz(State(state): State<Arc<AppState>>) -> Result<axum::Json<Health>, ApiError> {
    if state.draining.load(Ordering::Acquire) {
        return Err(ApiError::new(
            "shutting_down",
            "the server is draining its in-flight requests",
        ));
    }
    Ok(health(&state, "ready"))
}

/// Prometheus metrics (text exposition format).
#[utoipa::path(get, path = "/metrics", tag = "operations",
    responses((status = 200, description = "Prometheus text format", body = String, content_type = "text/plain")))]
pub(super) async fn metrics_text(State(state): State<Arc<AppState>>) -> Response {
    metrics::gauge!("graspd_plans_in_flight").set(state.admission.running() as f64);
    metrics::gauge!("graspd_plans_queued").set(state.admission.queued() as f64);
    metrics::gauge!("graspd_plan_slots").set(state.admission.capacity() as f64);
    let text = state.metrics().map(|h| h.render()).unwrap_or_default();
    (
        StatusCode::OK,
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4"),
        )],
        text,
    )
        .into_response()
}
