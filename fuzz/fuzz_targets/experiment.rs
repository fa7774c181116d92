//! The experiment reader (`carrot compare`'s TOML), built-ins only.
#![no_main]

#[path = "../common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::experiment(data));
