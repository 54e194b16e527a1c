//! Service settings: defaults, then a TOML file, then `GRASPD_*` environment variables, then flags,
//! each layer overriding the one before; an unknown key in any layer is an error.
//!
//! Every limit the service enforces lives here, with its default and its doc line; the README's
//! settings table and `docker/graspd.toml` list the same keys.

use serde::Deserialize;
use std::net::SocketAddr;
use std::path::Path;
use thiserror::Error;

/// One robot cell's API key.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApiKey {
    /// The cell's name, as it appears in logs and metrics.
    pub cell: String,
    /// The bearer token the cell sends (`Authorization: Bearer <key>`).
    pub key: String,
}

/// How log lines are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    Text,
    Json,
}

/// Everything the service can be told. `Settings::default()` is safe to expose on a cell network:
/// loopback only, bounded bodies, pixels, time and concurrency.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Address to listen on. Default `127.0.0.1:8080`.
    pub bind: SocketAddr,
    /// Largest request body, bytes. Default 32 MiB.
    pub max_body_bytes: usize,
    /// Largest decoded image, pixels (checked from the header, before any allocation). Default 40 M.
    pub max_pixels: u64,
    /// Largest image side, px. Default 8192.
    pub max_side_px: u32,
    /// Most triplets one plan may search: the default and the ceiling of the `max_triplets`
    /// parameter. Default 1,000,000.
    pub max_triplets: usize,
    /// Longest a plan may take, ms; beyond it the request gets 503 `plan_timeout` and the plan is
    /// cancelled. Default 30,000.
    pub request_timeout_ms: u64,
    /// Plans that run at once; 0 means one per CPU core. Default 0.
    pub max_concurrent_plans: usize,
    /// Plans that may wait for a free slot; more are refused with 503 at once. Default 32.
    pub max_queued_plans: usize,
    /// Longest a plan waits for a slot, ms, before 503. Default 5,000.
    pub queue_timeout_ms: u64,
    /// The `Retry-After` a shed request is given, s. Default 1.
    pub retry_after_s: u64,
    /// How long shutdown keeps serving, readiness failing, before it stops accepting, ms: a load
    /// balancer's health checks take the replica out meanwhile, so that no request reaches it as
    /// it closes its listener and idle connections. Default 0.
    pub shutdown_delay_ms: u64,
    /// How long shutdown waits for in-flight requests, ms. Default 30,000.
    pub shutdown_grace_ms: u64,
    /// `text` or `json`. Default `text`.
    pub log_format: LogFormat,
    /// A tracing filter (`info`, `graspd=debug,tower=warn`). Default `info`.
    pub log_filter: String,
    /// API keys, one per cell. None (the default) means no authentication.
    pub api_keys: Vec<ApiKey>,
    /// Refuse to start without at least one API key. Default `false`; the container's settings
    /// file sets it, so an image started without `GRASPD_API_KEYS` stops instead of serving openly.
    pub require_api_keys: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            max_body_bytes: 32 * 1024 * 1024,
            max_pixels: 40_000_000,
            max_side_px: 8192,
            max_triplets: 1_000_000,
            request_timeout_ms: 30_000,
            max_concurrent_plans: 0,
            max_queued_plans: 32,
            queue_timeout_ms: 5_000,
            retry_after_s: 1,
            shutdown_delay_ms: 0,
            shutdown_grace_ms: 30_000,
            log_format: LogFormat::Text,
            log_filter: "info".to_string(),
            api_keys: Vec::new(),
            require_api_keys: false,
        }
    }
}

/// The keys, in the order of the struct: environment variables are `GRASPD_` + the key in capitals.
pub const KEYS: &[&str] = &[
    "bind",
    "max_body_bytes",
    "max_pixels",
    "max_side_px",
    "max_triplets",
    "request_timeout_ms",
    "max_concurrent_plans",
    "max_queued_plans",
    "queue_timeout_ms",
    "retry_after_s",
    "shutdown_delay_ms",
    "shutdown_grace_ms",
    "log_format",
    "log_filter",
    "api_keys",
    "require_api_keys",
];

#[derive(Debug, Error, PartialEq)]
pub enum SettingsError {
    #[error("cannot read settings file {path}: {detail}")]
    Read { path: String, detail: String },
    #[error("settings file {path}: {detail}")]
    File { path: String, detail: String },
    #[error("unknown environment variable {name} (known: {known})")]
    UnknownEnv { name: String, known: String },
    #[error(
        "GRASPD_API_KEY is the clients' key (curl scripts, Python tests); the server reads \
         GRASPD_API_KEYS=\"cell-a:KEY,cell-b:KEY\": unset GRASPD_API_KEY before starting it"
    )]
    ClientKey,
    #[error("environment variable {name} = {value:?}: {detail}")]
    Env {
        name: String,
        value: String,
        detail: String,
    },
    #[error("setting `{key}` = {value:?}: {detail}")]
    Invalid {
        key: String,
        value: String,
        detail: String,
    },
}

impl Settings {
    /// Layer the sources: `file` (TOML) if given, then the `GRASPD_*` variables among `env`, then
    /// `flags` (key, value) in the same syntax as the environment.
    pub fn load(
        file: Option<&Path>,
        env: impl IntoIterator<Item = (String, String)>,
        flags: &[(&str, String)],
    ) -> Result<Self, SettingsError> {
        let mut table = toml::Table::new();
        if let Some(path) = file {
            let shown = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|e| SettingsError::Read {
                path: shown.clone(),
                detail: e.to_string(),
            })?;
            table = text.parse::<toml::Table>().map_err(|e| SettingsError::File {
                path: shown.clone(),
                detail: one_line(&e.to_string()),
            })?;
            // Check the file on its own first, so its errors name the file.
            Self::from_table(table.clone()).map_err(|detail| SettingsError::File { path: shown, detail })?;
        }
        let mut env: Vec<(String, String)> = env
            .into_iter()
            .filter(|(name, _)| name.starts_with("GRASPD_") && !is_others(name))
            .collect();
        env.sort();
        for (name, value) in env {
            let key = name["GRASPD_".len()..].to_ascii_lowercase();
            if name == "GRASPD_API_KEY" {
                // One letter from the server's key list: ignoring it could serve openly.
                return Err(SettingsError::ClientKey);
            }
            if !KEYS.contains(&key.as_str()) {
                return Err(SettingsError::UnknownEnv {
                    name,
                    known: KEYS
                        .iter()
                        .map(|k| format!("GRASPD_{}", k.to_ascii_uppercase()))
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            let parsed = parse_value(&key, &value).map_err(|detail| SettingsError::Env {
                name: name.clone(),
                value: value.clone(),
                detail,
            })?;
            table.insert(key, parsed);
        }
        for (key, value) in flags {
            let parsed = parse_value(key, value).map_err(|detail| SettingsError::Invalid {
                key: key.to_string(),
                value: value.clone(),
                detail,
            })?;
            table.insert(key.to_string(), parsed);
        }
        let settings = Self::from_table(table).map_err(|detail| SettingsError::Invalid {
            key: "settings".into(),
            value: String::new(),
            detail,
        })?;
        settings.validate()?;
        Ok(settings)
    }

    fn from_table(table: toml::Table) -> Result<Self, String> {
        Self::deserialize(toml::Value::Table(table)).map_err(|e| one_line(&e.to_string()))
    }

    fn validate(&self) -> Result<(), SettingsError> {
        let invalid = |key: &str, value: String, detail: &str| SettingsError::Invalid {
            key: key.into(),
            value,
            detail: detail.into(),
        };
        let positive = [
            ("max_body_bytes", self.max_body_bytes as u64),
            ("max_pixels", self.max_pixels),
            ("max_side_px", u64::from(self.max_side_px)),
            ("max_triplets", self.max_triplets as u64),
            ("request_timeout_ms", self.request_timeout_ms),
        ];
        for (key, value) in positive {
            if value == 0 {
                return Err(invalid(key, "0".into(), "must be at least 1"));
            }
        }
        if self.require_api_keys && self.api_keys.is_empty() {
            return Err(invalid(
                "require_api_keys",
                "true".into(),
                "no api_keys are configured: set GRASPD_API_KEYS=\"cell-a:KEY,cell-b:KEY\" \
                 (or require_api_keys = false to serve without keys)",
            ));
        }
        let mut cells = std::collections::BTreeSet::new();
        let mut keys = std::collections::BTreeSet::new();
        for k in &self.api_keys {
            if k.cell.is_empty()
                || !k
                    .cell
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
            {
                return Err(invalid(
                    "api_keys",
                    k.cell.clone(),
                    "a cell name is 1 or more of A-Z a-z 0-9 - _ .",
                ));
            }
            if k.key.len() < 16 || !k.key.chars().all(|c| c.is_ascii_graphic()) {
                return Err(invalid(
                    "api_keys",
                    format!("key of cell {}", k.cell),
                    "a key is at least 16 printable ASCII characters without spaces",
                ));
            }
            if !cells.insert(k.cell.as_str()) || !keys.insert(k.key.as_str()) {
                return Err(invalid(
                    "api_keys",
                    k.cell.clone(),
                    "cell names and keys must each be unique",
                ));
            }
        }
        Ok(())
    }

    /// The number of plans that run at once (`max_concurrent_plans`, 0 = cores).
    pub fn concurrent_plans(&self) -> usize {
        match self.max_concurrent_plans {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
    }
}

/// `GRASPD_*` variables that belong to others: the on-robot agent's (`GRASPD_AGENT_*`, it may share
/// a machine with the server) and the test scripts' (the binary under test, the stereo data).
fn is_others(name: &str) -> bool {
    name.starts_with("GRASPD_AGENT_") || name == "GRASPD_BIN" || name == "GRASPD_STEREO_DATA"
}

/// A value from the environment or a flag, typed by its key: `api_keys` is `cell:key,cell:key`,
/// `require_api_keys` is `true`/`false` (or `1`/`0`), the limits are whole numbers.
fn parse_value(key: &str, text: &str) -> Result<toml::Value, String> {
    match key {
        "bind" | "log_format" | "log_filter" => Ok(toml::Value::String(text.to_string())),
        "api_keys" => {
            let mut list = Vec::new();
            for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                let (cell, key) = item
                    .split_once(':')
                    .ok_or_else(|| "expected cell:key[,cell:key...]".to_string())?;
                let mut entry = toml::Table::new();
                entry.insert("cell".into(), toml::Value::String(cell.to_string()));
                entry.insert("key".into(), toml::Value::String(key.to_string()));
                list.push(toml::Value::Table(entry));
            }
            Ok(toml::Value::Array(list))
        }
        "require_api_keys" => match text.trim() {
            "true" | "1" => Ok(toml::Value::Boolean(true)),
            "false" | "0" => Ok(toml::Value::Boolean(false)),
            _ => Err("expected true or false".to_string()),
        },
        _ => text
            .trim()
            .parse::<i64>()
            .ok()
            .filter(|n| *n >= 0)
            .map(toml::Value::Integer)
            .ok_or_else(|| "expected a whole number >= 0".to_string()),
    }
}

fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn defaults_listen_on_loopback_port_8080_without_keys() {
        let s = Settings::load(None, env(&[]), &[]).expect("defaults load");
        assert_eq!(s.bind.to_string(), "127.0.0.1:8080");
        assert_eq!(s.max_body_bytes, 32 * 1024 * 1024);
        assert!(s.api_keys.is_empty());
    }

    #[test]
    fn environment_overrides_file_and_flags_override_environment() {
        let dir = std::env::temp_dir().join(format!("graspd-settings-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("layers.toml");
        std::fs::write(
            &path,
            "max_queued_plans = 3\nretry_after_s = 7\nbind = \"0.0.0.0:9000\"\n",
        )
        .expect("write");
        let s = Settings::load(
            Some(&path),
            env(&[
                ("GRASPD_RETRY_AFTER_S", "9"),
                ("HOME", "/root"),
                ("GRASPD_BIND", "127.0.0.1:1"),
            ]),
            &[("bind", "127.0.0.1:2".into())],
        )
        .expect("layers load");
        assert_eq!(s.max_queued_plans, 3);
        assert_eq!(s.retry_after_s, 9);
        assert_eq!(s.bind.to_string(), "127.0.0.1:2");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn unknown_keys_are_errors_in_every_layer() {
        let dir = std::env::temp_dir().join(format!("graspd-settings-u-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("unknown.toml");
        std::fs::write(&path, "max_body_byte = 3\n").expect("write");
        let e = Settings::load(Some(&path), env(&[]), &[]).expect_err("unknown file key");
        assert!(e.to_string().contains("max_body_byte"), "{e}");
        let e = Settings::load(None, env(&[("GRASPD_MAX_BODY", "3")]), &[]).expect_err("unknown env");
        assert!(matches!(e, SettingsError::UnknownEnv { .. }), "{e}");
        // The agent's and the test scripts' variables are not the server's business.
        let others = [
            ("GRASPD_AGENT_LOG", "debug"),
            ("GRASPD_BIN", "target/release/graspd"),
            ("GRASPD_STEREO_DATA", "/data"),
        ];
        Settings::load(None, env(&others), &[]).expect("others' variables ignored");
        // The clients' key is one letter from the server's list: refused, and the message says why.
        let e = Settings::load(None, env(&[("GRASPD_API_KEY", "0123456789abcdef")]), &[])
            .expect_err("the clients' key");
        assert!(matches!(e, SettingsError::ClientKey), "{e}");
        assert!(e.to_string().contains("GRASPD_API_KEYS="), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn api_keys_from_the_environment_name_their_cells() {
        let s = Settings::load(
            None,
            env(&[(
                "GRASPD_API_KEYS",
                "cell-a:0123456789abcdef, cell-b:fedcba9876543210",
            )]),
            &[],
        )
        .expect("keys load");
        assert_eq!(s.api_keys.len(), 2);
        assert_eq!(s.api_keys[1].cell, "cell-b");
        assert_eq!(s.api_keys[1].key, "fedcba9876543210");
    }

    #[test]
    fn short_or_duplicate_keys_and_zero_limits_are_refused() {
        for bad in [
            "a:short",
            "a:0123456789abcdef,b:0123456789abcdef",
            "a b:0123456789abcdef",
        ] {
            let e = Settings::load(None, env(&[("GRASPD_API_KEYS", bad)]), &[]);
            assert!(e.is_err(), "{bad} accepted");
        }
        let e = Settings::load(None, env(&[("GRASPD_MAX_PIXELS", "0")]), &[]);
        assert!(e.is_err());
        let e = Settings::load(None, env(&[("GRASPD_MAX_PIXELS", "-5")]), &[]);
        assert!(e.is_err());
        let e = Settings::load(None, env(&[("GRASPD_LOG_FORMAT", "xml")]), &[]);
        assert!(e.is_err());
    }

    #[test]
    fn required_keys_refuse_to_start_without_any_and_accept_some() {
        let keys = ("GRASPD_API_KEYS", "cell-a:0123456789abcdef");
        let e = Settings::load(None, env(&[("GRASPD_REQUIRE_API_KEYS", "true")]), &[])
            .expect_err("required keys but none");
        let text = e.to_string();
        assert!(
            text.contains("require_api_keys") && text.contains("GRASPD_API_KEYS"),
            "{text}"
        );
        assert!(!text.contains('\n'), "one line: {text}");
        // An empty list is no keys too.
        let empty = [("GRASPD_REQUIRE_API_KEYS", "1"), ("GRASPD_API_KEYS", "")];
        assert!(Settings::load(None, env(&empty), &[]).is_err());
        let s = Settings::load(None, env(&[("GRASPD_REQUIRE_API_KEYS", "true"), keys]), &[])
            .expect("required keys given");
        assert!(s.require_api_keys && s.api_keys.len() == 1);
        let s =
            Settings::load(None, env(&[("GRASPD_REQUIRE_API_KEYS", "false")]), &[]).expect("not required");
        assert!(!s.require_api_keys && s.api_keys.is_empty());
        let e = Settings::load(None, env(&[("GRASPD_REQUIRE_API_KEYS", "yes")]), &[]);
        assert!(
            e.expect_err("not a boolean")
                .to_string()
                .contains("true or false")
        );
    }
}
