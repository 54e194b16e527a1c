//! What the front door and the handlers share: the application state ([`AppState`]: settings,
//! admission, the draining flag, the metrics recorder's handle) and what they hand each other in
//! request and response extensions (the request id, the cell, a plan's report).

use super::admission::Admission;
use super::metrics;
use super::problem::ApiError;
use super::settings::Settings;
use crate::database::Timings;
use crate::decode::DecodeLimits;
use crate::params::PlanParams;
use axum::extract::Request;
use metrics_exporter_prometheus::PrometheusHandle;
use std::sync::atomic::AtomicBool;
use std::time::Duration;
use tower_http::request_id::RequestId;

/// What every handler can reach.
#[derive(Debug)]
pub struct AppState {
    pub settings: Settings,
    pub admission: Admission,
    /// Set once shutdown has begun: readiness fails so load balancers stop sending.
    pub draining: AtomicBool,
    metrics: Option<PrometheusHandle>,
}

impl AppState {
    pub fn new(settings: Settings) -> Self {
        let admission = Admission::new(
            settings.concurrent_plans(),
            settings.max_queued_plans,
            Duration::from_millis(settings.queue_timeout_ms),
            settings.retry_after_s,
        );
        Self {
            settings,
            admission,
            draining: AtomicBool::new(false),
            metrics: Some(metrics::handle().clone()),
        }
    }

    /// A state that only builds the OpenAPI document: default settings, one slot, no recorder.
    pub(super) fn document_only() -> Self {
        Self {
            settings: Settings::default(),
            admission: Admission::new(1, 0, Duration::ZERO, 1),
            draining: AtomicBool::new(false),
            metrics: None,
        }
    }

    /// The process's metrics recorder, if this state serves requests.
    pub(super) fn metrics(&self) -> Option<&PrometheusHandle> {
        self.metrics.as_ref()
    }

    /// The decode limits of these settings.
    pub fn decode_limits(&self) -> DecodeLimits {
        DecodeLimits {
            max_side_px: self.settings.max_side_px,
            max_pixels: self.settings.max_pixels,
            ..DecodeLimits::default()
        }
    }

    /// The server's `max_triplets` is the default and the ceiling of the request's.
    pub fn ceiling(&self, mut params: PlanParams, explicit_triplets: bool) -> Result<PlanParams, ApiError> {
        let ceiling = self.settings.max_triplets;
        if !explicit_triplets {
            params.max_triplets = ceiling;
        } else if params.max_triplets > ceiling {
            return Err(ApiError::from(crate::error::InputError::invalid(
                "max_triplets",
                params.max_triplets,
                format!("at most {ceiling} (this server's max_triplets)"),
            )));
        }
        Ok(params)
    }
}

/// The request id of this request, as the request-id layers settled it (the client's sane
/// `X-Request-Id` or a new one); empty for a request that did not come through the router.
pub fn request_id(request: &Request) -> String {
    request
        .extensions()
        .get::<RequestId>()
        .and_then(|id| id.header_value().to_str().ok())
        .unwrap_or_default()
        .to_string()
}

/// The robot cell a request came from (its API key's name; `anonymous` without keys).
#[derive(Clone, Debug)]
pub struct Cell(pub String);

/// What a plan handler tells the front door for logs and metrics.
#[derive(Clone, Copy, Debug)]
pub struct PlanReport {
    pub timings: Timings,
    pub triplets: usize,
    pub valid: usize,
    pub bytes_in: usize,
}
