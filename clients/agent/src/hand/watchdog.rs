//! The hand watchdog, as a wrapper that is itself a hand: it pings the hand every heartbeat period;
//! a missed heartbeat, a grasp not acknowledged within the ack timeout, or a lost connection trips it.
//! Tripping opens the hand (best effort) and pauses: grasps are refused without reaching the hand
//! until `recover_after` consecutive heartbeats are answered again and an `open` is acknowledged.
//! Heartbeats keep going while paused (they are how recovery is seen); nothing else is sent.

use super::{Ack, Hand, HandError};
use crate::BoxFuture;
use crate::journal::Journal;
use crate::safety::CheckedGrasp;
use serde_json::json;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

#[derive(Clone, Copy, Debug)]
pub struct WatchdogConfig {
    pub heartbeat_interval: Duration,
    pub heartbeat_timeout: Duration,
    pub ack_timeout: Duration,
    pub recover_after: u32,
}

struct State<H> {
    inner: H,
    config: WatchdogConfig,
    paused: AtomicBool,
    reason: Mutex<Option<String>>,
    trips: AtomicU64,
    answered_in_a_row: AtomicU32,
    journal: Option<Arc<Journal>>,
}

pub struct Watchdog<H: Hand + 'static> {
    state: Arc<State<H>>,
    heartbeat: tokio::task::JoinHandle<()>,
}

impl<H: Hand + 'static> State<H> {
    fn note(&self, event: serde_json::Value) {
        if let Some(j) = &self.journal {
            j.note("watchdog", event);
        }
    }

    async fn trip(&self, reason: String) {
        if self.paused.swap(true, Ordering::AcqRel) {
            return;
        }
        self.trips.fetch_add(1, Ordering::Relaxed);
        self.answered_in_a_row.store(0, Ordering::Relaxed);
        if let Ok(mut r) = self.reason.lock() {
            *r = Some(reason.clone());
        }
        tracing::error!(%reason, "watchdog tripped: opening the hand and pausing");
        let open = tokio::time::timeout(self.config.ack_timeout, self.inner.open()).await;
        let opened = match &open {
            Ok(Ok(_)) => "acknowledged".to_string(),
            Ok(Err(e)) => format!("not acknowledged: {e}"),
            Err(_) => format!(
                "not acknowledged within {} ms",
                self.config.ack_timeout.as_millis()
            ),
        };
        self.note(json!({"action": "tripped", "reason": reason, "open": opened}));
    }

    async fn beat(&self) {
        let answer = tokio::time::timeout(self.config.heartbeat_timeout, self.inner.heartbeat()).await;
        match answer {
            Ok(Ok(_)) => {
                if !self.paused.load(Ordering::Acquire) {
                    return;
                }
                let n = self.answered_in_a_row.fetch_add(1, Ordering::AcqRel) + 1;
                if n < self.config.recover_after {
                    return;
                }
                // Back to a known state before taking grasps again.
                match tokio::time::timeout(self.config.ack_timeout, self.inner.open()).await {
                    Ok(Ok(_)) => {
                        self.paused.store(false, Ordering::Release);
                        if let Ok(mut r) = self.reason.lock() {
                            *r = None;
                        }
                        tracing::warn!(heartbeats = n, "watchdog: hand answers again; resuming");
                        self.note(json!({"action": "recovered", "heartbeats_answered": n}));
                    }
                    _ => self.answered_in_a_row.store(0, Ordering::Relaxed),
                }
            }
            Ok(Err(e)) => {
                self.answered_in_a_row.store(0, Ordering::Relaxed);
                self.trip(format!("heartbeat failed: {e}")).await;
            }
            Err(_) => {
                self.answered_in_a_row.store(0, Ordering::Relaxed);
                self.trip(format!(
                    "heartbeat not answered within {} ms",
                    self.config.heartbeat_timeout.as_millis()
                ))
                .await;
            }
        }
    }
}

impl<H: Hand + 'static> Watchdog<H> {
    /// Wrap `inner` and start the heartbeat (needs a tokio runtime).
    pub fn start(inner: H, config: WatchdogConfig, journal: Option<Arc<Journal>>) -> Self {
        let state = Arc::new(State {
            inner,
            config,
            paused: AtomicBool::new(false),
            reason: Mutex::new(None),
            trips: AtomicU64::new(0),
            answered_in_a_row: AtomicU32::new(0),
            journal,
        });
        let s = state.clone();
        let heartbeat = tokio::spawn(async move {
            let mut tick = tokio::time::interval(s.config.heartbeat_interval);
            tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                tick.tick().await;
                s.beat().await;
            }
        });
        Self { state, heartbeat }
    }

    /// How often it has tripped.
    pub fn trips(&self) -> u64 {
        self.state.trips.load(Ordering::Relaxed)
    }
}

impl<H: Hand + 'static> Drop for Watchdog<H> {
    fn drop(&mut self) {
        self.heartbeat.abort();
    }
}

impl<H: Hand + 'static> Hand for Watchdog<H> {
    fn grasp<'a>(&'a self, grasp: &'a CheckedGrasp) -> BoxFuture<'a, Result<Ack, HandError>> {
        Box::pin(async move {
            if let Some(reason) = self.paused() {
                return Err(HandError::Paused { reason });
            }
            let timeout = self.state.config.ack_timeout;
            match tokio::time::timeout(timeout, self.state.inner.grasp(grasp)).await {
                Ok(Ok(ack)) => Ok(ack),
                // The controller is alive and said no: nothing moved, nothing to trip.
                Ok(Err(e @ HandError::Refused { .. })) => Err(e),
                Ok(Err(e)) => {
                    self.state.trip(format!("grasp failed: {e}")).await;
                    Err(e)
                }
                Err(_) => {
                    let e = HandError::AckTimeout {
                        command: "grasp",
                        id: 0,
                        after_ms: timeout.as_millis() as u64,
                    };
                    self.state.trip(format!("grasp failed: {e}")).await;
                    Err(e)
                }
            }
        })
    }

    fn open(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        Box::pin(async move {
            let timeout = self.state.config.ack_timeout;
            tokio::time::timeout(timeout, self.state.inner.open())
                .await
                .unwrap_or(Err(HandError::AckTimeout {
                    command: "open",
                    id: 0,
                    after_ms: timeout.as_millis() as u64,
                }))
        })
    }

    fn heartbeat(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        self.state.inner.heartbeat()
    }

    fn paused(&self) -> Option<String> {
        if self.state.paused.load(Ordering::Acquire) {
            let reason = self.state.reason.lock().ok().and_then(|r| r.clone());
            Some(reason.unwrap_or_else(|| "watchdog".into()))
        } else {
            self.state.inner.paused()
        }
    }

    fn describe(&self) -> String {
        format!("{} (watchdog)", self.state.inner.describe())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::protocol::Command;
    use crate::hand::sim::SimHand;

    fn config() -> WatchdogConfig {
        WatchdogConfig {
            heartbeat_interval: Duration::from_millis(20),
            heartbeat_timeout: Duration::from_millis(40),
            ack_timeout: Duration::from_millis(60),
            recover_after: 3,
        }
    }

    async fn wait_until(mut f: impl FnMut() -> bool, limit: Duration) -> bool {
        let start = std::time::Instant::now();
        while start.elapsed() < limit {
            if f() {
                return true;
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        f()
    }

    #[tokio::test]
    async fn silent_hand_trips_the_watchdog_and_grasps_are_then_refused_without_reaching_it() {
        let hand = Arc::new(SimHand::new());
        let dog = Watchdog::start(hand.clone(), config(), None);
        dog.grasp(&crate::safety::testing::checked(1))
            .await
            .expect("first grasp acked");
        hand.set_silent(true);
        assert!(
            wait_until(|| dog.paused().is_some(), Duration::from_secs(2)).await,
            "tripped"
        );
        let grasps_before = hand
            .commands()
            .iter()
            .filter(|c| matches!(c, Command::Grasp(_)))
            .count();
        let err = dog
            .grasp(&crate::safety::testing::checked(2))
            .await
            .expect_err("paused");
        assert!(matches!(err, HandError::Paused { .. }), "{err}");
        let cmds = hand.commands();
        assert_eq!(
            cmds.iter().filter(|c| matches!(c, Command::Grasp(_))).count(),
            grasps_before
        );
        assert!(
            cmds.iter().any(|c| matches!(c, Command::Open)),
            "tripping sent open"
        );
        assert_eq!(dog.trips(), 1);

        hand.set_silent(false);
        assert!(
            wait_until(|| dog.paused().is_none(), Duration::from_secs(2)).await,
            "recovered"
        );
        dog.grasp(&crate::safety::testing::checked(3))
            .await
            .expect("grasps flow again");
    }

    #[tokio::test]
    async fn grasp_not_acknowledged_in_time_trips_and_opens() {
        let hand = Arc::new(SimHand::new());
        let mut slow = config();
        // A heartbeat too slow to notice first: the grasp's own timeout must trip it.
        slow.heartbeat_interval = Duration::from_secs(3600);
        let dog = Watchdog::start(hand.clone(), slow, None);
        tokio::time::sleep(Duration::from_millis(10)).await;
        hand.set_silent(true);
        let err = dog
            .grasp(&crate::safety::testing::checked(1))
            .await
            .expect_err("timeout");
        assert!(
            matches!(err, HandError::AckTimeout { command: "grasp", .. }),
            "{err}"
        );
        assert!(dog.paused().is_some());
        assert!(matches!(hand.commands().last(), Some(Command::Open)));
    }
}
