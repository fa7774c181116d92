//! What the fuzz targets share: each reader behind one call, so that a
//! target is one line. A reader may fail on any input; it must not panic,
//! abort, or allocate past the caps of `carrot_formats::limits` (run.sh
//! gives libFuzzer an RSS limit to catch that).
#![allow(dead_code)] // each target uses one function

use carrot_formats::qtable_io::{
    parse_npy, parse_policy, parse_qtable_csv, parse_qtable_json, parse_qtable_npy, TableFormat,
};
use carrot_formats::registry::{by_name, parse_bytes, ReadOptions, FORMATS};

/// One model format's reader, with default options and with `--terminal 0`.
pub fn model_format(name: &str, data: &[u8]) {
    let Some(format) = by_name(name) else { return };
    let _ = parse_bytes(data, "fuzz", format, &ReadOptions::default());
    if format.expresses.terminal_option {
        let opts = ReadOptions { terminal: vec!["0".into()], ..ReadOptions::default() };
        let _ = parse_bytes(data, "fuzz", format, &opts);
    }
}

/// Detection, then every reader.
pub fn every_format(data: &[u8]) {
    let _ = carrot_formats::registry::detect_bytes(data);
    for f in FORMATS {
        let _ = parse_bytes(data, "fuzz", f, &ReadOptions::default());
    }
}

/// A Q-table (and policy) reader by extension.
pub fn qtable(ext: &str, data: &[u8]) {
    match ext {
        "npy" => {
            let _ = parse_npy(data, "fuzz.npy");
            let _ = parse_qtable_npy(data, "fuzz.npy");
        }
        _ => {
            let Ok(text) = std::str::from_utf8(data) else { return };
            if ext == "csv" {
                let _ = parse_qtable_csv(text, "fuzz.csv");
                let _ = parse_policy(text, "fuzz.csv", TableFormat::Csv);
            } else {
                let _ = parse_qtable_json(text, "fuzz.json");
                let _ = parse_policy(text, "fuzz.json", TableFormat::Json);
            }
        }
    }
}

/// The training-set readers.
pub fn transitions(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = carrot_formats::transitions::parse_csv("fuzz.csv", text);
    let _ = carrot_formats::transitions::parse_jsonl("fuzz.jsonl", text);
}
