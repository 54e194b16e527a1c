//! Every example config in clients/agent/examples/ loads and validates.

use graspd_agent::config::AgentConfig;

#[test]
fn every_example_config_loads() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut loaded = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("examples folder") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            // The robot example names its key by environment variable; loading does not need it set.
            let config = AgentConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            config
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            loaded.push(
                path.file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default(),
            );
        }
    }
    loaded.sort();
    assert_eq!(
        loaded,
        [
            "replay-sim-hand.toml",
            "rgbd-replay-parallel.toml",
            "rgbd-replay-sim-hand.toml",
            "robot-http-cameras.toml",
            "serial-side-by-side.toml",
            "v4l2-stereo-pair.toml"
        ]
    );
}

#[tokio::test]
async fn the_rgbd_example_replays_the_committed_table_scene_from_the_tables_own_frame() {
    use graspd_agent::camera::{self, FrameImages};
    use graspd_agent::nalgebra::{Point3, Vector3};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rgbd-replay-sim-hand.toml");
    let config = AgentConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(config.calibration, None);
    assert_eq!(config.scene.target_m, Some([0.17, 0.10, 0.11]));
    let mut source = camera::from_config(&config.camera).expect("the table scene opens");
    let frame = source.next_frame().await.expect("frame");
    assert_eq!(frame.origin, "rgb.png");
    assert!(matches!(frame.images, FrameImages::Rgbd { depth_scale_m, .. } if depth_scale_m == 0.001));
    // The table scene's camera (examples/test_rgbd_scenes): 0.9 m along its optical axis to the
    // table's origin, the axis tilted 50 deg from the table's normal, looking away (+y) and down.
    let base_from_camera = config.hand_eye.base_from_camera.isometry().expect("pose");
    let origin = base_from_camera * Point3::new(0.0, 0.0, 0.9);
    assert!(origin.coords.norm() < 1e-6, "{origin:?}");
    let t = 50f64.to_radians();
    let axis = base_from_camera.rotation * Vector3::z();
    assert!(
        (axis - Vector3::new(0.0, t.sin(), -t.cos())).norm() < 1e-9,
        "{axis:?}"
    );
}

#[test]
fn the_robot_example_names_a_target_and_the_empty_trays_picture() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/robot-http-cameras.toml");
    let config = AgentConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(config.scene.target, Some([320.0, 260.0]));
    assert_eq!(
        config.scene.background.as_deref(),
        Some(std::path::Path::new("/etc/graspd-agent/empty-tray.png"))
    );
}

#[test]
fn v4l2_example_loads_with_its_devices_and_pixel_format() {
    use graspd_agent::config::{CameraConfig, PixelFormat};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/v4l2-stereo-pair.toml");
    let config = AgentConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    config.validate().expect("valid");
    match &config.camera {
        CameraConfig::V4l2 {
            left_device,
            right_device,
            device,
            width,
            height,
            fps,
            pixel_format,
            ..
        } => {
            assert_eq!(left_device.as_deref(), Some(std::path::Path::new("/dev/video0")));
            assert_eq!(right_device.as_deref(), Some(std::path::Path::new("/dev/video2")));
            assert_eq!(device, &None);
            assert_eq!((*width, *height, *fps), (640, 480, Some(30)));
            assert_eq!(*pixel_format, PixelFormat::Yuyv);
        }
        other => panic!("expected a v4l2 camera, got {other:?}"),
    }
}

/// Without the feature the config still loads, and building the source says which feature is missing.
#[cfg(not(feature = "v4l2"))]
#[test]
fn v4l2_source_without_the_feature_names_the_feature() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/v4l2-stereo-pair.toml");
    let config = AgentConfig::load(&path).expect("load");
    let err = graspd_agent::camera::from_config(&config.camera)
        .err()
        .expect("no v4l2 without the feature");
    assert!(err.to_string().contains("--features v4l2"), "{err}");
}

/// With the feature, the example's devices are opened; on a machine without them the error names the
/// device (CI has no camera, so this is the path it takes there).
#[cfg(feature = "v4l2")]
#[test]
fn v4l2_source_from_the_example_opens_or_names_the_missing_device() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/v4l2-stereo-pair.toml");
    let config = AgentConfig::load(&path).expect("load");
    if !std::path::Path::new("/dev/video0").exists() {
        let err = graspd_agent::camera::from_config(&config.camera)
            .err()
            .expect("no camera here");
        assert!(err.to_string().contains("v4l2 /dev/video0: cannot open"), "{err}");
    }
}

#[test]
fn the_parallel_example_drives_a_parallel_gripper_of_its_stroke() {
    use graspd_agent::config::{Gripper, HandKind};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rgbd-replay-parallel.toml");
    let config = AgentConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(config.hand.kind, HandKind::Parallel);
    assert_eq!(
        config.hand.gripper().expect("gripper"),
        Gripper::Parallel {
            max_opening_m: 0.085,
            clearance_m: 0.01
        }
    );
}
