//! `POST /v1/plan/stereo` and `POST /v1/disparity`: a rectified pair (multipart `left`, `right`) in;
//! the grasp database with 3-D contacts, or the disparity map, out.
//!
//! Same error model, limits and admission as `/v1/plan`; the parameters of the query string and
//! the `params` part go to the planar or the stereo table by name.

use super::form::{Form, merge_params, names_parameter, query_and_format, within_body_deadline};
use super::plan::{FORMATS, media_type, wants_png};
use super::problem::{ApiError, Problem};
use super::schema::Binary;
use super::state::{AppState, PlanReport, request_id};
use super::work::{Encoded, database_to_json, run_admitted};
use crate::database::StereoDatabase;
use crate::params::{ParamValue, PlanParams};
use crate::pipeline::{disparity_bytes, plan_stereo_bytes};
use crate::stereo::{Calibration, StereoParams, is_stereo_parameter};
use axum::body::Bytes;
use axum::extract::{FromRequest, Multipart, Request, State};
use axum::response::Response;
use std::sync::Arc;

/// The multipart form of `/v1/plan/stereo` (documentation only).
#[derive(utoipa::ToSchema)]
#[allow(dead_code)]
pub struct StereoForm {
    /// The rectified left image (PNG, JPEG, BMP, TIFF or PNM); grasps are planned in it.
    #[schema(value_type = Binary)]
    left: Vec<u8>,
    /// The rectified right image, the same size.
    #[schema(value_type = Binary)]
    right: Vec<u8>,
    /// The calibration: JSON `{fx, fy, cx, cy, baseline_m, doffs_px?}`, or `{left, right}` ROS
    /// CameraInfo objects (K and P), or the text of a Middlebury `calib.txt`.
    calibration: String,
    /// Optional JSON object of parameters: the planar ones and every stereo one (`num_disparities`, `block_size`, `p1`, `p2`, ...: the query
    /// parameters of this operation list them all).
    params: Option<serde_json::Value>,
}

/// The multipart form of `/v1/disparity` (documentation only).
#[derive(utoipa::ToSchema)]
#[allow(dead_code)]
pub struct DisparityForm {
    /// The rectified left image; the disparity is the left image's.
    #[schema(value_type = Binary)]
    left: Vec<u8>,
    /// The rectified right image, the same size.
    #[schema(value_type = Binary)]
    right: Vec<u8>,
    /// Optional JSON object of stereo parameters (`num_disparities`, `block_size`, `p1`, `p2`, ...:
    /// the query parameters of this operation list them all).
    params: Option<serde_json::Value>,
}

/// The answers of `/v1/disparity` by `?format=`: the 16-bit map (default) or a false-colour picture.
pub const DISPARITY_FORMATS: &[&str] = &["png16", "color"];

/// Plan grasps in 3-D from a rectified stereo pair.
///
/// The disparity (of the whole frame, or of `roi` with `roi_margin_px` around it) becomes depth,
/// and the objects are found by it as on `/v1/plan/rgbd`: what stands on the support plane,
/// each planned in the left image and lifted on its own top surface. Every contact of the valid
/// and best grasps gains `point_m` and `normal` in the rectified left camera's optical frame
/// (metres; x right, y down, z forward), every grasp an `approach`, and the database a `scene`
/// and a `stereo` part. `finger_radius_m` is converted to pixels at each object's depth.
#[utoipa::path(
    post,
    path = "/v1/plan/stereo",
    tag = "planning",
    request_body(content = StereoForm, content_type = "multipart/form-data"),
    responses(
        (status = 200, description = "The grasp database with 3-D fields, or the overlay picture",
            content((StereoDatabase = "application/json"), (Binary = "image/png"))),
        (status = 400, description = "Malformed multipart, missing or unknown part, params not a JSON object", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and the request has no valid bearer key", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over `max_body_bytes`, or an image over the pixel limits", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not multipart, or a part in the wrong format", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Undecodable image, invalid parameter, invalid calibration, or left and right of different sizes", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shedding load (`overloaded`, with Retry-After) or over the time limit (`plan_timeout`)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn plan_stereo(State(state): State<Arc<AppState>>, request: Request) -> Result<Response, ApiError> {
    let request_id = request_id(&request);
    let (query, format) = query_and_format(request.uri().query(), FORMATS)?;
    let overlay = wants_png(format, request.headers());
    let mut form = read_form(&state, request, &["left", "right", "calibration", "params"]).await?;
    let left = form.required_image("left", "missing_part")?;
    let right = form.required_image("right", "missing_part")?;
    let calibration = form
        .take("calibration")
        .ok_or_else(|| ApiError::new("missing_part", "the multipart body has no `calibration` part"))?;
    let calibration = parse_calibration(&calibration.data)?;
    let json = form.params()?;
    let mut params = PlanParams::default();
    let mut stereo = StereoParams::default();
    merge_params(&query, json.as_ref(), |name, value| {
        route(&mut params, &mut stereo, name, value)
    })?;
    let params = state.ceiling(params, names_parameter(&query, json.as_ref(), "max_triplets"))?;
    let bytes_in = left.len() + right.len();
    let limits = state.decode_limits();
    run_admitted(&state, move |cancel| {
        let Some(mut plan) =
            plan_stereo_bytes(&left, &right, &calibration, &params, &stereo, &limits, cancel)?
        else {
            return Ok(None);
        };
        plan.database.database.request_id = Some(request_id);
        let db = &plan.database.database;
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
                body: database_to_json(&plan.database.database, &[("stereo", &plan.database.stereo)])?,
                content_type: "application/json",
                report,
            }
        }))
    })
    .await
}

/// The disparity map of a rectified pair.
///
/// A 16-bit grey PNG of the left image's size, value = round(disparity x 256), 0 = no disparity;
/// with `?format=color` a false-colour picture with a scale bar.
#[utoipa::path(
    post,
    path = "/v1/disparity",
    tag = "planning",
    request_body(content = DisparityForm, content_type = "multipart/form-data"),
    responses(
        (status = 200, description = "The disparity map", content_type = "image/png", body = Binary),
        (status = 400, description = "Malformed multipart, missing or unknown part, params not a JSON object", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and the request has no valid bearer key", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over `max_body_bytes`, or an image over the pixel limits", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not multipart, or a part in the wrong format", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Undecodable image, invalid parameter, or left and right of different sizes", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shedding load (`overloaded`, with Retry-After) or over the time limit (`plan_timeout`)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn disparity(State(state): State<Arc<AppState>>, request: Request) -> Result<Response, ApiError> {
    let (query, format) = query_and_format(request.uri().query(), DISPARITY_FORMATS)?;
    let color = format == Some("color");
    let mut form = read_form(&state, request, &["left", "right", "params"]).await?;
    let left = form.required_image("left", "missing_part")?;
    let right = form.required_image("right", "missing_part")?;
    let json = form.params()?;
    let mut stereo = StereoParams::default();
    // Planar names are unknown here: the stereo table's `set` refuses them with its own names.
    merge_params(&query, json.as_ref(), |name, value| stereo.set(name, value))?;
    let limits = state.decode_limits();
    run_admitted(&state, move |_cancel| {
        let map = disparity_bytes(&left, &right, &stereo, &limits)?;
        Ok(Some(Encoded {
            body: if color {
                crate::overlay::disparity::png(&map)
            } else {
                map.to_png16()
            },
            content_type: "image/png",
            report: None,
        }))
    })
    .await
}

fn route(
    params: &mut PlanParams,
    stereo: &mut StereoParams,
    name: &str,
    value: ParamValue<'_>,
) -> Result<(), crate::error::InputError> {
    if is_stereo_parameter(name) || crate::scene::depth::is_depth_parameter(name) {
        stereo.set_with_depth(name, value)
    } else {
        params.set(name, value)
    }
}

/// JSON in one of its shapes, else the text of a Middlebury `calib.txt`.
fn parse_calibration(bytes: &Bytes) -> Result<Calibration, ApiError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|_| ApiError::new("invalid_calibration", "the calibration part is not UTF-8 text"))?;
    let trimmed = text.trim_start();
    if trimmed.starts_with('{') {
        let json: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            ApiError::new(
                "invalid_calibration",
                format!("the calibration is not valid JSON: {e}"),
            )
        })?;
        Ok(Calibration::from_json(&json)?)
    } else {
        Ok(Calibration::from_middlebury(text)?)
    }
}

pub(super) async fn read_form(
    state: &Arc<AppState>,
    request: Request,
    allowed: &[&str],
) -> Result<Form, ApiError> {
    if media_type(request.headers()).as_deref() != Some("multipart/form-data") {
        return Err(ApiError::new(
            "unsupported_media_type",
            format!("{} takes multipart/form-data", request.uri().path()),
        ));
    }
    let read = async {
        let multipart = Multipart::from_request(request, state)
            .await
            .map_err(|e| ApiError::new("malformed_multipart", e.body_text()))?;
        Form::read(multipart, allowed).await
    };
    within_body_deadline(state, read).await
}
