//! Serving: bind and serve the application, stop on a signal or a call, and drain in-flight
//! requests for at most `shutdown_grace_ms` (readiness fails from the first moment of the drain).
//!
//! With `shutdown_delay_ms`, the server first goes on serving for that long with readiness
//! failing, and only then stops accepting. Behind a load balancer a request can reach a replica
//! the moment it closes: hyper closes a connection whose request it has not read yet as idle,
//! and the unread bytes turn the close into a reset that the balancer cannot tell from a lost
//! answer. After the delay its health checks have taken the replica out, so nothing arrives.

use super::metrics;
use super::router::app;
use super::settings::Settings;
use super::state::AppState;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;
use tokio::net::TcpListener;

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
    let delay = Duration::from_millis(settings.shutdown_delay_ms);
    let state = Arc::new(AppState::new(settings));
    let upkeep = state
        .metrics()
        .cloned()
        .map(|handle| tokio::spawn(metrics::upkeep(handle)));
    let draining = Arc::new(tokio::sync::Notify::new());
    let on_signal = {
        let state = state.clone();
        let draining = draining.clone();
        async move {
            shutdown.await;
            state.draining.store(true, Ordering::Release);
            if !delay.is_zero() {
                tracing::info!(
                    delay_ms = delay.as_millis() as u64,
                    "shutting down: readiness fails, still serving until the delay ends"
                );
                tokio::time::sleep(delay).await;
            }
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
