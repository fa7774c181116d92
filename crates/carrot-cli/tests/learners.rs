//! End-to-end runs of the learners, the multi-seed runner and experiments.

mod util;
use util::{carrot, fails, json, ok, path, repo, stderr, tmp};

#[test]
fn every_registered_algorithm_learns_the_delivery_grid_from_the_command_line() {
    for algorithm in [
        "q-learning",
        "sarsa",
        "expected-sarsa",
        "double-q",
        "nstep-sarsa",
        "tree-backup",
        "sarsa-lambda",
        "q-lambda",
        "mc",
        "dyna-q",
    ] {
        let v = json(&[
            "learn",
            "--algorithm",
            algorithm,
            "--episodes",
            "300",
            "--alpha",
            "0.5",
            "--json",
            "--eval-episodes",
            "0",
        ]);
        assert_eq!(v["algorithm"], algorithm);
        assert_eq!(v["stats"]["episodes"], 300, "{algorithm}");
        assert!(v["grade"]["ratio"].as_f64().unwrap() > 0.5, "{algorithm}: {}", v["grade"]);
    }
}

#[test]
fn an_unknown_algorithm_says_which_ones_exist_and_suggests_the_closest() {
    fails(&["learn", "--algorithm", "sarssa"], 2, "did you mean 'sarsa'?");
    fails(&["learn", "--algorithm", "nope"], 2, "expected one of q-learning, sarsa");
}

#[test]
fn schedules_are_written_as_text_and_recorded_in_the_metadata() {
    let v = json(&[
        "learn",
        "--epsilon",
        "linear:1:0.1:100",
        "--alpha",
        "visits:1",
        "--episodes",
        "50",
        "--json",
        "--eval-episodes",
        "0",
    ]);
    let h = &v["hyperparameters"];
    assert_eq!(h["epsilon"], "linear:1:0.1:100");
    assert_eq!(h["alpha"], "visits:1:1");
    fails(&["learn", "--epsilon", "exp:1:0.9"], 2, "exp takes 3 numbers");
    fails(&["learn", "--alpha", "1.5"], 2, "alpha must be in [0, 1]");
}

#[test]
fn the_metrics_file_has_one_row_per_episode_with_the_schedules_in_force() {
    let d = tmp();
    let m = path(&d, "m.csv");
    ok(&["learn", "--episodes", "20", "--metrics", &m, "--metrics-every", "10", "--eval-episodes", "0"]);
    let text = std::fs::read_to_string(&m).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "episode,return,length,epsilon,alpha,mean_abs_td,terminated,truncated,greedy_value,first_action"
    );
    assert_eq!(lines.len(), 21);
    // epsilon = max(0.05, 0.99^episode), the delivery grid's recipe
    assert!(lines[1].starts_with("0,"), "{}", lines[1]);
    assert_eq!(lines[1].split(',').nth(3), Some("1.0"));
    assert_eq!(lines[2].split(',').nth(3), Some("0.99"));
    // the exact greedy value every 10 episodes, empty otherwise
    assert_eq!(lines[1].split(',').nth(8), Some(""));
    assert!(lines[10].split(',').nth(8).unwrap().parse::<f64>().is_ok(), "{}", lines[10]);
    // the episode's first action, an index of the grid's four, in the last column
    assert!(lines[1..].iter().all(|l| l.split(',').nth(9).unwrap().parse::<usize>().is_ok_and(|a| a < 4)), "{text}");
}

#[test]
fn a_multi_seed_report_counts_every_seeds_steps_and_its_threads() {
    let v = json(&[
        "learn",
        "delivery-grid",
        "--seeds",
        "0..3",
        "--threads",
        "2",
        "--eval-episodes",
        "0",
        "--progress",
        "none",
        "--json",
    ]);
    let seeds = v["seeds"].as_array().unwrap();
    let steps: u64 = seeds.iter().map(|s| s["steps"].as_u64().unwrap()).sum();
    assert_eq!(v["steps"].as_u64(), Some(steps), "{v}");
    assert_eq!(v["threads"].as_u64(), Some(2), "{v}");
    assert!(v["seconds"].as_f64().unwrap() > 0.0, "{v}");
    assert!(seeds.iter().all(|s| s["seconds"].as_f64().is_some_and(|x| x > 0.0)), "{v}");
}

#[test]
fn the_curve_across_seeds_of_long_runs_stays_within_its_bins_and_covers_every_episode() {
    let d = tmp();
    let metrics = path(&d, "m.csv");
    let episodes: usize = 10_000;
    ok(&[
        "learn",
        "delivery-grid",
        "--episodes",
        &episodes.to_string(),
        "--seeds",
        "0..2",
        "--metrics",
        &metrics,
        "--eval-episodes",
        "0",
        "--progress",
        "none",
    ]);
    let curve = std::fs::read_to_string(path(&d, "m.curve.csv")).unwrap();
    let firsts: Vec<u64> = curve.lines().skip(1).map(|l| l.split(',').nth(2).unwrap().parse().unwrap()).collect();
    assert!(firsts.len() <= 4096, "{} rows", firsts.len());
    // 10,000 episodes: bins of 4 (4096 bins hold at most 4 x 4096 = 16,384), the last one short.
    assert_eq!(firsts.len(), episodes.div_ceil(4));
    assert!(firsts.iter().enumerate().all(|(i, &f)| f == 4 * i as u64), "{:?}", &firsts[..5]);
    // Each seed's own metrics file still has every episode.
    let rows = std::fs::read_to_string(path(&d, "m.seed0.csv")).unwrap().lines().count();
    assert_eq!(rows, episodes + 1);
}

#[test]
fn a_parallel_multi_seed_run_writes_what_each_seed_writes_alone() {
    let d = tmp();
    let many = path(&d, "q.csv");
    let metrics = path(&d, "m.csv");
    let report = ok(&[
        "learn",
        "FrozenLake-v1",
        "--episodes",
        "500",
        "--seeds",
        "0..4",
        "--threads",
        "2",
        "--out",
        &many,
        "--metrics",
        &metrics,
        "--eval-episodes",
        "0",
    ]);
    assert!(report.contains("4 seeds"), "{report}");
    for seed in 0..4 {
        let alone = path(&d, &format!("alone{seed}.csv"));
        let alone_m = path(&d, &format!("alone{seed}.m.csv"));
        let s = seed.to_string();
        ok(&[
            "learn",
            "FrozenLake-v1",
            "--episodes",
            "500",
            "--seed",
            &s,
            "--out",
            &alone,
            "--metrics",
            &alone_m,
            "--eval-episodes",
            "0",
        ]);
        let a = std::fs::read(&alone).unwrap();
        let b = std::fs::read(path(&d, &format!("q.seed{seed}.csv"))).unwrap();
        assert_eq!(a, b, "seed {seed}: the parallel run's table differs from the run alone");
        let a = std::fs::read(&alone_m).unwrap();
        let b = std::fs::read(path(&d, &format!("m.seed{seed}.csv"))).unwrap();
        assert_eq!(a, b, "seed {seed}: the parallel run's metrics differ from the run alone");
    }
    // one thread gives the same bytes
    let d1 = tmp();
    let one = path(&d1, "q.csv");
    ok(&[
        "learn",
        "FrozenLake-v1",
        "--episodes",
        "500",
        "--seeds",
        "0..4",
        "--threads",
        "1",
        "--out",
        &one,
        "--eval-episodes",
        "0",
    ]);
    for seed in 0..4 {
        let a = std::fs::read(path(&d1, &format!("q.seed{seed}.csv"))).unwrap();
        let b = std::fs::read(path(&d, &format!("q.seed{seed}.csv"))).unwrap();
        assert_eq!(a, b, "seed {seed}: one thread and two threads differ");
    }
    let curve = std::fs::read_to_string(path(&d, "m.curve.csv")).unwrap();
    assert!(curve.starts_with("env,config,episode,n,mean,ci95\nFrozenLake-v1,q-learning,0,4,"), "{curve}");
}

#[test]
fn personality_trains_and_evaluates_under_one_documented_time_limit() {
    let v = json(&["learn", "personality", "--json", "--eval-episodes", "20"]);
    assert_eq!(v["hyperparameters"]["time_limit"], 50);
    assert_eq!(v["evaluation"]["mean_length"], 50.0, "{}", v["evaluation"]);
    // a continuing task has no goal, and reports the reward per step instead
    assert!(v["evaluation"]["goal_rate"].is_null());
    assert!(v["evaluation"]["mean_reward_per_step"].as_f64().unwrap() > 0.0);
    assert_eq!(v["hyperparameters"]["start"], "uniform", "a model with no terminal state learns from uniform starts");
    let text = ok(&["learn", "personality", "--eval-episodes", "5", "--quiet"]);
    assert!(text.contains("episodes: at most 50 steps (the recipe's; the environment has none)"), "{text}");
    assert!(text.contains("start: uniform (the default for a model with no terminal state)"), "{text}");
}

#[test]
fn exploring_starts_visit_every_pair_of_the_delivery_grid() {
    let v = json(&["learn", "--start", "exploring", "--episodes", "400", "--json", "--eval-episodes", "0"]);
    let c = &v["coverage"];
    // every pair reachable from the start, and beyond: exploring starts also begin in s5
    assert!(c["pairs_visited"].as_u64() > c["pairs_that_matter"].as_u64(), "{c}");
    assert!(c["least_visited"]["visits"].as_u64().unwrap() > 0, "{c}");
}

#[test]
fn softmax_and_ucb_exploration_learn_the_delivery_grid() {
    for flags in
        [["--exploration", "softmax", "--temperature", "exp:5:0.99:0.05"], ["--exploration", "ucb", "--ucb-c", "2"]]
    {
        let mut args = vec!["learn", "--episodes", "500", "--alpha", "0.5", "--json", "--eval-episodes", "0"];
        args.extend(flags);
        let v = json(&args);
        assert_eq!(v["grade"]["ratio"].as_f64(), Some(1.0), "{flags:?}: {}", v["grade"]);
    }
}

#[test]
fn a_continuing_model_without_a_time_limit_is_refused_rather_than_run_for_ever() {
    fails(&["learn", "personality", "--time-limit", "0"], 2, "give --time-limit N");
}

#[test]
fn compare_runs_the_example_experiment_and_each_run_equals_carrot_learn() {
    let d = tmp();
    let out = path(&d, "res");
    let file = repo().join("examples/experiments/delivery.toml");
    let report = ok(&["compare", file.to_str().unwrap(), "--out", &out, "--progress", "none"]);
    assert!(report.contains("20 of 20 runs finished"), "{report}");
    assert!(report.contains("q-learning alpha=0.5"), "{report}");
    let summary = std::fs::read_to_string(d.path().join("res/summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 5, "{summary}");
    // The label has a space and an `=`: its directory is its safe form with a stable hash.
    let dir = carrot_lab::experiment::dir_name("q-learning alpha=0.5");
    assert!(dir.starts_with("q-learning_alpha_0.5-"), "{dir}");
    let run = d.path().join("res/runs/delivery-grid").join(dir).join("seed-3.q.csv");
    let alone = path(&d, "alone.csv");
    ok(&[
        "learn",
        "delivery-grid",
        "--seed",
        "3",
        "--episodes",
        "300",
        "--alpha",
        "0.5",
        "--out",
        &alone,
        "--eval-episodes",
        "0",
    ]);
    assert_eq!(std::fs::read(run).unwrap(), std::fs::read(&alone).unwrap());
}

#[test]
fn an_experiment_with_an_unknown_key_names_it() {
    let d = tmp();
    let f = path(&d, "x.toml");
    std::fs::write(&f, "envs = [\"delivery-grid\"]\n[[config]]\nalgoritm = \"sarsa\"\n").unwrap();
    let o = carrot(&["compare", &f]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("unknown field `algoritm`"), "{}", stderr(&o));
}

#[test]
fn the_default_learner_acts_optimally_in_every_reachable_cell_of_the_course_maze_in_9_of_10_seeds() {
    // A 6x6 maze in Russell & Norvig's style: walls, +1/-1/-0.04 cells, 0.8/0.1/0.1, no terminal state, γ 0.99.
    let maze = repo().join("examples/rn-maze.grid");
    let v = json(&["learn", maze.to_str().unwrap(), "--seeds", "0..10", "--eval-episodes", "0", "--json"]);
    let shares: Vec<f64> =
        v["seeds"].as_array().unwrap().iter().map(|r| r["optimal_action_share"].as_f64().unwrap()).collect();
    let perfect = shares.iter().filter(|&&s| s == 1.0).count();
    assert!(perfect >= 9, "optimal in every reachable cell in only {perfect} of 10 seeds: {shares:?}");
}

#[test]
fn show_colours_only_when_asked_and_never_under_no_color() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "--out", &q, "--eval-episodes", "0"]);
    assert!(ok(&["show", &q, "--env", "delivery-grid", "--color", "always"]).contains("\u{1b}["));
    assert!(!ok(&["show", &q, "--color", "never"]).contains('\u{1b}'));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_carrot"))
        .args(["show", &q])
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&o.stdout).contains('\u{1b}'));
}

#[test]
fn a_misspelt_environment_name_gets_a_suggestion() {
    fails(&["learn", "frozenlake-v1"], 2, "did you mean 'FrozenLake-v1'?");
    fails(&["solve", "delivery_grid"], 2, "did you mean 'delivery-grid'?");
}

#[test]
fn grade_fails_when_no_file_could_be_graded_and_takes_json_like_the_other_commands() {
    fails(&["grade", "delivery-grid", "missing/nothing.csv"], 3, "none of the 1 files could be graded");
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "--out", &q, "--eval-episodes", "0"]);
    let v = json(&["grade", "delivery-grid", &q, "--json"]);
    assert_eq!(v["grades"].as_array().unwrap().len(), 1, "{v}");
}

#[test]
fn the_metrics_first_action_is_the_action_the_episode_began_with() {
    let d = tmp();
    let m = path(&d, "m.csv");
    // a scripted first action (right, index 3) opens the first episode
    ok(&["learn", "--first-actions", "right", "--episodes", "2", "--metrics", &m, "--eval-episodes", "0"]);
    let text = std::fs::read_to_string(&m).unwrap();
    assert!(text.lines().nth(1).unwrap().ends_with(",3"), "{text}");
    let j = path(&d, "m.jsonl");
    ok(&["learn", "--first-actions", "down", "--episodes", "1", "--metrics", &j, "--eval-episodes", "0"]);
    let row: serde_json::Value =
        serde_json::from_str(std::fs::read_to_string(&j).unwrap().lines().next().unwrap()).unwrap();
    assert_eq!(row["first_action"], 1);
}
