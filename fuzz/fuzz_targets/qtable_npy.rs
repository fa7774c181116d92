//! The .npy Q-table reader (and the policy reader where there is one), on arbitrary bytes.
#![no_main]

#[path = "../common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| common::qtable("npy", data));
