//! `carrot solve --criterion average` end to end: pymdptoolbox's
//! RelativeValueIteration examples (its tests' models and policies, the
//! exact gains), the errors where the criterion does not apply, and the
//! discounted criterion's message at γ = 1 on a continuing model.

mod util;

use serde_json::Value;
use util::*;

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// pymdptoolbox's P_small and R_small (`P[a][s][s']`, `R[s][a]`) as a TOML model.
const SMALL: &str = r#"name = "pymdptoolbox-small"
discount = 1.0
states = ["s0", "s1"]
actions = ["a0", "a1"]
start = "s0"

[[transition]]
from = "s0"
action = "a0"
to = "s0"
probability = 0.5
reward = 5.0

[[transition]]
from = "s0"
action = "a0"
to = "s1"
probability = 0.5
reward = 5.0

[[transition]]
from = "s0"
action = "a1"
to = "s1"
reward = 10.0

[[transition]]
from = "s1"
action = "a0"
to = "s0"
probability = 0.8
reward = -1.0

[[transition]]
from = "s1"
action = "a0"
to = "s1"
probability = 0.2
reward = -1.0

[[transition]]
from = "s1"
action = "a1"
to = "s0"
probability = 0.1
reward = 2.0

[[transition]]
from = "s1"
action = "a1"
to = "s1"
probability = 0.9
reward = 2.0
"#;

#[test]
fn pymdptoolbox_small_example_has_the_gain_35_over_9_with_its_policy() {
    // pymdptoolbox's test_RelativeValueIteration_dense: policy (1, 0), average reward 3.88523524641183
    // (its epsilon 0.01); the exact gain of that policy is 4/9 * 10 - 5/9 = 35/9.
    let d = tmp();
    let model = path(&d, "small.toml");
    std::fs::write(&model, SMALL).unwrap();
    let v = json(&["solve", &model, "--criterion", "average", "--tolerance", "1e-10", "--json"]);
    assert!((num(&v["gain"]) - 35.0 / 9.0).abs() < 1e-9, "{}", v["gain"]);
    assert!((num(&v["gain"]) - 3.88523524641183).abs() < 0.01);
    assert_eq!(v["policy"], serde_json::json!(["a1", "a0"]));
    assert_eq!((v["criterion"].as_str(), v["algorithm"].as_str()), (Some("average"), Some("relative-value-iteration")));
    // the bias relative to the start: h(s0) = 0, h(s1) = -(1 + ρ) / 0.8
    assert_eq!(num(&v["values"][0]), 0.0);
    assert!((num(&v["values"][1]) + (1.0 + 35.0 / 9.0) / 0.8).abs() < 1e-8, "{}", v["values"]);
    let pi = json(&["solve", &model, "--criterion", "average", "--method", "pi", "--json"]);
    assert!((num(&pi["gain"]) - 35.0 / 9.0).abs() < 1e-12, "{}", pi["gain"]);
    assert_eq!((&pi["policy"], pi["algorithm"].as_str()), (&v["policy"], Some("policy-iteration-average")));
    let text = ok(&["solve", &model, "--criterion", "average"]);
    assert!(text.contains("gain ρ = 3.88888888") && text.contains("bias"), "{text}");
}

#[test]
fn pymdptoolbox_forest_example_waits_everywhere_with_gain_3_24() {
    // test_RelativeValueIteration_exampleForest: policy (0, 0, 0); RelativeValueIteration's docstring: 3.24.
    let v = json(&["solve", "forest", "--criterion", "average", "--tolerance", "1e-10", "--json"]);
    assert!((num(&v["gain"]) - 3.24).abs() < 1e-9, "{}", v["gain"]);
    assert_eq!(v["policy"], serde_json::json!(["wait", "wait", "wait"]));
}

#[test]
fn the_criterion_says_where_it_does_not_apply() {
    fails(&["solve", "random-walk", "--criterion", "average"], 2, "state left-end is terminal");
    fails(&["solve", "forest", "--criterion", "average", "--discount", "0.9"], 2, "--discount does not apply");
    fails(&["solve", "forest", "--criterion", "average", "--method", "gs"], 2, "method gs does not apply");
    let d = tmp();
    let model = path(&d, "two.toml");
    std::fs::write(
        &model,
        "discount = 1.0\nstates = [\"a\", \"b\", \"c\"]\nactions = [\"go\"]\nstart = \"a\"\n\
         [[transition]]\nfrom = \"a\"\naction = \"go\"\nto = \"b\"\nprobability = 0.5\n\
         [[transition]]\nfrom = \"a\"\naction = \"go\"\nto = \"c\"\nprobability = 0.5\n\
         [[transition]]\nfrom = \"b\"\naction = \"go\"\nto = \"b\"\nreward = 1.0\n\
         [[transition]]\nfrom = \"c\"\naction = \"go\"\nto = \"c\"\nreward = 2.0\n",
    )
    .unwrap();
    fails(&["solve", &model, "--criterion", "average"], 2, "multichain: {b} and {c}");
}

#[test]
fn at_discount_one_a_continuing_model_points_to_the_average_criterion_in_the_words_of_each_method() {
    fails(&["solve", "forest", "--discount", "1"], 1, "--criterion average");
    let o = carrot(&["solve", "forest", "--discount", "1", "--method", "pi"]);
    let e = stderr(&o);
    assert!(e.contains("iterations") && !e.contains("sweeps") && e.contains("--criterion average"), "{e}");
}
