//! Heavy work of one request: admitted to a plan slot, run on a blocking thread, bounded by
//! `request_timeout_ms`, and cancelled (through [`Cancel`]) when the request stops waiting for it.

use super::problem::ApiError;
use super::state::{AppState, PlanReport};
use crate::cancel::Cancel;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use std::sync::Arc;
use std::time::Duration;

/// What a job hands back: the body, its content type, and for plans what the front door logs.
pub struct Encoded {
    pub body: Vec<u8>,
    pub content_type: &'static str,
    pub report: Option<PlanReport>,
}

impl Encoded {
    pub fn into_response(self) -> Response {
        let mut response = (
            [(header::CONTENT_TYPE, HeaderValue::from_static(self.content_type))],
            self.body,
        )
            .into_response();
        if let Some(report) = self.report {
            response.extensions_mut().insert(report);
        }
        response
    }
}

/// Raises the cancel flag if the request stops waiting before the job's answer is taken: the
/// handler's future is dropped when the client closes its connection, and a plan nobody will read
/// must give its slot back instead of running to the end.
struct CancelOnDrop {
    cancel: Cancel,
    armed: bool,
}

impl CancelOnDrop {
    fn fire(&mut self, reason: &'static str) {
        if std::mem::take(&mut self.armed) {
            self.cancel.cancel();
            metrics::counter!("graspd_plans_cancelled_total", "reason" => reason).increment(1);
        }
    }
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.fire("client_gone");
    }
}

/// Run `job` in a plan slot on a blocking thread. The job returns `Ok(None)` only when it saw
/// the cancel flag, which only this function raises: after answering 503 `plan_timeout`, or when
/// the request is dropped (the client went away).
pub async fn run_admitted<F>(state: &Arc<AppState>, job: F) -> Result<Response, ApiError>
where
    F: FnOnce(&Cancel) -> Result<Option<Encoded>, ApiError> + Send + 'static,
{
    let slot = state.admission.admit().await?;
    let cancel = Cancel::default();
    let worker_cancel = cancel.clone();
    let mut guard = CancelOnDrop {
        cancel: cancel.clone(),
        armed: true,
    };
    let task = tokio::task::spawn_blocking(move || {
        // The slot moves in: a plan that outlives its request still holds it until it stops.
        let _slot = slot;
        job(&worker_cancel)
    });
    let timeout = Duration::from_millis(state.settings.request_timeout_ms);
    let joined = match tokio::time::timeout(timeout, task).await {
        Ok(joined) => {
            guard.armed = false;
            joined
        }
        Err(_elapsed) => {
            guard.fire("timeout");
            return Err(ApiError::new(
                "plan_timeout",
                format!(
                    "the work took longer than request_timeout_ms = {}; fewer triplets (max_triplets), \
                     a smaller image or a region of interest finish sooner",
                    state.settings.request_timeout_ms
                ),
            ));
        }
    };
    match joined.map_err(ApiError::internal)?? {
        Some(encoded) => Ok(encoded.into_response()),
        None => Err(ApiError::internal(
            "a job was cancelled while its request still waited",
        )),
    }
}

/// A grasp database as its response body, through the fast writer of [`crate::database::json`]
/// (the bytes of `serde_json::to_vec`), with `extra` fields after the database's own. Plain data
/// into memory: a failure is a bug, reported as one.
pub fn database_to_json(
    db: &crate::database::GraspDatabase,
    extra: &[(&str, &dyn crate::database::json::ErasedField)],
) -> Result<Vec<u8>, ApiError> {
    crate::database::database_json(db, extra)
        .map_err(|e| ApiError::internal(format!("serialising the response: {e}")))
}
