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

/// The policy reader for a model (every kind: deterministic, time-dependent,
/// stochastic), by extension, for a small model whose states and actions are
/// named and numbered.
pub fn policy(ext: &str, data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let m = policy_model();
    let _ = carrot_formats::policy_io::parse_policy_file(&m, ext, text, "fuzz");
}

fn policy_model() -> carrot_core::Mdp {
    static MODEL: std::sync::OnceLock<carrot_core::Mdp> = std::sync::OnceLock::new();
    MODEL.get_or_init(three_states).clone()
}

/// Three states (a, b, c; c terminal) and two actions (up, down).
fn three_states() -> carrot_core::Mdp {
    let mut b = carrot_core::MdpBuilder::new(3, 2);
    b.state_names(vec!["a".into(), "b".into(), "c".into()]).action_names(vec!["up".into(), "down".into()]);
    for s in 0..2 {
        for a in 0..2 {
            b.outcome(s, a, carrot_core::OutcomeSpec::new(2, 1.0, 1.0));
        }
    }
    b.terminal(2);
    b.build().expect("the policy model builds")
}

/// The metrics and curves readers, in both encodings.
pub fn metrics(data: &[u8]) {
    use carrot_formats::metrics::{read_metrics_from, MetricsLimits};
    use carrot_formats::transitions::TransitionFormat;
    let limits = MetricsLimits::from_env();
    let _ = read_metrics_from(data, "fuzz.csv", TransitionFormat::Csv, &limits);
    let _ = read_metrics_from(data, "fuzz.jsonl", TransitionFormat::Jsonl, &limits);
}

/// The experiment reader (`carrot compare`'s TOML), its models resolved in
/// an empty directory (so only built-ins resolve).
pub fn experiment(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("carrot-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&d);
        d
    });
    let _ = carrot_lab::experiment::Experiment::from_toml_named(text, "fuzz.toml", dir);
}
