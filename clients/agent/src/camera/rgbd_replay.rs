//! RGB-D replay: a folder of recorded colour + depth frames, looped at a set rate, as if an RGB-D
//! camera were capturing them.
//!
//! Naming: every PNG under the folder (subfolders included) whose file name contains `color` or
//! `rgb` (and not `depth`) is a colour frame; its depth is the file of the same folder whose name
//! has that word replaced by `depth` (`0001_color.png` + `0001_depth.png`, or `scene/rgb.png` +
//! `scene/depth.png` as in `tests/data/rgbd_scenes`). The depth must be 16-bit grey of the colour
//! frame's size (registered depth, `depth_scale_m` metres per unit, 0 = no data). Other PNGs
//! (`labels.png`, ...) are ignored.
//!
//! Intrinsics: the config's `camera_json` for every frame, else the `camera.json` beside the colour
//! frame, else the folder's own `camera.json`; `{fx, fy, cx, cy}` or a ROS CameraInfo (`K` or `k`,
//! nine numbers, row major). Each is checked at open (positive finite focal lengths) and sent as the
//! `camera` part unchanged. Frames play in path order, loaded once at open; sequence numbers keep
//! counting across loops.

use super::replay::{Playback, Recorded, pngs_under};
use super::{Frame, FrameError, FrameImages, FrameSource, pngs};
use crate::BoxFuture;
use std::path::Path;
use std::sync::Arc;

/// The words of a colour frame's file name, tried in this order; each is replaced by `depth`.
const COLOR_WORDS: [&str; 2] = ["color", "rgb"];

#[derive(Debug)]
pub struct RgbdReplaySource(Playback);

fn unavailable(folder: &Path, detail: impl Into<String>) -> FrameError {
    FrameError::Unavailable {
        source_name: format!("rgbd_replay {}", folder.display()),
        detail: detail.into(),
    }
}

/// The depth file name of a colour frame's file name, None when it is not a colour frame.
fn depth_name(color_name: &str) -> Option<String> {
    if color_name.contains("depth") {
        return None;
    }
    COLOR_WORDS
        .iter()
        .find(|w| color_name.contains(*w))
        .map(|w| color_name.replacen(w, "depth", 1))
}

fn number(value: &serde_json::Value) -> Option<f64> {
    value.as_f64().filter(|v| v.is_finite())
}

/// Check the intrinsics the way the service reads them: `fx, fy, cx, cy`, or a 9-number `K`/`k`;
/// focal lengths positive. The text is sent as it is.
pub fn check_camera_json(text: &str) -> Result<(), String> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("the camera json is not JSON: {e}"))?;
    let object = value
        .as_object()
        .ok_or_else(|| "the camera json is not an object".to_string())?;
    let (fx, fy, cx, cy) = if let Some(k) = object.get("K").or_else(|| object.get("k")) {
        let k: Vec<f64> = k
            .as_array()
            .map(|a| a.iter().filter_map(number).collect())
            .unwrap_or_default();
        if k.len() != 9 {
            return Err("the camera's K must be 9 finite numbers (row major)".into());
        }
        (k[0], k[4], k[2], k[5])
    } else {
        let get = |name: &str| {
            object
                .get(name)
                .and_then(number)
                .ok_or_else(|| format!("the camera json has no finite number {name} (nor a K)"))
        };
        (get("fx")?, get("fy")?, get("cx")?, get("cy")?)
    };
    if !(fx > 0.0 && fy > 0.0) {
        return Err(format!(
            "the camera's focal lengths fx {fx}, fy {fy} must be positive"
        ));
    }
    if !(cx.is_finite() && cy.is_finite()) {
        return Err("the camera's cx, cy must be finite".into());
    }
    Ok(())
}

fn read_camera(folder: &Path, path: &Path) -> Result<Arc<String>, FrameError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| unavailable(folder, format!("camera json {}: {e}", path.display())))?;
    check_camera_json(&text).map_err(|detail| FrameError::Malformed {
        origin: path.display().to_string(),
        detail,
    })?;
    Ok(Arc::new(text))
}

impl RgbdReplaySource {
    pub fn open(
        folder: &Path,
        camera_json: Option<&Path>,
        depth_scale_m: f64,
        rate_hz: f64,
    ) -> Result<Self, FrameError> {
        let read = |path: &Path| {
            std::fs::read(path).map_err(|e| unavailable(folder, format!("{}: {e}", path.display())))
        };
        let shared_camera = camera_json.map(|p| read_camera(folder, p)).transpose()?;
        let mut frames = Vec::new();
        for color_path in pngs_under(folder)? {
            let Some(name) = color_path.file_name().and_then(|n| n.to_str()) else {
                continue;
            };
            let Some(depth_file) = depth_name(name) else {
                continue;
            };
            let depth_path = color_path.with_file_name(depth_file);
            if !depth_path.is_file() {
                return Err(unavailable(
                    folder,
                    format!(
                        "{} has no depth partner {}",
                        color_path.display(),
                        depth_path.display()
                    ),
                ));
            }
            let origin = color_path
                .strip_prefix(folder)
                .unwrap_or(&color_path)
                .to_string_lossy()
                .to_string();
            let malformed = |detail: String| FrameError::Malformed {
                origin: origin.clone(),
                detail,
            };
            let color_png = read(&color_path)?;
            let depth_png = read(&depth_path)?;
            let (cw, ch) = pngs::png_size(&color_png).map_err(|e| malformed(format!("colour: {e}")))?;
            let (dw, dh) = pngs::png_size(&depth_png).map_err(|e| malformed(format!("depth: {e}")))?;
            if (cw, ch) != (dw, dh) {
                return Err(malformed(format!(
                    "colour is {cw} x {ch} px, depth {dw} x {dh} px (registered depth of the colour's size is needed)"
                )));
            }
            pngs::check_gray16(&depth_png).map_err(|e| malformed(format!("depth: {e}")))?;
            let camera = match &shared_camera {
                Some(camera) => camera.clone(),
                None => {
                    let beside = color_path.with_file_name("camera.json");
                    let at_root = folder.join("camera.json");
                    let path = [beside, at_root].into_iter().find(|p| p.is_file()).ok_or_else(|| {
                        malformed(
                            "no camera json: give [camera] camera_json, or put camera.json beside the frame or in the folder"
                                .into(),
                        )
                    })?;
                    read_camera(folder, &path)?
                }
            };
            frames.push(Recorded {
                images: FrameImages::Rgbd {
                    color_png: Arc::new(color_png),
                    depth_png: Arc::new(depth_png),
                    camera_json: camera,
                    depth_scale_m,
                },
                width_px: cw,
                height_px: ch,
                origin,
            });
        }
        if frames.is_empty() {
            return Err(unavailable(
                folder,
                "no colour frames found (PNG file names with `color` or `rgb`, each with its `depth` partner)",
            ));
        }
        Ok(Self(Playback::new("rgbd replay", folder, frames, rate_hz)))
    }

    /// How many recorded frames one loop plays.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.len() == 0
    }
}

impl FrameSource for RgbdReplaySource {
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

    const CAMERA: &str = r#"{"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5}"#;

    fn gray16(w: u32, h: u32) -> Vec<u8> {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, w, h);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Sixteen);
        let mut writer = encoder.write_header().expect("header");
        writer
            .write_image_data(&vec![3; (w * h * 2) as usize])
            .expect("data");
        writer.finish().expect("finish");
        out
    }

    fn gray8(w: u32, h: u32) -> Vec<u8> {
        pngs::encode_gray8(w, h, &vec![100; (w * h) as usize]).expect("encode")
    }

    #[tokio::test]
    async fn subfolders_of_rgb_and_depth_and_flat_color_depth_pairs_loop_in_path_order() {
        let dir = tempfile::tempdir().expect("temp dir");
        let d = dir.path();
        std::fs::create_dir_all(d.join("b_scene")).expect("mkdir");
        std::fs::write(d.join("b_scene/rgb.png"), gray8(4, 3)).expect("write");
        std::fs::write(d.join("b_scene/depth.png"), gray16(4, 3)).expect("write");
        std::fs::write(d.join("b_scene/labels.png"), gray8(4, 3)).expect("write");
        std::fs::write(
            d.join("b_scene/camera.json"),
            r#"{"K": [500, 0, 2, 0, 500, 1.5, 0, 0, 1]}"#,
        )
        .expect("write");
        std::fs::write(d.join("a_color.png"), gray8(4, 3)).expect("write");
        std::fs::write(d.join("a_depth.png"), gray16(4, 3)).expect("write");
        std::fs::write(d.join("camera.json"), CAMERA).expect("write");
        let mut source = RgbdReplaySource::open(d, None, 0.001, 1000.0).expect("open");
        assert_eq!(source.len(), 2);
        let mut origins = Vec::new();
        for expected_seq in 0..3 {
            let f = source.next_frame().await.expect("frame");
            assert_eq!(f.seq, expected_seq);
            assert_eq!((f.width_px, f.height_px), (4, 3));
            let FrameImages::Rgbd {
                camera_json,
                depth_scale_m,
                ..
            } = &f.images
            else {
                panic!("not an RGB-D frame: {:?}", f.images);
            };
            assert_eq!(*depth_scale_m, 0.001);
            // Each frame carries the camera.json beside it, else the folder's.
            let expected_camera = if f.origin.starts_with("b_scene") {
                "K"
            } else {
                "fx"
            };
            assert!(camera_json.contains(expected_camera), "{camera_json}");
            origins.push(f.origin);
        }
        assert_eq!(origins, ["a_color.png", "b_scene/rgb.png", "a_color.png"]);
    }

    #[test]
    fn a_colour_frame_without_depth_an_8_bit_depth_or_a_size_mismatch_is_refused() {
        let dir = tempfile::tempdir().expect("temp dir");
        let d = dir.path();
        std::fs::write(d.join("camera.json"), CAMERA).expect("write");
        std::fs::write(d.join("x_color.png"), gray8(4, 3)).expect("write");
        let err = RgbdReplaySource::open(d, None, 0.001, 10.0).expect_err("no depth");
        assert!(err.to_string().contains("has no depth partner"), "{err}");
        std::fs::write(d.join("x_depth.png"), gray8(4, 3)).expect("write");
        let err = RgbdReplaySource::open(d, None, 0.001, 10.0).expect_err("8-bit depth");
        assert!(
            err.to_string()
                .contains("8-bit grey; a depth frame must be 16-bit grey"),
            "{err}"
        );
        std::fs::write(d.join("x_depth.png"), gray16(5, 3)).expect("write");
        let err = RgbdReplaySource::open(d, None, 0.001, 10.0).expect_err("size");
        assert!(
            err.to_string().contains("colour is 4 x 3 px, depth 5 x 3 px"),
            "{err}"
        );
    }

    #[test]
    fn a_frame_without_intrinsics_or_with_bad_ones_is_refused_and_the_config_file_serves_all() {
        let dir = tempfile::tempdir().expect("temp dir");
        let d = dir.path();
        std::fs::write(d.join("x_rgb.png"), gray8(4, 3)).expect("write");
        std::fs::write(d.join("x_depth.png"), gray16(4, 3)).expect("write");
        let err = RgbdReplaySource::open(d, None, 0.001, 10.0).expect_err("no camera");
        assert!(err.to_string().contains("no camera json"), "{err}");
        let elsewhere = tempfile::tempdir().expect("temp dir");
        let camera = elsewhere.path().join("intrinsics.json");
        std::fs::write(&camera, r#"{"fx": 0, "fy": 500, "cx": 1, "cy": 1}"#).expect("write");
        let err = RgbdReplaySource::open(d, Some(&camera), 0.001, 10.0).expect_err("fx 0");
        assert!(err.to_string().contains("fx 0, fy 500 must be positive"), "{err}");
        std::fs::write(&camera, CAMERA).expect("write");
        let source = RgbdReplaySource::open(d, Some(&camera), 0.001, 10.0).expect("open");
        assert_eq!(source.len(), 1);
    }

    #[test]
    fn only_colour_names_have_a_depth_name() {
        assert_eq!(depth_name("0001_color.png").as_deref(), Some("0001_depth.png"));
        assert_eq!(depth_name("rgb.png").as_deref(), Some("depth.png"));
        assert_eq!(depth_name("depth.png"), None);
        assert_eq!(depth_name("labels.png"), None);
        assert!(check_camera_json(r#"{"K": [1, 0, 0]}"#).is_err());
        assert!(check_camera_json("[]").is_err());
        assert!(check_camera_json(CAMERA).is_ok());
    }
}
