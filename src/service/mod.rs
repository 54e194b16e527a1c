//! The HTTP planning service: the only module that knows HTTP, axum or utoipa. Below it the
//! pipeline takes bytes and parameters and returns data or typed input errors; plans run on
//! blocking threads, and the async executor only moves bytes. One file per job:
//!
//! [`serve`] binds, serves, and on a signal drains in-flight requests for at most
//! `shutdown_grace_ms`. [`router`] builds the routes and the OpenAPI document from the same
//! declarations, with [`openapi`](mod@openapi) adding what the declarations cannot say, and wraps them in the
//! layers every request passes: [`request_id`] (tower-http's request-id layers, with a client's
//! insane id dropped first), then [`front_door`] (API key, Content-Length limit, the request id in
//! every problem body, metrics, one log line). Outside them all, [`keep_alive`] reads off (bounded)
//! the unread body of an answer sent early, or marks that answer `Connection: close`.
//!
//! [`state`] holds what the handlers share ([`AppState`]) and what the front door and the handlers
//! hand each other in extensions. [`settings`] is every limit, layered from defaults, a TOML file,
//! the environment and flags. [`metrics`] is the process's Prometheus recorder; [`memory`] tunes
//! glibc's allocator for a long-running process.
//!
//! The endpoints: [`plan`] (`/v1/plan`), [`stereo`] (`/v1/plan/stereo`, `/v1/disparity`),
//! [`analyze`] (`/v1/analyze`), [`operations`] (`/healthz`, `/readyz`, `/metrics`). They read
//! bodies and parameters through [`form`], run their heavy part through [`work`] inside a slot of
//! [`admission`] (bounded running and queued plans, the rest shed with 503), and fail through
//! [`problem`], the one place that maps every error to its status and RFC 9457 body. `schema`
//! documents the wire types whose serde form is not their Rust shape. [`console`] serves the
//! browser page at `/` and `/console`, its files embedded, outside the OpenAPI document.

pub mod admission;
pub mod analyze;
mod console;
pub mod form;
mod front_door;
pub mod keep_alive;
pub mod memory;
mod metrics;
mod openapi;
mod operations;
pub mod plan;
pub mod problem;
pub mod rgbd;
mod request_id;
mod router;
mod schema;
mod serve;
pub mod settings;
mod state;
pub mod stereo;
pub mod work;

pub use self::metrics::METRICS_UPKEEP;
pub use operations::Health;
pub use router::{app, openapi};
pub use serve::{RunningServer, serve_until, shutdown_signal, spawn};
pub use state::{AppState, Cell, PlanReport};
