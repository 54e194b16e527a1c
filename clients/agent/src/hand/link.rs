//! The line-protocol driver: commands out, replies matched to their commands by id, a timeout per
//! command, and a fresh connection after any failure. The transport (TCP, serial) only moves lines.

use super::lines::{Lines, lines_of};
use super::protocol::{self, Command, GraspOrder, Reply, ReplyStatus, Request};
use super::{Ack, Hand, HandError};
use crate::BoxFuture;
use crate::safety::CheckedGrasp;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, oneshot};

type Pending = Arc<Mutex<HashMap<u64, oneshot::Sender<Reply>>>>;

struct Connection {
    outgoing: mpsc::Sender<String>,
    pending: Pending,
    alive: Arc<AtomicBool>,
}

type Connector = Box<dyn Fn() -> BoxFuture<'static, Result<Lines, String>> + Send + Sync>;

/// A hand controller at the other end of a line transport.
pub struct LineHand {
    name: String,
    connector: Connector,
    connection: tokio::sync::Mutex<Option<Connection>>,
    next_id: AtomicU64,
    ack_timeout: Duration,
    aperture_m: f64,
}

impl LineHand {
    /// A driver that connects (and reconnects) with `connector`.
    pub fn new(name: String, connector: Connector, ack_timeout: Duration, aperture_m: f64) -> Self {
        Self {
            name,
            connector,
            connection: tokio::sync::Mutex::new(None),
            next_id: AtomicU64::new(1),
            ack_timeout,
            aperture_m,
        }
    }

    /// The hand controller at a TCP address (`host:port`).
    pub fn tcp(address: String, ack_timeout: Duration, aperture_m: f64) -> Self {
        let target = address.clone();
        let connector: Connector = Box::new(move || {
            let target = target.clone();
            Box::pin(async move {
                let stream =
                    tokio::time::timeout(Duration::from_secs(2), tokio::net::TcpStream::connect(&target))
                        .await
                        .map_err(|_| format!("connect to {target} timed out after 2000 ms"))?
                        .map_err(|e| format!("connect to {target}: {e}"))?;
                let _ = stream.set_nodelay(true);
                Ok(lines_of(stream))
            })
        });
        Self::new(format!("tcp://{address}"), connector, ack_timeout, aperture_m)
    }

    /// The hand controller on a serial port (blocking port I/O on two threads).
    #[cfg(feature = "serial")]
    pub fn serial(path: String, baud: u32, ack_timeout: Duration, aperture_m: f64) -> Self {
        let port_path = path.clone();
        let connector: Connector = Box::new(move || {
            let port_path = port_path.clone();
            Box::pin(async move {
                let port = serialport::new(&port_path, baud)
                    .timeout(Duration::from_millis(100))
                    .open()
                    .map_err(|e| format!("open {port_path}: {e}"))?;
                super::serial::lines_of_port(port).map_err(|e| format!("{port_path}: {e}"))
            })
        });
        Self::new(format!("serial://{path}"), connector, ack_timeout, aperture_m)
    }

    async fn connection(&self) -> Result<(mpsc::Sender<String>, Pending), HandError> {
        let mut guard = self.connection.lock().await;
        if let Some(c) = guard.as_ref()
            && c.alive.load(Ordering::Acquire)
        {
            return Ok((c.outgoing.clone(), c.pending.clone()));
        }
        let Lines {
            mut incoming,
            outgoing,
        } = (self.connector)()
            .await
            .map_err(|detail| HandError::Disconnected {
                hand: self.name.clone(),
                detail,
            })?;
        let pending: Pending = Arc::new(Mutex::new(HashMap::new()));
        let alive = Arc::new(AtomicBool::new(true));
        let (p, a, name) = (pending.clone(), alive.clone(), self.name.clone());
        tokio::spawn(async move {
            while let Some(line) = incoming.recv().await {
                match serde_json::from_str::<Reply>(&line) {
                    Ok(reply) => {
                        let waiter = p.lock().ok().and_then(|mut m| m.remove(&reply.id));
                        match waiter {
                            Some(w) => {
                                let _ = w.send(reply);
                            }
                            None => {
                                tracing::debug!(hand = %name, id = reply.id, "reply to no waiting command (late ack)")
                            }
                        }
                    }
                    Err(e) => {
                        tracing::warn!(hand = %name, error = %e, "unreadable line from the hand controller")
                    }
                }
            }
            a.store(false, Ordering::Release);
            // Waiters see their sender dropped: the connection is gone.
            if let Ok(mut m) = p.lock() {
                m.clear();
            }
        });
        *guard = Some(Connection {
            outgoing: outgoing.clone(),
            pending: pending.clone(),
            alive,
        });
        Ok((outgoing, pending))
    }

    async fn forget_connection(&self) {
        *self.connection.lock().await = None;
    }

    async fn send(&self, command: Command) -> Result<Ack, HandError> {
        let name = command.name();
        let (outgoing, pending) = self.connection().await?;
        let id = self.next_id.fetch_add(1, Ordering::Relaxed);
        let line =
            protocol::to_line(&Request { id, command }).map_err(|detail| HandError::Protocol { detail })?;
        let (tx, rx) = oneshot::channel();
        if let Ok(mut m) = pending.lock() {
            m.insert(id, tx);
        }
        let sent = Instant::now();
        if outgoing.send(line.trim_end().to_string()).await.is_err() {
            self.forget_connection().await;
            return Err(HandError::Disconnected {
                hand: self.name.clone(),
                detail: "connection closed while sending".into(),
            });
        }
        let reply = match tokio::time::timeout(self.ack_timeout, rx).await {
            Ok(Ok(reply)) => reply,
            Ok(Err(_)) => {
                self.forget_connection().await;
                return Err(HandError::Disconnected {
                    hand: self.name.clone(),
                    detail: format!("connection closed before {name} #{id} was acknowledged"),
                });
            }
            Err(_) => {
                if let Ok(mut m) = pending.lock() {
                    m.remove(&id);
                }
                return Err(HandError::AckTimeout {
                    command: name,
                    id,
                    after_ms: self.ack_timeout.as_millis() as u64,
                });
            }
        };
        match reply.status {
            ReplyStatus::Ok => Ok(Ack {
                id,
                command: name,
                latency: sent.elapsed(),
            }),
            ReplyStatus::Refused | ReplyStatus::Error => Err(HandError::Refused {
                command: name,
                id,
                reason: reply
                    .reason
                    .unwrap_or_else(|| format!("{:?}", reply.status).to_lowercase()),
            }),
        }
    }
}

impl Hand for LineHand {
    fn grasp<'a>(&'a self, grasp: &'a CheckedGrasp) -> BoxFuture<'a, Result<Ack, HandError>> {
        Box::pin(self.send(Command::Grasp(GraspOrder::from_checked(grasp, self.aperture_m))))
    }
    fn open(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        Box::pin(self.send(Command::Open))
    }
    fn heartbeat(&self) -> BoxFuture<'_, Result<Ack, HandError>> {
        Box::pin(self.send(Command::Ping))
    }
    fn describe(&self) -> String {
        format!("line-protocol hand at {}", self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::super::controller::{Behaviour, DropMode, SimController};
    use super::*;

    #[tokio::test]
    async fn commands_are_acknowledged_by_id_and_recorded_by_the_controller() {
        let controller = SimController::spawn("127.0.0.1:0".parse().expect("addr"), Behaviour::default())
            .await
            .expect("controller");
        let hand = LineHand::tcp(controller.addr().to_string(), Duration::from_secs(2), 0.12);
        let a = hand.heartbeat().await.expect("ping");
        let b = hand
            .grasp(&crate::safety::testing::checked(3))
            .await
            .expect("grasp");
        let c = hand.open().await.expect("open");
        assert_eq!((a.id, b.id, c.id), (1, 2, 3));
        let seen: Vec<&str> = controller
            .received()
            .iter()
            .map(|r| r.request.command.name())
            .collect();
        assert_eq!(seen, ["ping", "grasp", "open"]);
    }

    #[tokio::test]
    async fn refused_grasp_is_an_error_with_the_controllers_reason() {
        let behaviour = Behaviour {
            refuse_grasps: true,
            ..Behaviour::default()
        };
        let controller = SimController::spawn("127.0.0.1:0".parse().expect("addr"), behaviour)
            .await
            .expect("controller");
        let hand = LineHand::tcp(controller.addr().to_string(), Duration::from_secs(2), 0.12);
        let err = hand
            .grasp(&crate::safety::testing::checked(3))
            .await
            .expect_err("refused");
        assert!(
            matches!(err, HandError::Refused { command: "grasp", .. }),
            "{err}"
        );
    }

    #[tokio::test]
    async fn dropped_command_times_out_and_a_ping_during_a_slow_grasp_is_answered() {
        let controller = SimController::spawn(
            "127.0.0.1:0".parse().expect("addr"),
            Behaviour {
                grasp_delay: Duration::from_millis(600),
                ..Behaviour::default()
            },
        )
        .await
        .expect("controller");
        let hand = Arc::new(LineHand::tcp(
            controller.addr().to_string(),
            Duration::from_millis(300),
            0.12,
        ));
        let slow = {
            let hand = hand.clone();
            tokio::spawn(async move { hand.grasp(&crate::safety::testing::checked(1)).await })
        };
        tokio::time::sleep(Duration::from_millis(50)).await;
        hand.heartbeat().await.expect("ping answered during the motion");
        let err = slow
            .await
            .expect("join")
            .expect_err("600 ms motion > 300 ms ack timeout");
        assert!(
            matches!(
                err,
                HandError::AckTimeout {
                    command: "grasp",
                    after_ms: 300,
                    ..
                }
            ),
            "{err}"
        );
        controller.set_behaviour(Behaviour {
            drop: DropMode::All,
            ..Behaviour::default()
        });
        let err = hand.heartbeat().await.expect_err("dropped");
        assert!(
            matches!(err, HandError::AckTimeout { command: "ping", .. }),
            "{err}"
        );
    }

    #[tokio::test]
    async fn nobody_listening_is_disconnected_and_a_later_controller_is_reached() {
        let probe = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        let addr = probe.local_addr().expect("addr");
        drop(probe);
        let hand = LineHand::tcp(addr.to_string(), Duration::from_millis(500), 0.12);
        assert!(matches!(
            hand.heartbeat().await,
            Err(HandError::Disconnected { .. })
        ));
        let _controller = SimController::spawn(addr, Behaviour::default())
            .await
            .expect("controller");
        hand.heartbeat().await.expect("reconnected");
    }

    #[tokio::test]
    async fn controller_that_goes_away_is_noticed_and_reconnected() {
        let addr: std::net::SocketAddr = "127.0.0.1:0".parse().expect("addr");
        let first = SimController::spawn(addr, Behaviour::default())
            .await
            .expect("controller");
        let addr = first.addr();
        let hand = LineHand::tcp(addr.to_string(), Duration::from_millis(500), 0.12);
        hand.heartbeat().await.expect("first");
        first.shutdown().await;
        assert!(
            hand.heartbeat().await.is_err(),
            "the closed connection is an error"
        );
        let _second = SimController::spawn(addr, Behaviour::default())
            .await
            .expect("controller again");
        hand.heartbeat()
            .await
            .expect("reconnected to the second controller");
    }
}
