//! The serial transport of the line protocol: a blocking serial port bridged to line channels by two
//! threads (serialport has no async API). Same protocol, ids and timeouts as TCP.

use super::lines::Lines;
use super::protocol::MAX_LINE_BYTES;
use std::io::{Read, Write};
use tokio::sync::mpsc;

/// Bridge a port to channels of lines. The reader thread ends when the port fails or the agent side
/// of the channel is dropped; the writer thread when the outgoing channel closes.
pub fn lines_of_port(port: Box<dyn serialport::SerialPort>) -> Result<Lines, String> {
    let mut reader = port.try_clone().map_err(|e| format!("clone port: {e}"))?;
    let mut writer = port;
    let (in_tx, incoming) = mpsc::channel::<String>(64);
    let (outgoing, mut out_rx) = mpsc::channel::<String>(64);
    std::thread::Builder::new()
        .name("hand-serial-rx".into())
        .spawn(move || {
            let mut line = Vec::new();
            let mut buf = [0u8; 512];
            loop {
                match reader.read(&mut buf) {
                    Ok(0) => continue,
                    Ok(n) => {
                        for &b in &buf[..n] {
                            if b == b'\n' {
                                let text = String::from_utf8_lossy(&line).trim_end().to_string();
                                line.clear();
                                if in_tx.blocking_send(text).is_err() {
                                    return;
                                }
                            } else if line.len() < MAX_LINE_BYTES {
                                line.push(b);
                            }
                        }
                    }
                    // The port's read timeout: check whether the agent still listens, then read on.
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {
                        if in_tx.is_closed() {
                            return;
                        }
                    }
                    Err(_) => return,
                }
            }
        })
        .map_err(|e| format!("spawn serial reader: {e}"))?;
    std::thread::Builder::new()
        .name("hand-serial-tx".into())
        .spawn(move || {
            while let Some(mut text) = out_rx.blocking_recv() {
                text.push('\n');
                if writer
                    .write_all(text.as_bytes())
                    .and_then(|()| writer.flush())
                    .is_err()
                {
                    return;
                }
            }
        })
        .map_err(|e| format!("spawn serial writer: {e}"))?;
    Ok(Lines { incoming, outgoing })
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use crate::hand::Hand;
    use crate::hand::link::LineHand;
    use crate::hand::protocol::{Reply, ReplyStatus, Request};
    use std::io::{BufRead, BufReader};
    use std::time::Duration;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn ping_over_a_pseudo_terminal_is_acknowledged() {
        let (agent_end, mut controller_end) = serialport::TTYPort::pair().expect("pty pair");
        let controller_reader = controller_end.try_clone_native().expect("clone");
        std::thread::spawn(move || {
            let mut reader = BufReader::new(controller_reader);
            let mut line = String::new();
            while reader.read_line(&mut line).map(|n| n > 0).unwrap_or(false) {
                if let Ok(request) = serde_json::from_str::<Request>(line.trim_end()) {
                    let reply = Reply {
                        id: request.id,
                        status: ReplyStatus::Ok,
                        reason: None,
                    };
                    let text = format!("{}\n", serde_json::to_string(&reply).unwrap_or_default());
                    if controller_end.write_all(text.as_bytes()).is_err() {
                        return;
                    }
                }
                line.clear();
            }
        });
        let port: Box<dyn serialport::SerialPort> = Box::new(agent_end);
        let lines = std::sync::Mutex::new(Some(lines_of_port(port).expect("bridge")));
        let hand = LineHand::new(
            "serial://pty".into(),
            Box::new(move || {
                let taken = lines.lock().ok().and_then(|mut l| l.take());
                Box::pin(async move { taken.ok_or_else(|| "pty already used".to_string()) })
            }),
            Duration::from_secs(2),
            0.12,
        );
        let ack = hand.heartbeat().await.expect("ping over the pty");
        assert_eq!((ack.id, ack.command), (1, "ping"));
    }
}
