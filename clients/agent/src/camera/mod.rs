//! Frame sources: anything that yields frames to plan (rectified stereo pairs, or colour + depth),
//! each stamped with a sequence number and its capture time. One small trait, one file per source.

pub mod pngs;
pub mod pixels;
pub mod replay;
pub mod rgbd_replay;
pub mod http;
#[cfg(feature = "v4l2")]
pub mod v4l2;

use crate::BoxFuture;
use crate::config::CameraConfig;
use std::sync::Arc;
use std::time::{Instant, SystemTime};
use thiserror::Error;

/// The pictures of one frame, PNG encoded, as they will be sent to the service.
#[derive(Clone, Debug)]
pub enum FrameImages {
    /// A rectified stereo pair: `POST /v1/plan/stereo` with the config's calibration.
    Stereo {
        left_png: Arc<Vec<u8>>,
        right_png: Arc<Vec<u8>>,
    },
    /// A colour image and the depth registered to it: `POST /v1/plan/rgbd`.
    Rgbd {
        color_png: Arc<Vec<u8>>,
        /// 16-bit grey, `depth_scale_m` metres per unit, 0 = no data.
        depth_png: Arc<Vec<u8>>,
        /// The colour camera's intrinsics, JSON (`{fx, fy, cx, cy}` or a ROS CameraInfo).
        camera_json: Arc<String>,
        depth_scale_m: f64,
    },
}

impl FrameImages {
    /// The picture planned in and shown to `at`: the left image, or the colour image.
    pub fn planar_png(&self) -> &Arc<Vec<u8>> {
        match self {
            FrameImages::Stereo { left_png, .. } => left_png,
            FrameImages::Rgbd { color_png, .. } => color_png,
        }
    }
}

/// One frame: its pictures, its size, and when it was captured.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Counts captures of this source from 0, never repeats within a run (a replay loop keeps counting).
    pub seq: u64,
    /// Wall-clock capture time (journal, logs).
    pub captured_at: SystemTime,
    /// Monotonic capture time: plan ages are measured from it.
    pub captured_mono: Instant,
    pub images: FrameImages,
    pub width_px: u32,
    pub height_px: u32,
    /// Where it came from (file name, URL), for the journal.
    pub origin: String,
}

#[derive(Debug, Error)]
pub enum FrameError {
    #[error("frame source {source_name}: {detail}")]
    Unavailable { source_name: String, detail: String },
    #[error("frame {origin}: {detail}")]
    Malformed { origin: String, detail: String },
    #[error("frame source {source_name} needs graspd-agent built with `--features {feature}`")]
    FeatureMissing {
        source_name: &'static str,
        feature: &'static str,
    },
}

/// A source of frames. `next_frame` waits for the next capture (pacing is the source's job).
pub trait FrameSource: Send {
    fn next_frame(&mut self) -> BoxFuture<'_, Result<Frame, FrameError>>;
    /// A one-line description for logs and `check`.
    fn describe(&self) -> String;
}

/// Build the configured source.
pub fn from_config(config: &CameraConfig) -> Result<Box<dyn FrameSource>, FrameError> {
    match config {
        CameraConfig::Replay {
            folder,
            rate_hz,
            layout,
        } => Ok(Box::new(replay::ReplaySource::open(folder, *rate_hz, *layout)?)),
        CameraConfig::RgbdReplay {
            folder,
            camera_json,
            depth_scale_m,
            rate_hz,
        } => Ok(Box::new(rgbd_replay::RgbdReplaySource::open(
            folder,
            camera_json.as_deref(),
            *depth_scale_m,
            *rate_hz,
        )?)),
        CameraConfig::Http {
            left_url,
            right_url,
            url,
            rate_hz,
            timeout_ms,
        } => {
            let urls = match (left_url, right_url, url) {
                (Some(l), Some(r), None) => http::SnapshotUrls::Pair {
                    left: l.clone(),
                    right: r.clone(),
                },
                (None, None, Some(u)) => http::SnapshotUrls::SideBySide(u.clone()),
                _ => {
                    return Err(FrameError::Unavailable {
                        source_name: "http".into(),
                        detail: "give left_url and right_url, or url".into(),
                    });
                }
            };
            Ok(Box::new(http::HttpSource::new(urls, *rate_hz, *timeout_ms)?))
        }
        #[cfg(feature = "v4l2")]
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
            let devices = match (left_device, right_device, device) {
                (Some(l), Some(r), None) => v4l2::Devices::Pair {
                    left: l.clone(),
                    right: r.clone(),
                },
                (None, None, Some(d)) => v4l2::Devices::SideBySide(d.clone()),
                _ => {
                    return Err(FrameError::Unavailable {
                        source_name: "v4l2".into(),
                        detail: "give left_device and right_device, or device".into(),
                    });
                }
            };
            let settings = v4l2::CaptureSettings {
                width_px: *width,
                height_px: *height,
                fps: *fps,
                pixel_format: *pixel_format,
                rate_hz: *rate_hz,
            };
            Ok(Box::new(v4l2::V4l2Source::open(devices, settings)?))
        }
        #[cfg(not(feature = "v4l2"))]
        CameraConfig::V4l2 { .. } => Err(FrameError::FeatureMissing {
            source_name: "v4l2",
            feature: "v4l2",
        }),
    }
}

/// Paces captures at a fixed rate without drift: the n-th capture is due at start + n / rate.
#[derive(Debug)]
pub struct Pacer {
    period: std::time::Duration,
    next_due: Option<tokio::time::Instant>,
}

impl Pacer {
    pub fn new(rate_hz: f64) -> Self {
        Self {
            period: std::time::Duration::from_secs_f64(1.0 / rate_hz),
            next_due: None,
        }
    }

    /// Wait until the next capture is due. A late caller is not made to catch up with a burst.
    pub async fn tick(&mut self) {
        let now = tokio::time::Instant::now();
        let due = self.next_due.unwrap_or(now);
        if due > now {
            tokio::time::sleep_until(due).await;
        }
        self.next_due = Some(due.max(now) + self.period);
    }
}
