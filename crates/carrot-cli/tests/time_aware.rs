//! `learn --time-aware` end to end, on a model whose best action depends on
//! the steps left: its time-aware table reaches the time-limited optimum,
//! which no stationary policy reaches, and `show`, `eval`, `play` and
//! `grade` read the table's time dimension.

mod util;
use util::{fails, json, ok, path, tmp};

/// Two states, `x` and the terminal `end`, and two steps. In `x`, `safe`
/// pays 0.5 and stays, `risky` pays 0.6 and ends. With two steps left the
/// best is safe then risky, 0.5 + 0.6 = 1.1 (the time-limited optimum);
/// with one left, risky (0.6 > 0.5). A stationary policy does at best
/// safe twice, 1.0 (risky alone is 0.6).
const LAST_STEP: &str = r#"
name = "last-step"
discount = 1.0
states = ["x", "end"]
actions = ["safe", "risky"]
terminal = ["end"]
start = "x"
max_steps = 2

[[transition]]
from = "x"
action = "safe"
to = "x"
reward = 0.5

[[transition]]
from = "x"
action = "risky"
to = "end"
reward = 0.6
"#;

fn model(dir: &tempfile::TempDir) -> String {
    let p = path(dir, "last-step.toml");
    std::fs::write(&p, LAST_STEP).unwrap();
    p
}

fn close(a: &serde_json::Value, b: f64) -> bool {
    a.as_f64().is_some_and(|a| (a - b).abs() < 1e-9)
}

#[test]
fn a_time_aware_learner_reaches_the_time_limited_optimum_a_stationary_one_cannot() {
    let dir = tmp();
    let m = model(&dir);
    let q = path(&dir, "q.csv");
    let learn = ["learn", &m, "--episodes", "3000", "--alpha", "0.1", "--seed", "1", "--json"];
    let timed = json(&[&learn[..], &["--time-aware", "--out", &q]].concat());
    assert!(close(&timed["grade"]["optimal_value"], 1.1), "{timed}");
    assert!(close(&timed["grade"]["policy_value"], 1.1), "{timed}");
    assert!(close(&timed["evaluation"]["mean_return"], 1.1), "{timed}");
    assert_eq!(timed["hyperparameters"]["time_aware"], true);
    let stationary = json(&learn);
    assert!(close(&stationary["grade"]["optimal_value"], 1.1), "{stationary}");
    assert!(stationary["grade"]["policy_value"].as_f64().unwrap() <= 1.0 + 1e-9, "{stationary}");

    // The table: two layers, steps_left 2 then 1, converged to Q_0 and Q_1.
    let text = std::fs::read_to_string(&q).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "steps_left,state,safe,risky");
    assert_eq!(lines.len(), 5, "{text}");
    let row = |i: usize| -> Vec<f64> { lines[i].split(',').skip(2).map(|v| v.parse().unwrap()).collect() };
    assert!(lines[1].starts_with("2,x,") && lines[3].starts_with("1,x,"), "{text}");
    assert!((row(1)[0] - 1.1).abs() < 1e-3 && (row(1)[1] - 0.6).abs() < 1e-3, "{text}");
    assert!((row(3)[0] - 0.5).abs() < 1e-3 && (row(3)[1] - 0.6).abs() < 1e-3, "{text}");

    // show prints one layer: the first step's by default, or the one asked for
    let first = ok(&["show", &q, "--color", "never"]);
    assert!(first.contains("2 of 2 steps left"), "{first}");
    let last = ok(&["show", &q, "--steps-left", "1", "--color", "never"]);
    assert!(last.contains("1 of 2 steps left"), "{last}");
    assert_ne!(first, last);
    fails(&["show", &q, "--steps-left", "3"], 2, "expected 1 to 2");

    // eval runs the time-dependent policy; grade evaluates it exactly
    let eval = json(&["eval", &m, &q, "--episodes", "20", "--json"]);
    assert!(close(&eval["mean_return"], 1.1) && close(&eval["ratio"], 1.0), "{eval}");
    let grade = json(&["grade", &m, &q, "--json"]);
    let text = grade.to_string();
    assert!(text.contains("1.1"), "{text}");
    let play = ok(&["play", &m, &q, "--episodes", "1", "--color", "never"]);
    assert!(play.contains("safe") && play.contains("risky"), "{play}");

    // every format keeps the time dimension
    for ext in ["json", "npy"] {
        let other = path(&dir, &format!("q.{ext}"));
        let again = json(&[&learn[..], &["--time-aware", "--out", &other]].concat());
        assert!(close(&again["grade"]["policy_value"], 1.1), "{again}");
        let eval = json(&["eval", &m, &other, "--episodes", "5", "--json"]);
        assert!(close(&eval["ratio"], 1.0), "{ext}: {eval}");
    }
}

#[test]
fn time_aware_needs_a_time_limit() {
    let dir = tmp();
    let m = model(&dir);
    fails(
        &["learn", &m, "--time-aware", "--time-limit", "0"],
        2,
        "--time-aware: learning that knows the clock needs a time limit",
    );
}
