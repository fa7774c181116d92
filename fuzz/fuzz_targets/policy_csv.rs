//! The policy reader for a model on CSV text (policies, time-dependent and stochastic policies, Q-tables told apart by header).
#![no_main]

#[path = "../common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::policy("csv", data));
