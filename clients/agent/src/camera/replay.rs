//! Replay: a folder of recorded stereo frames, looped at a set rate, as if a camera were capturing them.
//!
//! Layout `pairs`: files whose name contains `left` each with a partner where `left` is replaced by
//! `right` (`0001_left.png` + `0001_right.png`, or `left/0001.png` + `right/0001.png`). Layout
//! `side_by_side`: every `*.png` is one frame, left half then right half. Frames play in file-name order
//! and are loaded once at open (a replay folder is small). Sequence numbers keep counting across loops.

use super::{Frame, FrameError, FrameImages, FrameSource, Pacer, pngs};
use crate::BoxFuture;
use crate::config::Layout;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Instant, SystemTime};

/// One recorded frame, loaded at open.
#[derive(Debug)]
pub(super) struct Recorded {
    pub(super) images: FrameImages,
    pub(super) width_px: u32,
    pub(super) height_px: u32,
    pub(super) origin: String,
}

/// Recorded frames played in a loop at a set rate: what every replay source does once its folder
/// is read.
#[derive(Debug)]
pub(super) struct Playback {
    /// `replay`, `rgbd replay`: what [`Playback::describe`] calls it.
    kind: &'static str,
    folder: PathBuf,
    frames: Vec<Recorded>,
    next_index: usize,
    next_seq: u64,
    pacer: Pacer,
}

impl Playback {
    /// `frames` is not empty (each source refuses an empty folder with its own words).
    pub(super) fn new(kind: &'static str, folder: &Path, frames: Vec<Recorded>, rate_hz: f64) -> Self {
        Self {
            kind,
            folder: folder.to_path_buf(),
            frames,
            next_index: 0,
            next_seq: 0,
            pacer: Pacer::new(rate_hz),
        }
    }

    pub(super) fn len(&self) -> usize {
        self.frames.len()
    }

    /// The next frame, when the rate says; sequence numbers keep counting across loops.
    pub(super) async fn next_frame(&mut self) -> Frame {
        self.pacer.tick().await;
        let recorded = &self.frames[self.next_index % self.frames.len()];
        self.next_index = (self.next_index + 1) % self.frames.len();
        let seq = self.next_seq;
        self.next_seq += 1;
        Frame {
            seq,
            captured_at: SystemTime::now(),
            captured_mono: Instant::now(),
            images: recorded.images.clone(),
            width_px: recorded.width_px,
            height_px: recorded.height_px,
            origin: recorded.origin.clone(),
        }
    }

    pub(super) fn describe(&self) -> String {
        format!(
            "{} of {} frames from {}",
            self.kind,
            self.frames.len(),
            self.folder.display()
        )
    }
}

#[derive(Debug)]
pub struct ReplaySource(Playback);

fn unavailable(folder: &Path, detail: impl Into<String>) -> FrameError {
    FrameError::Unavailable {
        source_name: format!("replay {}", folder.display()),
        detail: detail.into(),
    }
}

pub(super) fn pngs_under(folder: &Path) -> Result<Vec<PathBuf>, FrameError> {
    let mut out = Vec::new();
    let mut stack = vec![folder.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let entries =
            std::fs::read_dir(&dir).map_err(|e| unavailable(folder, format!("{}: {e}", dir.display())))?;
        for entry in entries {
            let path = entry.map_err(|e| unavailable(folder, e.to_string()))?.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
                out.push(path);
            }
        }
    }
    out.sort();
    Ok(out)
}

fn read(folder: &Path, path: &Path) -> Result<Vec<u8>, FrameError> {
    std::fs::read(path).map_err(|e| unavailable(folder, format!("{}: {e}", path.display())))
}

impl ReplaySource {
    pub fn open(folder: &Path, rate_hz: f64, layout: Layout) -> Result<Self, FrameError> {
        let files = pngs_under(folder)?;
        let mut frames = Vec::new();
        match layout {
            Layout::Pairs => {
                for left_path in &files {
                    let rel = left_path.strip_prefix(folder).unwrap_or(left_path);
                    let rel_text = rel.to_string_lossy();
                    if !rel_text.contains("left") {
                        continue;
                    }
                    let right_path = folder.join(rel_text.replacen("left", "right", 1));
                    if !right_path.is_file() {
                        return Err(unavailable(
                            folder,
                            format!("{} has no partner {}", left_path.display(), right_path.display()),
                        ));
                    }
                    let left_png = read(folder, left_path)?;
                    let right_png = read(folder, &right_path)?;
                    let origin = rel_text.to_string();
                    let malformed = |detail: String| FrameError::Malformed {
                        origin: origin.clone(),
                        detail,
                    };
                    let (lw, lh) = pngs::png_size(&left_png).map_err(malformed)?;
                    let (rw, rh) = pngs::png_size(&right_png).map_err(malformed)?;
                    if (lw, lh) != (rw, rh) {
                        return Err(malformed(format!("left is {lw} x {lh} px, right {rw} x {rh} px")));
                    }
                    frames.push(Recorded {
                        images: FrameImages::Stereo {
                            left_png: Arc::new(left_png),
                            right_png: Arc::new(right_png),
                        },
                        width_px: lw,
                        height_px: lh,
                        origin,
                    });
                }
            }
            Layout::SideBySide => {
                for path in &files {
                    let origin = path
                        .strip_prefix(folder)
                        .unwrap_or(path)
                        .to_string_lossy()
                        .to_string();
                    let bytes = read(folder, path)?;
                    let (left_png, right_png, w, h) =
                        pngs::split_side_by_side(&bytes).map_err(|detail| FrameError::Malformed {
                            origin: origin.clone(),
                            detail,
                        })?;
                    frames.push(Recorded {
                        images: FrameImages::Stereo {
                            left_png: Arc::new(left_png),
                            right_png: Arc::new(right_png),
                        },
                        width_px: w,
                        height_px: h,
                        origin,
                    });
                }
            }
        }
        if frames.is_empty() {
            return Err(unavailable(folder, format!("no {layout:?} frames found")));
        }
        Ok(Self(Playback::new("replay", folder, frames, rate_hz)))
    }

    /// How many recorded frames one loop plays.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.len() == 0
    }
}

impl FrameSource for ReplaySource {
    fn next_frame(&mut self) -> BoxFuture<'_, Result<Frame, FrameError>> {
        Box::pin(async move { Ok(self.0.next_frame().await) })
    }

    fn describe(&self) -> String {
        self.0.describe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_folder(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("agent-replay-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    fn gray(w: u32, h: u32, v: u8) -> Vec<u8> {
        pngs::encode_gray8(w, h, &vec![v; (w * h) as usize]).expect("encode")
    }

    #[tokio::test]
    async fn pairs_loop_in_name_order_and_sequence_numbers_keep_counting() {
        let dir = temp_folder("pairs");
        for (name, v) in [("b", 2), ("a", 1)] {
            std::fs::write(dir.join(format!("{name}_left.png")), gray(4, 3, v)).expect("write");
            std::fs::write(dir.join(format!("{name}_right.png")), gray(4, 3, v)).expect("write");
        }
        let mut source = ReplaySource::open(&dir, 1000.0, Layout::Pairs).expect("open");
        assert_eq!(source.len(), 2);
        let mut seen = Vec::new();
        for _ in 0..5 {
            let f = source.next_frame().await.expect("frame");
            seen.push((f.seq, f.origin.clone()));
            assert_eq!((f.width_px, f.height_px), (4, 3));
        }
        let origins: Vec<&str> = seen.iter().map(|(_, o)| o.as_str()).collect();
        assert_eq!(
            origins,
            [
                "a_left.png",
                "b_left.png",
                "a_left.png",
                "b_left.png",
                "a_left.png"
            ]
        );
        let seqs: Vec<u64> = seen.iter().map(|(s, _)| *s).collect();
        assert_eq!(seqs, [0, 1, 2, 3, 4]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[tokio::test]
    async fn left_and_right_subfolders_pair_up() {
        let dir = temp_folder("subfolders");
        std::fs::create_dir_all(dir.join("left")).expect("mkdir");
        std::fs::create_dir_all(dir.join("right")).expect("mkdir");
        std::fs::write(dir.join("left/0001.png"), gray(2, 2, 5)).expect("write");
        std::fs::write(dir.join("right/0001.png"), gray(2, 2, 6)).expect("write");
        let source = ReplaySource::open(&dir, 10.0, Layout::Pairs).expect("open");
        assert_eq!(source.len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn left_frame_without_a_right_partner_is_an_error() {
        let dir = temp_folder("orphan");
        std::fs::write(dir.join("x_left.png"), gray(2, 2, 5)).expect("write");
        let err = ReplaySource::open(&dir, 10.0, Layout::Pairs).expect_err("orphan");
        assert!(err.to_string().contains("no partner"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn pair_of_different_sizes_is_malformed() {
        let dir = temp_folder("sizes");
        std::fs::write(dir.join("x_left.png"), gray(2, 2, 5)).expect("write");
        std::fs::write(dir.join("x_right.png"), gray(3, 2, 5)).expect("write");
        let err = ReplaySource::open(&dir, 10.0, Layout::Pairs).expect_err("sizes");
        assert!(
            err.to_string().contains("left is 2 x 2 px, right 3 x 2 px"),
            "{err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[tokio::test]
    async fn side_by_side_frames_are_split() {
        let dir = temp_folder("sbs");
        std::fs::write(dir.join("f.png"), gray(8, 2, 9)).expect("write");
        let mut source = ReplaySource::open(&dir, 1000.0, Layout::SideBySide).expect("open");
        let f = source.next_frame().await.expect("frame");
        assert_eq!((f.width_px, f.height_px), (4, 2));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[tokio::test]
    async fn frames_are_paced_at_the_set_rate() {
        let dir = temp_folder("rate");
        std::fs::write(dir.join("x_left.png"), gray(2, 2, 5)).expect("write");
        std::fs::write(dir.join("x_right.png"), gray(2, 2, 5)).expect("write");
        let mut source = ReplaySource::open(&dir, 20.0, Layout::Pairs).expect("open");
        let start = Instant::now();
        for _ in 0..5 {
            source.next_frame().await.expect("frame");
        }
        // 5 frames at 20 Hz: the first is immediate, four periods of 50 ms follow (tolerance +150 ms).
        let ms = start.elapsed().as_millis();
        assert!((195..=350).contains(&ms), "5 frames at 20 Hz took {ms} ms");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
