//! The transports' common shape: a connection's two directions as channels of lines (without the
//! `\n`), and the bridge that makes them from any async byte stream (TCP). The serial port's bridge
//! is in `serial`; the driver (`link`) and the simulated controller only see [`Lines`].

use super::protocol;
use tokio::io::{AsyncBufReadExt, AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt, BufReader};
use tokio::sync::mpsc;

/// A transport's two directions as channels of lines (without the `\n`).
pub struct Lines {
    pub incoming: mpsc::Receiver<String>,
    pub outgoing: mpsc::Sender<String>,
}

/// Read and write lines of any async byte stream on two tasks.
pub fn lines_of<S>(stream: S) -> Lines
where
    S: AsyncRead + AsyncWrite + Send + 'static,
{
    let (read_half, mut write_half) = tokio::io::split(stream);
    let (in_tx, incoming) = mpsc::channel::<String>(64);
    let (outgoing, mut out_rx) = mpsc::channel::<String>(64);
    tokio::spawn(async move {
        let mut reader = BufReader::new(read_half);
        let mut buf = Vec::new();
        loop {
            buf.clear();
            // Bounded read: a peer that never sends `\n` cannot grow the buffer without limit.
            let mut limited = (&mut reader).take(protocol::MAX_LINE_BYTES as u64 + 1);
            match limited.read_until(b'\n', &mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(_) if buf.last() != Some(&b'\n') && buf.len() > protocol::MAX_LINE_BYTES => break,
                Ok(_) => {
                    let line = String::from_utf8_lossy(&buf).trim_end().to_string();
                    if in_tx.send(line).await.is_err() {
                        break;
                    }
                }
            }
        }
    });
    tokio::spawn(async move {
        while let Some(mut line) = out_rx.recv().await {
            line.push('\n');
            if write_half.write_all(line.as_bytes()).await.is_err() || write_half.flush().await.is_err() {
                break;
            }
        }
    });
    Lines { incoming, outgoing }
}
