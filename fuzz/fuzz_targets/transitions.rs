//! The training-set readers (CSV and JSON Lines), on arbitrary bytes.
#![no_main]

#[path = "../common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::transitions(data));
