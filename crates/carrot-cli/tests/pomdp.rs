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

#[test]
fn eval_of_an_alpha_policy_tracks_beliefs_and_sets_its_exact_value_beside_the_optimum() {
    let dir = tmp();
    let f = path(&dir, "tiger.alpha");
    ok(&["solve", &tiger(), "--alpha", &f, "--gap", "1e-4"]);
    let v = json(&["eval", &tiger(), &f, "--episodes", "3000", "--time-limit", "300", "--json"]);
    assert_eq!(v["observed"], "belief");
    assert_eq!(v["policy_closed"], true, "{v}");
    assert_eq!(v["policy_nodes"], 5, "{v}");
    let (lo, hi) = (num(&v["policy_value_lower"]), num(&v["policy_value_upper"]));
    assert!((lo - TIGER_VALUE).abs() < 0.01 && hi - lo < 1e-6, "{v}");
    assert!(num(&v["optimal_lower"]) <= hi + 1e-9 && lo <= num(&v["optimal_upper"]) + 1e-9, "{v}");
    // The rollouts agree with the exact value (4 half-widths: a 1-in-10^7 failure).
    let (mean, ci) = (num(&v["mean_discounted_return"]), num(&v["discounted_ci95"]));
    assert!((mean - lo).abs() < 2.0 * ci, "{v}");
    let out = ok(&["eval", &tiger(), &f, "--episodes", "100"]);
    assert!(out.contains("Belief-tracking evaluation"), "{out}");
    assert!(out.contains("finite-state controller"), "{out}");
}

#[test]
fn eval_of_a_state_table_on_a_model_with_percepts_says_the_state_was_seen() {
    let dir = tmp();
    let q = path(&dir, "q.csv");
    ok(&["learn", &tiger(), "--episodes", "20", "--out", &q]);
    let out = ok(&["eval", &tiger(), &q, "--episodes", "10"]);
    assert!(out.contains("the table acted on the state"), "{out}");
    let v = json(&["eval", &tiger(), &q, "--episodes", "10", "--json"]);
    assert_eq!(v["observed"], "state");
    assert!(v["note"].as_str().unwrap().contains("fully observed optimum"), "{v}");
    let p = path(&dir, "qp.csv");
    ok(&["learn", &tiger(), "--episodes", "20", "--observe", "percept", "--out", &p]);
    let v = json(&["eval", &tiger(), &p, "--episodes", "10", "--observe", "percept", "--json"]);
    assert_eq!(v["observed"], "percept");
    assert!(v["note"].is_null(), "{v}");
}

#[test]
fn eval_of_an_alpha_policy_on_a_fully_observed_model_is_refused() {
    let dir = tmp();
    let f = path(&dir, "x.alpha");
    std::fs::write(&f, "0\n1 2\n").unwrap();
    fails(&["eval", "grid4x4", &f], 2, "the model has no percepts");
}

#[test]
fn grade_ranks_alpha_policies_by_their_exact_value_beside_the_optimum() {
    let dir = tmp();
    let good = path(&dir, "hsvi.alpha");
    ok(&["solve", &tiger(), "--alpha", &good, "--gap", "1e-4"]);
    // Listening for ever, whatever is heard: worth -1 / (1 - 0.95) = -20.
    let listen = path(&dir, "listen.alpha");
    std::fs::write(&listen, "0\n-20 -20\n").unwrap();
    let v = json(&["grade", &tiger(), &listen, &good, "--json"]);
    assert_eq!(v["observed"], "belief");
    let g = v["grades"].as_array().unwrap();
    assert!(g[0]["file"].as_str().unwrap().ends_with("hsvi.alpha"), "{v}");
    assert!((num(&g[0]["policy_value"]) - 19.3713683).abs() < 1e-6, "{v}");
    assert_eq!(g[0]["closed"], true);
    assert!((num(&g[1]["policy_value"]) + 20.0).abs() < 1e-6, "{v}");
    assert_eq!(num(&g[1]["regret_at_most"]), num(&v["optimal_upper"]) - num(&g[1]["policy_value"]), "{v}");
    let out = ok(&["grade", &tiger(), &good]);
    assert!(out.contains("over beliefs") && out.contains("optimal value between"), "{out}");
    let q = path(&dir, "q.csv");
    ok(&["learn", &tiger(), "--episodes", "5", "--out", &q]);
    fails(&["grade", &tiger(), &good, &q], 2, "grade them in two runs");
}
