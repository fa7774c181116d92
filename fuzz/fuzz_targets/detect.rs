//! Detection by content, then every reader of the registry, on arbitrary bytes.
#![no_main]

#[path = "../common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::every_format(data));
