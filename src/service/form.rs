//! Request bodies the endpoints share: multipart forms read into named parts (unknown and repeated
//! parts refused), image parts checked against their declared type, the `params` part, and the
//! parameters of the query string and `params` merged with one rule (a name may come from one place).

use super::problem::ApiError;
use super::state::AppState;
use crate::error::InputError;
use crate::params::ParamValue;
use axum::body::Bytes;
use axum::extract::Multipart;
use axum::http::StatusCode;
use image::ImageFormat;
use std::collections::BTreeMap;
use std::future::Future;
use std::time::Duration;

/// The raw-body content types the image endpoints take; `application/octet-stream` means "sniff it".
pub const IMAGE_MEDIA_TYPES: &[(&str, Option<ImageFormat>)] = &[
    ("image/png", Some(ImageFormat::Png)),
    ("image/jpeg", Some(ImageFormat::Jpeg)),
    ("image/bmp", Some(ImageFormat::Bmp)),
    ("image/tiff", Some(ImageFormat::Tiff)),
    ("image/x-portable-anymap", Some(ImageFormat::Pnm)),
    ("image/x-portable-bitmap", Some(ImageFormat::Pnm)),
    ("image/x-portable-graymap", Some(ImageFormat::Pnm)),
    ("image/x-portable-pixmap", Some(ImageFormat::Pnm)),
    ("application/octet-stream", None),
];

/// One part: its declared content type (lower case, without parameters) and its bytes.
#[derive(Debug)]
pub struct FormPart {
    pub content_type: Option<String>,
    pub data: Bytes,
}

/// A multipart body by part name.
#[derive(Debug, Default)]
pub struct Form {
    parts: BTreeMap<String, FormPart>,
}

impl Form {
    /// Read every part; a name outside `allowed` or one sent twice is refused.
    pub async fn read(mut multipart: Multipart, allowed: &[&str]) -> Result<Self, ApiError> {
        let mut form = Self::default();
        loop {
            let field = match multipart.next_field().await {
                Ok(Some(field)) => field,
                Ok(None) => return Ok(form),
                Err(e) => return Err(multipart_error(e)),
            };
            let name = field.name().unwrap_or("").to_string();
            if !allowed.contains(&name.as_str()) {
                return Err(ApiError::new(
                    "unknown_part",
                    format!(
                        "part `{name}` is not taken here (expected {})",
                        allowed.join(", ")
                    ),
                ));
            }
            let content_type = field
                .content_type()
                .map(|t| t.split(';').next().unwrap_or("").trim().to_ascii_lowercase());
            let data = field.bytes().await.map_err(multipart_error)?;
            if form.parts.contains_key(&name) {
                return Err(ApiError::new(
                    "duplicate_part",
                    format!("part `{name}` was sent twice"),
                ));
            }
            form.parts.insert(name, FormPart { content_type, data });
        }
    }

    /// An image part: its declared type must be an image type (or absent) and match its bytes.
    pub fn image(&mut self, name: &str) -> Result<Option<Bytes>, ApiError> {
        let Some(part) = self.parts.remove(name) else {
            return Ok(None);
        };
        if let Some(t) = part.content_type.as_deref() {
            let Some(&(_, expected)) = IMAGE_MEDIA_TYPES.iter().find(|(m, _)| *m == t) else {
                return Err(ApiError::new(
                    "unsupported_media_type",
                    format!("part `{name}` has content type `{t}`, not an image type"),
                ));
            };
            check_format(&part.data, expected, t, &format!("part `{name}`"))?;
        }
        Ok(Some(part.data))
    }

    /// A required image part.
    pub fn required_image(&mut self, name: &str, code: &'static str) -> Result<Bytes, ApiError> {
        self.image(name)?
            .ok_or_else(|| ApiError::new(code, format!("the multipart body has no `{name}` part")))
    }

    /// Any other part, as bytes.
    pub fn take(&mut self, name: &str) -> Option<FormPart> {
        self.parts.remove(name)
    }

    /// The `params` part: a JSON object, or absent.
    pub fn params(&mut self) -> Result<Option<serde_json::Map<String, serde_json::Value>>, ApiError> {
        let Some(part) = self.parts.remove("params") else {
            return Ok(None);
        };
        params_object(&part.data).map(Some)
    }
}

/// The bytes of a `params` part: a JSON object of parameters.
pub fn params_object(bytes: &[u8]) -> Result<serde_json::Map<String, serde_json::Value>, ApiError> {
    let value: serde_json::Value = serde_json::from_slice(bytes)
        .map_err(|e| ApiError::new("malformed_params", format!("part `params` is not JSON: {e}")))?;
    match value {
        serde_json::Value::Object(map) => Ok(map),
        other => Err(ApiError::new(
            "malformed_params",
            format!("part `params` must be a JSON object, not {other}"),
        )),
    }
}

/// Hand every parameter of the query string and then of the `params` object to `set`; a name in
/// both places is refused (which one should win is not for the server to guess).
pub fn merge_params(
    query: &[(String, String)],
    json: Option<&serde_json::Map<String, serde_json::Value>>,
    mut set: impl FnMut(&str, ParamValue<'_>) -> Result<(), InputError>,
) -> Result<(), ApiError> {
    let mut seen: Vec<&str> = Vec::new();
    for (name, value) in query {
        if seen.contains(&name.as_str()) {
            return Err(InputError::invalid(name, value, "the parameter only once").into());
        }
        seen.push(name);
        set(name, ParamValue::Text(value))?;
    }
    for (name, value) in json.into_iter().flatten() {
        if seen.contains(&name.as_str()) {
            return Err(InputError::invalid(
                name,
                value,
                "the parameter only once (it is in both the query string and the params part)",
            )
            .into());
        }
        set(name, ParamValue::Json(value))?;
    }
    Ok(())
}

/// Whether `name` is among the query string's or the `params` object's parameters.
pub fn names_parameter(
    query: &[(String, String)],
    json: Option<&serde_json::Map<String, serde_json::Value>>,
    name: &str,
) -> bool {
    query.iter().any(|(k, _)| k == name) || json.is_some_and(|j| j.contains_key(name))
}

/// `name=value` pairs of a query string.
pub type Pairs = Vec<(String, String)>;

/// The query string as `name=value` pairs with `format` taken out; `format`, when given, must be
/// one of `formats` (the first is the default, chosen by the caller).
pub fn query_and_format<'f>(
    query: Option<&str>,
    formats: &[&'f str],
) -> Result<(Pairs, Option<&'f str>), ApiError> {
    let pairs: Vec<(String, String)> = serde_urlencoded::from_str(query.unwrap_or(""))
        .map_err(|e| ApiError::new("invalid_parameter", format!("the query string is malformed: {e}")))?;
    let mut format = None;
    let mut rest = Vec::with_capacity(pairs.len());
    for (k, v) in pairs {
        if k != "format" {
            rest.push((k, v));
            continue;
        }
        if format.is_some() {
            return Err(InputError::invalid("format", v, "the parameter only once").into());
        }
        let Some(&known) = formats.iter().find(|f| **f == v) else {
            return Err(InputError::invalid("format", v, format!("one of {}", formats.join(", "))).into());
        };
        format = Some(known);
    }
    Ok((rest, format))
}

/// Reading a body gets `request_timeout_ms`: a body that trickles in holds a connection, not a
/// plan slot, but it must not hold it for ever.
pub async fn within_body_deadline<T>(
    state: &AppState,
    read: impl Future<Output = Result<T, ApiError>>,
) -> Result<T, ApiError> {
    let limit_ms = state.settings.request_timeout_ms;
    tokio::time::timeout(Duration::from_millis(limit_ms), read)
        .await
        .map_err(|_| {
            ApiError::new(
                "body_timeout",
                format!("the request body did not arrive within request_timeout_ms = {limit_ms}"),
            )
        })?
}

fn multipart_error(e: axum::extract::multipart::MultipartError) -> ApiError {
    if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::new(
            "body_too_large",
            format!("the multipart body is over the limit: {}", e.body_text()),
        )
    } else {
        ApiError::new("malformed_multipart", e.body_text())
    }
}

/// Empty images are `empty_image`; bytes whose magic names another known format than the declared
/// type are `content_type_mismatch`. Unknown magic goes on to the decoder, which says why.
pub fn check_format(
    bytes: &[u8],
    declared: Option<ImageFormat>,
    media_type: &str,
    what: &str,
) -> Result<(), ApiError> {
    if bytes.is_empty() {
        return Err(ApiError::from(InputError::EmptyImage));
    }
    if let (Some(declared), Ok(sniffed)) = (declared, image::guess_format(bytes))
        && sniffed != declared
    {
        return Err(ApiError::new(
            "content_type_mismatch",
            format!(
                "the {what} is declared `{media_type}` but its bytes are {}",
                sniffed.extensions_str().first().unwrap_or(&"another format")
            ),
        ));
    }
    Ok(())
}
