//! The agent's typed configuration (one TOML file): parsed once at the boundary, unknown keys rejected,
//! every number validated before any driver is built.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::Deserialize;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use thiserror::Error;

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AgentConfig {
    pub service: ServiceConfig,
    /// The rectified stereo head; the stereo cameras need it, an `rgbd_replay` camera takes none
    /// (its intrinsics come with its frames).
    #[serde(default)]
    pub calibration: Option<Calibration>,
    pub camera: CameraConfig,
    pub hand_eye: HandEye,
    pub hand: HandConfig,
    pub safety: SafetyConfig,
    pub journal: JournalConfig,
    /// Which object to grasp and the empty scene's picture; optional.
    #[serde(default)]
    pub scene: SceneConfig,
    #[serde(default)]
    pub status: StatusConfig,
    #[serde(default)]
    pub log: LogConfig,
}

/// Where the planning service is and how to talk to it.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ServiceConfig {
    /// Base URL, e.g. `http://10.0.0.5:8080`.
    pub url: String,
    /// API key sent as `Authorization: Bearer ...`. Prefer `api_key_env` so keys stay out of files.
    #[serde(default)]
    pub api_key: Option<String>,
    /// Name of an environment variable holding the API key.
    #[serde(default)]
    pub api_key_env: Option<String>,
    /// Whole-request timeout of one attempt, ms. Default 10000.
    #[serde(default = "default_request_timeout_ms")]
    pub request_timeout_ms: u64,
    /// TCP connect timeout, ms. Default 1000.
    #[serde(default = "default_connect_timeout_ms")]
    pub connect_timeout_ms: u64,
    /// First retry delay, ms; doubles per failure up to `max_backoff_ms`. Default 100.
    #[serde(default = "default_initial_backoff_ms")]
    pub initial_backoff_ms: u64,
    /// Longest retry delay, ms. Default 5000.
    #[serde(default = "default_max_backoff_ms")]
    pub max_backoff_ms: u64,
    /// Planning parameters sent as the `params` part (e.g. `friction`, `finger_radius_m`, `best`).
    /// The agent adds `max_valid = 0`, `max_rejected = 0` and `rank_by = "epsilon"` unless named
    /// here (it reads only `best`); `at` and `objects` are the agent's to set (see [`SceneConfig`]).
    #[serde(default)]
    pub params: toml::Table,
}

/// Which object the agent grasps, and the picture of the empty scene.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// `[x, y]`, px in the left (or colour) image: grasp the object nearest this point (by the
    /// distance to its outline, 0 inside). Without it (and without `target_m`), the scene's best grasp.
    #[serde(default)]
    pub target: Option<[f64; 2]>,
    /// `[x, y, z]`, m in the robot base frame: grasp the object whose 3-D centroid (the answer's
    /// `scene.objects[].centroid_m`, mapped by `base_from_camera`) is nearest this point. Not with
    /// `target`.
    #[serde(default)]
    pub target_m: Option<[f64; 3]>,
    /// A picture of the empty table, tray or tote from the left camera (same size as its frames),
    /// sent as the `background` part of the object search on `/v1/plan` with every frame. For an
    /// RGB-D camera, the empty scene's depth (16-bit grey PNG, the camera's size and scale), sent
    /// as the `background` of every `/v1/plan/rgbd` request: only what stands in front of it is an
    /// object.
    #[serde(default)]
    pub background: Option<PathBuf>,
}

/// The stereo matcher's parameters of `/v1/plan/stereo`, which `/v1/plan` and `/v1/plan/rgbd` do
/// not take (graspd's `stereo::params::STEREO_PARAMETERS`; a contract test keeps the two in step):
/// dropped from the object search.
pub const STEREO_PARAMETER_NAMES: [&str; 10] = [
    "min_disparity",
    "num_disparities",
    "block_size",
    "p1",
    "p2",
    "uniqueness_pct",
    "lr_max_diff",
    "speckle_window_px",
    "fill_invalid",
    "roi_margin_px",
];

/// The depth parameters of `/v1/plan/stereo` and `/v1/plan/rgbd`, which `/v1/plan` does not take
/// (graspd's `scene::depth::DEPTH_PARAMETERS`, kept in step by the same contract test): dropped
/// from the object search too.
pub const DEPTH_PARAMETER_NAMES: [&str; 4] =
    ["finger_radius_m", "max_opening_m", "min_height_m", "max_height_m"];

fn default_request_timeout_ms() -> u64 {
    10_000
}
fn default_connect_timeout_ms() -> u64 {
    1_000
}
fn default_initial_backoff_ms() -> u64 {
    100
}
fn default_max_backoff_ms() -> u64 {
    5_000
}

/// The rectified stereo head: the `calibration` part of `/v1/plan/stereo`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub baseline_m: f64,
    #[serde(default)]
    pub doffs_px: f64,
}

/// One frame source.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CameraConfig {
    /// A folder of `*left*.png` / `*right*.png` pairs, or of side-by-side frames, looped.
    Replay {
        folder: PathBuf,
        /// Frames per second. Default 5.
        #[serde(default = "default_rate_hz")]
        rate_hz: f64,
        /// `pairs` (default) or `side_by_side`.
        #[serde(default)]
        layout: Layout,
    },
    /// Snapshot URLs: two cameras (`left_url`, `right_url`) or one side-by-side camera (`url`).
    Http {
        #[serde(default)]
        left_url: Option<String>,
        #[serde(default)]
        right_url: Option<String>,
        #[serde(default)]
        url: Option<String>,
        #[serde(default = "default_rate_hz")]
        rate_hz: f64,
        #[serde(default = "default_snapshot_timeout_ms")]
        timeout_ms: u64,
    },
    /// A folder of recorded RGB-D frames, looped: each colour PNG (a file name with `color` or
    /// `rgb` in it) with the 16-bit depth PNG of the same folder whose name has `depth` there
    /// instead, and the colour camera's intrinsics (see [`crate::camera::rgbd_replay`]).
    RgbdReplay {
        folder: PathBuf,
        /// The intrinsics JSON (`{fx, fy, cx, cy}` or a ROS CameraInfo with `K`) of every frame.
        /// Default: the `camera.json` beside each frame, else the folder's own.
        #[serde(default)]
        camera_json: Option<PathBuf>,
        /// Metres per depth unit. Default 0.001 (millimetres).
        #[serde(default = "default_depth_scale_m")]
        depth_scale_m: f64,
        /// Frames per second. Default 5.
        #[serde(default = "default_rate_hz")]
        rate_hz: f64,
    },
    /// V4L2 cameras (Linux; the source needs `--features v4l2`): two devices (`left_device`,
    /// `right_device`) or one side-by-side device (`device`, `width` counts both halves).
    V4l2 {
        #[serde(default)]
        left_device: Option<PathBuf>,
        #[serde(default)]
        right_device: Option<PathBuf>,
        #[serde(default)]
        device: Option<PathBuf>,
        width: u32,
        height: u32,
        /// Frame rate asked of the camera. The driver's current rate when absent.
        #[serde(default)]
        fps: Option<u32>,
        /// `GREY` (default) or `YUYV`; either becomes an 8-bit grey image.
        #[serde(default)]
        pixel_format: PixelFormat,
        /// How often the agent takes a frame. Default 5.
        #[serde(default = "default_rate_hz")]
        rate_hz: f64,
    },
}

impl CameraConfig {
    /// Whether frames are colour + depth (planned on `/v1/plan/rgbd`) rather than stereo pairs.
    pub fn is_rgbd(&self) -> bool {
        matches!(self, CameraConfig::RgbdReplay { .. })
    }
}

/// The raw pixel layouts the V4L2 source converts to 8-bit grey, named by their V4L2 fourcc.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum PixelFormat {
    /// One luma byte per pixel.
    #[default]
    #[serde(rename = "GREY")]
    Grey,
    /// 4:2:2, Y0 U Y1 V per two pixels.
    #[serde(rename = "YUYV")]
    Yuyv,
}

impl PixelFormat {
    /// The V4L2 fourcc.
    pub fn fourcc(self) -> [u8; 4] {
        match self {
            PixelFormat::Grey => *b"GREY",
            PixelFormat::Yuyv => *b"YUYV",
        }
    }

    /// Bytes per pixel in a packed row (YUYV: 4 bytes per 2 pixels).
    pub fn bytes_per_pixel(self) -> usize {
        match self {
            PixelFormat::Grey => 1,
            PixelFormat::Yuyv => 2,
        }
    }
}

fn default_rate_hz() -> f64 {
    5.0
}
fn default_depth_scale_m() -> f64 {
    0.001
}
fn default_snapshot_timeout_ms() -> u64 {
    2_000
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    #[default]
    Pairs,
    SideBySide,
}

/// The hand-eye calibration: the pose of the rectified left camera's optical frame in the robot base.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HandEye {
    pub base_from_camera: PoseConfig,
}

/// A rigid pose: translation in metres and exactly one of a unit quaternion or roll-pitch-yaw.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PoseConfig {
    pub translation_m: [f64; 3],
    /// `[x, y, z, w]`, normalised to within 1e-6.
    #[serde(default)]
    pub quaternion_xyzw: Option<[f64; 4]>,
    /// Roll, pitch, yaw about fixed x, y, z (R = Rz(yaw) Ry(pitch) Rx(roll)), radians.
    #[serde(default)]
    pub rpy_rad: Option<[f64; 3]>,
}

impl PoseConfig {
    /// The isometry `base_from_camera` (maps camera coordinates into base coordinates).
    pub fn isometry(&self) -> Result<Isometry3<f64>, ConfigError> {
        let bad = |detail: String| ConfigError::Invalid {
            key: "hand_eye.base_from_camera".into(),
            detail,
        };
        if self.translation_m.iter().any(|v| !v.is_finite()) {
            return Err(bad("translation_m must be finite".into()));
        }
        let rotation = match (self.quaternion_xyzw, self.rpy_rad) {
            (Some([x, y, z, w]), None) => {
                let q = Quaternion::new(w, x, y, z);
                let norm = q.norm();
                if !norm.is_finite() || (norm - 1.0).abs() > 1e-6 {
                    return Err(bad(format!(
                        "quaternion_xyzw has norm {norm:.9}; it must be a unit quaternion (within 1e-6)"
                    )));
                }
                UnitQuaternion::from_quaternion(q)
            }
            (None, Some([roll, pitch, yaw])) => {
                if ![roll, pitch, yaw].iter().all(|v| v.is_finite()) {
                    return Err(bad("rpy_rad must be finite".into()));
                }
                UnitQuaternion::from_euler_angles(roll, pitch, yaw)
            }
            _ => return Err(bad("give exactly one of quaternion_xyzw or rpy_rad".into())),
        };
        let [x, y, z] = self.translation_m;
        Ok(Isometry3::from_parts(Translation3::new(x, y, z), rotation))
    }
}

/// The hand driver and the hand's geometry. `kind` says which keys the geometry takes:
/// `three_finger` (the default) `max_aperture_m`; `parallel` `max_opening_m` and `clearance_m`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HandConfig {
    pub driver: HandDriverConfig,
    /// `three_finger` (default) or `parallel` (a parallel-jaw gripper).
    #[serde(default)]
    pub kind: HandKind,
    /// Three-finger hand: widest span between two fingertips, m. Required for it, refused for a
    /// parallel hand.
    #[serde(default)]
    pub max_aperture_m: Option<f64>,
    /// Parallel hand: the jaws' stroke (widest opening), m. Required for it, refused for a
    /// three-finger hand.
    #[serde(default)]
    pub max_opening_m: Option<f64>,
    /// Parallel hand: free space each jaw keeps from its contact before closing, m. Default 0.01;
    /// refused for a three-finger hand.
    #[serde(default)]
    pub clearance_m: Option<f64>,
    /// Distance of the pre-grasp pose from the grasp centre, back along the approach, m. Default 0.05.
    #[serde(default = "default_standoff_m")]
    pub standoff_m: f64,
    /// Longest wait for an acknowledgement (a grasp's ack comes when the motion is done), ms. Default 5000.
    #[serde(default = "default_ack_timeout_ms")]
    pub ack_timeout_ms: u64,
    /// Heartbeat period, ms. Default 200.
    #[serde(default = "default_heartbeat_interval_ms")]
    pub heartbeat_interval_ms: u64,
    /// Longest wait for a heartbeat's ack, ms. Default 500.
    #[serde(default = "default_heartbeat_timeout_ms")]
    pub heartbeat_timeout_ms: u64,
    /// Consecutive answered heartbeats that end a watchdog pause. Default 3.
    #[serde(default = "default_recover_after")]
    pub recover_after_heartbeats: u32,
}

/// Which hand the agent drives.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum HandKind {
    /// Thumb and two fingers: grasps of three contacts.
    #[default]
    ThreeFinger,
    /// A parallel-jaw gripper: grasps of two contacts (`fingers = 2` on the service).
    Parallel,
}

/// The validated geometry of the configured hand (see [`HandConfig::gripper`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gripper {
    ThreeFinger { max_aperture_m: f64 },
    Parallel { max_opening_m: f64, clearance_m: f64 },
}

impl Gripper {
    /// The number of contacts of the grasps this hand takes.
    pub fn contacts(&self) -> usize {
        match self {
            Self::ThreeFinger { .. } => 3,
            Self::Parallel { .. } => 2,
        }
    }

    /// The hand's name in checks and messages: `three_finger` or `parallel`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::ThreeFinger { .. } => "three_finger",
            Self::Parallel { .. } => "parallel",
        }
    }

    /// The three-finger hand's aperture (what its grasp command opens to); 0 for a parallel hand,
    /// whose command carries its own openings.
    pub fn aperture_m(&self) -> f64 {
        match self {
            Self::ThreeFinger { max_aperture_m } => *max_aperture_m,
            Self::Parallel { .. } => 0.0,
        }
    }
}

/// The default `clearance_m` of a parallel hand, m.
pub const DEFAULT_CLEARANCE_M: f64 = 0.01;

impl HandConfig {
    /// The hand's geometry by its kind, or which key is missing, wrong or out of place.
    pub fn gripper(&self) -> Result<Gripper, ConfigError> {
        let invalid = |key: &str, detail: String| ConfigError::Invalid {
            key: format!("hand.{key}"),
            detail,
        };
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(invalid(key, format!("{v} must be positive and finite")))
            }
        };
        match self.kind {
            HandKind::ThreeFinger => {
                for (key, given) in [
                    ("max_opening_m", self.max_opening_m.is_some()),
                    ("clearance_m", self.clearance_m.is_some()),
                ] {
                    if given {
                        return Err(invalid(
                            key,
                            "a parallel hand's key: a three_finger hand takes max_aperture_m (set kind = \"parallel\" for a parallel-jaw gripper)".into(),
                        ));
                    }
                }
                let max_aperture_m = self.max_aperture_m.ok_or_else(|| {
                    invalid(
                        "max_aperture_m",
                        "a three_finger hand needs its aperture, m".into(),
                    )
                })?;
                Ok(Gripper::ThreeFinger {
                    max_aperture_m: positive("max_aperture_m", max_aperture_m)?,
                })
            }
            HandKind::Parallel => {
                if self.max_aperture_m.is_some() {
                    return Err(invalid(
                        "max_aperture_m",
                        "a three_finger hand's key: a parallel hand takes max_opening_m (its stroke) and clearance_m".into(),
                    ));
                }
                let max_opening_m = self.max_opening_m.ok_or_else(|| {
                    invalid(
                        "max_opening_m",
                        "a parallel hand needs its stroke (widest opening), m".into(),
                    )
                })?;
                let max_opening_m = positive("max_opening_m", max_opening_m)?;
                let clearance_m = self.clearance_m.unwrap_or(DEFAULT_CLEARANCE_M);
                if !(clearance_m.is_finite() && clearance_m >= 0.0 && 2.0 * clearance_m < max_opening_m) {
                    return Err(invalid(
                        "clearance_m",
                        format!(
                            "{clearance_m} must be >= 0 and leave room: 2 * clearance_m < max_opening_m ({max_opening_m})"
                        ),
                    ));
                }
                Ok(Gripper::Parallel {
                    max_opening_m,
                    clearance_m,
                })
            }
        }
    }
}

fn default_standoff_m() -> f64 {
    0.05
}
fn default_ack_timeout_ms() -> u64 {
    5_000
}
fn default_heartbeat_interval_ms() -> u64 {
    200
}
fn default_heartbeat_timeout_ms() -> u64 {
    500
}
fn default_recover_after() -> u32 {
    3
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum HandDriverConfig {
    /// In process: acknowledges everything and records the commands (dry runs). A struct variant,
    /// not a unit one: serde ignores unknown keys next to the tag of a unit variant.
    Sim {},
    /// Newline-delimited JSON over TCP to a hand controller.
    Tcp { address: String },
    /// The same protocol over a serial port (feature `serial`).
    Serial {
        path: String,
        #[serde(default = "default_baud")]
        baud: u32,
    },
}

fn default_baud() -> u32 {
    115_200
}

/// The limits every grasp must meet before it reaches the hand.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// Minimum `quality.epsilon_l1` (the L1 grasp quality of the service). Default 0.
    #[serde(default)]
    pub min_epsilon: f64,
    /// Minimum `quality.min_independent_range_px` (the positioning tolerance of the worst finger), px.
    #[serde(default)]
    pub min_independent_range_px: f64,
    /// Oldest plan acted on, measured from the frame's capture, ms.
    pub max_plan_age_ms: u64,
    /// The workspace box in the base frame, m: every contact and the pre-grasp position must lie inside.
    pub workspace_min_m: [f64; 3],
    pub workspace_max_m: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JournalConfig {
    /// Append-only JSON-lines file; created if missing.
    pub path: PathBuf,
}

#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StatusConfig {
    /// Address of the status endpoint (`/healthz`). None: no endpoint.
    #[serde(default)]
    pub listen: Option<SocketAddr>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LogConfig {
    /// `text` or `json`.
    #[serde(default)]
    pub format: LogFormat,
    /// A tracing filter. Default `info`.
    #[serde(default = "default_log_filter")]
    pub filter: String,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self {
            format: LogFormat::Text,
            filter: default_log_filter(),
        }
    }
}

fn default_log_filter() -> String {
    "info".into()
}

#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    #[default]
    Text,
    Json,
}

#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("cannot read config {path}: {detail}")]
    Read { path: String, detail: String },
    #[error("config {path}: {detail}")]
    Parse { path: String, detail: String },
    #[error("config key {key}: {detail}")]
    Invalid { key: String, detail: String },
}

impl AgentConfig {
    /// Read, parse and validate a config file. Relative paths inside it are taken from its folder.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
            path: path.display().to_string(),
            detail: e.to_string(),
        })?;
        let mut config = Self::parse(&text).map_err(|e| match e {
            ConfigError::Parse { detail, .. } => ConfigError::Parse {
                path: path.display().to_string(),
                detail,
            },
            other => other,
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        config.resolve_relative_paths(base);
        Ok(config)
    }

    /// Parse and validate TOML text.
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: "<text>".into(),
            detail: e.to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    fn resolve_relative_paths(&mut self, base: &Path) {
        match &mut self.camera {
            CameraConfig::Replay { folder, .. } => {
                if folder.is_relative() {
                    *folder = base.join(&*folder);
                }
            }
            CameraConfig::RgbdReplay {
                folder, camera_json, ..
            } => {
                if folder.is_relative() {
                    *folder = base.join(&*folder);
                }
                if let Some(path) = camera_json
                    && path.is_relative()
                {
                    *path = base.join(&*path);
                }
            }
            CameraConfig::Http { .. } | CameraConfig::V4l2 { .. } => {}
        }
        if self.journal.path.is_relative() {
            self.journal.path = base.join(&self.journal.path);
        }
        if let Some(background) = &mut self.scene.background
            && background.is_relative()
        {
            *background = base.join(&*background);
        }
    }

    /// The API key: `api_key`, else the variable named by `api_key_env` (which must then be set).
    pub fn api_key(&self) -> Result<Option<String>, ConfigError> {
        match (&self.service.api_key, &self.service.api_key_env) {
            (Some(key), _) => Ok(Some(key.clone())),
            (None, Some(var)) => std::env::var(var).map(Some).map_err(|_| ConfigError::Invalid {
                key: "service.api_key_env".into(),
                detail: format!("environment variable {var} is not set"),
            }),
            (None, None) => Ok(None),
        }
    }

    /// Every check a value can fail without touching the network or the hardware.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let invalid = |key: &str, detail: String| {
            Err(ConfigError::Invalid {
                key: key.into(),
                detail,
            })
        };
        let s = &self.service;
        if !(s.url.starts_with("http://") || s.url.starts_with("https://")) {
            return invalid(
                "service.url",
                format!("{:?} must start with http:// or https://", s.url),
            );
        }
        if s.api_key.is_some() && s.api_key_env.is_some() {
            return invalid("service.api_key", "give api_key or api_key_env, not both".into());
        }
        if s.request_timeout_ms == 0 || s.connect_timeout_ms == 0 {
            return invalid("service.request_timeout_ms", "timeouts must be positive".into());
        }
        if s.initial_backoff_ms == 0 || s.max_backoff_ms < s.initial_backoff_ms {
            return invalid(
                "service.max_backoff_ms",
                format!(
                    "need 0 < initial_backoff_ms ({}) <= max_backoff_ms ({})",
                    s.initial_backoff_ms, s.max_backoff_ms
                ),
            );
        }
        match (self.camera.is_rgbd(), &self.calibration) {
            (false, None) => {
                return invalid(
                    "calibration",
                    "a stereo camera (replay, http, v4l2) needs the [calibration] of its rectified head"
                        .into(),
                );
            }
            (true, Some(_)) => {
                return invalid(
                    "calibration",
                    "an rgbd_replay camera takes its intrinsics from its camera json, not [calibration]: remove the table"
                        .into(),
                );
            }
            (true, None) => {}
            (false, Some(c)) => {
                for (key, v) in [("fx", c.fx), ("fy", c.fy), ("baseline_m", c.baseline_m)] {
                    if !(v.is_finite() && v > 0.0) {
                        return invalid(
                            &format!("calibration.{key}"),
                            format!("{v} must be positive and finite"),
                        );
                    }
                }
                for (key, v) in [("cx", c.cx), ("cy", c.cy), ("doffs_px", c.doffs_px)] {
                    if !v.is_finite() {
                        return invalid(&format!("calibration.{key}"), format!("{v} must be finite"));
                    }
                }
            }
        }
        let rate_hz = match &self.camera {
            CameraConfig::Replay { rate_hz, .. } => *rate_hz,
            CameraConfig::RgbdReplay {
                depth_scale_m,
                rate_hz,
                ..
            } => {
                if !(depth_scale_m.is_finite() && *depth_scale_m > 0.0 && *depth_scale_m <= 1.0) {
                    return invalid(
                        "camera.depth_scale_m",
                        format!("{depth_scale_m} m per depth unit must be in (0, 1]"),
                    );
                }
                if let Some(name) = s
                    .params
                    .keys()
                    .find(|name| STEREO_PARAMETER_NAMES.contains(&name.as_str()))
                {
                    return invalid(
                        &format!("service.params.{name}"),
                        "a stereo matcher parameter: /v1/plan/rgbd takes none (the depth comes with the frame)".into(),
                    );
                }
                if s.params.contains_key("depth_scale_m") {
                    return invalid(
                        "service.params.depth_scale_m",
                        "the depth's scale belongs to the camera: set [camera] depth_scale_m instead".into(),
                    );
                }
                *rate_hz
            }
            CameraConfig::V4l2 {
                left_device,
                right_device,
                device,
                width,
                height,
                fps,
                pixel_format,
                rate_hz,
            } => {
                let pair = left_device.is_some() && right_device.is_some() && device.is_none();
                let single = device.is_some() && left_device.is_none() && right_device.is_none();
                if !(pair ^ single) {
                    return invalid(
                        "camera",
                        "v4l2 camera: give left_device and right_device, or device (side by side)".into(),
                    );
                }
                if !(1..=8192).contains(width) || !(1..=8192).contains(height) {
                    return invalid(
                        "camera.width",
                        format!("{width} x {height} px: both must be in 1..=8192"),
                    );
                }
                // Side by side needs two equal halves; YUYV packs pixels in twos.
                if (single || *pixel_format == PixelFormat::Yuyv) && !width.is_multiple_of(2) {
                    return invalid(
                        "camera.width",
                        format!("{width} px must be even (side by side or YUYV)"),
                    );
                }
                if let Some(fps) = fps
                    && !(1..=1000).contains(fps)
                {
                    return invalid("camera.fps", format!("{fps} must be in 1..=1000"));
                }
                *rate_hz
            }
            CameraConfig::Http {
                left_url,
                right_url,
                url,
                rate_hz,
                ..
            } => {
                let pair = left_url.is_some() && right_url.is_some();
                let single = url.is_some() && left_url.is_none() && right_url.is_none();
                if !(pair ^ single) {
                    return invalid(
                        "camera",
                        "http camera: give left_url and right_url, or url (side by side)".into(),
                    );
                }
                *rate_hz
            }
        };
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1000.0) {
            return invalid("camera.rate_hz", format!("{rate_hz} must be in (0, 1000]"));
        }
        self.hand_eye.base_from_camera.isometry()?;
        let h = &self.hand;
        h.gripper()?;
        for name in ["fingers", "max_opening_px", "max_opening_m"] {
            if s.params.contains_key(name) {
                return invalid(
                    &format!("service.params.{name}"),
                    "the hand decides it: set [hand] kind (and a parallel hand's max_opening_m) instead"
                        .into(),
                );
            }
        }
        if !(h.standoff_m.is_finite() && h.standoff_m >= 0.0) {
            return invalid("hand.standoff_m", format!("{} must be >= 0", h.standoff_m));
        }
        if h.ack_timeout_ms == 0 || h.heartbeat_interval_ms == 0 || h.heartbeat_timeout_ms == 0 {
            return invalid(
                "hand.ack_timeout_ms",
                "hand timeouts and the heartbeat must be positive".into(),
            );
        }
        if h.recover_after_heartbeats == 0 {
            return invalid("hand.recover_after_heartbeats", "must be at least 1".into());
        }
        let f = &self.safety;
        if !(f.min_epsilon.is_finite() && f.min_independent_range_px.is_finite()) {
            return invalid("safety.min_epsilon", "limits must be finite".into());
        }
        for axis in 0..3 {
            let (lo, hi) = (f.workspace_min_m[axis], f.workspace_max_m[axis]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return invalid(
                    "safety.workspace_min_m",
                    format!("axis {axis}: need finite min {lo} < max {hi}"),
                );
            }
        }
        if f.max_plan_age_ms == 0 {
            return invalid("safety.max_plan_age_ms", "must be positive".into());
        }
        for name in ["at", "objects"] {
            if s.params.contains_key(name) {
                return invalid(
                    &format!("service.params.{name}"),
                    "the agent chooses the object itself: set [scene] target instead".into(),
                );
            }
        }
        if let Some(target) = self.scene.target
            && !target.iter().all(|v| v.is_finite() && *v >= 0.0)
        {
            return invalid(
                "scene.target",
                format!("{target:?} must be a pixel [x, y] with finite x, y >= 0"),
            );
        }
        if let Some(target_m) = self.scene.target_m {
            if self.scene.target.is_some() {
                return invalid(
                    "scene.target_m",
                    "give target (a pixel) or target_m (a base-frame point), not both".into(),
                );
            }
            if self.scene.background.is_some() && !self.camera.is_rgbd() {
                return invalid(
                    "scene.background",
                    "the background serves the object search of a pixel target; target_m chooses from the 3-D answer's scene part: remove it"
                        .into(),
                );
            }
            if !target_m.iter().all(|v| v.is_finite()) {
                return invalid(
                    "scene.target_m",
                    format!("{target_m:?} must be a base-frame point [x, y, z] of finite metres"),
                );
            }
        }
        if let Some(var) = &s.api_key_env
            && var.is_empty()
        {
            return invalid("service.api_key_env", "must name a variable".into());
        }
        tracing_subscriber::EnvFilter::try_new(&self.log.filter).map_err(|e| ConfigError::Invalid {
            key: "log.filter".into(),
            detail: e.to_string(),
        })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    const MINIMAL: &str = r#"
        [service]
        url = "http://127.0.0.1:8080"
        [calibration]
        fx = 500.0
        fy = 500.0
        cx = 320.0
        cy = 240.0
        baseline_m = 0.06
        [camera]
        kind = "replay"
        folder = "frames"
        [hand_eye.base_from_camera]
        translation_m = [0.0, 0.0, 1.0]
        rpy_rad = [3.141592653589793, 0.0, 0.0]
        [hand]
        driver = { kind = "sim" }
        max_aperture_m = 0.12
        [safety]
        max_plan_age_ms = 2000
        workspace_min_m = [-0.5, -0.5, -0.1]
        workspace_max_m = [0.5, 0.5, 0.5]
        [journal]
        path = "journal.jsonl"
    "#;

    fn with_camera(camera: &str) -> Result<AgentConfig, ConfigError> {
        let text = MINIMAL.replace("kind = \"replay\"\n        folder = \"frames\"", camera);
        let config = AgentConfig::parse(&text)?;
        config.validate()?;
        Ok(config)
    }

    #[test]
    fn v4l2_camera_takes_a_pair_or_one_side_by_side_device_and_defaults_to_grey() {
        let pair = with_camera(
            "kind = \"v4l2\"\nleft_device = \"/dev/video0\"\nright_device = \"/dev/video2\"\nwidth = 640\nheight = 480",
        )
        .expect("pair");
        assert!(matches!(
            pair.camera,
            CameraConfig::V4l2 {
                pixel_format: PixelFormat::Grey,
                fps: None,
                ..
            }
        ));
        with_camera(
            "kind = \"v4l2\"\ndevice = \"/dev/video0\"\nwidth = 1280\nheight = 480\npixel_format = \"YUYV\"",
        )
        .expect("side by side");
    }

    #[test]
    fn v4l2_camera_with_both_device_forms_odd_side_by_side_width_or_unknown_format_is_refused() {
        let both = with_camera(
            "kind = \"v4l2\"\ndevice = \"/dev/video0\"\nleft_device = \"/dev/video1\"\nright_device = \"/dev/video2\"\nwidth = 640\nheight = 480",
        )
        .expect_err("both forms");
        assert!(
            both.to_string()
                .contains("give left_device and right_device, or device"),
            "{both}"
        );
        let odd = with_camera("kind = \"v4l2\"\ndevice = \"/dev/video0\"\nwidth = 641\nheight = 480")
            .expect_err("odd width");
        assert!(odd.to_string().contains("641 px must be even"), "{odd}");
        let mjpg = with_camera(
            "kind = \"v4l2\"\ndevice = \"/dev/video0\"\nwidth = 640\nheight = 480\npixel_format = \"MJPG\"",
        )
        .expect_err("unknown format");
        assert!(mjpg.to_string().contains("MJPG"), "{mjpg}");
        let fps =
            with_camera("kind = \"v4l2\"\ndevice = \"/dev/video0\"\nwidth = 640\nheight = 480\nfps = 0")
                .expect_err("fps 0");
        assert!(fps.to_string().contains("camera.fps"), "{fps}");
    }

    #[test]
    fn minimal_config_parses_with_defaults_filled_in() {
        let config = AgentConfig::parse(MINIMAL).expect("minimal config");
        assert_eq!(config.service.max_backoff_ms, 5_000);
        assert_eq!(config.hand.recover_after_heartbeats, 3);
        assert_eq!(config.status.listen, None);
    }

    #[test]
    fn unknown_key_at_top_level_is_rejected() {
        let text = format!("{MINIMAL}\n[extra]\nx = 1\n");
        let err = AgentConfig::parse(&text).expect_err("unknown table");
        assert!(err.to_string().contains("extra"), "{err}");
    }

    #[test]
    fn unknown_key_inside_a_tagged_driver_is_rejected() {
        let text = MINIMAL.replace(r#"{ kind = "sim" }"#, r#"{ kind = "sim", speed = 3 }"#);
        let err = AgentConfig::parse(&text).expect_err("unknown key in sim driver");
        assert!(err.to_string().contains("speed"), "{err}");
    }

    #[test]
    fn unknown_key_in_the_camera_is_rejected() {
        let text = MINIMAL.replace(r#"folder = "frames""#, "folder = \"frames\"\nfps = 3");
        assert!(AgentConfig::parse(&text).is_err());
    }

    #[test]
    fn rotation_given_twice_is_rejected() {
        let text = MINIMAL.replace(
            "rpy_rad = [3.141592653589793, 0.0, 0.0]",
            "rpy_rad = [0.0, 0.0, 0.0]\nquaternion_xyzw = [0.0, 0.0, 0.0, 1.0]",
        );
        let err = AgentConfig::parse(&text).expect_err("two rotations");
        assert!(err.to_string().contains("exactly one"), "{err}");
    }

    #[test]
    fn quaternion_that_is_not_unit_is_rejected() {
        let text = MINIMAL.replace(
            "rpy_rad = [3.141592653589793, 0.0, 0.0]",
            "quaternion_xyzw = [0.0, 0.0, 0.0, 2.0]",
        );
        let err = AgentConfig::parse(&text).expect_err("quaternion norm 2");
        assert!(err.to_string().contains("norm 2.0"), "{err}");
    }

    #[test]
    fn empty_workspace_axis_is_rejected() {
        let text = MINIMAL.replace("[0.5, 0.5, 0.5]", "[0.5, -0.5, 0.5]");
        let err = AgentConfig::parse(&text).expect_err("min > max");
        assert!(err.to_string().contains("axis 1"), "{err}");
    }

    #[test]
    fn roll_of_pi_maps_camera_forward_to_base_down() {
        let config = AgentConfig::parse(MINIMAL).expect("config");
        let iso = config.hand_eye.base_from_camera.isometry().expect("pose");
        let forward_in_base = iso.rotation * Vector3::new(0.0, 0.0, 1.0);
        assert!((forward_in_base - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn relative_paths_are_taken_from_the_config_folder() {
        let dir = std::env::temp_dir().join(format!("agent-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("agent.toml");
        std::fs::write(&path, MINIMAL).expect("write config");
        let config = AgentConfig::load(&path).expect("load");
        assert_eq!(config.journal.path, dir.join("journal.jsonl"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn scene_target_and_background_are_read_and_the_background_is_taken_from_the_config_folder() {
        let text = format!("{MINIMAL}\n[scene]\ntarget = [120.5, 80.0]\nbackground = \"empty.png\"\n");
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("agent.toml");
        std::fs::write(&path, text).expect("write config");
        let config = AgentConfig::load(&path).expect("load");
        assert_eq!(config.scene.target, Some([120.5, 80.0]));
        assert_eq!(config.scene.background, Some(dir.path().join("empty.png")));
        assert_eq!(
            AgentConfig::parse(MINIMAL).expect("minimal").scene,
            SceneConfig::default()
        );
    }

    #[test]
    fn a_negative_target_or_an_at_parameter_is_refused() {
        let text = format!("{MINIMAL}\n[scene]\ntarget = [-1.0, 5.0]\n");
        let err = AgentConfig::parse(&text).expect_err("negative target");
        assert!(err.to_string().contains("scene.target"), "{err}");
        let text = MINIMAL.replace(
            "url = \"http://127.0.0.1:8080\"",
            "url = \"http://127.0.0.1:8080\"\nparams = { at = \"1,2\" }",
        );
        let err = AgentConfig::parse(&text).expect_err("at in params");
        assert!(err.to_string().contains("service.params.at"), "{err}");
    }

    /// MINIMAL with an `rgbd_replay` camera (`camera` lines) and no `[calibration]`.
    fn rgbd(camera: &str) -> String {
        let without_calibration = MINIMAL.replace(
            "[calibration]\n        fx = 500.0\n        fy = 500.0\n        cx = 320.0\n        cy = 240.0\n        baseline_m = 0.06\n",
            "",
        );
        assert!(!without_calibration.contains("[calibration]"));
        without_calibration.replace("kind = \"replay\"\n        folder = \"frames\"", camera)
    }

    #[test]
    fn an_rgbd_replay_camera_needs_no_calibration_and_its_paths_are_taken_from_the_config_folder() {
        let config = AgentConfig::parse(&rgbd("kind = \"rgbd_replay\"\nfolder = \"rgbd\"")).expect("rgbd");
        assert_eq!(config.calibration, None);
        assert!(config.camera.is_rgbd());
        assert_eq!(
            config.camera,
            CameraConfig::RgbdReplay {
                folder: "rgbd".into(),
                camera_json: None,
                depth_scale_m: 0.001,
                rate_hz: 5.0,
            }
        );
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("agent.toml");
        let text = rgbd(
            "kind = \"rgbd_replay\"\nfolder = \"rgbd\"\ncamera_json = \"k.json\"\ndepth_scale_m = 0.0001\nrate_hz = 2.0",
        );
        std::fs::write(&path, text).expect("write config");
        let config = AgentConfig::load(&path).expect("load");
        let CameraConfig::RgbdReplay {
            folder,
            camera_json,
            depth_scale_m,
            ..
        } = &config.camera
        else {
            panic!("{:?}", config.camera);
        };
        assert_eq!(folder, &dir.path().join("rgbd"));
        assert_eq!(camera_json.as_deref(), Some(dir.path().join("k.json").as_path()));
        assert_eq!(*depth_scale_m, 0.0001);
    }

    #[test]
    fn a_calibration_for_rgbd_none_for_stereo_or_a_bad_depth_scale_is_refused() {
        let with_calibration = MINIMAL.replace(
            "kind = \"replay\"\n        folder = \"frames\"",
            "kind = \"rgbd_replay\"\nfolder = \"rgbd\"",
        );
        let err = AgentConfig::parse(&with_calibration).expect_err("calibration with rgbd");
        assert!(
            err.to_string()
                .contains("takes its intrinsics from its camera json"),
            "{err}"
        );
        let err = AgentConfig::parse(&rgbd("kind = \"replay\"\nfolder = \"frames\""))
            .expect_err("stereo without calibration");
        assert!(err.to_string().contains("needs the [calibration]"), "{err}");
        for scale in ["0.0", "-0.001", "nan", "2.0"] {
            let text = rgbd(&format!(
                "kind = \"rgbd_replay\"\nfolder = \"rgbd\"\ndepth_scale_m = {scale}"
            ));
            let err = AgentConfig::parse(&text).expect_err("bad scale");
            assert!(err.to_string().contains("camera.depth_scale_m"), "{scale}: {err}");
        }
    }

    #[test]
    fn an_rgbd_camera_refuses_stereo_parameters_and_its_scale_in_params() {
        let camera = "kind = \"rgbd_replay\"\nfolder = \"rgbd\"";
        let with_params = |params: &str| {
            rgbd(camera).replace(
                "url = \"http://127.0.0.1:8080\"",
                &format!("url = \"http://127.0.0.1:8080\"\nparams = {{ {params} }}"),
            )
        };
        let err = AgentConfig::parse(&with_params("num_disparities = 64")).expect_err("stereo parameter");
        assert!(
            err.to_string().contains("service.params.num_disparities"),
            "{err}"
        );
        let err = AgentConfig::parse(&with_params("depth_scale_m = 0.001")).expect_err("scale in params");
        assert!(err.to_string().contains("set [camera] depth_scale_m"), "{err}");
        AgentConfig::parse(&with_params("friction = 0.5, best = 3")).expect("planar parameters");
        // Its background is the empty scene's depth, with target_m too.
        let text = format!(
            "{}\n[scene]\nbackground = \"empty-depth.png\"\ntarget_m = [0.4, 0.0, 0.0]\n",
            rgbd(camera)
        );
        AgentConfig::parse(&text).expect("an empty scene's depth");
    }

    #[test]
    fn target_m_is_a_finite_base_point_given_alone() {
        let config = AgentConfig::parse(&format!("{MINIMAL}\n[scene]\ntarget_m = [0.45, -0.05, 0.02]\n"))
            .expect("target_m");
        assert_eq!(config.scene.target_m, Some([0.45, -0.05, 0.02]));
        let both = format!("{MINIMAL}\n[scene]\ntarget = [1.0, 2.0]\ntarget_m = [0.4, 0.0, 0.0]\n");
        let err = AgentConfig::parse(&both).expect_err("both targets");
        assert!(err.to_string().contains("not both"), "{err}");
        let inf = format!("{MINIMAL}\n[scene]\ntarget_m = [0.4, inf, 0.0]\n");
        let err = AgentConfig::parse(&inf).expect_err("inf");
        assert!(err.to_string().contains("scene.target_m"), "{err}");
        let short = format!("{MINIMAL}\n[scene]\ntarget_m = [0.4, 0.0]\n");
        assert!(AgentConfig::parse(&short).is_err());
        let with_background =
            format!("{MINIMAL}\n[scene]\ntarget_m = [0.4, 0.0, 0.0]\nbackground = \"e.png\"\n");
        let err = AgentConfig::parse(&with_background).expect_err("background");
        assert!(err.to_string().contains("scene.background"), "{err}");
    }

    /// MINIMAL with these `[hand]` geometry lines instead of `max_aperture_m = 0.12`.
    fn hand(lines: &str) -> Result<AgentConfig, ConfigError> {
        AgentConfig::parse(&MINIMAL.replace("max_aperture_m = 0.12", lines))
    }

    #[test]
    fn a_hand_is_three_finger_by_default_and_parallel_takes_its_stroke_and_clearance() {
        let three = AgentConfig::parse(MINIMAL).expect("today's config");
        assert_eq!(three.hand.kind, HandKind::ThreeFinger);
        assert_eq!(
            three.hand.gripper().expect("gripper"),
            Gripper::ThreeFinger { max_aperture_m: 0.12 }
        );
        let explicit = hand("kind = \"three_finger\"\nmax_aperture_m = 0.1").expect("explicit kind");
        assert_eq!(explicit.hand.gripper().expect("gripper").contacts(), 3);
        let parallel = hand("kind = \"parallel\"\nmax_opening_m = 0.085").expect("parallel");
        assert_eq!(
            parallel.hand.gripper().expect("gripper"),
            Gripper::Parallel {
                max_opening_m: 0.085,
                clearance_m: DEFAULT_CLEARANCE_M
            }
        );
        let clearance =
            hand("kind = \"parallel\"\nmax_opening_m = 0.085\nclearance_m = 0.004").expect("clearance");
        assert!(matches!(
            clearance.hand.gripper(),
            Ok(Gripper::Parallel { clearance_m, .. }) if clearance_m == 0.004
        ));
    }

    #[test]
    fn each_hand_refuses_the_other_kinds_keys_and_needs_its_own() {
        let cases = [
            ("kind = \"parallel\"", "hand.max_opening_m", "needs its stroke"),
            (
                "kind = \"parallel\"\nmax_opening_m = 0.08\nmax_aperture_m = 0.12",
                "hand.max_aperture_m",
                "a parallel hand takes max_opening_m",
            ),
            (
                "max_opening_m = 0.08",
                "hand.max_opening_m",
                "a three_finger hand takes max_aperture_m",
            ),
            (
                "max_aperture_m = 0.12\nclearance_m = 0.01",
                "hand.clearance_m",
                "a parallel hand's key",
            ),
            ("clearance_m = 0.01", "hand.clearance_m", "a parallel hand's key"),
            (
                "kind = \"three_finger\"",
                "hand.max_aperture_m",
                "needs its aperture",
            ),
            (
                "kind = \"parallel\"\nmax_opening_m = -0.08",
                "hand.max_opening_m",
                "positive",
            ),
            (
                "kind = \"parallel\"\nmax_opening_m = 0.02\nclearance_m = 0.01",
                "hand.clearance_m",
                "2 * clearance_m < max_opening_m",
            ),
            (
                "kind = \"parallel\"\nmax_opening_m = 0.08\nclearance_m = -0.001",
                "hand.clearance_m",
                "must be >= 0",
            ),
            ("max_aperture_m = 0.0", "hand.max_aperture_m", "positive"),
        ];
        for (lines, key, says) in cases {
            let err = hand(lines).expect_err(lines);
            let text = err.to_string();
            assert!(text.contains(key) && text.contains(says), "{lines}: {text}");
        }
        let err = hand("kind = \"vacuum\"\nmax_aperture_m = 0.1").expect_err("unknown kind");
        assert!(err.to_string().contains("vacuum"), "{err}");
    }

    #[test]
    fn the_hand_not_the_params_says_how_many_fingers_to_plan() {
        for name in ["fingers = 2", "max_opening_m = 0.05", "max_opening_px = 40"] {
            let text = MINIMAL.replace(
                "url = \"http://127.0.0.1:8080\"",
                &format!("url = \"http://127.0.0.1:8080\"\nparams = {{ {name} }}"),
            );
            let err = AgentConfig::parse(&text).expect_err(name);
            assert!(err.to_string().contains("set [hand] kind"), "{name}: {err}");
        }
    }

    #[test]
    fn http_camera_needs_two_urls_or_one() {
        let text = MINIMAL.replace(
            "kind = \"replay\"\n        folder = \"frames\"",
            "kind = \"http\"\n        left_url = \"http://cam/left.png\"",
        );
        let err = AgentConfig::parse(&text).expect_err("one of two urls");
        assert!(err.to_string().contains("left_url and right_url"), "{err}");
    }
}
