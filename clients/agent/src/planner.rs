//! The planning client: one stereo frame -> `POST /v1/plan/stereo` -> a parsed grasp database, with
//! timeouts, errors classified for retrying, and the backoff schedule the control loop sleeps on.
//!
//! Backoff is exponential with "equal jitter": after n consecutive failures the ceiling is
//! c_n = min(max, initial * 2^n) and the delay is uniform in [c_n / 2, c_n]. Half the ceiling keeps
//! a floor (no hot loop), the other half spreads robots that failed together (no thundering herd).
//! A `Retry-After` from the service raises the delay to at least what it asks for.

use crate::camera::StereoFrame;
use crate::config::{Calibration, ServiceConfig};
use crate::wire::{GraspDatabase, Problem};
use std::time::{Duration, Instant};
use thiserror::Error;

/// A database the service returned for one frame.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The service's `request_id` (or the one the agent sent, if the service echoed none).
    pub plan_id: String,
    pub frame_seq: u64,
    pub database: GraspDatabase,
    /// Request sent to answer parsed.
    pub latency: Duration,
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum PlanError {
    #[error("cannot reach the service at {url}: {detail}")]
    Unreachable { url: String, detail: String },
    #[error("the service did not answer within {after_ms} ms")]
    Timeout { after_ms: u64 },
    #[error("the service answered {status} ({code}): {detail}")]
    Refused {
        status: u16,
        code: String,
        detail: String,
        retry_after: Option<Duration>,
    },
    #[error("the service's answer is not a grasp database: {detail}")]
    Undecodable { detail: String },
    #[error("cannot build the planning client: {detail}")]
    Build { detail: String },
}

impl PlanError {
    /// Whether trying again later can succeed (network trouble, overload, server faults).
    pub fn is_retryable(&self) -> bool {
        match self {
            Self::Unreachable { .. } | Self::Timeout { .. } => true,
            Self::Refused { status, .. } => *status >= 500 || *status == 408 || *status == 429,
            Self::Undecodable { .. } | Self::Build { .. } => false,
        }
    }

    /// What the service asked for with `Retry-After`.
    pub fn retry_after(&self) -> Option<Duration> {
        match self {
            Self::Refused { retry_after, .. } => *retry_after,
            _ => None,
        }
    }

    /// A stable short name for logs, the journal and the status counts.
    pub fn code(&self) -> String {
        match self {
            Self::Unreachable { .. } => "unreachable".into(),
            Self::Timeout { .. } => "timeout".into(),
            Self::Refused { code, .. } => code.clone(),
            Self::Undecodable { .. } => "undecodable_answer".into(),
            Self::Build { .. } => "client_build".into(),
        }
    }
}

#[derive(Clone, Debug)]
pub struct GraspdClient {
    http: reqwest::Client,
    base_url: String,
    api_key: Option<String>,
    calibration_json: String,
    params_json: Option<String>,
    request_timeout_ms: u64,
}

impl GraspdClient {
    pub fn new(
        service: &ServiceConfig,
        calibration: &Calibration,
        api_key: Option<String>,
    ) -> Result<Self, PlanError> {
        let build = |detail: String| PlanError::Build { detail };
        let http = reqwest::Client::builder()
            .timeout(Duration::from_millis(service.request_timeout_ms))
            .connect_timeout(Duration::from_millis(service.connect_timeout_ms))
            .user_agent(concat!("graspd-agent/", env!("CARGO_PKG_VERSION")))
            .build()
            .map_err(|e| build(e.to_string()))?;
        let calibration_json = serde_json::to_string(calibration).map_err(|e| build(e.to_string()))?;
        let params_json = if service.params.is_empty() {
            None
        } else {
            Some(serde_json::to_string(&service.params).map_err(|e| build(e.to_string()))?)
        };
        Ok(Self {
            http,
            base_url: service.url.trim_end_matches('/').to_string(),
            api_key,
            calibration_json,
            params_json,
            request_timeout_ms: service.request_timeout_ms,
        })
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base_url)
    }

    fn classify(&self, url: &str, e: reqwest::Error) -> PlanError {
        if e.is_timeout() {
            PlanError::Timeout {
                after_ms: self.request_timeout_ms,
            }
        } else {
            // Walk the source chain: reqwest's own message ("error sending request") hides the cause.
            let mut detail = e.to_string();
            let mut source = std::error::Error::source(&e);
            while let Some(s) = source {
                detail = format!("{detail}: {s}");
                source = s.source();
            }
            PlanError::Unreachable {
                url: url.to_string(),
                detail,
            }
        }
    }

    /// Plan one frame.
    pub async fn plan(&self, frame: &StereoFrame) -> Result<Plan, PlanError> {
        use reqwest::multipart::{Form, Part};
        let png = |bytes: &[u8], name: &'static str| {
            Part::bytes(bytes.to_vec())
                .file_name(name)
                .mime_str("image/png")
                .map_err(|e| PlanError::Build {
                    detail: e.to_string(),
                })
        };
        let json = |text: &str| {
            Part::text(text.to_string())
                .mime_str("application/json")
                .map_err(|e| PlanError::Build {
                    detail: e.to_string(),
                })
        };
        let mut form = Form::new()
            .part("left", png(&frame.left_png, "left.png")?)
            .part("right", png(&frame.right_png, "right.png")?)
            .part("calibration", json(&self.calibration_json)?);
        if let Some(params) = &self.params_json {
            form = form.part("params", json(params)?);
        }
        let url = self.url("/v1/plan/stereo");
        let request_id = format!("agent-frame-{}-{}", std::process::id(), frame.seq);
        let mut request = self
            .http
            .post(&url)
            .header("x-request-id", &request_id)
            .header("accept", "application/json")
            .multipart(form);
        if let Some(key) = &self.api_key {
            request = request.bearer_auth(key);
        }
        let sent = Instant::now();
        let response = request.send().await.map_err(|e| self.classify(&url, e))?;
        let status = response.status();
        let retry_after = response
            .headers()
            .get("retry-after")
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.trim().parse::<u64>().ok())
            .map(Duration::from_secs);
        let body = response.bytes().await.map_err(|e| self.classify(&url, e))?;
        if !status.is_success() {
            let problem: Problem = serde_json::from_slice(&body).unwrap_or_default();
            let text = String::from_utf8_lossy(&body);
            return Err(PlanError::Refused {
                status: status.as_u16(),
                code: problem
                    .code
                    .unwrap_or_else(|| format!("http_{}", status.as_u16())),
                detail: problem
                    .detail
                    .or(problem.title)
                    .unwrap_or_else(|| text.chars().take(200).collect()),
                retry_after,
            });
        }
        let database: GraspDatabase = serde_json::from_slice(&body).map_err(|e| PlanError::Undecodable {
            detail: e.to_string(),
        })?;
        Ok(Plan {
            plan_id: database.request_id.clone().unwrap_or(request_id),
            frame_seq: frame.seq,
            database,
            latency: sent.elapsed(),
        })
    }

    /// `GET /healthz` (for `check`): the body on 200.
    pub async fn health(&self) -> Result<String, PlanError> {
        let url = self.url("/healthz");
        let response = self
            .http
            .get(&url)
            .send()
            .await
            .map_err(|e| self.classify(&url, e))?;
        let status = response.status();
        let text = response.text().await.map_err(|e| self.classify(&url, e))?;
        if status.is_success() {
            Ok(text)
        } else {
            Err(PlanError::Refused {
                status: status.as_u16(),
                code: format!("http_{}", status.as_u16()),
                detail: text.chars().take(200).collect(),
                retry_after: None,
            })
        }
    }
}

/// The retry schedule (see the module doc).
#[derive(Clone, Debug)]
pub struct Backoff {
    initial: Duration,
    max: Duration,
    failures: u32,
    rng_state: u64,
}

impl Backoff {
    pub fn new(initial: Duration, max: Duration) -> Self {
        use std::hash::{BuildHasher, RandomState};
        let seed = RandomState::new().hash_one(std::process::id());
        Self::with_seed(initial, max, seed)
    }

    /// A reproducible schedule (tests).
    pub fn with_seed(initial: Duration, max: Duration, seed: u64) -> Self {
        Self {
            initial,
            max: max.max(initial),
            failures: 0,
            rng_state: seed,
        }
    }

    /// Consecutive failures so far.
    pub fn failures(&self) -> u32 {
        self.failures
    }

    /// The ceiling c_n of the current failure count.
    pub fn ceiling(&self) -> Duration {
        let factor = 1u32.checked_shl(self.failures.min(31)).unwrap_or(u32::MAX);
        self.initial.saturating_mul(factor).min(self.max)
    }

    /// The delay before the next attempt, after one more failure; at least `at_least`.
    pub fn next_delay(&mut self, at_least: Option<Duration>) -> Duration {
        let ceiling = self.ceiling();
        self.failures = self.failures.saturating_add(1);
        let half = ceiling / 2;
        let spread_ns = (ceiling - half).as_nanos() as u64;
        let jitter = Duration::from_nanos(if spread_ns == 0 {
            0
        } else {
            self.next_random() % (spread_ns + 1)
        });
        (half + jitter).max(at_least.unwrap_or(Duration::ZERO))
    }

    /// A success: the next failure starts again from `initial`.
    pub fn reset(&mut self) {
        self.failures = 0;
    }

    /// splitmix64: small, fast, and good enough to decorrelate retries.
    fn next_random(&mut self) -> u64 {
        self.rng_state = self.rng_state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.rng_state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn backoff_doubles_up_to_the_maximum_then_resets() {
        let mut b = Backoff::with_seed(Duration::from_millis(100), Duration::from_millis(1000), 7);
        let ceilings: Vec<u128> = (0..6)
            .map(|_| {
                let c = b.ceiling().as_millis();
                b.next_delay(None);
                c
            })
            .collect();
        assert_eq!(ceilings, [100, 200, 400, 800, 1000, 1000]);
        b.reset();
        assert_eq!(b.ceiling(), Duration::from_millis(100));
    }

    #[test]
    fn retry_after_raises_the_delay() {
        let mut b = Backoff::with_seed(Duration::from_millis(10), Duration::from_millis(20), 1);
        assert_eq!(b.next_delay(Some(Duration::from_secs(2))), Duration::from_secs(2));
    }

    #[test]
    fn server_faults_and_overload_are_retryable_client_faults_are_not() {
        let refused = |status| PlanError::Refused {
            status,
            code: "x".into(),
            detail: String::new(),
            retry_after: None,
        };
        assert!(refused(503).is_retryable());
        assert!(refused(429).is_retryable());
        assert!(!refused(400).is_retryable());
        assert!(!refused(401).is_retryable());
        assert!(PlanError::Timeout { after_ms: 1 }.is_retryable());
    }

    proptest! {
        #[test]
        fn every_delay_lies_between_half_the_ceiling_and_the_ceiling(
            seed in any::<u64>(), initial_ms in 1u64..1000, max_ms in 1u64..60_000, n in 0usize..40
        ) {
            let mut b = Backoff::with_seed(Duration::from_millis(initial_ms), Duration::from_millis(max_ms), seed);
            for _ in 0..n {
                let ceiling = b.ceiling();
                let d = b.next_delay(None);
                prop_assert!(d >= ceiling / 2 && d <= ceiling, "delay {d:?} outside [{:?}, {ceiling:?}]", ceiling / 2);
                prop_assert!(ceiling <= Duration::from_millis(max_ms.max(initial_ms)));
                prop_assert!(b.ceiling() >= ceiling);
            }
        }
    }
}
