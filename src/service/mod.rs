//! The HTTP planning service: routes, the OpenAPI document built from the same declarations, and the
//! front door every request passes (request id, API key, body limit, metrics, one log line).
//!
//! This is the only module that knows HTTP, axum or utoipa. Below it the pipeline takes bytes and
//! parameters and returns data or typed input errors; [`problem`] maps those to RFC 9457 bodies.
//! Plans run on blocking threads, admitted by [`admission`]; the async executor only moves bytes.

pub mod admission;
pub mod analyze;
pub mod form;
pub mod memory;
pub mod plan;
pub mod problem;
mod schema;
pub mod settings;
pub mod stereo;
pub mod work;

use crate::database::Timings;
use crate::decode::DecodeLimits;
use crate::params::PlanParams;
use admission::Admission;
use axum::Router;
use axum::extract::{DefaultBodyLimit, MatchedPath, Request, State};
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};
use problem::{ApiError, Problem};
use serde::Serialize;
use settings::Settings;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};
use tokio::net::TcpListener;
use tracing::Instrument;
use utoipa::OpenApi;
use utoipa::ToSchema;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::SwaggerUi;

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
            metrics: Some(metrics_handle().clone()),
        }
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

/// The request id of this request (from `X-Request-Id`, or made here).
#[derive(Clone, Debug)]
pub struct RequestId(pub String);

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

#[derive(OpenApi)]
#[openapi(
    info(
        title = "graspd",
        description = "Grasp planning for three-finger hands from images of planar objects: the object's \
                       contour, its grasping regions and every force-closure triplet of contacts. Errors \
                       are RFC 9457 problem+json with a stable `code`.",
        license(name = "MIT OR Apache-2.0")
    ),
    tags(
        (name = "planning", description = "Grasp planning and force-closure analysis"),
        (name = "operations", description = "Health, readiness, metrics")
    ),
    components(schemas(Problem))
)]
struct ApiDoc;

/// The routes and the OpenAPI document, from the same declarations.
fn routes(state: Arc<AppState>) -> (Router, utoipa::openapi::OpenApi) {
    let (router, mut api) = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(plan::plan))
        .routes(routes!(stereo::plan_stereo))
        .routes(routes!(stereo::disparity))
        .routes(routes!(analyze::analyze_contacts))
        .routes(routes!(healthz))
        .routes(routes!(readyz))
        .routes(routes!(metrics_text))
        .with_state(state)
        .split_for_parts();
    finish_openapi(&mut api);
    (router, api)
}

/// What the route declarations cannot say: the parameter table as query parameters, the bearer
/// scheme, the version.
fn finish_openapi(api: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
    api.info.version = env!("CARGO_PKG_VERSION").to_string();
    if let Some(op) = api
        .paths
        .paths
        .get_mut("/v1/plan")
        .and_then(|item| item.post.as_mut())
    {
        op.parameters
            .get_or_insert_with(Vec::new)
            .extend(plan::query_parameters().into_iter().map(Into::into));
    }
    // The stereo endpoints take the same names in the query string as in their `params` part.
    type Table = &'static [crate::params::Spec];
    let stereo_tables: [(&str, &[Table]); 2] = [
        (
            "/v1/plan/stereo",
            &[crate::params::PARAMETERS, crate::stereo::STEREO_PARAMETERS],
        ),
        ("/v1/disparity", &[crate::stereo::STEREO_PARAMETERS]),
    ];
    for (path, tables) in stereo_tables {
        if let Some(op) = api.paths.paths.get_mut(path).and_then(|item| item.post.as_mut()) {
            let parameters = op.parameters.get_or_insert_with(Vec::new);
            for table in tables {
                parameters.extend(plan::table_parameters(table).into_iter().map(Into::into));
            }
        }
    }
    for (path, formats, description) in [
        (
            "/v1/plan/stereo",
            plan::FORMATS,
            "`json` (default) or `png` (the overlay of the left image); without it, `Accept: image/png` asks for the overlay",
        ),
        (
            "/v1/disparity",
            stereo::DISPARITY_FORMATS,
            "`png16` (default) or `color`",
        ),
    ] {
        if let Some(op) = api.paths.paths.get_mut(path).and_then(|item| item.post.as_mut()) {
            op.parameters
                .get_or_insert_with(Vec::new)
                .push(plan::format_parameter(formats, description).into());
        }
    }
    let components = api.components.get_or_insert_with(Default::default);
    components.add_security_scheme(
        "cell_key",
        SecurityScheme::Http(
            HttpBuilder::new()
                .scheme(HttpAuthScheme::Bearer)
                .description(Some(
                    "The cell's API key. Required only when the server is configured with api_keys.",
                ))
                .build(),
        ),
    );
    for (path, item) in api.paths.paths.iter_mut() {
        if path.starts_with("/v1/")
            && let Some(op) = item.post.as_mut()
        {
            op.security = Some(vec![
                SecurityRequirement::new("cell_key", Vec::<String>::new()),
                SecurityRequirement::default(),
            ]);
        }
    }
}

/// The OpenAPI document (`graspd openapi`, `/openapi.json`).
pub fn openapi() -> utoipa::openapi::OpenApi {
    routes(Arc::new(AppState {
        settings: Settings::default(),
        admission: Admission::new(1, 0, Duration::ZERO, 1),
        draining: AtomicBool::new(false),
        metrics: None,
    }))
    .1
}

/// The whole application: routes, docs, the front door.
pub fn app(state: Arc<AppState>) -> Router {
    let (router, api) = routes(state.clone());
    router
        .merge(SwaggerUi::new("/docs").url("/openapi.json", api))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(state.settings.max_body_bytes))
        .layer(tower_http::catch_panic::CatchPanicLayer::custom(panicked))
        .layer(axum::middleware::from_fn_with_state(state, front_door))
}

/// A running server (tests and `serve`): its address, and a way to stop it gracefully.
pub struct RunningServer {
    pub addr: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
}

impl RunningServer {
    /// Stop accepting, drain in-flight requests (up to `shutdown_grace_ms`), and wait.
    pub async fn shutdown(mut self) -> std::io::Result<()> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        self.task.await.map_err(std::io::Error::other)?
    }
}

/// Bind `settings.bind` and serve in the background on the current runtime.
pub async fn spawn(settings: Settings) -> std::io::Result<RunningServer> {
    let listener = TcpListener::bind(settings.bind).await?;
    let addr = listener.local_addr()?;
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(serve_until(listener, settings, async {
        let _ = stopped.await;
    }));
    Ok(RunningServer {
        addr,
        stop: Some(stop),
        task,
    })
}

/// Serve on `listener` until `shutdown` completes, then drain for at most `shutdown_grace_ms`.
pub async fn serve_until(
    listener: TcpListener,
    settings: Settings,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let grace = Duration::from_millis(settings.shutdown_grace_ms);
    let state = Arc::new(AppState::new(settings));
    let upkeep = state
        .metrics
        .clone()
        .map(|handle| tokio::spawn(metrics_upkeep(handle)));
    let draining = Arc::new(tokio::sync::Notify::new());
    let on_signal = {
        let state = state.clone();
        let draining = draining.clone();
        async move {
            shutdown.await;
            state.draining.store(true, Ordering::Release);
            tracing::info!(
                running = state.admission.running(),
                queued = state.admission.queued(),
                "shutting down: no new connections, draining in-flight requests"
            );
            draining.notify_one();
        }
    };
    let server = axum::serve(listener, app(state)).with_graceful_shutdown(on_signal);
    let deadline = async move {
        draining.notified().await;
        tokio::time::sleep(grace).await;
    };
    let result = tokio::select! {
        result = server.into_future() => {
            tracing::info!("stopped: every in-flight request was answered");
            result
        }
        () = deadline => {
            tracing::warn!(grace_ms = grace.as_millis() as u64, "shutdown grace expired with requests still in flight");
            Ok(())
        }
    };
    if let Some(task) = upkeep {
        task.abort();
    }
    result
}

/// How often histogram samples are folded into their buckets when nobody scrapes `/metrics`.
pub const METRICS_UPKEEP: Duration = Duration::from_secs(5);

/// The Prometheus exporter keeps every histogram sample (24 bytes, eight per plan) until it is
/// drained, which only a scrape of `/metrics` or this upkeep does: without it a server that nobody
/// scrapes grows by about 200 bytes per plan for as long as it runs (found by the soak, issue 7).
async fn metrics_upkeep(handle: PrometheusHandle) {
    let mut tick = tokio::time::interval(METRICS_UPKEEP);
    loop {
        tick.tick().await;
        handle.run_upkeep();
    }
}

/// SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let interrupt = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = interrupt => {},
        () = terminate => {},
    }
}

/// The one metrics recorder of the process (the `metrics` facade is global).
fn metrics_handle() -> &'static PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE.get_or_init(|| {
        let seconds = [
            0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
        ];
        let recorder = PrometheusBuilder::new()
            .set_buckets_for_metric(Matcher::Suffix("_seconds".into()), &seconds)
            .map(|b| b.build_recorder());
        match recorder {
            Ok(recorder) => {
                let handle = recorder.handle();
                // Fails only if another recorder is installed, and then ours just stays empty.
                let _ = metrics::set_global_recorder(recorder);
                describe_metrics();
                handle
            }
            // Unreachable with a non-empty bucket list; an empty handle keeps /metrics answering.
            Err(_) => PrometheusBuilder::new().build_recorder().handle(),
        }
    })
}

fn describe_metrics() {
    metrics::describe_counter!(
        "graspd_http_requests_total",
        "HTTP requests by route, method, status and cell"
    );
    metrics::describe_histogram!(
        "graspd_http_request_duration_seconds",
        metrics::Unit::Seconds,
        "Time from request to response, by route"
    );
    metrics::describe_histogram!(
        "graspd_plan_duration_seconds",
        metrics::Unit::Seconds,
        "Whole plans (decode to database), by cell"
    );
    metrics::describe_histogram!(
        "graspd_plan_stage_duration_seconds",
        metrics::Unit::Seconds,
        "Pipeline stages of each plan, by stage"
    );
    metrics::describe_counter!(
        "graspd_triplets_evaluated_total",
        "Triplets of grasping regions searched"
    );
    metrics::describe_counter!("graspd_grasps_valid_total", "Force-closure grasps found");
    metrics::describe_counter!(
        "graspd_plans_cancelled_total",
        "Plans stopped early, by reason: timeout (request_timeout_ms) or client_gone"
    );
    metrics::describe_gauge!("graspd_plans_in_flight", "Plans running now");
    metrics::describe_gauge!("graspd_plans_queued", "Plans waiting for a slot now");
    metrics::describe_gauge!("graspd_plan_slots", "Plans that may run at once");
}

/// Request ids: the client's when it is sane, else 32 hex digits.
fn request_id(request: &Request) -> String {
    let given = request
        .headers()
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .filter(|v| {
            !v.is_empty()
                && v.len() <= 128
                && v.bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b"-_.:".contains(&b))
        });
    match given {
        Some(id) => id.to_string(),
        None => new_request_id(),
    }
}

fn new_request_id() -> String {
    use std::hash::{BuildHasher, RandomState};
    static STATE: OnceLock<RandomState> = OnceLock::new();
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    // RandomState is seeded from the OS per process: ids differ across replicas and restarts.
    let state = STATE.get_or_init(RandomState::new);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!(
        "{:016x}{:016x}",
        state.hash_one((n, 0u8)),
        state.hash_one((n, 1u8))
    )
}

/// Equal without an early exit, so timing does not tell how much of a key was right.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    let mut diff = a.len() ^ b.len();
    for i in 0..a.len().max(b.len()) {
        diff |= usize::from(a.get(i).copied().unwrap_or(0) ^ b.get(i).copied().unwrap_or(0));
    }
    std::hint::black_box(diff) == 0
}

/// The cell of a request to `/v1/...`: every key is compared, whichever matches.
fn authenticate(state: &AppState, request: &Request) -> Result<String, ApiError> {
    if state.settings.api_keys.is_empty() {
        return Ok("anonymous".to_string());
    }
    let unauthorized = |detail: &str| {
        let mut e = ApiError::new("unauthorized", detail);
        e.www_authenticate = true;
        e
    };
    let Some(value) = request.headers().get(header::AUTHORIZATION) else {
        return Err(unauthorized(
            "this server requires `Authorization: Bearer <cell key>`",
        ));
    };
    let token = value
        .to_str()
        .ok()
        .and_then(|v| v.strip_prefix("Bearer ").or_else(|| v.strip_prefix("bearer ")))
        .map(str::trim)
        .ok_or_else(|| unauthorized("the Authorization header is not `Bearer <cell key>`"))?;
    let mut cell = None;
    for key in &state.settings.api_keys {
        if constant_time_eq(token.as_bytes(), key.key.as_bytes()) {
            cell = Some(key.cell.clone());
        }
    }
    cell.ok_or_else(|| unauthorized("the bearer key is not one of this server's cell keys"))
}

/// Every request: id, auth for `/v1/`, the body limit from Content-Length, then metrics and one log
/// line with the stage timings.
async fn front_door(State(state): State<Arc<AppState>>, mut request: Request, next: Next) -> Response {
    let started = Instant::now();
    let id = request_id(&request);
    let method = request.method().clone();
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", |p| p.as_str())
        .to_string();
    let content_length = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    let needs_key = request.uri().path().starts_with("/v1/");
    let span = tracing::info_span!("request", request_id = %id);
    let (cell, mut response) = match needs_key.then(|| authenticate(&state, &request)).transpose() {
        Err(e) => ("unauthenticated".to_string(), e.into_response()),
        Ok(cell) => {
            let cell = cell.unwrap_or_else(|| "-".to_string());
            let limit = state.settings.max_body_bytes as u64;
            if content_length.is_some_and(|n| n > limit) {
                let e = ApiError::new(
                    "body_too_large",
                    format!(
                        "the body is {} bytes, over max_body_bytes = {limit}",
                        content_length.unwrap_or(0)
                    ),
                );
                (cell, e.into_response())
            } else {
                request.extensions_mut().insert(RequestId(id.clone()));
                request.extensions_mut().insert(Cell(cell.clone()));
                (cell, next.run(request).instrument(span.clone()).await)
            }
        }
    };

    let error = response.extensions().get::<ApiError>().cloned();
    if let Some(e) = &error {
        // Re-render the problem with its request id; the status and headers stay.
        let body = serde_json::to_vec(&e.problem(Some(id.clone()))).unwrap_or_default();
        *response.body_mut() = axum::body::Body::from(body);
        response.headers_mut().remove(header::CONTENT_LENGTH);
    }
    if let Ok(value) = HeaderValue::from_str(&id) {
        response.headers_mut().insert("x-request-id", value);
    }
    let status = response.status();
    let elapsed = started.elapsed().as_secs_f64();
    let bytes_out = axum::body::HttpBody::size_hint(response.body())
        .exact()
        .unwrap_or(0);
    let report = response.extensions().get::<PlanReport>().copied();
    let labels = [
        ("route", route.clone()),
        ("method", method.to_string()),
        ("status", status.as_u16().to_string()),
        ("cell", cell.clone()),
    ];
    metrics::counter!("graspd_http_requests_total", &labels).increment(1);
    metrics::histogram!("graspd_http_request_duration_seconds", "route" => route.clone()).record(elapsed);
    let code = error.as_ref().map_or("-", |e| e.code);
    let bytes_in = report.map_or(content_length.unwrap_or(0), |r| r.bytes_in as u64);
    let _enter = span.enter();
    match report {
        Some(r) => {
            metrics::histogram!("graspd_plan_duration_seconds", "cell" => cell.clone())
                .record(r.timings.total / 1e3);
            for (stage, ms) in plan::stage_timings(&r.timings) {
                if stage != "total" {
                    metrics::histogram!("graspd_plan_stage_duration_seconds", "stage" => stage)
                        .record(ms / 1e3);
                }
            }
            metrics::counter!("graspd_triplets_evaluated_total").increment(r.triplets as u64);
            metrics::counter!("graspd_grasps_valid_total").increment(r.valid as u64);
            let t = r.timings;
            tracing::info!(
                method = %method, route, status = status.as_u16(), cell, bytes_in, bytes_out,
                total_ms = elapsed * 1e3, decode_ms = t.decode, mask_ms = t.mask, contour_ms = t.contour,
                polygon_ms = t.polygon, regions_ms = t.regions, planning_ms = t.planning,
                triplets = r.triplets, valid = r.valid,
                "request"
            );
        }
        None => {
            tracing::info!(
                method = %method, route, status = status.as_u16(), cell, bytes_in, bytes_out,
                total_ms = elapsed * 1e3, code,
                "request"
            );
        }
    }
    response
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

/// Liveness and readiness answers.
#[derive(Serialize, ToSchema)]
pub struct Health {
    /// `ok` (liveness) or `ready` (readiness).
    pub status: &'static str,
    pub version: &'static str,
    /// Plans running now.
    pub plans_running: usize,
    /// Plans waiting for a slot now.
    pub plans_queued: usize,
    /// Plans that may run at once.
    pub plan_slots: usize,
}

fn health(state: &AppState, status: &'static str) -> axum::Json<Health> {
    axum::Json(Health {
        status,
        version: env!("CARGO_PKG_VERSION"),
        plans_running: state.admission.running(),
        plans_queued: state.admission.queued(),
        plan_slots: state.admission.capacity(),
    })
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = Health)))]
async fn healthz(State(state): State<Arc<AppState>>) -> axum::Json<Health> {
    health(&state, "ok")
}

/// Readiness: 200 while the server takes plans, 503 once it is shutting down.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, description = "Taking plans", body = Health),
        (status = 503, description = "Shutting down (`shutting_down`)", body = Problem, content_type = "application/problem+json")
    ))]
async fn readyz(State(state): State<Arc<AppState>>) -> Result<axum::Json<Health>, ApiError> {
    if state.draining.load(Ordering::Acquire) {
        return Err(ApiError::new(
            "shutting_down",
            "the server is draining its in-flight requests",
        ));
    }
    Ok(health(&state, "ready"))
}

/// Prometheus metrics (text exposition format).
#[utoipa::path(get, path = "/metrics", tag = "operations",
    responses((status = 200, description = "Prometheus text format", body = String, content_type = "text/plain")))]
async fn metrics_text(State(state): State<Arc<AppState>>) -> Response {
    metrics::gauge!("graspd_plans_in_flight").set(state.admission.running() as f64);
    metrics::gauge!("graspd_plans_queued").set(state.admission.queued() as f64);
    metrics::gauge!("graspd_plan_slots").set(state.admission.capacity() as f64);
    let text = state.metrics.as_ref().map(|h| h.render()).unwrap_or_default();
    (
        StatusCode::OK,
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4"),
        )],
        text,
    )
        .into_response()
}
