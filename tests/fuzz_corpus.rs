//! The fuzzers' corpora replayed on stable: every file under `fuzz/corpus/<target>/` (and under
//! `fuzz/regressions/<target>/`, the inputs of crashes that were fixed) goes through the same case
//! function its libFuzzer target calls, from `fuzz/harness.rs`.

#[path = "../fuzz/harness.rs"]
mod harness;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

fn fuzz_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

/// The files of `dir`, sorted by name (an absent directory has none).
fn files_in(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Run every corpus and regression input of `target` through `case`; fail naming each input that
/// panicked. Returns how many corpus inputs there were.
fn replay(target: &str, case: fn(&[u8])) -> usize {
    let corpus = files_in(&fuzz_dir().join("corpus").join(target));
    let regressions = files_in(&fuzz_dir().join("regressions").join(target));
    let mut failed = Vec::new();
    for path in corpus.iter().chain(&regressions) {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if catch_unwind(AssertUnwindSafe(|| case(&bytes))).is_err() {
            failed.push(path.display().to_string());
        }
    }
    assert!(failed.is_empty(), "inputs that failed: {failed:#?}");
    corpus.len()
}

#[test]
fn every_decode_and_plan_corpus_input_plans_or_is_refused_as_an_input_error() {
    let inputs = replay("plan_bytes", harness::plan_case);
    // The committed corpus is a few hundred inputs; an empty one would make this test vacuous.
    assert!(inputs >= 10, "fuzz/corpus/plan_bytes has only {inputs} inputs");
}

#[test]
fn every_parameter_corpus_input_parses_within_range_or_is_refused_with_a_4xx() {
    let inputs = replay("params", harness::params_case);
    assert!(inputs >= 10, "fuzz/corpus/params has only {inputs} inputs");
}
