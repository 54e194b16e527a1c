//! Parameter parsing as `/v1/plan` does it: a query string, then optionally a newline and the
//! `params` part's bytes. See `../harness.rs` for the checks.

#![no_main]

#[path = "../harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| harness::params_case(data));
