//! The planning client: one frame -> `POST /v1/plan/stereo` (a stereo pair) or `POST /v1/plan/rgbd`
//! (colour + depth) -> a parsed grasp database, with timeouts, errors classified for retrying, and
//! the backoff schedule the control loop sleeps on.
//!
//! It asks for what the agent reads: the scene's `best` (as many as `best` says), so `max_valid=0`,
//! `max_rejected=0` and `rank_by=epsilon` unless the config says otherwise (the service then boxes
//! only the listed grasps). For a parallel hand it adds `fingers = 2` (every request) and
//! `max_opening_m` = the stroke less both clearances, the widest contact distance the jaws can
//! close on (the 3-D requests, which convert it per object at its depth); a three-finger hand's
//! requests carry neither. Which object ([`Choice`]): with no `[scene]` settings, the scene's best
//! of one 3-D request. With a pixel `target` inside the frame and no background, the 3-D request
//! asks `at=target` first; when no object is there (`no_object_at`), or the target is outside the
//! frame, or a `background` is configured (the stereo endpoint takes no background part yet), an
//! object search lists the objects (stereo: `/v1/plan` of the left image, its background, the
//! planar parameters; RGB-D: the RGB-D request without `at`, which plans every object standing on
//! the support plane), [`crate::target`] picks the nearest to the target (or, without one, the
//! object of the search's best grasp), and the 3-D request asks `at` a pixel deep inside it. With a
//! base-frame `target_m`: the 3-D request without `at` first, the object of its `scene` part whose
//! centroid lies nearest the point in the base frame, then the 3-D request with `at` inside it.
//!
//! Backoff is exponential with "equal jitter": after n consecutive failures the ceiling is
//! c_n = min(max, initial * 2^n) and the delay is uniform in [c_n / 2, c_n]. Half the ceiling keeps
//! a floor (no hot loop), the other half spreads robots that failed together (no thundering herd).
//! A `Retry-After` from the service raises the delay to at least what it asks for.

use crate::camera::{Frame, FrameImages};
use crate::config::{Calibration, Gripper, SceneConfig, ServiceConfig};
use crate::target::{interior_pixel, nearest_in_base, nearest_object, project_to_pixel};
use crate::wire::{GraspDatabase, Problem};
use nalgebra::{Isometry3, Point3};
use serde::Serialize;
use serde_json::{Map, Value};
use std::time::{Duration, Instant};
use thiserror::Error;

/// The contract version the agent reads.
pub const API_VERSION: &str = "2";

/// The stereo parameters, dropped from the object search (declared with the config, which refuses
/// the matcher's ones for an RGB-D camera).
pub use crate::config::{DEPTH_PARAMETER_NAMES, STEREO_PARAMETER_NAMES};

/// How the object of a plan was chosen (journaled with each decision).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "by", rename_all = "snake_case")]
pub enum Choice {
    /// No target: the scene's best grasps, as the service ranks them.
    SceneBest,
    /// The target lies inside an object: planned with `at` = the target's pixel.
    AtTarget { at: [u32; 2] },
    /// The object nearest the target in the object search, planned with `at` deep inside it.
    Nearest {
        object: u64,
        distance_px: f64,
        at: [u32; 2],
    },
    /// No target, a background: the object of the search's best grasp, planned with `at` inside it.
    SearchBest { object: u64, at: [u32; 2] },
    /// `target_m`: the object of the scene part whose base-frame centroid is nearest the point
    /// (`distance_m` away), planned with `at` inside it.
    NearestInBase {
        object: u64,
        distance_m: f64,
        at: [u32; 2],
    },
    /// The object search found no object.
    NoObject,
}

/// What the agent aims at (from `[scene]`).
#[derive(Clone, Debug, PartialEq)]
enum Target {
    /// The scene's best.
    None,
    /// A pixel of the left (or colour) image.
    Pixel([f64; 2]),
    /// A point of the robot base frame, and the hand-eye pose that maps centroids there.
    Base {
        point_base_m: Point3<f64>,
        base_from_camera: Isometry3<f64>,
    },
}

/// A database the service returned for one frame.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The service's `request_id` (or the one the agent sent, if the service echoed none).
    pub plan_id: String,
    pub frame_seq: u64,
    pub database: GraspDatabase,
    pub choice: Choice,
    /// Requests this plan took (1 to 3).
    pub requests: u32,
    /// First request sent to the last answer parsed.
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

/// One answer: the database and the request id it carries.
struct Answer {
    request_id: String,
    database: GraspDatabase,
}

#[derive(Clone, Debug)]
pub struct GraspdClient {
    http: reqwest::Client,
    base_url: String,
    api_key: Option<String>,
    /// The stereo head's calibration, JSON; None for an RGB-D camera.
    calibration_json: Option<String>,
    /// The `params` of the 3-D requests: the config's, plus the lean defaults.
    stereo_params: Map<String, Value>,
    /// The `params` of the object search on `/v1/plan`: the planar ones of `stereo_params`.
    search_params: Map<String, Value>,
    target: Target,
    /// The empty scene's picture for the object search of a stereo frame.
    background_png: Option<Vec<u8>>,
    /// The empty scene's depth (16-bit PNG), the `background` of every `/v1/plan/rgbd` request.
    empty_depth_png: Option<Vec<u8>>,
    request_timeout_ms: u64,
}

/// The pixel under `target` when it lies in a `width` x `height` frame.
fn pixel_in_frame(target: [f64; 2], width: u32, height: u32) -> Option<[u32; 2]> {
    let [x, y] = target.map(f64::floor);
    (x >= 0.0 && y >= 0.0 && x < f64::from(width) && y < f64::from(height)).then_some([x as u32, y as u32])
}

impl GraspdClient {
    /// `calibration`: the stereo head's (None for an RGB-D camera); `base_from_camera` maps the
    /// scene's centroids for `target_m`; `gripper` says how many contacts to plan.
    pub fn new(
        service: &ServiceConfig,
        calibration: Option<&Calibration>,
        scene: &SceneConfig,
        base_from_camera: &Isometry3<f64>,
        gripper: &Gripper,
        api_key: Option<String>,
    ) -> Result<Self, PlanError> {
        let build = |detail: String| PlanError::Build { detail };
        let http = reqwest::Client::builder()
            .timeout(Duration::from_millis(service.request_timeout_ms))
            .connect_timeout(Duration::from_millis(service.connect_timeout_ms))
            .user_agent(concat!("graspd-agent/", env!("CARGO_PKG_VERSION")))
            .build()
            .map_err(|e| build(e.to_string()))?;
        let calibration_json = calibration
            .map(|c| serde_json::to_string(c).map_err(|e| build(e.to_string())))
            .transpose()?;
        let mut stereo_params =
            match serde_json::to_value(&service.params).map_err(|e| build(e.to_string()))? {
                Value::Object(map) => map,
                other => return Err(build(format!("service.params is not a table: {other}"))),
            };
        for (name, value) in [
            ("max_valid", Value::from(0)),
            ("max_rejected", Value::from(0)),
            ("rank_by", Value::from("epsilon")),
        ] {
            stereo_params.entry(name).or_insert(value);
        }
        // The hand's, not the config's to override (it refuses these in service.params).
        if let Gripper::Parallel {
            max_opening_m,
            clearance_m,
        } = gripper
        {
            stereo_params.insert("fingers".into(), Value::from(2));
            stereo_params.insert(
                "max_opening_m".into(),
                Value::from(max_opening_m - 2.0 * clearance_m),
            );
        }
        let search_params = stereo_params
            .iter()
            .filter(|(name, _)| {
                !STEREO_PARAMETER_NAMES.contains(&name.as_str())
                    && !DEPTH_PARAMETER_NAMES.contains(&name.as_str())
            })
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let background = match &scene.background {
            Some(path) => Some(
                std::fs::read(path)
                    .map_err(|e| build(format!("scene.background {}: {e}", path.display())))?,
            ),
            None => None,
        };
        // An RGB-D camera's background is the empty scene's depth, sent with every frame.
        let (background_png, empty_depth_png) = if calibration.is_none() {
            if let (Some(bytes), Some(path)) = (&background, &scene.background) {
                crate::camera::pngs::check_gray16(bytes)
                    .map_err(|e| build(format!("scene.background {}: {e}", path.display())))?;
            }
            (None, background)
        } else {
            (background, None)
        };
        Ok(Self {
            http,
            base_url: service.url.trim_end_matches('/').to_string(),
            api_key,
            calibration_json,
            stereo_params,
            search_params,
            target: match (scene.target, scene.target_m) {
                (Some(pixel), _) => Target::Pixel(pixel),
                (None, Some(point)) => Target::Base {
                    point_base_m: Point3::from(point),
                    base_from_camera: *base_from_camera,
                },
                (None, None) => Target::None,
            },
            background_png,
            empty_depth_png,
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

    /// Plan one frame: choose the object (see the module doc) and plan it in 3-D.
    pub async fn plan(&self, frame: &Frame) -> Result<Plan, PlanError> {
        let sent = Instant::now();
        let pid = std::process::id();
        let seq = frame.seq;
        let finish = |answer: Answer, choice: Choice, requests: u32| Plan {
            plan_id: answer.request_id,
            frame_seq: seq,
            database: answer.database,
            choice,
            requests,
            latency: sent.elapsed(),
        };
        let no_object = |mut answer: Answer, requests: u32| {
            // Nothing to grasp: the search's answer (no object, so no grasp) is the plan.
            answer.database.best.clear();
            finish(answer, Choice::NoObject, requests)
        };
        if let Target::Base {
            point_base_m,
            base_from_camera,
        } = &self.target
        {
            let search = self
                .plan_3d(frame, None, format!("agent-scene-{pid}-{seq}"))
                .await?;
            let Some(scene) = &search.database.scene else {
                return Err(PlanError::Undecodable {
                    detail: "the answer has no `scene` part: [scene] target_m needs a graspd that \
                             reports the objects' 3-D centroids"
                        .into(),
                });
            };
            let chosen =
                nearest_in_base(&scene.objects, point_base_m, base_from_camera).and_then(|(o, d)| {
                    let planned = search.database.objects.iter().find(|p| p.id == o.id);
                    let projected = || {
                        let camera = scene.camera.as_ref()?;
                        project_to_pixel(camera, o.centroid_m?, frame.width_px, frame.height_px)
                    };
                    planned
                        .and_then(interior_pixel)
                        .or_else(projected)
                        .map(|at| (o.id, d, at))
                });
            let Some((object, distance_m, at)) = chosen else {
                return Ok(no_object(search, 1));
            };
            let answer = self
                .plan_3d(frame, Some(at), format!("agent-object-{pid}-{seq}"))
                .await?;
            let choice = Choice::NearestInBase {
                object,
                distance_m,
                at,
            };
            return Ok(finish(answer, choice, 2));
        }
        let pixel_target = match self.target {
            Target::Pixel(pixel) => Some(pixel),
            _ => None,
        };
        let mut requests = 0;
        if self.background_png.is_none() {
            let Some(target) = pixel_target else {
                let answer = self
                    .plan_3d(frame, None, format!("agent-frame-{pid}-{seq}"))
                    .await?;
                return Ok(finish(answer, Choice::SceneBest, 1));
            };
            if let Some(at) = pixel_in_frame(target, frame.width_px, frame.height_px) {
                let answer = self
                    .plan_3d(frame, Some(at), format!("agent-frame-{pid}-{seq}"))
                    .await?;
                requests += 1;
                if !answer.database.objects.is_empty() {
                    return Ok(finish(answer, Choice::AtTarget { at }, requests));
                }
            }
        }
        let search = self.search(frame, format!("agent-scene-{pid}-{seq}")).await?;
        requests += 1;
        let objects = &search.database.objects;
        let chosen = match pixel_target {
            Some(target) => nearest_object(objects, target).map(|(o, d)| (o, Some(d))),
            None => search
                .database
                .best
                .first()
                .and_then(|g| objects.iter().find(|o| o.id == g.object))
                .or(objects.first())
                .map(|o| (o, None)),
        };
        let Some((object, at)) = chosen.and_then(|(o, d)| interior_pixel(o).map(|at| ((o.id, d), at))) else {
            return Ok(no_object(search, requests));
        };
        let answer = self
            .plan_3d(frame, Some(at), format!("agent-object-{pid}-{seq}"))
            .await?;
        requests += 1;
        let choice = match object {
            (object, Some(distance_px)) => Choice::Nearest {
                object,
                distance_px,
                at,
            },
            (object, None) => Choice::SearchBest { object, at },
        };
        Ok(finish(answer, choice, requests))
    }

    /// The frame's 3-D request, with `at` when given: `/v1/plan/stereo` of a pair (with the
    /// config's calibration), `/v1/plan/rgbd` of colour + depth (with the frame's intrinsics).
    async fn plan_3d(
        &self,
        frame: &Frame,
        at: Option<[u32; 2]>,
        request_id: String,
    ) -> Result<Answer, PlanError> {
        use reqwest::multipart::Form;
        let mut params = self.stereo_params.clone();
        if let Some([x, y]) = at {
            params.insert("at".into(), Value::from(vec![x, y]));
        }
        match &frame.images {
            FrameImages::Stereo { left_png, right_png } => {
                let calibration = self.calibration_json.clone().ok_or_else(|| PlanError::Build {
                    detail: "a stereo frame needs the [calibration] of its head".into(),
                })?;
                let form = Form::new()
                    .part("left", png_part(left_png, "left.png")?)
                    .part("right", png_part(right_png, "right.png")?)
                    .part("calibration", json_part(calibration)?)
                    .part("params", json_part(Value::Object(params).to_string())?);
                self.send("/v1/plan/stereo", form, request_id).await
            }
            FrameImages::Rgbd {
                color_png,
                depth_png,
                camera_json,
                depth_scale_m,
            } => {
                // The depth's scale is the camera's (the config refuses it in service.params).
                params.insert("depth_scale_m".into(), Value::from(*depth_scale_m));
                let mut form = Form::new()
                    .part("color", png_part(color_png, "color.png")?)
                    .part("depth", png_part(depth_png, "depth.png")?)
                    .part("camera", json_part(camera_json.to_string())?);
                if let Some(empty) = &self.empty_depth_png {
                    form = form.part("background", png_part(empty, "empty-depth.png")?);
                }
                let form = form.part("params", json_part(Value::Object(params).to_string())?);
                self.send("/v1/plan/rgbd", form, request_id).await
            }
        }
    }

    /// The object search: `/v1/plan` of the left image (and the background) for a stereo frame;
    /// the RGB-D request without `at` (every object on the support plane) for colour + depth.
    async fn search(&self, frame: &Frame, request_id: String) -> Result<Answer, PlanError> {
        use reqwest::multipart::Form;
        let left_png = match &frame.images {
            FrameImages::Stereo { left_png, .. } => left_png,
            FrameImages::Rgbd { .. } => return self.plan_3d(frame, None, request_id).await,
        };
        let mut form = Form::new().part("image", png_part(left_png, "left.png")?);
        if let Some(background) = &self.background_png {
            form = form.part("background", png_part(background, "background.png")?);
        }
        let form = form.part(
            "params",
            json_part(Value::Object(self.search_params.clone()).to_string())?,
        );
        self.send("/v1/plan", form, request_id).await
    }

    async fn send(
        &self,
        path: &str,
        form: reqwest::multipart::Form,
        request_id: String,
    ) -> Result<Answer, PlanError> {
        let url = self.url(path);
        let mut request = self
            .http
            .post(&url)
            .header("x-request-id", &request_id)
            .header("accept", "application/json")
            .multipart(form);
        if let Some(key) = &self.api_key {
            request = request.bearer_auth(key);
        }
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
        // A server of another contract version would be read wrongly (v1 has no scene `best`).
        if let Some(version) = database.api_version.as_deref()
            && version != API_VERSION
        {
            return Err(PlanError::Undecodable {
                detail: format!("api_version {version:?}; this agent reads {API_VERSION:?}"),
            });
        }
        Ok(Answer {
            request_id: database.request_id.clone().unwrap_or(request_id),
            database,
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

fn png_part(bytes: &[u8], name: &'static str) -> Result<reqwest::multipart::Part, PlanError> {
    reqwest::multipart::Part::bytes(bytes.to_vec())
        .file_name(name)
        .mime_str("image/png")
        .map_err(|e| PlanError::Build {
            detail: e.to_string(),
        })
}

fn json_part(text: String) -> Result<reqwest::multipart::Part, PlanError> {
    reqwest::multipart::Part::text(text)
        .mime_str("application/json")
        .map_err(|e| PlanError::Build {
            detail: e.to_string(),
        })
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
    fn a_target_is_a_pixel_only_inside_the_frame() {
        assert_eq!(pixel_in_frame([10.7, 3.2], 20, 10), Some([10, 3]));
        assert_eq!(pixel_in_frame([19.99, 9.99], 20, 10), Some([19, 9]));
        assert_eq!(pixel_in_frame([20.0, 5.0], 20, 10), None);
        assert_eq!(pixel_in_frame([5.0, 10.0], 20, 10), None);
    }

    #[test]
    fn the_stereo_request_asks_for_only_the_best_and_the_search_drops_the_stereo_parameters() {
        let mut params = toml::Table::new();
        params.insert("friction".into(), toml::Value::Float(0.4));
        params.insert("finger_radius_m".into(), toml::Value::Float(0.004));
        params.insert("num_disparities".into(), toml::Value::Integer(64));
        params.insert("max_rejected".into(), toml::Value::Integer(3));
        let service = ServiceConfig {
            url: "http://127.0.0.1:1".into(),
            api_key: None,
            api_key_env: None,
            request_timeout_ms: 1000,
            connect_timeout_ms: 100,
            initial_backoff_ms: 10,
            max_backoff_ms: 100,
            params,
        };
        let calibration = Calibration {
            fx: 1.0,
            fy: 1.0,
            cx: 0.0,
            cy: 0.0,
            baseline_m: 0.1,
            doffs_px: 0.0,
        };
        let client = GraspdClient::new(
            &service,
            Some(&calibration),
            &SceneConfig::default(),
            &Isometry3::identity(),
            &Gripper::ThreeFinger { max_aperture_m: 0.1 },
            None,
        )
        .expect("client");
        let names = |m: &Map<String, Value>| {
            let mut names: Vec<String> = m.keys().cloned().collect();
            names.sort();
            names
        };
        assert_eq!(
            names(&client.stereo_params),
            [
                "finger_radius_m",
                "friction",
                "max_rejected",
                "max_valid",
                "num_disparities",
                "rank_by"
            ]
        );
        assert_eq!(client.stereo_params["max_valid"], 0);
        assert_eq!(client.stereo_params["rank_by"], "epsilon");
        // The config's own value wins over the lean default.
        assert_eq!(client.stereo_params["max_rejected"], 3);
        assert_eq!(
            names(&client.search_params),
            ["friction", "max_rejected", "max_valid", "rank_by"]
        );
        let parallel = GraspdClient::new(
            &service,
            Some(&calibration),
            &SceneConfig::default(),
            &Isometry3::identity(),
            &Gripper::Parallel {
                max_opening_m: 0.1,
                clearance_m: 0.01,
            },
            None,
        )
        .expect("parallel client");
        // Two fingers everywhere; the widest contact distance (stroke less both clearances) on
        // the 3-D request only (a depth parameter: /v1/plan takes none).
        assert_eq!(parallel.stereo_params["fingers"], 2);
        assert!((parallel.stereo_params["max_opening_m"].as_f64().unwrap_or(0.0) - 0.08).abs() < 1e-12);
        assert_eq!(parallel.search_params["fingers"], 2);
        assert!(!parallel.search_params.contains_key("max_opening_m"));
        let missing = SceneConfig {
            background: Some("/nonexistent/empty.png".into()),
            ..SceneConfig::default()
        };
        let err = GraspdClient::new(
            &service,
            Some(&calibration),
            &missing,
            &Isometry3::identity(),
            &Gripper::ThreeFinger { max_aperture_m: 0.1 },
            None,
        )
        .expect_err("no background file");
        assert!(
            err.to_string()
                .contains("scene.background /nonexistent/empty.png"),
            "{err}"
        );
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
