//! Errors over HTTP: every failure becomes an RFC 9457 `application/problem+json` body with a stable
//! `code`, and this file is the one place that decides each code's status.
//!
//! Library errors ([`InputError`], [`ClosureError`]) and the service's own refusals (bodies, media
//! types, multipart, auth, load) all pass through [`ApiError`]. Internal failures are logged once,
//! with the request id, and answered with a generic message: nothing internal leaks.

use crate::closure::ClosureError;
use crate::error::InputError;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

/// The body of every error response (RFC 9457), content type `application/problem+json`.
#[derive(Clone, Debug, PartialEq, Serialize, ToSchema)]
pub struct Problem {
    /// A URI naming the problem type: `https://graspd.dev/problems/<code>`.
    #[serde(rename = "type")]
    pub type_uri: String,
    /// A short summary that is the same for every occurrence of this code.
    pub title: &'static str,
    /// The HTTP status, repeated.
    pub status: u16,
    /// What exactly was wrong with this request, with the numbers that explain it.
    pub detail: String,
    /// The stable, machine-readable code (see the README's error table).
    pub code: &'static str,
    /// The request id (also in the `X-Request-Id` header), when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
}

/// A refused request: status, code and detail; rendered by [`IntoResponse`].
#[derive(Clone, Debug, PartialEq)]
pub struct ApiError {
    pub status: StatusCode,
    pub code: &'static str,
    pub detail: String,
    /// Seconds, for 503s that shed load.
    pub retry_after_s: Option<u64>,
    /// Set on 401s.
    pub www_authenticate: bool,
}

/// Every code the service answers with, its status and title: the table the README and the OpenAPI
/// descriptions are written from.
pub const CODES: &[(&str, u16, &str)] = &[
    ("empty_image", 400, "The image body is empty"),
    ("malformed_multipart", 400, "The multipart body could not be read"),
    ("missing_image", 400, "The multipart body has no `image` part"),
    ("missing_part", 400, "A required multipart part is missing"),
    (
        "unknown_part",
        400,
        "The multipart body has a part this endpoint does not take",
    ),
    ("duplicate_part", 400, "A multipart part was sent twice"),
    ("malformed_params", 400, "The `params` part is not a JSON object"),
    ("malformed_body", 400, "The request body could not be read"),
    (
        "malformed_json",
        400,
        "The request body is not valid JSON for this endpoint",
    ),
    ("unauthorized", 401, "A valid API key is required"),
    ("not_found", 404, "No such endpoint"),
    ("body_timeout", 408, "The request body did not arrive in time"),
    (
        "method_not_allowed",
        405,
        "This endpoint does not take that method",
    ),
    ("body_too_large", 413, "The request body is over the size limit"),
    ("image_too_large", 413, "The image is over the pixel limit"),
    (
        "unsupported_media_type",
        415,
        "The content type is not one this endpoint takes",
    ),
    (
        "content_type_mismatch",
        415,
        "The body is not in the format its content type names",
    ),
    ("undecodable_image", 422, "The image could not be decoded"),
    (
        "invalid_parameter",
        422,
        "A parameter is out of range or malformed",
    ),
    ("unknown_parameter", 422, "A parameter name is not known"),
    ("mask_size_mismatch", 422, "The mask and the image differ in size"),
    ("at_outside_image", 422, "The `at` pixel is outside the image"),
    (
        "background_size_mismatch",
        422,
        "The background picture and the image differ in size",
    ),
    (
        "invalid_calibration",
        422,
        "The stereo calibration is invalid or not rectified",
    ),
    (
        "stereo_size_mismatch",
        422,
        "The left and right images differ in size",
    ),
    ("invalid_camera", 422, "The camera intrinsics are invalid"),
    ("invalid_depth", 422, "The depth image is not a 16-bit grey image"),
    (
        "depth_size_mismatch",
        422,
        "The depth and colour images differ in size",
    ),
    ("invalid_contacts", 422, "The contacts cannot be analysed"),
    ("internal_error", 500, "Internal error"),
    ("overloaded", 503, "The server is at its plan limit; retry later"),
    (
        "plan_timeout",
        503,
        "The plan took longer than the server's time limit",
    ),
    ("shutting_down", 503, "The server is shutting down"),
];

impl ApiError {
    /// An error with `code`'s status from [`CODES`].
    pub fn new(code: &'static str, detail: impl Into<String>) -> Self {
        let status = CODES
            .iter()
            .find(|(c, _, _)| *c == code)
            .and_then(|&(_, s, _)| StatusCode::from_u16(s).ok())
            .unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        Self {
            status,
            code,
            detail: detail.into(),
            retry_after_s: None,
            www_authenticate: false,
        }
    }

    pub fn retry_after(mut self, seconds: u64) -> Self {
        self.retry_after_s = Some(seconds);
        self
    }

    /// Log the cause (which never reaches the client) and answer 500.
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        tracing::error!(cause = %cause, "internal error");
        Self::new(
            "internal_error",
            "the server failed on this request; it has been logged",
        )
    }

    fn title(&self) -> &'static str {
        CODES
            .iter()
            .find(|(c, _, _)| *c == self.code)
            .map_or("Error", |&(_, _, t)| t)
    }

    /// The body, with the request id when the caller knows it.
    pub fn problem(&self, request_id: Option<String>) -> Problem {
        Problem {
            type_uri: format!("https://graspd.dev/problems/{}", self.code),
            title: self.title(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            code: self.code,
            request_id,
        }
    }
}

impl From<InputError> for ApiError {
    fn from(e: InputError) -> Self {
        Self::new(e.code(), e.to_string())
    }
}

impl From<ClosureError> for ApiError {
    fn from(e: ClosureError) -> Self {
        Self::new("invalid_contacts", e.to_string())
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        // The request id is filled in by the observing middleware, which knows it; the error
        // travels in the extensions so that middleware can log its code.
        let body = serde_json::to_vec(&self.problem(None)).unwrap_or_default();
        let mut response = (self.status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        );
        if let Some(s) = self.retry_after_s {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if self.www_authenticate {
            headers.insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static("Bearer realm=\"graspd\""),
            );
        }
        response.extensions_mut().insert(self);
        response
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_error_code_has_a_client_status() {
        let errors = [
            InputError::EmptyImage,
            InputError::UndecodableImage { detail: "x".into() },
            InputError::ImageTooLarge {
                width: 1,
                height: 1,
                pixels: 1,
                max_pixels: 1,
                max_side_px: 1,
            },
            InputError::invalid("friction", "-1", "a number"),
            InputError::UnknownParameter {
                name: "x".into(),
                known: "y".into(),
            },
            InputError::MaskSizeMismatch {
                mask_width: 1,
                mask_height: 1,
                image_width: 2,
                image_height: 2,
            },
            InputError::AtOutsideImage {
                x: 9,
                y: 1,
                width: 4,
                height: 4,
            },
            InputError::BackgroundSizeMismatch {
                background_width: 1,
                background_height: 2,
                image_width: 3,
                image_height: 4,
            },
            InputError::InvalidCalibration { detail: "x".into() },
            InputError::InvalidCamera { detail: "x".into() },
            InputError::InvalidDepth { detail: "x".into() },
            InputError::DepthSizeMismatch {
                depth_width: 1,
                depth_height: 1,
                image_width: 2,
                image_height: 2,
            },
            InputError::StereoSizeMismatch {
                left_width: 1,
                left_height: 1,
                right_width: 2,
                right_height: 2,
            },
        ];
        for e in errors {
            let api = ApiError::from(e.clone());
            assert!(api.status.is_client_error(), "{} -> {}", e.code(), api.status);
            assert_eq!(api.code, e.code());
        }
    }

    #[test]
    fn codes_are_unique_and_statuses_are_errors() {
        let mut seen = std::collections::BTreeSet::new();
        for &(code, status, _) in CODES {
            assert!(seen.insert(code), "{code} twice");
            assert!(status >= 400, "{code}: {status}");
        }
    }

    #[test]
    fn shed_load_carries_retry_after_and_problem_json() {
        let response = ApiError::new("overloaded", "busy").retry_after(3).into_response();
        assert_eq!(response.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(response.headers()[header::RETRY_AFTER], "3");
        assert_eq!(
            response.headers()[header::CONTENT_TYPE],
            "application/problem+json"
        );
    }
}
