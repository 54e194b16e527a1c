//! Decode + plan: arbitrary bytes (first byte: parameters; the rest: the image) through
//! `graspd::pipeline::plan_bytes` with small size limits. See `../harness.rs` for the checks.

#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::plan_case(data));
