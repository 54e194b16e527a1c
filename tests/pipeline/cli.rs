//! The `graspd plan` command: JSON on stdout, an overlay file, one-line errors and exit codes.

use crate::helpers::data_dir;
use std::process::{Command, Output};

fn graspd(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_graspd"))
        .args(args)
        .output()
        .expect("the graspd binary runs")
}

fn spoon() -> String {
    data_dir().join("images/spoon.png").to_string_lossy().into_owned()
}

#[test]
fn plan_prints_the_database_as_json_with_the_effective_parameters() {
    let out = graspd(&["plan", &spoon(), "--finger-radius-px", "8", "--compact"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let db: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(db["params"]["finger_radius_px"], 8.0);
    assert_eq!(db["params"]["blur_sigma"], 1.4);
    assert_eq!(db["image"]["width"], 256);
    assert_eq!(db["objects"].as_array().unwrap().len(), 1);
    assert!(db["objects"][0]["segments"].as_array().unwrap().len() >= 3);
    assert_eq!(db["best"][0]["object"], 0);
}

#[test]
fn plan_writes_an_overlay_png_of_the_image_with_the_legend_beside_it() {
    let dir = std::env::temp_dir().join(format!("graspd-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let overlay = dir.join("spoon.png");
    let out = graspd(&["plan", &spoon(), "--overlay", overlay.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let picture = image::open(&overlay).expect("the overlay decodes");
    // The image at its size, the legend panel to its right.
    assert!(
        picture.width() > 256 && picture.height() >= 256,
        "{}x{}",
        picture.width(),
        picture.height()
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn assert_one_line_failure(out: &Output, needle: &str) {
    assert!(!out.status.success());
    assert!(out.stdout.is_empty(), "nothing on stdout");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(needle), "{stderr}");
}

#[test]
fn a_bad_parameter_is_one_line_naming_it_and_a_non_zero_exit() {
    let out = graspd(&["plan", &spoon(), "--finger-radius-px", "-3"]);
    assert_one_line_failure(&out, "finger_radius_px");
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn a_missing_file_and_an_undecodable_file_are_one_line_errors() {
    assert_one_line_failure(&graspd(&["plan", "/nonexistent/object.png"]), "cannot read");
    let not_an_image = data_dir().join("README.md");
    assert_one_line_failure(
        &graspd(&["plan", not_an_image.to_str().unwrap()]),
        "could not be decoded",
    );
}

#[test]
fn an_image_over_the_pixel_limit_is_refused() {
    let out = graspd(&["plan", &spoon(), "--max-pixels", "1000"]);
    assert_one_line_failure(&out, "over the limit");
}

#[test]
fn a_bare_graspd_prints_its_help_and_an_unknown_flag_is_one_line() {
    let bare = graspd(&[]);
    assert_eq!(bare.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bare.stderr).contains("plan"));
    let out = graspd(&["plan", &spoon(), "--hands", "3"]);
    assert_one_line_failure(&out, "--hands");
    assert_eq!(out.status.code(), Some(2));
}

/// `graspd plan --compact` of a test image with `extra` flags, as JSON.
fn plan_json(image: &str, extra: &[&str]) -> serde_json::Value {
    let path = data_dir().join("images").join(image);
    let mut args = vec!["plan", "--compact"];
    args.extend_from_slice(extra);
    args.push(path.to_str().expect("a UTF-8 path"));
    let out = graspd(&args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

// See: issue 14, point 5 (a valid grasp's entry is made only once the ranking has listed it).
#[test]
fn listing_fewer_valid_grasps_leaves_best_the_counts_and_the_listed_entries_exactly_as_in_the_full_list() {
    for image in ["hammer.png", "wrench.png"] {
        for rank_by in ["epsilon", "robustness"] {
            let full = plan_json(image, &["--rank-by", rank_by, "--best", "5"]);
            let objects = full["objects"].as_array().expect("a list of objects");
            assert!(!objects.is_empty(), "{image}: an object");
            for listed in [0usize, 2, 7] {
                let name = format!("{image}, rank_by {rank_by}, max_valid {listed}");
                let n = listed.to_string();
                let some = plan_json(image, &["--rank-by", rank_by, "--best", "5", "--max-valid", &n]);
                // Parsed from the same digits, equal values are equal bytes on the wire.
                assert_eq!(some["best"], full["best"], "{name}");
                assert_eq!(some["counts"], full["counts"], "{name}");
                assert_eq!(some["warnings"], full["warnings"], "{name}");
                let some_objects = some["objects"].as_array().expect("a list of objects");
                assert_eq!(some_objects.len(), objects.len(), "{name}");
                for (o, all) in some_objects.iter().zip(objects) {
                    let valid = all["grasps"]["valid"].as_array().expect("a list");
                    assert!(valid.len() > 5, "{name}: more valid grasps than best");
                    assert_eq!(o["grasps"]["best"], all["grasps"]["best"], "{name}");
                    assert_eq!(
                        o["grasps"]["valid"].as_array().expect("a list")[..],
                        valid[..listed],
                        "{name}"
                    );
                    assert_eq!(o["grasps"]["rejected"], all["grasps"]["rejected"], "{name}");
                    let mut counts = all["counts"].clone();
                    counts["valid_listed"] = listed.into();
                    assert_eq!(o["counts"], counts, "{name}");
                }
            }
        }
    }
}
