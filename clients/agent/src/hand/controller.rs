//! The simulated hand controller (`graspd-agent sim-hand`): the controller end of the line protocol,
//! for tests and demos. It records every command it receives (dropped ones too), acknowledges
//! `grasp` after a simulated motion time, and can be told to refuse grasps or drop commands. It
//! plays a three-finger hand's and a parallel gripper's grasps alike; given a stroke
//! ([`Behaviour::max_opening_m`]) it refuses a parallel grasp that opens wider.

use super::lines::{Lines, lines_of};
use super::protocol::{self, Command, GraspOrder, Reply, ReplyStatus, Request};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::net::TcpListener;

/// Which commands go unanswered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DropMode {
    #[default]
    None,
    /// `grasp` is never acknowledged (a stuck motion).
    Grasps,
    /// Nothing is acknowledged (a hung controller).
    All,
}

impl std::str::FromStr for DropMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(Self::None),
            "grasps" => Ok(Self::Grasps),
            "all" => Ok(Self::All),
            other => Err(format!("drop mode {other:?}: expected none, grasps or all")),
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Behaviour {
    /// Simulated motion time before a grasp is acknowledged.
    pub grasp_delay: Duration,
    /// Delay before every other reply.
    pub reply_delay: Duration,
    pub refuse_grasps: bool,
    pub drop: DropMode,
    /// A parallel gripper's stroke, m: a parallel grasp whose `opening_before_m` exceeds it (or is
    /// not a finite opening of at least `opening_after_m`) is refused. None: no limit.
    pub max_opening_m: Option<f64>,
}

/// A command as the controller saw it.
#[derive(Clone, Debug, PartialEq)]
pub struct Received {
    pub at: Instant,
    pub request: Request,
    /// Whether it was answered (false: dropped).
    pub answered: bool,
}

/// What the simulated hand is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HandState {
    Open,
    Moving { grasp_id: u64 },
    Holding { grasp_id: u64 },
}

#[derive(Debug)]
struct Shared {
    behaviour: Mutex<Behaviour>,
    received: Mutex<Vec<Received>>,
    state: Mutex<HandState>,
}

/// A running simulated controller.
#[derive(Debug)]
pub struct SimController {
    addr: SocketAddr,
    shared: Arc<Shared>,
    task: Option<tokio::task::JoinHandle<()>>,
}

impl SimController {
    /// Listen on `listen` (port 0 picks one) and serve every connection until shut down.
    pub async fn spawn(listen: SocketAddr, behaviour: Behaviour) -> std::io::Result<Self> {
        let listener = TcpListener::bind(listen).await?;
        let addr = listener.local_addr()?;
        let shared = Arc::new(Shared {
            behaviour: Mutex::new(behaviour),
            received: Mutex::new(Vec::new()),
            state: Mutex::new(HandState::Open),
        });
        let s = shared.clone();
        let task = tokio::spawn(async move {
            let mut connections = tokio::task::JoinSet::new();
            loop {
                let Ok((stream, peer)) = listener.accept().await else {
                    continue;
                };
                let _ = stream.set_nodelay(true);
                tracing::info!(%peer, "sim-hand: agent connected");
                connections.spawn(serve_lines(lines_of(stream), s.clone()));
            }
        });
        Ok(Self {
            addr,
            shared,
            task: Some(task),
        })
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Every command received so far, in arrival order.
    pub fn received(&self) -> Vec<Received> {
        self.shared.received.lock().map(|r| r.clone()).unwrap_or_default()
    }

    /// The three-finger grasp commands received so far.
    pub fn grasps(&self) -> Vec<protocol::GraspCommand> {
        self.received()
            .into_iter()
            .filter_map(|r| match r.request.command {
                Command::Grasp(GraspOrder::ThreeFinger(g)) => Some(g),
                _ => None,
            })
            .collect()
    }

    /// The parallel-jaw grasp commands received so far.
    pub fn parallel_grasps(&self) -> Vec<protocol::ParallelGraspCommand> {
        self.received()
            .into_iter()
            .filter_map(|r| match r.request.command {
                Command::Grasp(GraspOrder::Parallel(g)) => Some(g),
                _ => None,
            })
            .collect()
    }

    pub fn state(&self) -> HandState {
        self.shared.state.lock().map(|s| *s).unwrap_or(HandState::Open)
    }

    pub fn set_behaviour(&self, behaviour: Behaviour) {
        if let Ok(mut b) = self.shared.behaviour.lock() {
            *b = behaviour;
        }
    }

    /// Stop listening and drop every connection.
    pub async fn shutdown(mut self) {
        if let Some(task) = self.task.take() {
            task.abort();
            let _ = task.await;
        }
    }
}

impl Drop for SimController {
    fn drop(&mut self) {
        if let Some(task) = &self.task {
            task.abort();
        }
    }
}

/// Serve one connection's lines (also usable over a serial port's lines).
async fn serve_lines(lines: Lines, shared: Arc<Shared>) {
    let Lines {
        mut incoming,
        outgoing,
    } = lines;
    // Connections end with the task that serves them: aborting the listener's task drops this set.
    let mut replies = tokio::task::JoinSet::new();
    while let Some(line) = incoming.recv().await {
        let request: Request = match serde_json::from_str(&line) {
            Ok(r) => r,
            Err(e) => {
                tracing::warn!(error = %e, "sim-hand: unreadable command line");
                continue;
            }
        };
        let behaviour = shared.behaviour.lock().map(|b| b.clone()).unwrap_or_default();
        let dropped = matches!(
            (&request.command, behaviour.drop),
            (_, DropMode::All) | (Command::Grasp(_), DropMode::Grasps)
        );
        tracing::info!(
            id = request.id,
            command = request.command.name(),
            dropped,
            "sim-hand: command"
        );
        if let Ok(mut r) = shared.received.lock() {
            r.push(Received {
                at: Instant::now(),
                request: request.clone(),
                answered: !dropped,
            });
        }
        if dropped {
            continue;
        }
        let (status, reason, delay) = match &request.command {
            Command::Grasp(_) if behaviour.refuse_grasps => (
                ReplyStatus::Refused,
                Some("sim-hand told to refuse grasps".to_string()),
                behaviour.reply_delay,
            ),
            Command::Grasp(g) => match beyond_stroke(g, behaviour.max_opening_m) {
                Some(reason) => (ReplyStatus::Refused, Some(reason), behaviour.reply_delay),
                None => {
                    if let Ok(mut s) = shared.state.lock() {
                        *s = HandState::Moving {
                            grasp_id: g.grasp_id(),
                        };
                    }
                    (ReplyStatus::Ok, None, behaviour.grasp_delay)
                }
            },
            Command::Open => {
                if let Ok(mut s) = shared.state.lock() {
                    *s = HandState::Open;
                }
                (ReplyStatus::Ok, None, behaviour.reply_delay)
            }
            Command::Ping => (ReplyStatus::Ok, None, behaviour.reply_delay),
        };
        let out = outgoing.clone();
        let s = shared.clone();
        let (id, grasp_id) = match &request.command {
            Command::Grasp(g) => (request.id, Some(g.grasp_id())),
            _ => (request.id, None),
        };
        replies.spawn(async move {
            tokio::time::sleep(delay).await;
            if let (Some(grasp_id), ReplyStatus::Ok) = (grasp_id, status)
                && let Ok(mut state) = s.lock_state()
                && *state == (HandState::Moving { grasp_id })
            {
                // An `open` during the motion wins: the hand stays open.
                *state = HandState::Holding { grasp_id };
            }
            if let Ok(line) = protocol::to_line(&Reply { id, status, reason }) {
                let _ = out.send(line.trim_end().to_string()).await;
            }
        });
    }
}

/// Why the gripper cannot open as a parallel grasp asks, if it cannot.
fn beyond_stroke(grasp: &GraspOrder, max_opening_m: Option<f64>) -> Option<String> {
    let GraspOrder::Parallel(g) = grasp else {
        return None;
    };
    let (before, after) = (g.opening_before_m, g.opening_after_m);
    if !(before.is_finite() && after.is_finite() && after > 0.0 && before >= after) {
        return Some(format!(
            "openings before {before} m, after {after} m: need finite 0 < after <= before"
        ));
    }
    match max_opening_m {
        Some(stroke) if before > stroke => Some(format!(
            "opening_before_m {before:.4} m exceeds the stroke {stroke:.4} m"
        )),
        _ => None,
    }
}

impl Shared {
    fn lock_state(&self) -> Result<std::sync::MutexGuard<'_, HandState>, ()> {
        self.state.lock().map_err(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::Hand;
    use crate::hand::link::LineHand;

    #[tokio::test]
    async fn open_during_a_motion_leaves_the_hand_open() {
        let controller = SimController::spawn(
            "127.0.0.1:0".parse().expect("addr"),
            Behaviour {
                grasp_delay: Duration::from_millis(300),
                ..Behaviour::default()
            },
        )
        .await
        .expect("controller");
        let hand = Arc::new(LineHand::tcp(
            controller.addr().to_string(),
            Duration::from_secs(2),
            0.12,
        ));
        let h = hand.clone();
        let grasp = tokio::spawn(async move { h.grasp(&crate::safety::testing::checked(1)).await });
        tokio::time::sleep(Duration::from_millis(100)).await;
        assert_eq!(controller.state(), HandState::Moving { grasp_id: 0 });
        hand.open().await.expect("open");
        grasp.await.expect("join").expect("grasp acked");
        assert_eq!(controller.state(), HandState::Open);
    }

    #[tokio::test]
    async fn a_parallel_grasp_is_played_within_the_stroke_and_refused_beyond_it() {
        let controller = SimController::spawn(
            "127.0.0.1:0".parse().expect("addr"),
            Behaviour {
                max_opening_m: Some(0.07),
                ..Behaviour::default()
            },
        )
        .await
        .expect("controller");
        let hand = LineHand::tcp(controller.addr().to_string(), Duration::from_secs(2), 0.0);
        // A 6 cm pair opens to 8 cm before closing: wider than 7 cm.
        let pair = crate::safety::testing::checked_pair(3);
        let err = hand.grasp(&pair).await.expect_err("beyond the stroke");
        assert!(
            err.to_string()
                .contains("opening_before_m 0.0800 m exceeds the stroke 0.0700 m"),
            "{err}"
        );
        assert_eq!(controller.state(), HandState::Open);
        controller.set_behaviour(Behaviour {
            max_opening_m: Some(0.08),
            ..Behaviour::default()
        });
        hand.grasp(&pair).await.expect("within the stroke");
        assert_eq!(controller.state(), HandState::Holding { grasp_id: 0 });
        let received = controller.parallel_grasps();
        assert_eq!(received.len(), 2);
        assert!(controller.grasps().is_empty());
        assert_eq!(received[1].jaws.len(), 2);
        assert!((received[1].opening_after_m - 0.06).abs() < 1e-12);
    }

    #[test]
    fn openings_that_are_not_numbers_or_close_wider_than_they_open_are_refused() {
        let GraspOrder::Parallel(mut g) =
            GraspOrder::from_checked(&crate::safety::testing::checked_pair(1), 0.0)
        else {
            panic!("not a parallel grasp");
        };
        assert_eq!(beyond_stroke(&GraspOrder::Parallel(g.clone()), None), None);
        g.opening_after_m = 0.09;
        assert!(beyond_stroke(&GraspOrder::Parallel(g.clone()), None).is_some());
        g.opening_after_m = f64::NAN;
        assert!(beyond_stroke(&GraspOrder::Parallel(g), None).is_some());
        let three = GraspOrder::from_checked(&crate::safety::testing::checked(1), 0.1);
        assert_eq!(beyond_stroke(&three, Some(0.001)), None);
    }

    #[test]
    fn drop_modes_parse_from_their_names() {
        assert_eq!("grasps".parse::<DropMode>(), Ok(DropMode::Grasps));
        assert!("some".parse::<DropMode>().is_err());
    }
}
