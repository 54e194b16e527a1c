//! Hand drivers: one small object-safe trait, a simulated hand beside the real links. Only a
//! [`CheckedGrasp`] can be commanded; opening and heartbeats need nothing.
//!
//! Drivers: [`sim::SimHand`] (in process, records commands), [`link::LineHand`] over TCP or (feature
//! `serial`) a serial port, speaking the line protocol of [`protocol`] over [`lines`]. [`controller`]
//! is the other end of that protocol, played by `graspd-agent sim-hand`. Guards wrap any driver and
//! are hands themselves: [`watchdog::Watchdog`] (heartbeats, ack timeouts) and
//! [`once::OncePerFrame`].

pub mod protocol;
pub mod lines;
pub mod link;
pub mod sim;
pub mod controller;
pub mod once;
pub mod watchdog;
#[cfg(feature = "serial")]
pub mod serial;

use crate::BoxFuture;
use crate::config::{HandConfig, HandDriverConfig};
use crate::safety::CheckedGrasp;
use std::sync::Arc;
use std::time::Duration;
use thiserror::Error;

/// An acknowledged command.
#[derive(Clone, Debug, PartialEq)]
pub struct Ack {
    pub id: u64,
    pub command: &'static str,
    pub latency: Duration,
}

#[derive(Clone, Debug, Error, PartialEq)]
pub enum HandError {
    #[error("hand {hand} unreachable: {detail}")]
    Disconnected { hand: String, detail: String },
    #[error("hand did not acknowledge {command} #{id} within {after_ms} ms")]
    AckTimeout {
        command: &'static str,
        id: u64,
        after_ms: u64,
    },
    #[error("hand refused {command} #{id}: {reason}")]
    Refused {
        command: &'static str,
        id: u64,
        reason: String,
    },
    #[error("hand paused by the watchdog: {reason}")]
    Paused { reason: String },
    #[error("frame {frame_seq} was already executed; a frame's plan runs at most once")]
    AlreadyExecuted { frame_seq: u64 },
    #[error("hand protocol: {detail}")]
    Protocol { detail: String },
}

impl HandError {
    /// A stable short name for the journal.
    pub fn code(&self) -> &'static str {
        match self {
            Self::Disconnected { .. } => "disconnected",
            Self::AckTimeout { .. } => "ack_timeout",
            Self::Refused { .. } => "refused",
            Self::Paused { .. } => "paused",
            Self::AlreadyExecuted { .. } => "already_executed",
            Self::Protocol { .. } => "protocol",
        }
    }
}

/// A hand: three-finger or parallel-jaw (the checked grasp is placed for the configured one).
pub trait Hand: Send + Sync {
    /// Move to the pre-grasp pose, approach, close on the contacts; the ack comes when done.
    fn grasp<'a>(&'a self, grasp: &'a CheckedGrasp) -> BoxFuture<'a, Result<Ack, HandError>>;
    /// Open the fingers (always allowed: it is the safe action).
    fn open(&self) -> BoxFuture<'_, Result<Ack, HandError>>;
    /// Liveness probe; the watchdog calls it periodically.
    fn heartbeat(&self) -> BoxFuture<'_, Result<Ack, HandError>>;
    /// Why the hand takes no grasps now (a wrapper's pause), if it does not.
    fn paused(&self) -> Option<String> {
        None
    }
    fn describe(&self) -> String;
}

impl<H: Hand + ?Sized> Hand for Arc<H> {
    fn grasp<'a>(&'a self, grasp: &'a CheckedGrasp) -> BoxFuture<'a, Result<Ack, HandError>> {
        (**self).grasp(grasp)
    }
    fn open(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        (**self).open()
    }
    fn heartbeat(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        (**self).heartbeat()
    }
    fn paused(&self) -> Option<String> {
        (**self).paused()
    }
    fn describe(&self) -> String {
        (**self).describe()
    }
}

impl<H: Hand + ?Sized> Hand for Box<H> {
    fn grasp<'a>(&'a self, grasp: &'a CheckedGrasp) -> BoxFuture<'a, Result<Ack, HandError>> {
        (**self).grasp(grasp)
    }
    fn open(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        (**self).open()
    }
    fn heartbeat(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        (**self).heartbeat()
    }
    fn paused(&self) -> Option<String> {
        (**self).paused()
    }
    fn describe(&self) -> String {
        (**self).describe()
    }
}

/// The configured driver, unwrapped (the caller adds the safety wrappers).
pub fn driver_from_config(config: &HandConfig) -> Result<Box<dyn Hand>, HandError> {
    let ack_timeout = Duration::from_millis(config.ack_timeout_ms);
    // The three-finger command's aperture (a parallel command carries its own openings).
    let aperture_m = config
        .gripper()
        .map_err(|e| HandError::Protocol {
            detail: e.to_string(),
        })?
        .aperture_m();
    match &config.driver {
        HandDriverConfig::Sim {} => Ok(Box::new(sim::SimHand::new())),
        HandDriverConfig::Tcp { address } => Ok(Box::new(link::LineHand::tcp(
            address.clone(),
            ack_timeout,
            aperture_m,
        ))),
        #[cfg(feature = "serial")]
        HandDriverConfig::Serial { path, baud } => Ok(Box::new(link::LineHand::serial(
            path.clone(),
            *baud,
            ack_timeout,
            aperture_m,
        ))),
        #[cfg(not(feature = "serial"))]
        HandDriverConfig::Serial { .. } => Err(HandError::Disconnected {
            hand: "serial".into(),
            detail: "the serial driver is not compiled in (build with --features serial)".into(),
        }),
    }
}
