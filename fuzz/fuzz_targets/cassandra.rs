//! The cassandra reader (the registry's row), on arbitrary bytes, with and without `--terminal`.
#![no_main]

#[path = "../common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::model_format("cassandra", data));
