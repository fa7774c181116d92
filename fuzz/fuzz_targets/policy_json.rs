//! The policy reader for a model on JSON text.
#![no_main]

#[path = "../common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::policy("json", data));
