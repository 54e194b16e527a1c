//! The front door every routed request passes, inside the request-id layers: the API key for
//! `/v1/`, the body limit from Content-Length, the request id into every problem+json body, then
//! the metrics and one log line with the stage timings.

use super::plan;
use super::problem::ApiError;
use super::state::{AppState, Cell, PlanReport, request_id};
use axum::extract::{MatchedPath, Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::sync::Arc;
use std::time::Instant;
use tracing::Instrument;

/// Equal without an early exit, so timing does not tell how much of a key was right.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = a.len() ^ b.len();
    for i in 0..a.len().max(b.len()) {
        diff |= usize::from(a.get(i).copied().unwrap_or(0) ^ b.get(i).copied().unwrap_or(0));
    }
    std::hint::black_box(diff) == 0
}

/// The cell of a request to `/v1/...`: every key is compared, whichever matches.
fn authenticate(state: &AppState, request: &Request) -> Result<String, ApiError> {
    if state.settings.api_keys.is_empty() {
        return Ok("anonymous".to_string());
    }
    let unauthorized = |detail: &str| {
        let mut e = ApiError::new("unauthorized", detail);
        e.www_authenticate = true;
        e
    };
    let Some(value) = request.headers().get(header::AUTHORIZATION) else {
        return Err(unauthorized(
            "this server requires `Authorization: Bearer <cell key>`",
        ));
    };
    let token = value
        .to_str()
        .ok()
        .and_then(|v| v.strip_prefix("Bearer ").or_else(|| v.strip_prefix("bearer ")))
        .map(str::trim)
        .ok_or_else(|| unauthorized("the Authorization header is not `Bearer <cell key>`"))?;
    let mut cell = None;
    for key in &state.settings.api_keys {
        if constant_time_eq(token.as_bytes(), key.key.as_bytes()) {
            cell = Some(key.cell.clone());
        }
    }
    cell.ok_or_else(|| unauthorized("the bearer key is not one of this server's cell keys"))
}

/// Every request: auth for `/v1/`, the body limit from Content-Length, then metrics and one log
/// line with the stage timings.
pub(super) async fn front_door(
    State(state): State<Arc<AppState>>,
    mut request: Request,
    next: Next,
) -> Response {
    let started = Instant::now();
    let id = request_id(&request);
    let method = request.method().clone();
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", |p| p.as_str())
        .to_string();
    let content_length = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    let needs_key = request.uri().path().starts_with("/v1/");
    let span = tracing::info_span!("request", request_id = %id);
    let (cell, mut response) = match needs_key.then(|| authenticate(&state, &request)).transpose() {
        Err(e) => ("unauthenticated".to_string(), e.into_response()),
        Ok(cell) => {
            let cell = cell.unwrap_or_else(|| "-".to_string());
            let limit = state.settings.max_body_bytes as u64;
            if content_length.is_some_and(|n| n > limit) {
                let e = ApiError::new(
                    "body_too_large",
                    format!(
                        "the body is {} bytes, over max_body_bytes = {limit}",
                        content_length.unwrap_or(0)
                    ),
                );
                (cell, e.into_response())
            } else {
                request.extensions_mut().insert(Cell(cell.clone()));
                (cell, next.run(request).instrument(span.clone()).await)
            }
        }
    };

    let error = response.extensions().get::<ApiError>().cloned();
    if let Some(e) = &error {
        // Re-render the problem with its request id; the status and headers stay.
        let body = serde_json::to_vec(&e.problem(Some(id.clone()))).unwrap_or_default();
        *response.body_mut() = axum::body::Body::from(body);
        response.headers_mut().remove(header::CONTENT_LENGTH);
    }
    let status = response.status();
    let elapsed = started.elapsed().as_secs_f64();
    let bytes_out = axum::body::HttpBody::size_hint(response.body())
        .exact()
        .unwrap_or(0);
    let report = response.extensions().get::<PlanReport>().copied();
    let labels = [
        ("route", route.clone()),
        ("method", method.to_string()),
        ("status", status.as_u16().to_string()),
        ("cell", cell.clone()),
    ];
    metrics::counter!("graspd_http_requests_total", &labels).increment(1);
    metrics::histogram!("graspd_http_request_duration_seconds", "route" => route.clone()).record(elapsed);
    let code = error.as_ref().map_or("-", |e| e.code);
    let bytes_in = report.map_or(content_length.unwrap_or(0), |r| r.bytes_in as u64);
    let _enter = span.enter();
    match report {
        Some(r) => {
            metrics::histogram!("graspd_plan_duration_seconds", "cell" => cell.clone())
                .record(r.timings.total / 1e3);
            for (stage, ms) in plan::stage_timings(&r.timings) {
                if stage != "total" {
                    metrics::histogram!("graspd_plan_stage_duration_seconds", "stage" => stage)
                        .record(ms / 1e3);
                }
            }
            metrics::counter!("graspd_triplets_evaluated_total").increment(r.triplets as u64);
            metrics::counter!("graspd_grasps_valid_total").increment(r.valid as u64);
            let t = r.timings;
            tracing::info!(
                method = %method, route, status = status.as_u16(), cell, bytes_in, bytes_out,
                total_ms = elapsed * 1e3, decode_ms = t.decode, mask_ms = t.mask, contour_ms = t.contour,
                polygon_ms = t.polygon, regions_ms = t.regions, planning_ms = t.planning,
                triplets = r.triplets, valid = r.valid,
                "request"
            );
        }
        None => {
            tracing::info!(
                method = %method, route, status = status.as_u16(), cell, bytes_in, bytes_out,
                total_ms = elapsed * 1e3, code,
                "request"
            );
        }
    }
    response
}
