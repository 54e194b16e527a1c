//! The in-process simulated hand: acknowledges every command at once and records it (dry runs of the
//! whole loop without a controller, and tests of the safety wrappers).

use super::protocol::{Command, GraspOrder};
use super::{Ack, Hand, HandError};
use crate::BoxFuture;
use crate::safety::CheckedGrasp;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

#[derive(Debug, Default)]
pub struct SimHand {
    commands: Mutex<Vec<Command>>,
    next_id: AtomicU64,
    /// While set, nothing is acknowledged (a silent hand, for watchdog tests).
    silent: AtomicBool,
}

impl SimHand {
    pub fn new() -> Self {
        Self::default()
    }

    /// The commands received so far, in order.
    pub fn commands(&self) -> Vec<Command> {
        self.commands.lock().map(|c| c.clone()).unwrap_or_default()
    }

    /// Stop (true) or resume (false) acknowledging.
    pub fn set_silent(&self, silent: bool) {
        self.silent.store(silent, Ordering::Release);
    }

    async fn record(&self, command: Command) -> Result<Ack, HandError> {
        let name = command.name();
        if let Ok(mut c) = self.commands.lock() {
            c.push(command);
        }
        let id = self.next_id.fetch_add(1, Ordering::Relaxed) + 1;
        if self.silent.load(Ordering::Acquire) {
            // A silent hand never answers; the caller's timeout decides.
            std::future::pending::<()>().await;
        }
        Ok(Ack {
            id,
            command: name,
            latency: Duration::ZERO,
        })
    }
}

impl Hand for SimHand {
    fn grasp<'a>(&'a self, grasp: &'a CheckedGrasp) -> BoxFuture<'a, Result<Ack, HandError>> {
        Box::pin(self.record(Command::Grasp(GraspOrder::from_checked(grasp, 0.0))))
    }
    fn open(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        Box::pin(self.record(Command::Open))
    }
    fn heartbeat(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        Box::pin(self.record(Command::Ping))
    }
    fn describe(&self) -> String {
        "simulated hand (in process)".into()
    }
}
