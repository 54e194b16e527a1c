//! V4L2 cameras (Linux, `--features v4l2`): two devices captured side by side in time, or one
//! side-by-side device split in halves. Each device streams on its own thread (mmap buffers) and keeps
//! its few newest frames, already converted to grey, so a frame is never older than one camera period.
//! A pair is the newest left frame and the right frame whose capture time is nearest to it.
//!
//! Capture time: the buffer's timestamp when the driver stamps it on CLOCK_MONOTONIC (the age of the
//! frame is then exact), else the wall clock when the buffer was dequeued.

use super::{Frame, FrameError, FrameImages, FrameSource, Pacer, pixels, pngs};
use crate::BoxFuture;
use crate::config::PixelFormat;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime};
use tokio::sync::watch;
use v4l::buffer::{Flags, Metadata, Type};
use v4l::io::mmap::Stream;
use v4l::io::traits::CaptureStream;
use v4l::video::Capture;
use v4l::{Device, Format, FourCC};

/// Frames each device keeps for pairing (about 4 camera periods).
const RECENT_FRAMES: usize = 4;
/// Longest wait for a device's next frame before `next_frame` gives up.
const FRAME_WAIT: Duration = Duration::from_millis(2_000);
/// Longest wait for the first frame after the stream starts.
const FIRST_FRAME_WAIT: Duration = Duration::from_millis(5_000);
/// How often a capture thread looks at its stop flag while no frame arrives, milliseconds.
const POLL_MS: i32 = 250;
/// A buffer timestamp older than this is not trusted (a driver stamping some other clock).
const MAX_BUFFER_AGE: Duration = Duration::from_secs(2);
/// Wait for a right frame at or after the left one when the camera rate is not configured.
const DEFAULT_PARTNER_WAIT: Duration = Duration::from_millis(100);

/// Which devices make the stereo pair.
#[derive(Clone, Debug)]
pub enum Devices {
    Pair { left: PathBuf, right: PathBuf },
    SideBySide(PathBuf),
}

/// What is asked of each device.
#[derive(Clone, Copy, Debug)]
pub struct CaptureSettings {
    /// Device frame size (a side-by-side device: both halves).
    pub width_px: u32,
    pub height_px: u32,
    pub fps: Option<u32>,
    pub pixel_format: PixelFormat,
    pub rate_hz: f64,
}

/// Where a capture time came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stamp {
    Buffer,
    WallClock,
}

/// One converted frame of one device.
#[derive(Debug)]
struct Captured {
    luma: Vec<u8>,
    captured_mono: Instant,
    captured_at: SystemTime,
    /// The driver's sequence number.
    device_seq: u32,
    /// Counts this feed's frames from 1.
    count: u64,
}

#[derive(Debug, Default)]
struct FeedState {
    recent: VecDeque<Arc<Captured>>,
    /// Why the capture thread stopped; it sends nothing after this.
    failure: Option<String>,
}

#[derive(Debug)]
struct Feed {
    path: PathBuf,
    rx: watch::Receiver<FeedState>,
    stop: Arc<AtomicBool>,
    width_px: u32,
    height_px: u32,
}

#[derive(Debug)]
pub struct V4l2Source {
    devices: Devices,
    feeds: Vec<Feed>,
    settings: CaptureSettings,
    pacer: Pacer,
    next_seq: u64,
    last_count: u64,
}

fn unavailable(path: &Path, detail: impl Into<String>) -> FrameError {
    FrameError::Unavailable {
        source_name: format!("v4l2 {}", path.display()),
        detail: detail.into(),
    }
}

/// The error for a device that lacks the asked format: what was asked, what the driver answered
/// (when it answered something else) and every format and size it offers.
pub fn unsupported_format_detail(
    wanted: &str,
    answered: Option<&str>,
    offered: &[(String, Vec<String>)],
) -> String {
    let offers: Vec<String> = offered
        .iter()
        .map(|(fourcc, sizes)| {
            if sizes.is_empty() {
                fourcc.clone()
            } else {
                format!("{fourcc} {}", sizes.join(", "))
            }
        })
        .collect();
    let answered = answered
        .map(|a| format!(" (the driver chose {a})"))
        .unwrap_or_default();
    let offers = if offers.is_empty() {
        "no capture formats".to_string()
    } else {
        offers.join("; ")
    };
    format!("does not support {wanted}{answered}; it offers {offers}")
}

fn offered_formats(device: &Device) -> Vec<(String, Vec<String>)> {
    let Ok(formats) = device.enum_formats() else {
        return Vec::new();
    };
    formats
        .iter()
        .map(|f| {
            let sizes = device
                .enum_framesizes(f.fourcc)
                .map(|sizes| sizes.iter().map(|s| s.size.to_string()).collect())
                .unwrap_or_default();
            (f.fourcc.to_string(), sizes)
        })
        .collect()
}

/// Open a device and set its format (and rate); the returned format carries the driver's stride.
fn open_device(path: &Path, settings: &CaptureSettings) -> Result<(Device, Format), FrameError> {
    let device = Device::with_path(path).map_err(|e| unavailable(path, format!("cannot open: {e}")))?;
    let caps = device
        .query_caps()
        .map_err(|e| unavailable(path, format!("not a V4L2 device: {e}")))?;
    let needed = v4l::capability::Flags::VIDEO_CAPTURE | v4l::capability::Flags::STREAMING;
    if !caps.capabilities.contains(needed) {
        return Err(unavailable(
            path,
            format!(
                "{} (driver {}) cannot stream video capture (capabilities {})",
                caps.card, caps.driver, caps.capabilities
            ),
        ));
    }
    let fourcc = FourCC::new(&settings.pixel_format.fourcc());
    let wanted = format!("{fourcc} {}x{}", settings.width_px, settings.height_px);
    let offered = offered_formats(&device);
    if !offered.iter().any(|(f, _)| *f == fourcc.to_string()) {
        return Err(unavailable(
            path,
            unsupported_format_detail(&wanted, None, &offered),
        ));
    }
    let asked = Format::new(settings.width_px, settings.height_px, fourcc);
    let set = device
        .set_format(&asked)
        .map_err(|e| unavailable(path, format!("setting {wanted}: {e}")))?;
    if set.fourcc != fourcc || set.width != settings.width_px || set.height != settings.height_px {
        let answered = format!("{} {}x{}", set.fourcc, set.width, set.height);
        return Err(unavailable(
            path,
            unsupported_format_detail(&wanted, Some(&answered), &offered),
        ));
    }
    if let Some(fps) = settings.fps {
        let params = device
            .set_params(&v4l::video::capture::Parameters::with_fps(fps))
            .map_err(|e| unavailable(path, format!("setting {fps} fps: {e}")))?;
        let interval = params.interval;
        if interval.numerator.saturating_mul(fps) != interval.denominator {
            tracing::warn!(
                device = %path.display(),
                asked_fps = fps,
                "the driver set a frame interval of {}/{} s",
                interval.numerator,
                interval.denominator
            );
        }
    }
    Ok((device, set))
}

/// CLOCK_MONOTONIC now: the clock V4L2 stamps buffers with (and Rust's `Instant` on Linux).
fn monotonic_now() -> Option<Duration> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid, exclusive pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    if rc != 0 {
        return None;
    }
    Some(Duration::new(
        u64::try_from(ts.tv_sec).ok()?,
        u32::try_from(ts.tv_nsec).ok()?,
    ))
}

/// The buffer's CLOCK_MONOTONIC timestamp, when the driver says it set one.
fn buffer_stamp(meta: &Metadata) -> Option<Duration> {
    let monotonic = (meta.flags & Flags::TIMESTAMP_MASK) == Flags::TIMESTAMP_MONOTONIC;
    let sec = u64::try_from(meta.timestamp.sec).ok()?;
    let usec = u32::try_from(meta.timestamp.usec).ok()?;
    if !monotonic || (sec == 0 && usec == 0) || usec >= 1_000_000 {
        return None;
    }
    Some(Duration::new(sec, usec * 1_000))
}

/// The capture time of a buffer dequeued at (`mono_now`, `instant_now`, `system_now`): shifted back
/// by the buffer's age when its monotonic stamp is plausible (not in the future, under
/// `MAX_BUFFER_AGE`), else the dequeue time itself.
pub fn capture_time(
    buffer_mono: Option<Duration>,
    mono_now: Option<Duration>,
    instant_now: Instant,
    system_now: SystemTime,
) -> (Instant, SystemTime, Stamp) {
    let age = match (buffer_mono, mono_now) {
        (Some(stamp), Some(now)) => now.checked_sub(stamp).filter(|age| *age <= MAX_BUFFER_AGE),
        _ => None,
    };
    age.and_then(|age| Some((instant_now.checked_sub(age)?, system_now.checked_sub(age)?)))
        .map_or((instant_now, system_now, Stamp::WallClock), |(i, s)| {
            (i, s, Stamp::Buffer)
        })
}

/// The index of the capture time nearest to `target`.
pub fn nearest_in_time(times: &[Instant], target: Instant) -> Option<usize> {
    let distance = |t: Instant| t.max(target) - t.min(target);
    (0..times.len()).min_by_key(|&i| distance(times[i]))
}

struct CaptureThread {
    path: PathBuf,
    device: Device,
    format: Format,
    pixel_format: PixelFormat,
    tx: watch::Sender<FeedState>,
    stop: Arc<AtomicBool>,
}

impl CaptureThread {
    fn fail(&self, detail: String) {
        tracing::error!(device = %self.path.display(), "v4l2 capture stopped: {detail}");
        self.tx.send_modify(|s| s.failure = Some(detail));
    }

    fn run(self) {
        let mut stream = match Stream::with_buffers(&self.device, Type::VideoCapture, 4) {
            Ok(stream) => stream,
            Err(e) => return self.fail(format!("mapping capture buffers: {e}")),
        };
        // The first `next` starts the stream; after a timeout the v4l crate would re-queue a queued
        // buffer, so a missing first frame ends the feed and later waits poll the handle instead.
        stream.set_timeout(FIRST_FRAME_WAIT);
        let handle = self.device.handle();
        let mut count = 0_u64;
        let mut malformed = 0_u64;
        while !self.stop.load(Ordering::Relaxed) {
            if count > 0 {
                match handle.poll(libc::POLLIN, POLL_MS) {
                    Ok(0) => continue,
                    Ok(_) => {}
                    Err(e) => return self.fail(format!("poll: {e}")),
                }
            }
            let (bytes, meta) = match CaptureStream::next(&mut stream) {
                Ok(next) => next,
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {
                    return self.fail(format!(
                        "no frame within {} ms of starting the stream",
                        FIRST_FRAME_WAIT.as_millis()
                    ));
                }
                Err(e) => return self.fail(format!("capture: {e}")),
            };
            let (captured_mono, captured_at, _) = capture_time(
                buffer_stamp(meta),
                monotonic_now(),
                Instant::now(),
                SystemTime::now(),
            );
            let used = match meta.bytesused as usize {
                0 => bytes.len(),
                n => n.min(bytes.len()),
            };
            let luma = pixels::luma_from_raw(
                self.pixel_format,
                self.format.width,
                self.format.height,
                self.format.stride,
                &bytes[..used],
            );
            let device_seq = meta.sequence;
            if count == 0 {
                stream.clear_timeout();
            }
            count += 1;
            match luma {
                Ok(luma) => {
                    let frame = Arc::new(Captured {
                        luma,
                        captured_mono,
                        captured_at,
                        device_seq,
                        count,
                    });
                    self.tx.send_modify(|s| {
                        if s.recent.len() == RECENT_FRAMES {
                            s.recent.pop_front();
                        }
                        s.recent.push_back(frame);
                    });
                }
                Err(detail) => {
                    // A torn buffer is skipped, not fatal; say so the first time and then rarely.
                    if malformed.is_multiple_of(100) {
                        tracing::warn!(device = %self.path.display(), skipped = malformed + 1, "{detail}");
                    }
                    malformed += 1;
                }
            }
        }
    }
}

fn start_feed(path: &Path, settings: &CaptureSettings) -> Result<Feed, FrameError> {
    let (device, format) = open_device(path, settings)?;
    let (tx, rx) = watch::channel(FeedState::default());
    let stop = Arc::new(AtomicBool::new(false));
    let thread = CaptureThread {
        path: path.to_path_buf(),
        device,
        format,
        pixel_format: settings.pixel_format,
        tx,
        stop: stop.clone(),
    };
    std::thread::Builder::new()
        .name(format!("v4l2 {}", path.display()))
        .spawn(move || thread.run())
        .map_err(|e| unavailable(path, format!("capture thread: {e}")))?;
    Ok(Feed {
        path: path.to_path_buf(),
        rx,
        stop,
        width_px: format.width,
        height_px: format.height,
    })
}

impl Feed {
    /// This feed's newest frame counted after `after`, waiting up to `FRAME_WAIT`.
    async fn newest_after(&mut self, after: u64) -> Result<Arc<Captured>, FrameError> {
        let deadline = tokio::time::Instant::now() + FRAME_WAIT;
        loop {
            {
                let state = self.rx.borrow_and_update();
                if let Some(failure) = &state.failure {
                    return Err(unavailable(&self.path, failure.clone()));
                }
                if let Some(newest) = state.recent.back()
                    && newest.count > after
                {
                    return Ok(newest.clone());
                }
            }
            match tokio::time::timeout_at(deadline, self.rx.changed()).await {
                Ok(Ok(())) => {}
                Ok(Err(_)) => return Err(unavailable(&self.path, "capture thread ended")),
                Err(_) => {
                    return Err(unavailable(
                        &self.path,
                        format!("no frame within {} ms", FRAME_WAIT.as_millis()),
                    ));
                }
            }
        }
    }

    /// The frame nearest in time to `target`: waits up to `wait` for one captured at or after it.
    async fn nearest_to(&mut self, target: Instant, wait: Duration) -> Result<Arc<Captured>, FrameError> {
        self.newest_after(0).await?;
        let deadline = tokio::time::Instant::now() + wait;
        loop {
            {
                let state = self.rx.borrow_and_update();
                if let Some(failure) = &state.failure {
                    return Err(unavailable(&self.path, failure.clone()));
                }
                let reached = state.recent.back().is_some_and(|f| f.captured_mono >= target);
                if reached || tokio::time::Instant::now() >= deadline {
                    let times: Vec<Instant> = state.recent.iter().map(|f| f.captured_mono).collect();
                    if let Some(i) = nearest_in_time(&times, target) {
                        return Ok(state.recent[i].clone());
                    }
                }
            }
            // A timeout here is the end of the wait, not an error: the nearest frame so far is used.
            let _ = tokio::time::timeout_at(deadline, self.rx.changed()).await;
        }
    }
}

impl Drop for V4l2Source {
    fn drop(&mut self) {
        // The threads see the flag within one poll period and close their devices.
        for feed in &self.feeds {
            feed.stop.store(true, Ordering::Relaxed);
        }
    }
}

impl V4l2Source {
    /// Open and configure the devices and start streaming. Errors name the device and, for a
    /// format it lacks, what it offers.
    pub fn open(devices: Devices, settings: CaptureSettings) -> Result<Self, FrameError> {
        let feeds = match &devices {
            Devices::Pair { left, right } => {
                vec![start_feed(left, &settings)?, start_feed(right, &settings)?]
            }
            Devices::SideBySide(device) => vec![start_feed(device, &settings)?],
        };
        Ok(Self {
            devices,
            feeds,
            settings,
            pacer: Pacer::new(settings.rate_hz),
            next_seq: 0,
            last_count: 0,
        })
    }

    fn partner_wait(&self) -> Duration {
        // One and a half camera periods: the right camera's next frame is then surely in.
        self.settings.fps.map_or(DEFAULT_PARTNER_WAIT, |fps| {
            Duration::from_secs_f64(1.5 / f64::from(fps))
        })
    }

    async fn capture(&mut self) -> Result<Frame, FrameError> {
        let partner_wait = self.partner_wait();
        let encode = |path: &Path, w: u32, h: u32, luma: &[u8]| {
            pngs::encode_gray8(w, h, luma).map_err(|detail| FrameError::Malformed {
                origin: path.display().to_string(),
                detail,
            })
        };
        let last_count = self.last_count;
        let (first, rest) = self
            .feeds
            .split_first_mut()
            .ok_or_else(|| FrameError::Unavailable {
                source_name: "v4l2".into(),
                detail: "no devices".into(),
            })?;
        let left = first.newest_after(last_count).await?;
        let (left_png, right_png, width_px, height_px, captured, origin) = match rest.first_mut() {
            Some(second) => {
                let right = second.nearest_to(left.captured_mono, partner_wait).await?;
                let skew =
                    left.captured_mono.max(right.captured_mono) - left.captured_mono.min(right.captured_mono);
                if (first.width_px, first.height_px) != (second.width_px, second.height_px) {
                    return Err(FrameError::Malformed {
                        origin: first.path.display().to_string(),
                        detail: format!(
                            "left is {} x {} px, right {} x {} px",
                            first.width_px, first.height_px, second.width_px, second.height_px
                        ),
                    });
                }
                let (w, h) = (first.width_px, first.height_px);
                // The older of the two: a plan's age is never understated.
                let captured = if left.captured_mono <= right.captured_mono {
                    (left.captured_mono, left.captured_at)
                } else {
                    (right.captured_mono, right.captured_at)
                };
                let origin = format!(
                    "{}#{} + {}#{} (skew {:.1} ms)",
                    first.path.display(),
                    left.device_seq,
                    second.path.display(),
                    right.device_seq,
                    skew.as_secs_f64() * 1e3
                );
                (
                    encode(&first.path, w, h, &left.luma)?,
                    encode(&second.path, w, h, &right.luma)?,
                    w,
                    h,
                    captured,
                    origin,
                )
            }
            None => {
                let (l, r) =
                    pngs::split_halves(&left.luma, first.width_px, first.height_px, 1).map_err(|detail| {
                        FrameError::Malformed {
                            origin: first.path.display().to_string(),
                            detail,
                        }
                    })?;
                let (w, h) = (first.width_px / 2, first.height_px);
                (
                    encode(&first.path, w, h, &l)?,
                    encode(&first.path, w, h, &r)?,
                    w,
                    h,
                    (left.captured_mono, left.captured_at),
                    format!("{}#{}", first.path.display(), left.device_seq),
                )
            }
        };
        self.last_count = left.count;
        let seq = self.next_seq;
        self.next_seq += 1;
        Ok(Frame {
            seq,
            captured_at: captured.1,
            captured_mono: captured.0,
            images: FrameImages::Stereo {
                left_png: Arc::new(left_png),
                right_png: Arc::new(right_png),
            },
            width_px,
            height_px,
            origin,
        })
    }
}

impl FrameSource for V4l2Source {
    fn next_frame(&mut self) -> BoxFuture<'_, Result<Frame, FrameError>> {
        Box::pin(async move {
            self.pacer.tick().await;
            self.capture().await
        })
    }

    fn describe(&self) -> String {
        let s = &self.settings;
        let format = String::from_utf8_lossy(&s.pixel_format.fourcc()).to_string();
        match &self.devices {
            Devices::Pair { left, right } => format!(
                "v4l2 {} + {} ({format} {} x {} px)",
                left.display(),
                right.display(),
                s.width_px,
                s.height_px
            ),
            Devices::SideBySide(device) => format!(
                "v4l2 side-by-side {} ({format} {} x {} px)",
                device.display(),
                s.width_px,
                s.height_px
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> CaptureSettings {
        CaptureSettings {
            width_px: 640,
            height_px: 480,
            fps: Some(30),
            pixel_format: PixelFormat::Yuyv,
            rate_hz: 5.0,
        }
    }

    #[test]
    fn missing_device_error_names_the_path_and_the_os_reason() {
        let devices = Devices::Pair {
            left: PathBuf::from("/dev/graspd-no-such-video0"),
            right: PathBuf::from("/dev/graspd-no-such-video2"),
        };
        let err = V4l2Source::open(devices, settings()).expect_err("no device");
        let text = err.to_string();
        assert!(text.contains("v4l2 /dev/graspd-no-such-video0"), "{text}");
        assert!(text.contains("cannot open: No such file or directory"), "{text}");
    }

    #[test]
    fn a_file_that_is_not_a_camera_is_refused_by_name() {
        let path = std::env::temp_dir().join(format!("agent-v4l2-not-a-camera-{}", std::process::id()));
        std::fs::write(&path, b"not a camera").expect("write");
        let err = V4l2Source::open(Devices::SideBySide(path.clone()), settings()).expect_err("file");
        let text = err.to_string();
        assert!(text.contains(&format!("v4l2 {}", path.display())), "{text}");
        assert!(text.contains("not a V4L2 device"), "{text}");
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn unsupported_format_message_lists_what_the_device_offers() {
        let offered = vec![
            (
                "MJPG".to_string(),
                vec!["640x480".to_string(), "1280x720".to_string()],
            ),
            ("YUYV".to_string(), vec!["640x480".to_string()]),
        ];
        let text = unsupported_format_detail("GREY 640x480", None, &offered);
        assert_eq!(
            text,
            "does not support GREY 640x480; it offers MJPG 640x480, 1280x720; YUYV 640x480"
        );
        let text = unsupported_format_detail("YUYV 1920x1080", Some("YUYV 1280x720"), &offered);
        assert!(text.contains("(the driver chose YUYV 1280x720)"), "{text}");
        assert!(unsupported_format_detail("GREY 1x1", None, &[]).ends_with("no capture formats"));
    }

    #[test]
    fn plausible_buffer_stamp_moves_the_capture_time_back_by_the_frame_age() {
        let (instant_now, system_now) = (Instant::now(), SystemTime::now());
        let mono_now = Duration::from_millis(10_000);
        let (i, s, stamp) = capture_time(
            Some(Duration::from_millis(9_970)),
            Some(mono_now),
            instant_now,
            system_now,
        );
        assert_eq!(stamp, Stamp::Buffer);
        // Exact: durations are integers (tolerance 0).
        assert_eq!(instant_now - i, Duration::from_millis(30));
        assert_eq!(system_now.duration_since(s).ok(), Some(Duration::from_millis(30)));
    }

    #[test]
    fn missing_future_or_stale_buffer_stamps_fall_back_to_the_wall_clock() {
        let (instant_now, system_now) = (Instant::now(), SystemTime::now());
        let now = Some(Duration::from_secs(100));
        for stamp in [
            None,
            Some(Duration::from_secs(101)),
            Some(Duration::from_secs(90)),
        ] {
            let (i, s, source) = capture_time(stamp, now, instant_now, system_now);
            assert_eq!(
                (i, s, source),
                (instant_now, system_now, Stamp::WallClock),
                "{stamp:?}"
            );
        }
        let (_, _, source) = capture_time(Some(Duration::from_secs(99)), None, instant_now, system_now);
        assert_eq!(source, Stamp::WallClock);
    }

    #[test]
    fn the_partner_frame_is_the_one_nearest_in_time() {
        let t0 = Instant::now();
        let times = [t0, t0 + Duration::from_millis(33), t0 + Duration::from_millis(66)];
        assert_eq!(nearest_in_time(&times, t0 + Duration::from_millis(40)), Some(1));
        assert_eq!(nearest_in_time(&times, t0 + Duration::from_millis(60)), Some(2));
        assert_eq!(nearest_in_time(&times, t0 + Duration::from_millis(500)), Some(2));
        assert_eq!(nearest_in_time(&[], t0), None);
    }

    #[test]
    fn the_monotonic_clock_is_readable() {
        let a = monotonic_now().expect("clock");
        let b = monotonic_now().expect("clock");
        assert!(b >= a);
    }
}
