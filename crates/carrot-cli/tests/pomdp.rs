//! End-to-end runs of `carrot solve` on models with percepts: planning over beliefs.

mod util;

use serde_json::Value;
use util::{carrot, fails, json, ok, path, repo, stderr, tmp};

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("expected a number, found {v}"))
}

fn tiger() -> String {
    repo().join("examples/tiger.POMDP").display().to_string()
}

/// The optimal value of tiger (γ = 0.95) at the uniform belief, to the
/// digits pomdp-solve's incremental pruning reports (docs/pomdp.md).
const TIGER_VALUE: f64 = 19.37;

#[test]
fn solve_on_tiger_plans_over_beliefs_and_says_so() {
    let out = ok(&["solve", &tiger()]);
    assert!(out.contains("senses 2 percepts (tiger-left, tiger-right), not the state"), "{out}");
    assert!(out.contains("converged"), "{out}");
    assert!(!out.contains("start value 200"), "{out}");
    let v = json(&["solve", &tiger(), "--json", "--gap", "1e-2"]);
    let (lo, hi) = (num(&v["lower"]), num(&v["upper"]));
    assert!(lo <= TIGER_VALUE + 0.01 && TIGER_VALUE - 0.01 <= hi, "{v}");
    assert!(num(&v["gap"]) <= 1e-2, "{v}");
    assert_eq!(v["termination"], "converged");
    assert_eq!(v["model"], "pomdp");
    assert_eq!(v["algorithm"], "hsvi");
}

#[test]
fn fully_observed_is_todays_answer_labelled_as_an_upper_bound() {
    let out = ok(&["solve", &tiger(), "--fully-observed"]);
    assert!(out.contains("start value 200.000000"), "{out}");
    assert!(out.contains("an upper bound on the value over beliefs"), "{out}");
    let v = json(&["solve", &tiger(), "--fully-observed", "--json"]);
    assert_eq!(v["fully_observed"], true);
    assert!((num(&v["start_value"]) - 200.0).abs() < 1e-6);
}

#[test]
fn every_belief_method_brackets_tigers_value() {
    for m in ["hsvi", "pbvi", "exact", "fib", "qmdp"] {
        let v = json(&["solve", &tiger(), "--belief-method", m, "--json", "--gap", "0.05", "--allow-unconverged"]);
        let (lo, hi) = (num(&v["lower"]), num(&v["upper"]));
        assert!(lo <= TIGER_VALUE + 0.01 && TIGER_VALUE - 0.01 <= hi, "{m}: {v}");
    }
}

#[test]
fn alpha_vectors_are_written_in_pomdp_solves_format() {
    let dir = tmp();
    let f = path(&dir, "tiger.alpha");
    ok(&["solve", &tiger(), "--alpha", &f]);
    let text = std::fs::read_to_string(&f).unwrap();
    let back = carrot_formats::alpha::parse(&text, &f, 2, 3).unwrap();
    // the vectors' best value at the uniform belief is the lower bound
    let best = (0..back.actions.len())
        .map(|i| 0.5 * back.values[2 * i] + 0.5 * back.values[2 * i + 1])
        .fold(f64::NEG_INFINITY, f64::max);
    let v = json(&["solve", &tiger(), "--json"]);
    assert!((best - num(&v["lower"])).abs() < 1e-9, "{best} {v}");
}

#[test]
fn a_budget_that_ends_before_the_gap_exits_5_with_the_bounds() {
    let o = carrot(&["solve", &tiger(), "--gap", "1e-9", "--max-iterations", "2", "--json"]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["termination"], "iteration-budget");
    assert!(num(&v["lower"]) <= num(&v["upper"]));
    assert!(stderr(&o).contains("stopped at the iteration limit (2 trials)"), "{}", stderr(&o));
}

#[test]
fn flags_of_the_fully_observed_answer_are_refused_on_a_model_with_percepts() {
    fails(&["solve", &tiger(), "--horizon", "5"], 2, "--horizon on a model with percepts");
    fails(&["solve", &tiger(), "--discount", "1"], 2, "belief solvers need a discount in [0, 1)");
    // what is written over states, and the MDP planners, need --fully-observed
    fails(&["solve", &tiger(), "--out", "q.csv"], 2, "--out writes the fully observed answer");
    fails(&["solve", &tiger(), "--method", "pi"], 2, "--method chooses an MDP planner");
}
