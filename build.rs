//! Sets `cfg(shared_data_missing)` when the real-image data beside the repository is absent and
//! CI is not running, so that the tests reading it are reported as ignored with their reason
//! (`#[cfg_attr(shared_data_missing, ignore = "...")]`) instead of passing with nothing checked.
//!
//! The data is `../shared/data/silhouettes_mpeg7`, `../shared/data/stereo_middeval3_q` and
//! `../shared/data/scenes` (read at run time, never copied into the repository). Under CI
//! (`CI=true`) the cfg is never set: the tests run and fail, naming the missing folder.
//!
//! Rebuild cost: a build script that reruns makes cargo recompile the whole crate, so this one
//! reruns only when `CI` changes, when this file changes, or when a file under the folders
//! changes while they exist. Cargo reruns a script every build for a watched path that does not
//! exist, so an absent folder is not watched: after adding the data to a clone that was built
//! without it, `touch build.rs` (the ignore reasons say so).

use std::path::Path;

/// The folders the real-image tests read, relative to the manifest directory.
const SHARED_FOLDERS: &[&str] = &[
    "../shared/data/silhouettes_mpeg7",
    "../shared/data/stereo_middeval3_q",
    "../shared/data/scenes",
];

fn main() {
    println!("cargo::rustc-check-cfg=cfg(shared_data_missing)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=CI");
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let mut missing = false;
    for folder in SHARED_FOLDERS {
        if Path::new(&manifest).join(folder).is_dir() {
            println!("cargo::rerun-if-changed={folder}");
        } else {
            missing = true;
        }
    }
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    if missing && !ci {
        println!("cargo::rustc-cfg=shared_data_missing");
    }
}
