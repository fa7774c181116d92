//! The fuzz corpus kept in the repository (`fuzz/corpus/<target>/`, the
//! reproducers of fixed bugs among it) replayed through the readers its
//! targets call, on stable Rust: none of them may panic, so that CI fails if
//! a fixed crash comes back.

use std::path::{Path, PathBuf};

use carrot_core::{MdpBuilder, OutcomeSpec};
use carrot_formats::metrics::{read_metrics_from, MetricsLimits};
use carrot_formats::qtable_io::{
    parse_npy, parse_policy, parse_qtable_csv, parse_qtable_json, parse_qtable_npy, TableFormat,
};
use carrot_formats::registry::{by_name, detect_bytes, parse_bytes, ReadOptions, FORMATS};
use carrot_formats::transitions::TransitionFormat;

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus").join(target);
    let mut files: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: an empty corpus", dir.display());
    files
}

fn text(bytes: &[u8]) -> Option<&str> {
    std::str::from_utf8(bytes).ok()
}

#[test]
fn the_model_corpus_reads_without_panicking() {
    for (target, name) in [
        ("course", "course"),
        ("toml", "toml"),
        ("grid", "grid"),
        ("cassandra", "cassandra"),
        ("gym_json", "gym-json"),
        ("npz", "npz"),
    ] {
        let format = by_name(name).unwrap();
        for (_, bytes) in corpus(target) {
            let _ = parse_bytes(&bytes, "fuzz", format, &ReadOptions::default());
        }
    }
    for (_, bytes) in corpus("detect") {
        let _ = detect_bytes(&bytes);
        for f in FORMATS {
            let _ = parse_bytes(&bytes, "fuzz", f, &ReadOptions::default());
        }
    }
}

#[test]
fn the_table_log_and_metrics_corpus_reads_without_panicking() {
    for (_, b) in corpus("qtable_npy") {
        let _ = parse_npy(&b, "fuzz.npy");
        let _ = parse_qtable_npy(&b, "fuzz.npy");
    }
    for (target, format) in [("qtable_csv", TableFormat::Csv), ("qtable_json", TableFormat::Json)] {
        for (_, b) in corpus(target) {
            let Some(t) = text(&b) else { continue };
            let _ = if format == TableFormat::Csv {
                parse_qtable_csv(t, "fuzz").map(drop)
            } else {
                parse_qtable_json(t, "fuzz").map(drop)
            };
            let _ = parse_policy(t, "fuzz", format);
        }
    }
    for (_, b) in corpus("transitions") {
        let Some(t) = text(&b) else { continue };
        let _ = carrot_formats::transitions::parse_csv("fuzz.csv", t);
        let _ = carrot_formats::transitions::parse_jsonl("fuzz.jsonl", t);
    }
    for (_, b) in corpus("metrics") {
        for format in [TransitionFormat::Csv, TransitionFormat::Jsonl] {
            let _ = read_metrics_from(&b[..], "fuzz", format, &MetricsLimits::default());
        }
    }
}

#[test]
fn the_policy_corpus_reads_without_panicking() {
    let mut b = MdpBuilder::new(3, 2);
    b.state_names(vec!["a".into(), "b".into(), "c".into()]).action_names(vec!["up".into(), "down".into()]);
    for s in 0..2 {
        for a in 0..2 {
            b.outcome(s, a, OutcomeSpec::new(2, 1.0, 1.0));
        }
    }
    b.terminal(2);
    let m = b.build().unwrap();
    for (target, ext) in [("policy_csv", "csv"), ("policy_json", "json")] {
        for (_, bytes) in corpus(target) {
            let Some(t) = text(&bytes) else { continue };
            let _ = carrot_formats::policy_io::parse_policy_file(&m, ext, t, "fuzz");
        }
    }
}
