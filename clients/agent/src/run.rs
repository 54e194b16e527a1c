//! The control loop: capture -> plan the newest frame -> select and check -> grasp -> repeat, with
//! cancellation that always ends in an open hand and a closed journal.
//!
//! Latest frame wins: the capture task publishes into a one-slot `watch` channel, so frames that
//! arrive while a plan is in flight replace each other and the planner only ever takes the newest.
//! Planning failures back off (see [`crate::planner::Backoff`]) and the next attempt takes whatever
//! frame is newest then, so a service that was down is planned against fresh frames, not a backlog.

use crate::camera::{self, Frame, FrameSource};
use crate::config::{AgentConfig, ConfigError};
use crate::hand::once::OncePerFrame;
use crate::hand::protocol::GraspOrder;
use crate::hand::watchdog::{Watchdog, WatchdogConfig};
use crate::hand::{self, Hand, HandError};
use crate::journal::{Journal, unix_ms};
use crate::planner::{Backoff, GraspdClient, PlanError};
use crate::safety::{self, SafetyLimits};
use crate::status::{Snapshot, Status};
use serde_json::json;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use thiserror::Error;
use tokio::sync::{oneshot, watch};

#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("journal {path}: {detail}")]
    Journal { path: String, detail: String },
    #[error(transparent)]
    Frames(#[from] camera::FrameError),
    #[error(transparent)]
    Planner(#[from] PlanError),
    #[error(transparent)]
    Hand(#[from] HandError),
    #[error("status endpoint {addr}: {detail}")]
    Status { addr: SocketAddr, detail: String },
    #[error("the control loop stopped abnormally: {0}")]
    Aborted(String),
}

/// Everything the loop needs, already built (tests assemble their own).
pub struct Parts {
    pub source: Box<dyn FrameSource>,
    pub client: GraspdClient,
    /// The full driver stack, safety wrappers included.
    pub hand: Arc<dyn Hand>,
    pub limits: SafetyLimits,
    pub journal: Arc<Journal>,
    pub status: Arc<Status>,
    pub backoff: Backoff,
    /// Longest wait for the final `open` at shutdown.
    pub open_timeout: Duration,
}

/// How the loop ended.
#[derive(Debug)]
pub struct StopSummary {
    pub counts: Snapshot,
    /// Whether the hand acknowledged the final `open`.
    pub hand_opened: bool,
}

/// Build every part from a config (journal, source, client, the hand with its watchdog).
pub fn parts_from_config(config: &AgentConfig) -> Result<Parts, RunError> {
    let journal = Arc::new(
        Journal::open(&config.journal.path).map_err(|e| RunError::Journal {
            path: config.journal.path.display().to_string(),
            detail: e.to_string(),
        })?,
    );
    let source = camera::from_config(&config.camera)?;
    let client = GraspdClient::new(
        &config.service,
        config.calibration.as_ref(),
        &config.scene,
        &config.hand_eye.base_from_camera.isometry()?,
        &config.hand.gripper()?,
        config.api_key()?,
    )?;
    let driver = hand::driver_from_config(&config.hand)?;
    let h = &config.hand;
    let watchdog = Watchdog::start(
        driver,
        WatchdogConfig {
            heartbeat_interval: Duration::from_millis(h.heartbeat_interval_ms),
            heartbeat_timeout: Duration::from_millis(h.heartbeat_timeout_ms),
            ack_timeout: Duration::from_millis(h.ack_timeout_ms),
            recover_after: h.recover_after_heartbeats,
        },
        Some(journal.clone()),
    );
    Ok(Parts {
        source,
        client,
        hand: Arc::new(OncePerFrame::new(watchdog)),
        limits: SafetyLimits::from_config(config)?,
        journal,
        status: Arc::new(Status::default()),
        backoff: Backoff::new(
            Duration::from_millis(config.service.initial_backoff_ms),
            Duration::from_millis(config.service.max_backoff_ms),
        ),
        open_timeout: Duration::from_millis(h.ack_timeout_ms),
    })
}

/// A loop running in the background.
pub struct RunningAgent {
    pub status: Arc<Status>,
    /// Where `/healthz` is served, if configured.
    pub status_addr: Option<SocketAddr>,
    stop: Option<oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<StopSummary>,
    status_task: Option<tokio::task::JoinHandle<()>>,
}

impl RunningAgent {
    /// Stop the loop: the hand is opened and the journal closed before this returns.
    pub async fn stop(mut self) -> Result<StopSummary, RunError> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        let summary = (&mut self.task)
            .await
            .map_err(|e| RunError::Aborted(e.to_string()));
        if let Some(t) = self.status_task.take() {
            t.abort();
        }
        summary
    }
}

/// Start the configured agent on the current runtime.
pub async fn start(config: &AgentConfig) -> Result<RunningAgent, RunError> {
    let parts = parts_from_config(config)?;
    spawn(parts, config.status.listen).await
}

/// Start a loop from assembled parts, with the status endpoint on `status_listen` if given.
pub async fn spawn(parts: Parts, status_listen: Option<SocketAddr>) -> Result<RunningAgent, RunError> {
    let status = parts.status.clone();
    let (status_addr, status_task) = match status_listen {
        Some(addr) => {
            let (bound, task) =
                crate::status::serve(addr, status.clone())
                    .await
                    .map_err(|e| RunError::Status {
                        addr,
                        detail: e.to_string(),
                    })?;
            tracing::info!(addr = %bound, "status endpoint listening");
            (Some(bound), Some(task))
        }
        None => (None, None),
    };
    let (stop, stopped) = oneshot::channel::<()>();
    let task = tokio::spawn(run_until(parts, async move {
        let _ = stopped.await;
    }));
    Ok(RunningAgent {
        status,
        status_addr,
        stop: Some(stop),
        task,
        status_task,
    })
}

fn spawn_capture(
    mut source: Box<dyn FrameSource>,
    frames: watch::Sender<Option<Frame>>,
    status: Arc<Status>,
) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        let mut failures_in_a_row = 0u32;
        loop {
            match source.next_frame().await {
                Ok(frame) => {
                    failures_in_a_row = 0;
                    Status::bump(&status.frames_captured);
                    frames.send_replace(Some(frame));
                }
                Err(e) => {
                    Status::bump(&status.frame_errors);
                    failures_in_a_row = failures_in_a_row.saturating_add(1);
                    tracing::warn!(error = %e, failures_in_a_row, "frame capture failed");
                    // A camera that fails at once must not spin the core.
                    let pause_ms = 50u64.saturating_mul(u64::from(failures_in_a_row.min(20)));
                    tokio::time::sleep(Duration::from_millis(pause_ms)).await;
                }
            }
        }
    })
}

/// Run until `shutdown` completes; then open the hand and write the last journal line.
pub async fn run_until(parts: Parts, shutdown: impl Future<Output = ()> + Send) -> StopSummary {
    let Parts {
        source,
        client,
        hand,
        limits,
        journal,
        status,
        mut backoff,
        open_timeout,
    } = parts;
    journal.note(
        "start",
        json!({"source": source.describe(), "hand": hand.describe(), "pid": std::process::id()}),
    );
    let (frames_tx, mut frames) = watch::channel::<Option<Frame>>(None);
    let capture = spawn_capture(source, frames_tx, status.clone());
    tokio::pin!(shutdown);
    let mut last_planned_seq: Option<u64> = None;
    let mut was_paused = false;

    loop {
        // Take the newest frame (waiting for one that has not been taken yet).
        let frame = tokio::select! {
            () = &mut shutdown => break,
            changed = frames.changed() => {
                if changed.is_err() {
                    break;
                }
                match frames.borrow_and_update().clone() {
                    Some(f) => f,
                    None => continue,
                }
            }
        };
        if let Some(reason) = hand.paused() {
            if !was_paused {
                tracing::warn!(%reason, "hand paused: not planning until it recovers");
                was_paused = true;
            }
            status.set_paused(Some(reason));
            continue;
        }
        if was_paused {
            tracing::info!("hand ready again: planning resumes");
            was_paused = false;
            status.set_paused(None);
        }
        if let Some(prev) = last_planned_seq {
            status.frames_skipped.fetch_add(
                frame.seq.saturating_sub(prev + 1),
                std::sync::atomic::Ordering::Relaxed,
            );
        }
        last_planned_seq = Some(frame.seq);
        let age_at_send_ms = frame.captured_mono.elapsed().as_secs_f64() * 1e3;
        journal.note(
            "plan_request",
            json!({"frame": frame.seq, "origin": frame.origin, "captured_unix_ms": unix_ms(frame.captured_at),
                   "frame_age_ms": age_at_send_ms}),
        );
        let planned = tokio::select! {
            () = &mut shutdown => break,
            p = client.plan(&frame) => p,
        };
        let plan = match planned {
            Ok(plan) => plan,
            Err(e) => {
                Status::bump(&status.plans_failed);
                let delay = backoff.next_delay(e.retry_after());
                tracing::warn!(frame = frame.seq, error = %e, retry_in_ms = delay.as_millis() as u64,
                               "planning failed");
                journal.note(
                    "plan_failed",
                    json!({"frame": frame.seq, "code": e.code(), "retryable": e.is_retryable(),
                           "detail": e.to_string(), "retry_in_ms": delay.as_millis() as u64}),
                );
                tokio::select! {
                    () = &mut shutdown => break,
                    () = tokio::time::sleep(delay) => continue,
                }
            }
        };
        backoff.reset();
        Status::bump(&status.plans_ok);
        status.planned_now();

        let selection = safety::select(&plan, frame.captured_mono, &limits, Instant::now());
        let chosen_id = selection.chosen.as_ref().map(|g| g.grasp_id());
        journal.note(
            "decision",
            json!({"frame": frame.seq, "plan_id": plan.plan_id, "latency_ms": plan.latency.as_secs_f64() * 1e3,
                   "requests": plan.requests, "choice": plan.choice,
                   "objects": plan.database.objects.iter().map(|o| o.id).collect::<Vec<_>>(),
                   "best": plan.database.best.len(), "chosen": chosen_id,
                   "chosen_object": selection.chosen.as_ref().map(|g| g.object_id()),
                   "candidates": selection.reports}),
        );
        let Some(grasp) = selection.chosen else {
            if !plan.database.best.is_empty() {
                Status::bump(&status.plans_refused);
            }
            tracing::info!(frame = frame.seq, plan_id = %plan.plan_id, candidates = selection.reports.len(),
                           "no grasp passed every check");
            continue;
        };
        // Write-ahead: the command is in the journal before the hand can act on it.
        journal.note(
            "command",
            json!({"frame": frame.seq, "plan_id": plan.plan_id, "object": grasp.object_id(),
                   "grasp_id": grasp.grasp_id(), "grasp": GraspOrder::from_checked(&grasp, limits.gripper.aperture_m())}),
        );
        Status::bump(&status.grasps_sent);
        tracing::info!(frame = frame.seq, plan_id = %plan.plan_id, object = grasp.object_id(),
                       grasp = grasp.grasp_id(), "sending grasp");
        let result = tokio::select! {
            () = &mut shutdown => {
                journal.note("hand_error", json!({"frame": frame.seq, "grasp_id": grasp.grasp_id(),
                                                  "code": "interrupted", "detail": "shutdown during the grasp"}));
                break;
            }
            r = hand.grasp(&grasp) => r,
        };
        match result {
            Ok(ack) => {
                Status::bump(&status.grasps_acked);
                journal.note(
                    "ack",
                    json!({"frame": frame.seq, "grasp_id": grasp.grasp_id(), "ack_id": ack.id,
                           "latency_ms": ack.latency.as_secs_f64() * 1e3}),
                );
            }
            Err(e) => {
                Status::bump(&status.hand_errors);
                tracing::error!(frame = frame.seq, error = %e, "grasp not executed");
                journal.note(
                    "hand_error",
                    json!({"frame": frame.seq, "grasp_id": grasp.grasp_id(), "code": e.code(), "detail": e.to_string()}),
                );
            }
        }
    }

    capture.abort();
    let opened = tokio::time::timeout(open_timeout, hand.open()).await;
    let (hand_opened, open_detail) = match opened {
        Ok(Ok(_)) => (true, "acknowledged".to_string()),
        Ok(Err(e)) => (false, e.to_string()),
        Err(_) => (
            false,
            format!("not acknowledged within {} ms", open_timeout.as_millis()),
        ),
    };
    if !hand_opened {
        tracing::error!(detail = %open_detail, "the hand did not confirm it opened");
    }
    let counts = status.snapshot();
    journal.note(
        "stop",
        json!({"hand_opened": hand_opened, "open": open_detail, "counts": counts}),
    );
    tracing::info!(hand_opened, "agent stopped");
    StopSummary { counts, hand_opened }
}
