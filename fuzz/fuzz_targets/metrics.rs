//! The metrics and curves readers (CSV and JSON Lines), under the caps of run.sh.
#![no_main]

#[path = "../common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::metrics(data));
