//! End-to-end runs of planning and grading: `carrot solve`, `evaluate-policy`,
//! `eval` (its exact grade), `grade` and `generate`.

mod util;

use std::path::Path;

use serde_json::Value;
use util::{carrot, fails, json, ok, path, stderr, tmp};

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("expected a number, found {v}"))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn values(v: &Value) -> Vec<f64> {
    v["values"].as_array().expect("values").iter().map(num).collect()
}

#[test]
fn solve_gives_the_delivery_grid_optimum() {
    let v = json(&["solve", "delivery-grid", "--json"]);
    assert_eq!(v["states"][0], "s1");
    assert_eq!(v["actions"][3], "right");
    assert!(close(num(&v["values"][0]), 4.58, 1e-9), "{v}");
    assert!(close(num(&v["q"][0][3]), 4.58, 1e-9), "{v}");
    assert!(close(num(&v["start_value"]), 4.58, 1e-9));
    assert_eq!(v["termination"], "converged");
    assert_eq!(v["discount"], 0.9);
    // the text report draws the policy on the grid, around the hazard
    let out = ok(&["solve", "delivery-grid"]);
    assert!(out.contains("start value 4.580000"), "{out}");
    assert!(out.contains("Q*") && out.contains("right"), "{out}");
    assert!(out.lines().any(|l| l.trim() == "↓ X ↓"), "{out}");
}

#[test]
fn all_four_methods_agree() {
    let d = tmp();
    let (forest, random) = (path(&d, "forest.toml"), path(&d, "random.toml"));
    ok(&["generate", "forest", "--states", "10", "--out", &forest]);
    ok(&[
        "generate",
        "random",
        "--states",
        "60",
        "--actions",
        "3",
        "--successors",
        "4",
        "--seed",
        "7",
        "--out",
        &random,
    ]);
    for env in ["delivery-grid", forest.as_str(), random.as_str(), "grid4x4:slip=0.2"] {
        let base = json(&["solve", env, "--method", "pi", "--json"]);
        for method in ["vi", "gs", "mpi"] {
            let v = json(&["solve", env, "--method", method, "--tolerance", "1e-10", "--json"]);
            for (a, b) in values(&v).iter().zip(values(&base)) {
                assert!(close(*a, b, 1e-8), "{env}: {method} gives {a}, pi gives {b}");
            }
            // each chosen action is optimal (ties may go either way within rounding)
            let actions: Vec<&str> = base["actions"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
            for (s, chosen) in v["policy"].as_array().unwrap().iter().enumerate() {
                let a = actions.iter().position(|n| *n == chosen.as_str().unwrap()).unwrap();
                let row: Vec<f64> = base["q"][s].as_array().unwrap().iter().map(num).collect();
                let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert!(row[a] >= best - 1e-7, "{env}: {method} takes a suboptimal action in state {s}");
            }
        }
    }
}

#[test]
fn forest_matches_pymdptoolbox() {
    let d = tmp();
    let forest = path(&d, "forest.toml");
    ok(&["generate", "forest", "--out", &forest]);
    let forest = forest.as_str();
    // mdptoolbox.mdp.PolicyIteration(P, R, 0.9) on forest(): V = (26.244, 29.484, 33.484), policy (0, 0, 0)
    let v = json(&["solve", forest, "--method", "pi", "--json"]);
    for (got, want) in values(&v).iter().zip([26.244, 29.484, 33.484]) {
        assert!(close(*got, want, 1e-9), "{v}");
    }
    assert_eq!(v["policy"], serde_json::json!(["wait", "wait", "wait"]));
    // ValueIteration(P, R, 0.96) ends after 4 sweeps with V = (5.93215488, 9.38815488, 13.38815488)
    let v = json(&["solve", forest, "--discount", "0.96", "--max-iterations", "4", "--allow-unconverged", "--json"]);
    for (got, want) in values(&v).iter().zip([5.93215488, 9.38815488, 13.38815488]) {
        assert!(close(*got, want, 1e-9), "{v}");
    }
    assert_eq!(v["termination"], "max-iterations");
    // FiniteHorizon(P, R, 0.9, 3): V[:, 0] = (2.6973, 5.9373, 9.9373), last stage cuts in state 1
    let p = path(&d, "timed.csv");
    let v = json(&["solve", forest, "--horizon", "3", "--policy", &p, "--json"]);
    for (got, want) in values(&v).iter().zip([2.6973, 5.9373, 9.9373]) {
        assert!(close(*got, want, 1e-9), "{v}");
    }
    let csv = std::fs::read_to_string(&p).unwrap();
    assert_eq!(csv, "state,t0,t1,t2\n0,wait,wait,wait\n1,wait,wait,cut\n2,wait,wait,wait\n");
}

#[test]
fn frozen_lake_optimal_success_within_the_time_limit() {
    let v = json(&["solve", "FrozenLake-v1", "--horizon", "100", "--json"]);
    assert!(close(num(&v["start_value"]), 0.744, 5e-4), "{}", v["start_value"]);
    assert_eq!(v["horizon"], 100);
    let v = json(&["solve", "FrozenLake8x8-v1", "--horizon", "limit", "--json"]);
    assert!(close(num(&v["start_value"]), 0.913, 5e-4), "{}", v["start_value"]);
    assert_eq!(v["horizon"], 200);
    assert_eq!(v["timed_policy"].as_array().unwrap().len(), 200);
    // without a horizon: the infinite-horizon optimum of the 4x4 lake is 14/17... from the start
    let v = json(&["solve", "FrozenLake-v1", "--method", "pi", "--json"]);
    assert!(close(num(&v["start_value"]), 0.8235, 1e-4), "{}", v["start_value"]);
}

#[test]
fn a_q_table_learned_on_the_delivery_grid_grades_at_least_099_of_optimal() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "delivery-grid", "--out", &q]);
    let v = json(&["eval", "delivery-grid", &q, "--json"]);
    for key in ["mean_return", "episodes", "policy_value", "optimal_value", "ratio", "regret", "optimal_action_share"] {
        assert!(v.get(key).is_some_and(|x| !x.is_null()), "missing {key} in {v}");
    }
    assert!(num(&v["ratio"]) >= 0.99, "{v}");
    assert!(close(num(&v["optimal_value"]), 4.58, 1e-9), "{v}");
    assert!(num(&v["max_q_error"]) >= 0.0);
    assert!(v["grade_horizon"].is_null(), "the delivery grid has no time limit: {v}");
    assert_eq!(v["grade_discount"], 0.9);
    let out = ok(&["eval", "delivery-grid", &q]);
    assert!(out.contains("Exact grade") && out.contains("policy_value"), "{out}");
}

#[test]
fn eval_grades_an_environment_with_a_time_limit_under_that_limit() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["solve", "FrozenLake-v1", "--out", &q]);
    let v = json(&["eval", "FrozenLake-v1", &q, "--json", "--episodes", "10"]);
    assert_eq!(v["grade_horizon"], 100);
    assert_eq!(v["grade_discount"], 1.0);
    assert!(close(num(&v["optimal_value"]), 0.744, 5e-4), "{v}");
    assert!(num(&v["policy_value"]) <= num(&v["optimal_value"]) + 1e-12);
}

#[test]
fn grade_ranks_the_good_and_explains_the_rest() {
    let d = tmp();
    let (good, worse, broken, misfit) =
        (path(&d, "good.csv"), path(&d, "worse.csv"), path(&d, "broken.csv"), path(&d, "misfit.csv"));
    ok(&["solve", "delivery-grid", "--out", &good]);
    // three episodes and no covering pass: a table that is worse than the optimum
    ok(&[
        "learn",
        "delivery-grid",
        "--episodes",
        "3",
        "--cover-visits",
        "0",
        "--seed",
        "1",
        "--out",
        &worse,
        "--eval-episodes",
        "0",
    ]);
    std::fs::write(&broken, "state,up,down\ns1,0,zero\n").unwrap();
    ok(&["learn", "personality", "--episodes", "5", "--out", &misfit, "--eval-episodes", "0"]);
    let v = json(&["grade", "delivery-grid", &broken, &worse, &misfit, &good, "--format", "json"]);
    assert!(close(num(&v["optimal_value"]), 4.58, 1e-9), "{v}");
    let g = v["grades"].as_array().unwrap();
    assert_eq!(g.len(), 4);
    assert_eq!(g[0]["file"], good.as_str());
    assert_eq!(g[0]["rank"], 1);
    assert!(close(num(&g[0]["ratio"]), 1.0, 1e-12));
    assert!(g[0]["error"].is_null());
    assert_eq!(g[1]["file"], worse.as_str());
    assert_eq!(g[1]["rank"], 2);
    assert!(num(&g[1]["policy_value"]) < num(&g[0]["policy_value"]));
    let reason = |f: &str| {
        let row = g.iter().find(|r| r["file"] == f).unwrap();
        assert!(row["rank"].is_null() && row["policy_value"].is_null());
        row["error"].as_str().unwrap().to_string()
    };
    assert!(reason(&broken).contains("broken.csv:2:"), "{}", reason(&broken));
    assert!(reason(&misfit).contains("4 rows, the environment has 9 states"), "{}", reason(&misfit));
    let csv = ok(&["grade", "delivery-grid", &good, &broken, "--format", "csv"]);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "rank,file,policy_value,ratio,regret,optimal_action_share,max_q_error,max_q_error_greedy,grade_from,error"
    );
    assert!(lines[1].starts_with(&format!("1,{good},4.58")), "{csv}");
    assert!(lines[2].starts_with(&format!(",{broken},,")), "{csv}");
    let out_file = path(&d, "grades.txt");
    ok(&["grade", "delivery-grid", &good, &misfit, "--out", &out_file]);
    let text = std::fs::read_to_string(&out_file).unwrap();
    assert!(text.contains("not graded: ") && text.contains("optimal value 4.580000"), "{text}");
}

const DIVERGING: &str = r#"
name = "money-pump"
discount = 1.0
states = ["a", "b"]
actions = ["stay", "leave"]
terminal = ["b"]

[[transition]]
from = "a"
action = "stay"
to = "a"
reward = 1.0

[[transition]]
from = "a"
action = "leave"
to = "b"
"#;

#[test]
fn a_diverging_model_is_a_clear_error() {
    let d = tmp();
    let f = path(&d, "pump.toml");
    std::fs::write(&f, DIVERGING).unwrap();
    for method in ["vi", "gs", "mpi"] {
        let o = carrot(&["solve", &f, "--method", method]);
        assert_eq!(o.status.code(), Some(1), "{method}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("values diverge") && e.contains("discount 1"), "{method}: {e}");
    }
    let o = carrot(&["solve", &f, "--method", "pi"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("unbounded") || stderr(&o).contains("diverge"), "{}", stderr(&o));
    // discounted, or under a horizon, the same model is fine
    let v = json(&["solve", &f, "--discount", "0.5", "--json"]);
    assert!(close(num(&v["values"][0]), 2.0, 1e-7), "{v}");
    let v = json(&["solve", &f, "--horizon", "7", "--json"]);
    assert_eq!(num(&v["values"][0]), 7.0);
}

/// The member names of a zip archive, from its local file headers.
fn zip_members(bytes: &[u8]) -> Vec<String> {
    let mut names = Vec::new();
    let mut i = 0;
    while i + 30 <= bytes.len() && bytes[i..i + 4] == [0x50, 0x4b, 0x03, 0x04] {
        let u16_at = |o: usize| u16::from_le_bytes([bytes[i + o], bytes[i + o + 1]]) as usize;
        let size = u32::from_le_bytes(bytes[i + 18..i + 22].try_into().unwrap()) as usize;
        let (name_len, extra) = (u16_at(26), u16_at(28));
        names.push(String::from_utf8_lossy(&bytes[i + 30..i + 30 + name_len]).into_owned());
        i += 30 + name_len + extra + size;
    }
    names
}

#[test]
fn generate_random_writes_the_documented_npz_arrays() {
    let d = tmp();
    let f = path(&d, "r.npz");
    let out = ok(&[
        "generate",
        "random",
        "--states",
        "20",
        "--actions",
        "3",
        "--successors",
        "4",
        "--seed",
        "5",
        "--out",
        &f,
    ]);
    assert!(out.contains("20 states x 3 actions, 240 transitions"), "{out}");
    let bytes = std::fs::read(&f).unwrap();
    let names = zip_members(&bytes);
    assert_eq!(
        names,
        ["offsets", "next", "prob", "terminates", "reward", "terminal", "start", "discount"]
            .map(|n| format!("{n}.npy"))
    );
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains("'descr': '<f8', 'fortran_order': False, 'shape': (20, 3)"), "reward header");
    assert!(text.contains("'descr': '<i8', 'fortran_order': False, 'shape': (61,)"), "offsets header");
    assert!(text.contains("'descr': '<u4', 'fortran_order': False, 'shape': (240,)"), "next header");
    // the same arguments give the same bytes, and the JSON export reads back as an environment
    let g = path(&d, "g.npz");
    ok(&["generate", "random", "--states", "20", "--actions", "3", "--successors", "4", "--seed", "5", "--out", &g]);
    assert_eq!(bytes, std::fs::read(&g).unwrap());
    let j = path(&d, "r.json");
    // gymnasium-json carries no discount (Gymnasium's returns are undiscounted): the model's 0.95 is
    // refused rather than dropped, and an undiscounted model is written, to be solved at 0.95
    let gen = ["generate", "random", "--states", "20", "--actions", "3", "--successors", "4", "--seed", "5"];
    fails(&[&gen[..], &["--out", &j]].concat(), 3, "cannot say the model's discount 0.95");
    assert!(!std::path::Path::new(&j).exists());
    ok(&[&gen[..], &["--discount", "1", "--out", &j]].concat());
    let a = json(&["solve", &j, "--discount", "0.95", "--json"]);
    let toml = path(&d, "r.toml");
    ok(&["generate", "random", "--states", "20", "--actions", "3", "--successors", "4", "--seed", "5", "--out", &toml]);
    let b = json(&["solve", &toml, "--json"]);
    assert_eq!(b["discount"], 0.95);
    for (x, y) in values(&a).iter().zip(values(&b)) {
        assert!(close(*x, y, 1e-9));
    }
    // the forest, as TOML
    let t = path(&d, "forest.toml");
    ok(&["generate", "forest", "--states", "3", "--out", &t]);
    let v = json(&["solve", &t, "--method", "pi", "--json"]);
    assert!(close(num(&v["values"][0]), 26.244, 1e-9), "{v}");
}

#[test]
fn generate_refuses_absurd_sizes_clearly() {
    let d = tmp();
    let f = path(&d, "big.npz");
    let o = carrot(&[
        "generate",
        "random",
        "--states",
        "2000000000",
        "--actions",
        "1000",
        "--successors",
        "100",
        "--out",
        &f,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("transitions"), "{}", stderr(&o));
    assert!(!Path::new(&f).exists());
    let o = carrot(&["generate", "random", "--states", "5", "--successors", "6", "--out", &f]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--successors 6 is more than the number of states (5)"), "{}", stderr(&o));
    let o = carrot(&["generate", "forest", "--out", &path(&d, "f.txt")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(".npz, .json, .toml or .course"), "{}", stderr(&o));
}

#[test]
fn evaluate_policy_gives_exact_values_from_every_state() {
    let d = tmp();
    let (p, q, v_file) = (path(&d, "policy.csv"), path(&d, "q.json"), path(&d, "v.csv"));
    ok(&["solve", "delivery-grid", "--policy", &p, "--out", &q, "--values", &v_file]);
    let policy = std::fs::read_to_string(&p).unwrap();
    assert!(policy.starts_with("state,action\ns1,down\n"), "{policy}");
    let values_csv = std::fs::read_to_string(&v_file).unwrap();
    assert!(values_csv.starts_with("state,value\ns1,4.58"), "{values_csv}");
    let v = json(&["evaluate-policy", "delivery-grid", &p, "--json"]);
    assert!(close(num(&v["start_value"]), 4.58, 1e-9), "{v}");
    assert!(close(num(&v["values"][1]), 6.2, 1e-9), "{v}");
    assert_eq!(v["values"][8], 0.0);
    // a Q-table's greedy policy, ties uniform
    let v = json(&["evaluate-policy", "delivery-grid", &q, "--json"]);
    assert!(close(num(&v["start_value"]), 4.58, 1e-9), "{v}");
    // a hand-written policy that walks into the hazard from s2: s1 right, s2 down (-10, back to s1)
    let hand = path(&d, "hand.json");
    let mut entries: Vec<String> = (1..=8).map(|i| format!("\"s{i}\": \"down\"")).collect();
    entries[0] = "\"s1\": \"right\"".into();
    entries[5] = "\"s6\": \"down\"".into();
    std::fs::write(&hand, format!("{{{}}}", entries.join(", "))).unwrap();
    let v = json(&["evaluate-policy", "delivery-grid", &hand, "--json"]);
    // V(s1) = -1 + 0.9 V(s2), V(s2) = -10 + 0.9 V(s1): V(s1) = -10 / 0.19
    assert!(close(num(&v["values"][0]), -10.0 / 0.19, 1e-9), "{v}");
    // a policy that names a state the environment does not have
    let bad = path(&d, "bad.csv");
    std::fs::write(&bad, "state,action\ns1,down\ns42,up\n").unwrap();
    let o = carrot(&["evaluate-policy", "delivery-grid", &bad]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("no state is named 's42'"), "{}", stderr(&o));
    assert!(stderr(&o).contains("state 's2' has no action"), "{}", stderr(&o));
}

#[test]
fn evaluate_policy_reads_a_time_dependent_policy() {
    let d = tmp();
    let p = path(&d, "timed.csv");
    ok(&["solve", "FrozenLake-v1", "--horizon", "100", "--policy", &p]);
    let v = json(&["evaluate-policy", "FrozenLake-v1", &p, "--json"]);
    assert_eq!(v["horizon"], 100);
    assert!(close(num(&v["start_value"]), 0.744, 5e-4), "{v}");
    // a stationary policy under the time limit does at most as well
    let s = path(&d, "stationary.csv");
    ok(&["solve", "FrozenLake-v1", "--policy", &s]);
    let w = json(&["evaluate-policy", "FrozenLake-v1", &s, "--json"]);
    assert!(num(&w["start_value"]) <= num(&v["start_value"]) + 1e-12);
    let w = json(&["evaluate-policy", "FrozenLake-v1", &s, "--horizon", "none", "--json"]);
    assert!(close(num(&w["start_value"]), 14.0 / 17.0, 1e-6), "{w}");
}

#[test]
fn planning_commands_have_examples_in_their_help() {
    for cmd in [&["solve"][..], &["evaluate-policy"], &["grade"], &["generate"], &["generate", "random"]] {
        let mut args = cmd.to_vec();
        args.push("--help");
        let out = ok(&args);
        assert!(out.contains("Examples:"), "{cmd:?} --help has no examples");
    }
    assert!(ok(&["generate", "--help"]).contains("offsets     int64   (S*A+1,)"));
}

#[test]
fn solve_by_the_span_rule_gives_value_iterations_values_and_says_its_rule() {
    let span = json(&["solve", "delivery-grid", "--method", "span", "--json"]);
    let vi = json(&["solve", "delivery-grid", "--method", "vi", "--json"]);
    assert_eq!(span["algorithm"], "span");
    assert!(span["stopping_rule"].as_str().unwrap().contains("MacQueen"), "{}", span["stopping_rule"]);
    let values = |v: &serde_json::Value| v["values"].as_array().unwrap().iter().map(num).collect::<Vec<_>>();
    for (a, b) in values(&span).iter().zip(values(&vi)) {
        assert!(close(*a, b, 1e-8), "{a} against {b}");
    }
    assert!(close(num(&span["start_value"]), 4.58, 1e-8));
    // a random model where the span rule stops much sooner than the residual rule
    let d = tmp();
    let model = path(&d, "r.npz");
    ok(&[
        "generate",
        "random",
        "--states",
        "2000",
        "--actions",
        "3",
        "--successors",
        "4",
        "--seed",
        "2",
        "--out",
        &model,
    ]);
    let span = json(&["solve", &model, "--method", "span", "--json", "--discount", "0.95"]);
    let vi = json(&["solve", &model, "--method", "vi", "--json", "--discount", "0.95"]);
    assert!(
        num(&span["iterations"]) * 3.0 < num(&vi["iterations"]),
        "{} against {}",
        span["iterations"],
        vi["iterations"]
    );
    for (a, b) in values(&span).iter().zip(values(&vi)) {
        assert!(close(*a, b, 1e-8), "{a} against {b}");
    }
}

#[test]
fn solve_by_the_span_rule_refuses_a_discount_of_one() {
    fails(&["solve", "FrozenLake-v1", "--method", "span"], 2, "the span rule needs a discount in (0, 1)");
}

#[test]
fn solve_on_a_large_model_that_never_ends_chooses_the_span_rule_and_says_so() {
    let d = tmp();
    let model = path(&d, "big.npz");
    ok(&[
        "generate",
        "random",
        "--states",
        "100000",
        "--actions",
        "2",
        "--successors",
        "3",
        "--seed",
        "4",
        "--out",
        &model,
    ]);
    let v = json(&["solve", &model, "--json", "--discount", "0.95", "--progress", "none"]);
    assert_eq!(v["algorithm"], "span");
    let why = v["method_chosen"].as_str().unwrap();
    assert!(why.contains("--method vi") && !why.contains("  "), "{why}");
    assert!(num(&v["iterations"]) < 100.0, "{}", v["iterations"]);
    // a small model keeps value iteration's residual rule
    let small = json(&["solve", "delivery-grid", "--json"]);
    assert_eq!(small["algorithm"], "vi");
    assert!(small["method_chosen"].is_null());
}
