//! The append-only journal: one JSON object per line, each line written, flushed and fsynced before
//! the call returns, so a line the agent has acted on survives a crash or power cut. A crash can at
//! worst leave one torn last line, which [`read_journal`] skips.
//!
//! Every line has `t_unix_ms` (wall clock) and `event`; the other fields depend on the event:
//! `start`, `plan_request`, `plan_failed`, `decision` (frame, plan id, every candidate's checks, the
//! chosen grasp), `command` (written before the command is sent), `ack`, `hand_error`, `watchdog`,
//! `stop`.

use serde_json::{Map, Value};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{SystemTime, UNIX_EPOCH};

#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
}

pub fn unix_ms(t: SystemTime) -> u64 {
    t.duration_since(UNIX_EPOCH)
        .map(|d| d.as_millis() as u64)
        .unwrap_or(0)
}

impl Journal {
    /// Open for appending, creating the file (and its folder) if missing.
    pub fn open(path: &Path) -> std::io::Result<Self> {
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir)?;
        }
        let file = OpenOptions::new().create(true).append(true).open(path)?;
        Ok(Self {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Append one event; `fields` must be a JSON object (other values are stored under `value`).
    pub fn record(&self, event: &str, fields: Value) -> std::io::Result<()> {
        let mut line = Map::new();
        line.insert("t_unix_ms".into(), Value::from(unix_ms(SystemTime::now())));
        line.insert("event".into(), Value::from(event));
        match fields {
            Value::Object(map) => line.extend(map),
            Value::Null => {}
            other => {
                line.insert("value".into(), other);
            }
        }
        let mut text = serde_json::to_string(&Value::Object(line)).map_err(std::io::Error::other)?;
        text.push('\n');
        let file = self
            .file
            .lock()
            .map_err(|_| std::io::Error::other("journal lock poisoned"))?;
        // One write call per line: O_APPEND keeps concurrent lines whole; then flush and fsync.
        (&*file).write_all(text.as_bytes())?;
        (&*file).flush()?;
        file.sync_data()
    }

    /// Record, logging instead of failing: the control loop must not stop because a disk hiccups,
    /// but the operator must hear about it.
    pub fn note(&self, event: &str, fields: Value) {
        if let Err(e) = self.record(event, fields) {
            tracing::error!(error = %e, path = %self.path.display(), event, "cannot write the journal");
        }
    }
}

/// Every complete line of a journal, in order; a torn last line (crash mid-write) is skipped.
pub fn read_journal(path: &Path) -> std::io::Result<Vec<Value>> {
    let text = std::fs::read_to_string(path)?;
    let mut out = Vec::new();
    let mut lines = text.split_inclusive('\n').peekable();
    while let Some(line) = lines.next() {
        match serde_json::from_str::<Value>(line.trim_end()) {
            Ok(v) => out.push(v),
            Err(e) if lines.peek().is_none() && !line.ends_with('\n') => {
                tracing::warn!(error = %e, "journal ends with a torn line; skipped");
            }
            Err(e) => return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, e)),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn temp(name: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!("agent-journal-{name}-{}.jsonl", std::process::id()));
        let _ = std::fs::remove_file(&p);
        p
    }

    #[test]
    fn lines_are_appended_across_reopenings() {
        let path = temp("append");
        Journal::open(&path)
            .expect("open")
            .record("start", json!({"n": 1}))
            .expect("write");
        Journal::open(&path)
            .expect("reopen")
            .record("stop", json!({"n": 2}))
            .expect("write");
        let lines = read_journal(&path).expect("read");
        assert_eq!(lines.len(), 2);
        assert_eq!(
            (lines[0]["event"].as_str(), lines[1]["n"].as_u64()),
            (Some("start"), Some(2))
        );
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn torn_last_line_is_skipped_but_a_torn_middle_line_is_an_error() {
        let path = temp("torn");
        let j = Journal::open(&path).expect("open");
        j.record("a", json!({})).expect("write");
        j.record("b", json!({})).expect("write");
        drop(j);
        let mut file = OpenOptions::new().append(true).open(&path).expect("open");
        file.write_all(b"{\"event\":\"c\",\"t_u").expect("torn write");
        drop(file);
        assert_eq!(read_journal(&path).expect("read").len(), 2);
        std::fs::write(&path, "{\"event\":\nnot json\n").expect("write");
        assert!(read_journal(&path).is_err());
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn concurrent_writers_never_interleave_inside_a_line() {
        let path = temp("concurrent");
        let j = std::sync::Arc::new(Journal::open(&path).expect("open"));
        let threads: Vec<_> = (0..4)
            .map(|t| {
                let j = j.clone();
                std::thread::spawn(move || {
                    for i in 0..25 {
                        j.record("x", json!({"thread": t, "i": i, "pad": "y".repeat(300)}))
                            .expect("write");
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().expect("join");
        }
        assert_eq!(read_journal(&path).expect("read").len(), 100);
        let _ = std::fs::remove_file(&path);
    }
}
