//! The defaults of `carrot learn` as `--explain` states them: the recipe,
//! the budget rule, the time limit and the grade rule, read from the same
//! table and rules a run uses.

mod util;

use util::{carrot, json, ok, path, repo, stdout, tmp};

#[test]
fn explain_names_the_rules_a_run_uses_and_learns_nothing() {
    let d = tmp();
    let q = path(&d, "q.csv");
    let text = ok(&["learn", "drone", "--explain", "--out", &q]);
    for says in [
        "recipe: large model (no recipe of its own) (no recipe by name or twin; the model's episodes end and it has 94752 pairs that matter, more than 20000)",
        "budget: 100000 episodes, one per pair that matters (94752 pairs, rounded up to a multiple of 10000, at most 2000000)",
        "then a covering pass",
        "time limit: at most 100 steps an episode (the environment's)",
        "grade: exact, against the optimum: an estimated 189196800 transition updates",
    ] {
        assert!(text.contains(says), "missing {says:?} in:\n{text}");
    }
    assert!(!std::path::Path::new(&q).exists(), "--explain wrote the table");
    // a budget given keeps the generic recipe, as before the per-pair rule
    let given = ok(&["learn", "drone", "--explain", "--episodes", "5000"]);
    assert!(given.contains("recipe: generic (no recipe by name or twin; the model has 94752 pairs"), "{given}");
    assert!(given.contains("alpha 0.1, gamma 0.99, epsilon max(0.05, 1 * 0.995^t)"), "{given}");
    assert!(given.contains("budget: 5000 episodes, exactly (--episodes)"), "{given}");

    let lake = ok(&["learn", "FrozenLake8x8-v1", "--explain"]);
    assert!(
        lake.contains("recipe: FrozenLake 8x8, slippery (the environment's name, FrozenLake8x8-v1, has it)"),
        "{lake}"
    );
    assert!(lake.contains("budget: 300000 episodes (the recipe's own)"), "{lake}");
    let given = ok(&["learn", "FrozenLake8x8-v1", "--explain", "--episodes", "7"]);
    assert!(given.contains("budget: 7 episodes, exactly (--episodes)"), "{given}");
    assert!(!given.contains("covering pass"), "an explicit budget runs exactly what it asks for: {given}");
    let lake_file = path(&d, "lake.toml");
    ok(&["export", "FrozenLake-v1", "--format", "toml", "--out", &lake_file]);
    let file = ok(&["learn", &lake_file, "--explain"]);
    assert!(file.contains("the model has the dynamics of the built-in FrozenLake-v1"), "{file}");
}

#[test]
fn explain_gives_the_budget_and_limit_a_run_records() {
    // the run's metadata and the explanation come from one plan
    let text = ok(&["learn", "robot-nav", "--explain", "--time-limit", "40"]);
    let run =
        json(&["learn", "robot-nav", "--episodes", "20000", "--time-limit", "40", "--json", "--eval-episodes", "0"]);
    assert_eq!(run["hyperparameters"]["budget"]["episodes"], 20000);
    assert!(text.contains("budget: 20000 episodes (the recipe's own)"), "{text}");
    assert_eq!(run["hyperparameters"]["time_limit"], 40);
    assert!(text.contains("time limit: at most 40 steps an episode (--time-limit)"), "{text}");
    // a recipe's own budget adds no key to the metadata (its outputs stay as they were)
    assert!(run["hyperparameters"].get("budget_rule").is_none());
}

#[test]
fn a_grade_past_its_bound_is_skipped_and_the_report_says_why() {
    // γ = 1 with no time limit: value iteration's cap of sweeps over 240,000 transitions
    let env = "random:states=10000,discount=1";
    let o = carrot(&["learn", env, "--episodes", "1", "-q", "--eval-episodes", "1"]);
    let text = stdout(&o);
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains("Exact grade: skipped (an estimated 48000000000 transition updates (2 x 240000 transitions x 100000 sweeps), over the bound of 20000000000)"),
        "{text}"
    );
    let explained = ok(&["learn", env, "--explain"]);
    assert!(explained.contains("grade: skipped (an estimated 48000000000"), "{explained}");
    let asked = ok(&["learn", "delivery-grid", "--explain", "--no-grade"]);
    assert!(asked.contains("grade: skipped (--no-grade)"), "{asked}");
}

#[test]
fn an_on_policy_learner_on_a_continuing_model_does_not_follow_the_uniformly_random_behaviour() {
    // The continuing recipe's uniformly random behaviour taught SARSA the random policy's
    // values (0.745 of the optimum on the forest); its own recipe fades ε from exploring starts.
    for algorithm in ["sarsa", "expected-sarsa", "nstep-sarsa", "sarsa-lambda", "mc", "tile-sarsa"] {
        let text = ok(&["learn", "forest", "--algorithm", algorithm, "--explain"]);
        for says in [
            "recipe: continuing (no terminal state), on-policy learner (no recipe by name or twin; the model has no \
             terminal state and",
            "learns the values of the policy it follows (on-policy)",
            "epsilon max(0.01, 1 * 0.99991^t) per episode",
            "budget: 100000 episodes (the recipe's own)",
            "time limit: at most 100 steps an episode (the recipe's; the environment has none)",
            "start: exploring",
        ] {
            assert!(text.contains(says), "{algorithm}: missing {says:?} in:\n{text}");
        }
    }
    // the whole default run (10 M steps): the greedy policy is optimal, and ε ended at its floor
    let v = json(&["learn", "forest", "--algorithm", "sarsa", "--seed", "0", "--json", "--eval-episodes", "0"]);
    assert_eq!(v["hyperparameters"]["start"], "exploring", "{}", v["hyperparameters"]);
    assert_eq!(v["stats"]["final_epsilon"], 0.01, "{}", v["stats"]);
    let ratio = v["grade"]["ratio"].as_f64().unwrap();
    assert!(ratio > 0.99, "sarsa's default on the forest reaches {ratio} of the optimum");
    // explicit flags win: a start and an ε given are kept
    let given = ok(&["learn", "forest", "--algorithm", "sarsa", "--explain", "--start", "uniform", "--epsilon", "0.2"]);
    assert!(given.contains("epsilon const:0.2") && given.contains("start: uniform"), "{given}");
}

#[test]
fn off_policy_learners_keep_the_continuing_recipe_and_its_outputs_byte_for_byte() {
    let text = ok(&["learn", "forest", "--explain"]);
    assert!(
        text.contains(
            "recipe: continuing (no terminal state) (no recipe by name or twin; the model has no terminal state, and \
             q-learning learns the greedy policy's values (off-policy) from a uniformly random behaviour)"
        ),
        "{text}"
    );
    assert!(text.contains("epsilon max(1, 1 * 1^t) per episode") && text.contains("start: uniform"), "{text}");
    // the table written before on-policy learners got a recipe of their own
    let d = tmp();
    let q = path(&d, "q.csv");
    let maze = repo().join("examples/rn-maze.grid");
    let args = ["--episodes", "30", "--seed", "1", "--out", &q, "--quiet", "--eval-episodes", "0"];
    ok(&[&["learn", maze.to_str().unwrap(), "--algorithm", "q-learning"][..], &args[..]].concat());
    let golden = repo().join("crates/carrot-cli/tests/golden/rn-maze-q-learning-30-episodes-seed1.csv");
    assert_eq!(std::fs::read(&q).unwrap(), std::fs::read(golden).unwrap(), "q-learning's table changed");
}
