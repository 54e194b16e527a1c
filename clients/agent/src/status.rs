//! What the agent is doing, for operators: counters the loop updates, and a small HTTP endpoint
//! (`GET /healthz`) that reports them with the age of the last plan and whether the hand is paused.

use axum::Json;
use axum::Router;
use axum::extract::State;
use axum::routing::get;
use serde::Serialize;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

#[derive(Debug, Default)]
pub struct Status {
    pub frames_captured: AtomicU64,
    pub frame_errors: AtomicU64,
    /// Frames replaced by a newer one before they could be planned (latest frame wins).
    pub frames_skipped: AtomicU64,
    pub plans_ok: AtomicU64,
    pub plans_failed: AtomicU64,
    pub grasps_sent: AtomicU64,
    pub grasps_acked: AtomicU64,
    /// Plans whose every candidate was refused by a safety check.
    pub plans_refused: AtomicU64,
    pub hand_errors: AtomicU64,
    last_plan: Mutex<Option<Instant>>,
    paused: Mutex<Option<String>>,
}

#[derive(Debug, Serialize, PartialEq)]
pub struct Snapshot {
    pub status: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paused_reason: Option<String>,
    pub last_plan_age_ms: Option<u64>,
    pub frames_captured: u64,
    pub frame_errors: u64,
    pub frames_skipped: u64,
    pub plans_ok: u64,
    pub plans_failed: u64,
    pub plans_refused: u64,
    pub grasps_sent: u64,
    pub grasps_acked: u64,
    pub hand_errors: u64,
}

impl Status {
    pub fn bump(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }

    pub fn planned_now(&self) {
        if let Ok(mut t) = self.last_plan.lock() {
            *t = Some(Instant::now());
        }
    }

    pub fn set_paused(&self, reason: Option<String>) {
        if let Ok(mut p) = self.paused.lock() {
            *p = reason;
        }
    }

    pub fn snapshot(&self) -> Snapshot {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        let paused_reason = self.paused.lock().ok().and_then(|p| p.clone());
        Snapshot {
            status: if paused_reason.is_some() { "paused" } else { "ok" },
            paused_reason,
            last_plan_age_ms: self
                .last_plan
                .lock()
                .ok()
                .and_then(|t| t.map(|t| t.elapsed().as_millis() as u64)),
            frames_captured: get(&self.frames_captured),
            frame_errors: get(&self.frame_errors),
            frames_skipped: get(&self.frames_skipped),
            plans_ok: get(&self.plans_ok),
            plans_failed: get(&self.plans_failed),
            plans_refused: get(&self.plans_refused),
            grasps_sent: get(&self.grasps_sent),
            grasps_acked: get(&self.grasps_acked),
            hand_errors: get(&self.hand_errors),
        }
    }
}

async fn healthz(State(status): State<Arc<Status>>) -> Json<Snapshot> {
    Json(status.snapshot())
}

/// Serve `/healthz` on `listen` in the background; returns the bound address.
pub async fn serve(
    listen: SocketAddr,
    status: Arc<Status>,
) -> std::io::Result<(SocketAddr, tokio::task::JoinHandle<()>)> {
    let listener = tokio::net::TcpListener::bind(listen).await?;
    let addr = listener.local_addr()?;
    let app = Router::new().route("/healthz", get(healthz)).with_state(status);
    let task = tokio::spawn(async move {
        if let Err(e) = axum::serve(listener, app).await {
            tracing::error!(error = %e, "status endpoint stopped");
        }
    });
    Ok((addr, task))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn healthz_reports_counts_and_the_last_plan_age() {
        let status = Arc::new(Status::default());
        Status::bump(&status.plans_ok);
        status.planned_now();
        status.set_paused(Some("watchdog".into()));
        let (addr, task) = serve("127.0.0.1:0".parse().expect("addr"), status)
            .await
            .expect("serve");
        let body: serde_json::Value = reqwest::get(format!("http://{addr}/healthz"))
            .await
            .expect("get")
            .json()
            .await
            .expect("json");
        assert_eq!(body["status"], "paused");
        assert_eq!(body["plans_ok"], 1);
        assert!(
            body["last_plan_age_ms"].as_u64().is_some_and(|ms| ms < 5_000),
            "{body}"
        );
        task.abort();
    }
}
