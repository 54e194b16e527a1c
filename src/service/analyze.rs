//! `POST /v1/analyze`: force closure of contacts given directly (points with inward normals, mu,
//! centre of mass, torque scale), answered by [`crate::analyze::analyze`].

use super::form::within_body_deadline;
use super::plan::{media_type, read_body};
use super::problem::{ApiError, Problem};
use super::state::AppState;
use crate::analyze::{Analysis, analyze};
use crate::closure::{Contact, MAX_CONTACTS};
use crate::geometry::{Point2, Vec2};
use axum::Json;
use axum::extract::{Request, State};
use serde::Deserialize;
use std::sync::Arc;
use utoipa::ToSchema;

/// One finger: where it touches and the object's inward normal there (need not be unit).
#[derive(Clone, Copy, Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AnalyzeContact {
    /// Contact point, px (image frame: x right, y down).
    pub point: Point2,
    /// Inward normal, into the object.
    pub inward_normal: Vec2,
}

/// Contacts to analyse.
#[derive(Clone, Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AnalyzeRequest {
    /// Two or more contacts (at most 64).
    #[schema(min_items = 2, max_items = 64)]
    pub contacts: Vec<AnalyzeContact>,
    /// Coulomb friction coefficient, in [0, 1000] (`min_friction`'s search limit).
    #[schema(minimum = 0, maximum = 1000)]
    pub mu: f64,
    /// The object's centre of mass, px.
    pub com: Point2,
    /// Torque scale, px (> 0); by default the largest distance from `com` to a contact.
    #[serde(default)]
    #[schema(exclusive_minimum = 0)]
    pub rho: Option<f64>,
}

/// Decide force closure for contacts given directly.
///
/// The exact wrench-hull test decides and gives the Ferrari-Canny epsilon (L1); with three
/// contacts that close, `focus` is where their lines of action meet. `min_friction` is the
/// smallest mu at which the same contacts close.
#[utoipa::path(
    post,
    path = "/v1/analyze",
    tag = "planning",
    request_body(content = AnalyzeRequest, content_type = "application/json"),
    responses(
        (status = 200, description = "The verdict", body = Analysis),
        (status = 400, description = "The body is not JSON of this shape (`malformed_json`)", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and the request has no valid bearer key", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over `max_body_bytes`", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content type is not application/json", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Fewer than two contacts, a normal of zero length, mu or rho out of range (`invalid_contacts`)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn analyze_contacts(
    State(state): State<Arc<AppState>>,
    request: Request,
) -> Result<Json<Analysis>, ApiError> {
    if media_type(request.headers()).as_deref() != Some("application/json") {
        return Err(ApiError::new(
            "unsupported_media_type",
            "/v1/analyze takes `Content-Type: application/json`",
        ));
    }
    let read = read_body(request.into_body(), state.settings.max_body_bytes);
    let body = within_body_deadline(&state, read).await?;
    let req: AnalyzeRequest = serde_json::from_slice(&body).map_err(|e| {
        ApiError::new(
            "malformed_json",
            format!("the body is not an analyze request: {e}"),
        )
    })?;
    if req.contacts.len() < 2 || req.contacts.len() > MAX_CONTACTS {
        return Err(ApiError::new(
            "invalid_contacts",
            format!(
                "{} contacts given: force closure of a planar object needs at least 2 (at most {MAX_CONTACTS})",
                req.contacts.len()
            ),
        ));
    }
    let contacts: Vec<Contact> = req
        .contacts
        .iter()
        .map(|c| Contact {
            point: c.point,
            inward_normal: c.inward_normal,
        })
        .collect();
    let rho = req.rho.unwrap_or_else(|| {
        contacts
            .iter()
            .map(|c| c.point.distance(req.com))
            .fold(0.0, f64::max)
    });
    // Three contacts take microseconds, but 64 take hull tests over 128 wrenches (milliseconds):
    // off the executor either way, so no request can stall the others' I/O.
    let (mu, com) = (req.mu, req.com);
    let analysis = tokio::task::spawn_blocking(move || analyze(&contacts, mu, com, rho))
        .await
        .map_err(ApiError::internal)??;
    Ok(Json(analysis))
}
