//! Simulators are environments: the drone past its model's cap and the
//! continuous drone run under `learn`, `eval`, `play` and `sample`; the
//! commands that need a model say so and how to get one.

mod util;

use util::{carrot, fails, ok, path, stderr, stdout, tmp};

#[test]
fn learn_and_eval_on_the_medium_simulator_report_delivery_beside_the_baseline() {
    let d = tmp();
    let q = path(&d, "q.npy");
    let o = carrot(&[
        "learn",
        "drone:preset=medium",
        "--episodes",
        "30",
        "--eval-episodes",
        "5",
        "--out",
        &q,
        "--progress",
        "none",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // one line on stderr says why the simulator runs
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with(
            "carrot: drone:preset=medium: running the simulator; the explicit model would have 32912384 transitions"
        ),
        "{err}"
    );
    let out = stdout(&o);
    assert!(out.starts_with("carrot learn drone:preset=medium: tile-q, 30 episodes"), "{out}");
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["eval", "drone:preset=medium", &q, "--episodes", "20", "--json"])).unwrap();
    let (policy, baseline) = (&v["delivery"]["policy"], &v["delivery"]["baseline"]);
    assert_eq!(policy["episodes"], 20);
    assert_eq!(baseline["episodes"], 20);
    for r in [policy, baseline] {
        let rate = |k: &str| r[k].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rate("delivery_rate")) && (0.0..=1.0).contains(&rate("crash_rate")), "{r}");
        assert!(rate("mean_battery_used") > 0.0, "{r}");
    }
    assert!(baseline["delivery_rate"].as_f64().unwrap() > 0.5, "{baseline}");
    let text = ok(&["eval", "drone:preset=medium", &q, "--episodes", "20"]);
    assert!(text.contains("Delivery, 20 episodes") && text.contains("baseline       delivered"), "{text}");
    // play and sample run on it too
    let played = ok(&["play", "drone:preset=medium", &q]);
    assert!(played.contains("episode 0 step 0: x4 y4 z0 N v0 b4 calm p0"), "{played}");
    let log = path(&d, "log.csv");
    ok(&["sample", "drone:preset=medium", "--episodes", "3", "--out", &log]);
    assert!(std::fs::read_to_string(&log).unwrap().lines().count() > 3);
}

#[test]
fn the_medium_city_raised_past_its_cap_is_a_model_again() {
    // the model wins when it fits: no line about the simulator, and q-learning by default
    let o = carrot(&["learn", "drone:preset=medium,weather=calm,drones=0", "--episodes", "5", "--eval-episodes", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("simulator"), "{}", stderr(&o));
    assert!(stdout(&o).contains(": q-learning, 5 episodes"), "{}", stdout(&o));
}

#[test]
fn the_large_city_starts_without_building_a_model_and_learns_for_three_episodes() {
    let started = std::time::Instant::now();
    let o = carrot(&["learn", "drone:preset=large", "--episodes", "3", "--progress", "none"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("would have at least"), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("carrot learn drone:preset=large: tile-q, 3 episodes"), "{out}");
    assert!(out.contains("Greedy evaluation: skipped (the learner kept no table"), "{out}");
    // a model of the large city would take minutes to enumerate in a debug build
    assert!(started.elapsed().as_secs() < 300, "{:?}", started.elapsed());
}

#[test]
fn the_continuous_drone_learns_with_tile_sarsa_and_tile_q_and_tabular_learners_use_its_index() {
    for algorithm in ["tile-sarsa", "tile-q", "q-learning"] {
        let out = ok(&[
            "learn",
            "drone-continuous",
            "--algorithm",
            algorithm,
            "--episodes",
            "50",
            "--eval-episodes",
            "5",
            "--progress",
            "none",
        ]);
        assert!(out.starts_with(&format!("carrot learn drone-continuous: {algorithm}, 50 episodes")), "{out}");
        assert!(out.contains("Greedy evaluation, 5 episodes"), "{out}");
    }
    // a simulator-only built-in says nothing about caps
    let o = carrot(&["learn", "drone-continuous", "--episodes", "5", "--eval-episodes", "1"]);
    assert!(o.status.success() && stderr(&o).is_empty(), "{}", stderr(&o));
}

#[test]
fn solve_on_a_simulator_says_it_needs_a_model_and_how_to_get_one() {
    fails(&["solve", "drone:preset=large"], 2, "drone:preset=large has no explicit model");
    fails(
        &["solve", "drone:preset=large"],
        2,
        "hint: solve, evaluate-policy, grade, export and the exact grade need an explicit model",
    );
    fails(&["solve", "drone:preset=medium"], 2, "max_transitions=N raises it");
    fails(&["evaluate-policy", "drone-continuous", "p.csv"], 2, "its state is real-valued");
    fails(&["learn", "drone:preset=medium", "--seeds", "0..2"], 2, "is a simulator");
}

#[test]
fn envs_says_which_names_are_simulators() {
    let out = ok(&["envs"]);
    let line = |name: &str| out.lines().find(|l| l.split_whitespace().next() == Some(name)).unwrap().to_string();
    assert!(line("drone").contains("model or simulator"), "{out}");
    assert!(line("drone-continuous").contains(" simulator "), "{out}");
    assert!(line("delivery-grid").contains(" model "), "{out}");
}

#[test]
fn serve_runs_a_simulator_that_a_learner_reaches_over_tcp() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(["serve", "drone-continuous", "--listen", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("carrot serve starts");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("piped stdout")).read_line(&mut line).expect("a first line");
    let addr = line.trim().strip_prefix("listening on ").unwrap_or_else(|| panic!("{line:?}")).to_string();
    let o = carrot(&["learn", "--env-tcp", &addr, "--episodes", "3", "--eval-episodes", "1", "--progress", "none"]);
    let _ = child.kill();
    let _ = child.wait();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with(&format!("carrot learn tcp:{addr}: q-learning, 3 episodes")), "{}", stdout(&o));
}
