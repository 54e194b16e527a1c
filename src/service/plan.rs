//! `POST /v1/plan`: an image (raw body or multipart) in, the grasp database (JSON) or its overlay
//! (PNG) out.
//!
//! The request is read and checked on the async side (content type, body size, parts, parameters);
//! the plan itself, its JSON and its picture are made on a blocking thread inside an admission slot,
//! bounded by `request_timeout_ms` and cancelled when the request gives up on it.

use super::form::{
    Form, IMAGE_MEDIA_TYPES, check_format, merge_params, names_parameter, query_and_format,
    within_body_deadline,
};
use super::problem::{ApiError, Problem};
use super::schema::Binary;
use super::state::{AppState, PlanReport, request_id};
use super::work::{Encoded, database_to_json, run_admitted};
use crate::database::{GraspDatabase, Timings};
use crate::params::{PARAMETERS, PlanParams, Spec};
use crate::pipeline::{PlanBytes, plan_bytes_cancellable};
use axum::body::{Body, Bytes};
use axum::extract::{FromRequest, Multipart, Request, State};
use axum::http::{HeaderMap, header};
use axum::response::{IntoResponse, Response};
use std::sync::Arc;

/// What the response is: the database or the overlay.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Json,
    Png,
}

/// An image to plan, read from either kind of body.
struct PlanInput {
    image: Bytes,
    mask: Option<Bytes>,
    background: Option<Bytes>,
    params: PlanParams,
    format: Format,
}

/// The multipart form of `/v1/plan` (documentation only: the handler reads the parts itself so that
/// every malformed body gets its own code).
#[derive(utoipa::ToSchema)]
#[allow(dead_code)]
pub struct PlanForm {
    /// The image (PNG, JPEG, BMP, TIFF or PNM).
    #[schema(value_type = Binary)]
    image: Vec<u8>,
    /// Optional client segmentation of the same size: a label image (each distinct non-zero value
    /// one object; a binary mask is one object; a JPEG mask is read as binary).
    #[schema(value_type = Option<Binary>)]
    mask: Option<Vec<u8>>,
    /// Optional picture of the empty scene (same camera, same size): object pixels are those that
    /// differ from it beyond its noise, shadows tolerated.
    #[schema(value_type = Option<Binary>)]
    background: Option<Vec<u8>>,
    /// Optional JSON object of planning parameters (same names as the query parameters).
    params: Option<serde_json::Value>,
}

/// Plan grasps for every object in an image.
///
/// Send the image as the raw body (`Content-Type: image/png`, ...) with parameters in the query
/// string, or as `multipart/form-data` with a part `image`, an optional `mask` (a label image),
/// an optional `background` (the empty scene) and an optional `params` JSON object. The answer is the grasp database, or with `Accept: image/png` or
/// `?format=png` the overlay picture. An image with no graspable object is not an error: the
/// database has empty lists and a warning.
#[utoipa::path(
    post,
    path = "/v1/plan",
    tag = "planning",
    request_body(
        description = "The image: a raw body in one of the image media types, or a multipart form.",
        content(
            (Binary = "image/png"),
            (Binary = "image/jpeg"),
            (Binary = "image/bmp"),
            (Binary = "image/tiff"),
            (Binary = "image/x-portable-anymap"),
            (Binary = "application/octet-stream"),
            (PlanForm = "multipart/form-data"),
        )
    ),
    responses(
        (status = 200, description = "The grasp database, or the overlay picture",
            content((GraspDatabase = "application/json"), (Binary = "image/png"))),
        (status = 400, description = "Malformed request: empty body, bad multipart, missing or unknown part, params not a JSON object", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API keys are configured and the request has no valid bearer key", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over `max_body_bytes`, or image over `max_pixels` / `max_side_px`", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Content type not taken, or body not in the format it names", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Undecodable image, invalid or unknown parameter, mask or background of another size, `at` outside the image", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shedding load (`overloaded`, with Retry-After), over the time limit (`plan_timeout`), or shutting down", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn plan(State(state): State<Arc<AppState>>, request: Request) -> Response {
    match plan_inner(state, request).await {
        Ok(response) => response,
        Err(e) => e.into_response(),
    }
}

async fn plan_inner(state: Arc<AppState>, request: Request) -> Result<Response, ApiError> {
    let request_id = request_id(&request);
    let content_type = media_type(request.headers());
    let (query_pairs, format) = query_and_format(request.uri().query(), FORMATS)?;
    let format = if wants_png(format, request.headers()) {
        Format::Png
    } else {
        Format::Json
    };
    let read = read_input(&state, request, content_type.as_deref(), &query_pairs, format);
    let input = within_body_deadline(&state, read).await?;
    run_plan(state, input, request_id).await
}

async fn read_input(
    state: &Arc<AppState>,
    request: Request,
    content_type: Option<&str>,
    query_pairs: &[(String, String)],
    format: Format,
) -> Result<PlanInput, ApiError> {
    let state = state.clone();
    let input = match content_type {
        Some("multipart/form-data") => {
            let multipart = Multipart::from_request(request, &state)
                .await
                .map_err(|e| ApiError::new("malformed_multipart", e.body_text()))?;
            read_multipart(multipart, query_pairs, &state, format).await?
        }
        Some(t) if IMAGE_MEDIA_TYPES.iter().any(|(m, _)| *m == t) => {
            let declared = IMAGE_MEDIA_TYPES
                .iter()
                .find(|(m, _)| *m == t)
                .and_then(|(_, f)| *f);
            let image = read_body(request.into_body(), state.settings.max_body_bytes).await?;
            check_format(&image, declared, t, "body")?;
            PlanInput {
                image,
                mask: None,
                background: None,
                params: plan_params(&state, query_pairs, None)?,
                format,
            }
        }
        other => {
            return Err(ApiError::new(
                "unsupported_media_type",
                format!(
                    "content type {} is not taken by /v1/plan (expected multipart/form-data or one of {})",
                    other.map_or("(none)".to_string(), |t| format!("`{t}`")),
                    IMAGE_MEDIA_TYPES
                        .iter()
                        .map(|(m, _)| *m)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
    };
    Ok(input)
}

/// Plan on a blocking thread, within a slot and the time limit.
async fn run_plan(state: Arc<AppState>, input: PlanInput, request_id: String) -> Result<Response, ApiError> {
    let bytes_in = input.image.len()
        + input.mask.as_ref().map_or(0, |m| m.len())
        + input.background.as_ref().map_or(0, |b| b.len());
    let limits = state.decode_limits();
    run_admitted(&state, move |cancel| {
        let parts = PlanBytes {
            image: &input.image,
            mask: input.mask.as_deref(),
            background: input.background.as_deref(),
        };
        let planned = plan_bytes_cancellable(parts, &input.params, &limits, cancel)?;
        let Some(mut plan) = planned else {
            return Ok(None);
        };
        // The JSON and the picture are made here too: a large plan's JSON takes milliseconds.
        plan.database.request_id = Some(request_id);
        let report = Some(PlanReport {
            timings: plan.database.timings_ms,
            triplets: plan.database.counts.triplets,
            valid: plan.database.counts.valid,
            bytes_in,
        });
        Ok(Some(match input.format {
            Format::Json => Encoded {
                body: database_to_json(&plan.database, &[])?,
                content_type: "application/json",
                report,
            },
            Format::Png => Encoded {
                body: crate::overlay::encode_png(&crate::overlay::render(&plan.gray, &plan.database)),
                content_type: "image/png",
                report,
            },
        }))
    })
    .await
}

async fn read_multipart(
    multipart: Multipart,
    query_pairs: &[(String, String)],
    state: &AppState,
    format: Format,
) -> Result<PlanInput, ApiError> {
    let mut form = Form::read(multipart, &["image", "mask", "background", "params"]).await?;
    let image = form.required_image("image", "missing_image")?;
    let mask = form.image("mask")?;
    let background = form.image("background")?;
    let json = form.params()?;
    Ok(PlanInput {
        image,
        mask,
        background,
        params: plan_params(state, query_pairs, json.as_ref())?,
        format,
    })
}

/// The planning parameters of a request: the query string's and the `params` object's (a name in
/// one place only), under this server's `max_triplets` ceiling. The fuzz target
/// `fuzz/fuzz_targets/params.rs` calls this too.
pub fn plan_params(
    state: &AppState,
    query_pairs: &[(String, String)],
    json: Option<&serde_json::Map<String, serde_json::Value>>,
) -> Result<PlanParams, ApiError> {
    let mut params = PlanParams::default();
    merge_params(query_pairs, json, |name, value| params.set(name, value))?;
    state.ceiling(params, names_parameter(query_pairs, json, "max_triplets"))
}

/// Read a raw body up to `limit` bytes (the front door has already refused a larger
/// Content-Length; this catches chunked bodies that grow past it).
pub async fn read_body(mut body: Body, limit: usize) -> Result<Bytes, ApiError> {
    use http_body_util::BodyExt;
    let mut buffer = Vec::new();
    while let Some(frame) = body.frame().await {
        let frame =
            frame.map_err(|e| ApiError::new("malformed_body", format!("the body could not be read: {e}")))?;
        if let Ok(data) = frame.into_data() {
            if buffer.len() + data.len() > limit {
                return Err(ApiError::new(
                    "body_too_large",
                    format!("the body is over max_body_bytes = {limit}"),
                ));
            }
            buffer.extend_from_slice(&data);
        }
    }
    Ok(Bytes::from(buffer))
}

/// The media type of the body without parameters, lower case.
pub fn media_type(headers: &HeaderMap) -> Option<String> {
    let value = headers.get(header::CONTENT_TYPE)?.to_str().ok()?;
    Some(value.split(';').next().unwrap_or("").trim().to_ascii_lowercase())
}

/// Whether a plan is answered with its overlay: `?format=` decides, else `Accept`
/// (`/v1/plan` and `/v1/plan/stereo` alike).
pub(super) fn wants_png(format: Option<&str>, headers: &HeaderMap) -> bool {
    format.map_or_else(|| prefers_png(headers), |f| f == "png")
}

/// `Accept` asks for a PNG and does not prefer JSON.
fn prefers_png(headers: &HeaderMap) -> bool {
    let Some(accept) = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok()) else {
        return false;
    };
    let types: Vec<&str> = accept
        .split(',')
        .map(|t| t.split(';').next().unwrap_or("").trim())
        .collect();
    let png = types.iter().position(|t| *t == "image/png");
    let json = types.iter().position(|t| *t == "application/json");
    match (png, json) {
        (Some(p), Some(j)) => p < j,
        (Some(_), None) => true,
        _ => false,
    }
}

/// One optional string query parameter per declared parameter, described by its help line.
pub fn table_parameters(table: &[Spec]) -> Vec<utoipa::openapi::path::Parameter> {
    use utoipa::openapi::Required;
    use utoipa::openapi::extensions::ExtensionsBuilder;
    use utoipa::openapi::path::{ParameterBuilder, ParameterIn};
    use utoipa::openapi::schema::{ObjectBuilder, Type};
    table
        .iter()
        .map(|spec| {
            ParameterBuilder::new()
                .name(spec.name)
                .parameter_in(ParameterIn::Query)
                .required(Required::False)
                .description(Some(spec.help()))
                .schema(Some(ObjectBuilder::new().schema_type(Type::String)))
                .extensions(Some(
                    ExtensionsBuilder::new()
                        .add("x-graspd-value", accepted_value(spec))
                        .build(),
                ))
                .build()
        })
        .collect()
}

/// What a parameter accepts as a JSON Schema of its value (`x-graspd-value` on each query
/// parameter), for forms made from the document such as the console's: the wire type stays
/// `string` (every query value is text), so schema-driven fuzzers keep sending any text. `default`
/// is the default as text, `unset` what leaving an optional parameter unset means.
fn accepted_value(spec: &Spec) -> serde_json::Value {
    use crate::params::Kind;
    use serde_json::json;
    let mut value = match spec.kind {
        Kind::Number {
            lo,
            hi,
            lo_open,
            hi_open,
            ..
        } => json!({
            "type": "number", "minimum": lo, "maximum": hi,
            "exclusiveMinimum": lo_open, "exclusiveMaximum": hi_open,
        }),
        Kind::Integer { lo, hi, .. } => json!({"type": "integer", "minimum": lo, "maximum": hi}),
        Kind::OneOf(values) => json!({"type": "integer", "enum": values}),
        Kind::Choice(names) => json!({"type": "string", "enum": names}),
        Kind::Flag => json!({"type": "boolean"}),
        Kind::Parsed(_) => json!({"type": "string"}),
    };
    value["expected"] = json!(spec.expected());
    match (spec.shown_default)() {
        Some(default) => value["default"] = json!(default),
        None => value["unset"] = json!(spec.none),
    }
    value
}

/// The parameter table as the OpenAPI query parameters of `/v1/plan` (one declaration for the CLI,
/// the query string and the spec).
pub fn query_parameters() -> Vec<utoipa::openapi::path::Parameter> {
    let mut out = table_parameters(PARAMETERS);
    out.push(format_parameter(
        FORMATS,
        "`json` (default) or `png` (the overlay picture); wins over `Accept`",
    ));
    out
}

/// The answers `/v1/plan` and `/v1/plan/stereo` give by `?format=`: the database (default) or the
/// overlay.
pub const FORMATS: &[&str] = &["json", "png"];

/// The `format` query parameter, one of `formats` (the handlers read it with the same list).
pub fn format_parameter(formats: &[&str], description: &str) -> utoipa::openapi::path::Parameter {
    use utoipa::openapi::Required;
    use utoipa::openapi::path::{ParameterBuilder, ParameterIn};
    use utoipa::openapi::schema::{ObjectBuilder, Type};
    ParameterBuilder::new()
        .name("format")
        .parameter_in(ParameterIn::Query)
        .required(Required::False)
        .description(Some(description))
        .schema(Some(
            ObjectBuilder::new()
                .schema_type(Type::String)
                .enum_values(Some(formats.iter().copied())),
        ))
        .build()
}

/// The stage timings by name, in the order the log line and the metrics give them.
pub fn stage_timings(t: &Timings) -> [(&'static str, f64); 7] {
    [
        ("decode", t.decode),
        ("mask", t.mask),
        ("contour", t.contour),
        ("polygon", t.polygon),
        ("regions", t.regions),
        ("planning", t.planning),
        ("total", t.total),
    ]
}
