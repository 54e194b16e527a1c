//! `POST /v1/plan/rgbd`: a colour image and its registered depth (multipart `color`, `depth`,
//! `camera`, optional `params`) in; the grasp database of the objects standing on the support
//! surface out.
//!
//! Same error model, limits and admission as `/v1/plan`; the parameters of the query string and the
//! `params` part go to the planar or the RGB-D table by name.

use super::form::{merge_params, names_parameter, query_and_format};
use super::plan::{FORMATS, wants_png};
use super::problem::{ApiError, Problem};
use super::schema::Binary;
use super::state::{AppState, PlanReport, request_id};
use super::stereo::read_form;
use super::work::{Encoded, database_to_json, run_admitted};
use crate::database::GraspDatabase;
use crate::geometry::camera::Pinhole;
use crate::params::PlanParams;
use crate::pipeline::{RgbdBytes, plan_rgbd_cancellable};
use crate::scene::depth::{DepthParams, RgbdParams, is_depth_parameter, is_rgbd_parameter};
use axum::extract::{Request, State};
use axum::response::Response;
use std::sync::Arc;

/// The multipart form of `/v1/plan/rgbd` (documentation only).
#[derive(utoipa::ToSchema)]
#[allow(dead_code)]
pub struct RgbdForm {
    /// The colour image (PNG, JPEG, BMP, TIFF or PNM); grasps are planned in it.
    #[schema(value_type = Binary)]
    color: Vec<u8>,
    /// The depth image registered to it (one depth along the optical axis per colour pixel):
    /// 16-bit grey PNG or TIFF, `depth_scale_m` metres per unit (millimetres by default), 0 = no
    /// data.
    #[schema(value_type = Binary)]
    depth: Vec<u8>,
    /// The colour camera's intrinsics: JSON `{fx, fy, cx, cy}` or a ROS CameraInfo (`K` or `k`).
    camera: String,
    /// Optional depth image of the empty scene (same camera, size and scale): only what stands in
    /// front of it by more than `min_height_m` along the viewing ray is object, so fixtures drop out.
    #[schema(value_type = Option<Binary>)]
    background: Option<Vec<u8>>,
    /// Optional JSON object of parameters: the planar ones, the depth ones (`finger_radius_m`,
    /// `min_height_m`, `max_height_m`) and `depth_scale_m`.
    params: Option<serde_json::Value>,
}

/// Plan grasps on the objects of an RGB-D frame.
///
/// The support plane is fitted to the depth (RANSAC, then least squares); the objects are what
/// stands on it between `min_height_m` and `max_height_m`, cut apart where the depth jumps (and
/// where a colour boundary agrees with a change of depth); each is planned in the colour image as
/// by `/v1/plan`.
#[utoipa::path(
    post,
    path = "/v1/plan/rgbd",
    tag = "planning",
    request_body(content = RgbdForm, content_type = "multipart/form-data"),
    responses(
        (status = 200, description = "The grasp database, or the overlay picture",
            content((GraspDatabase = "application/json"), (Binary = "image/png"))),
        (status = 400, description = "Malformed multipart, missing or unknown part, params not a JSON object", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and the request has no valid bearer key", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over `max_body_bytes`, or an image over the pixel limits", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not multipart", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Undecodable image, invalid parameter, invalid camera, a depth image that is not 16-bit grey, or colour and depth of different sizes", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shedding load (`overloaded`, with Retry-After) or over the time limit (`plan_timeout`)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn plan_rgbd(State(state): State<Arc<AppState>>, request: Request) -> Result<Response, ApiError> {
    let request_id = request_id(&request);
    let (query, format) = query_and_format(request.uri().query(), FORMATS)?;
    let overlay = wants_png(format, request.headers());
    let mut form = read_form(
        &state,
        request,
        &["color", "depth", "camera", "background", "params"],
    )
    .await?;
    let color = form.required_image("color", "missing_part")?;
    let depth = form.required_image("depth", "missing_part")?;
    let background = form.image("background")?;
    let camera = form
        .take("camera")
        .ok_or_else(|| ApiError::new("missing_part", "the multipart body has no `camera` part"))?;
    let camera: serde_json::Value = serde_json::from_slice(&camera.data)
        .map_err(|e| ApiError::new("invalid_camera", format!("the camera is not valid JSON: {e}")))?;
    let camera = Pinhole::from_json(&camera)?;
    let json = form.params()?;
    let mut params = PlanParams::default();
    let mut rgbd = RgbdParams::default();
    let mut depth_params = DepthParams::default();
    merge_params(&query, json.as_ref(), |name, value| {
        if is_rgbd_parameter(name) {
            rgbd.set(name, value)
        } else if is_depth_parameter(name) {
            depth_params.set(name, value)
        } else {
            params.set(name, value)
        }
    })?;
    let settings = depth_params.settings()?;
    let params = state.ceiling(params, names_parameter(&query, json.as_ref(), "max_triplets"))?;
    let bytes_in = color.len() + depth.len() + background.as_ref().map_or(0, |b| b.len());
    let limits = state.decode_limits();
    run_admitted(&state, move |cancel| {
        let parts = RgbdBytes {
            color: &color,
            depth: &depth,
            depth_scale_m: rgbd.depth_scale_m,
            camera,
            settings,
            finger_radius_m: depth_params.finger_radius_m,
            max_opening_m: depth_params.max_opening_m,
            background: background.as_deref(),
        };
        let Some(mut plan) = plan_rgbd_cancellable(parts, &params, &limits, cancel)? else {
            return Ok(None);
        };
        plan.database.request_id = Some(request_id);
        let db = &plan.database;
        let report = Some(PlanReport {
            timings: db.timings_ms,
            triplets: db.counts.triplets,
            valid: db.counts.valid,
            bytes_in,
        });
        Ok(Some(if overlay {
            Encoded {
                body: crate::overlay::encode_png(&crate::overlay::render(&plan.gray, db)),
                content_type: "image/png",
                report,
            }
        } else {
            Encoded {
                body: database_to_json(db, &[])?,
                content_type: "application/json",
                report,
            }
        }))
    })
    .await
}
