//! The browser console (`GET /`, `GET /console` and its files under `/console/`): a page embedded
//! in the binary that plans images through `/v1/` and draws the answers, served with a strict
//! Content-Security-Policy so that it reaches nothing off this server's origin.
//!
//! The files are plain HTML, CSS and JavaScript modules in `src/service/console/` (no build step);
//! they are not API, so they are not in the OpenAPI document, and the front door asks no key for
//! them (only `/v1/` needs one: the page asks for it when a call answers 401).

use super::problem::ApiError;
use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

/// The page may load and call only its own origin; blob: and data: images are the user's picked
/// files and the downloads made from them.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self'; \
    style-src 'self'; img-src 'self' blob: data:; connect-src 'self'; font-src 'self'; \
    object-src 'none'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

/// Every file of the console: its name under `/console/` and its contents.
const FILES: &[(&str, &str)] = &[
    ("index.html", include_str!("console/index.html")),
    ("console.css", include_str!("console/console.css")),
    ("main.js", include_str!("console/main.js")),
    ("api.js", include_str!("console/api.js")),
    ("params.js", include_str!("console/params.js")),
    ("draw.js", include_str!("console/draw.js")),
    ("lists.js", include_str!("console/lists.js")),
    ("status.js", include_str!("console/status.js")),
];

/// A file's media type by its extension (the files are HTML, CSS and JavaScript modules only).
fn media_type(name: &str) -> &'static str {
    match name.rsplit('.').next() {
        Some("html") => "text/html; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        _ => "text/javascript; charset=utf-8",
    }
}

/// The console's routes, merged outside the OpenAPI document.
pub(super) fn routes() -> Router {
    Router::new()
        .route("/", get(page))
        .route("/console", get(page))
        .route("/console/", get(page))
        .route("/console/{file}", get(file))
}

async fn page() -> Response {
    serve("index.html")
}

async fn file(Path(name): Path<String>) -> Response {
    serve(&name)
}

fn serve(name: &str) -> Response {
    let Some(&(_, body)) = FILES.iter().find(|(n, _)| *n == name) else {
        return ApiError::new("not_found", format!("the console has no file `{name}`")).into_response();
    };
    (
        [
            (header::CONTENT_TYPE, HeaderValue::from_static(media_type(name))),
            (
                header::CONTENT_SECURITY_POLICY,
                HeaderValue::from_static(CONTENT_SECURITY_POLICY),
            ),
            (
                header::X_CONTENT_TYPE_OPTIONS,
                HeaderValue::from_static("nosniff"),
            ),
            (header::REFERRER_POLICY, HeaderValue::from_static("no-referrer")),
            // The files change with the binary: a browser asks again rather than keep a stale one.
            (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
        ],
        body,
    )
        .into_response()
}
