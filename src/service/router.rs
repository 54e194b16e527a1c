//! The routes and the OpenAPI document from the same declarations, and the whole application:
//! the routes, `/docs` and `/openapi.json`, the console (`/`, `/console`, outside the document),
//! problem+json fallbacks (404, 405, panics), and the layers every request passes, outermost
//! first: keep-alive after early answers, request ids, the front door, the panic catcher, the body
//! limit.

use super::front_door::front_door;
use super::keep_alive::keep_alive;
use super::openapi::ApiDoc;
use super::problem::ApiError;
use super::request_id::{NewRequestId, drop_insane};
use super::state::AppState;
use super::{analyze, console, operations, plan, rgbd, stereo};
use axum::Router;
use axum::extract::{DefaultBodyLimit, Request};
use axum::http::Method;
use axum::response::{IntoResponse, Response};
use std::sync::Arc;
use tower::ServiceBuilder;
use tower::util::MapRequestLayer;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::request_id::{PropagateRequestIdLayer, SetRequestIdLayer};
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::SwaggerUi;

/// The routes and the OpenAPI document, from the same declarations.
fn routes(state: Arc<AppState>) -> (Router, utoipa::openapi::OpenApi) {
    let (router, mut api) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(plan::plan))
        .routes(routes!(stereo::plan_stereo))
        .routes(routes!(rgbd::plan_rgbd))
        .routes(routes!(stereo::disparity))
        .routes(routes!(analyze::analyze_contacts))
        .routes(routes!(operations::healthz))
        .routes(routes!(operations::readyz))
        .routes(routes!(operations::metrics_text))
        .with_state(state)
        .split_for_parts();
    super::openapi::finish(&mut api);
    (router, api)
}

/// The OpenAPI document (`graspd openapi`, `/openapi.json`).
pub fn openapi() -> utoipa::openapi::OpenApi {
    routes(Arc::new(AppState::document_only())).1
}

/// The whole application: routes, docs, the front door.
pub fn app(state: Arc<AppState>) -> Router {
    let (router, api) = routes(state.clone());
    let max_body_bytes = state.settings.max_body_bytes;
    router
        .merge(SwaggerUi::new("/docs").url("/openapi.json", api))
        .merge(console::routes())
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(
            ServiceBuilder::new()
                // Outermost, so that it sees every answer sent before its body was read: the front
                // door's 401 and 413, the handlers' refusals, the 404 and 405 fallbacks, panics.
                .layer(axum::middleware::from_fn(move |request, next| {
                    keep_alive(max_body_bytes, request, next)
                }))
                .layer(MapRequestLayer::new(drop_insane))
                .layer(SetRequestIdLayer::x_request_id(NewRequestId))
                .layer(PropagateRequestIdLayer::x_request_id())
                .layer(axum::middleware::from_fn_with_state(state, front_door))
                .layer(CatchPanicLayer::custom(panicked))
                .layer(DefaultBodyLimit::max(max_body_bytes)),
        )
}

fn panicked(cause: Box<dyn std::any::Any + Send + 'static>) -> Response {
    let detail = cause
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| cause.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".to_string());
    ApiError::internal(format!("panic: {detail}")).into_response()
}

async fn not_found(request: Request) -> ApiError {
    ApiError::new(
        "not_found",
        format!(
            "no endpoint {} (see /openapi.json or /docs)",
            request.uri().path()
        ),
    )
}

async fn method_not_allowed(method: Method, request: Request) -> ApiError {
    ApiError::new(
        "method_not_allowed",
        format!("{} does not take {method}", request.uri().path()),
    )
}
