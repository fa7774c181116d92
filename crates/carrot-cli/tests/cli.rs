//! End-to-end runs of the `carrot` binary.

mod util;

use std::path::Path;

use util::{carrot, json, ok, path, repo, stderr, tmp};

#[test]
fn learn_with_no_arguments_learns_the_delivery_grid_and_grades_it() {
    let out = ok(&["learn"]);
    assert!(out.contains("carrot learn delivery-grid"), "{out}");
    assert!(out.contains("Q-table"));
    assert!(out.contains("state") && out.contains("right"));
    // the greedy policy goes around the hazard: right, right, down, down
    assert!(out.contains("→ → ↓"), "{out}");
    assert!(out.contains("mean_return             7.0000"), "{out}");
}

#[test]
fn learn_then_eval_reports_a_mean_return_of_7_on_the_delivery_grid() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "delivery-grid", "--out", &q]);
    let v = json(&["eval", "delivery-grid", &q, "--json"]);
    for key in ["mean_return", "std_return", "ci95", "mean_discounted_return", "mean_length", "goal_rate", "episodes"] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["mean_return"], 7.0);
    assert_eq!(v["goal_rate"], 1.0);
    assert_eq!(v["mean_length"], 4.0);
    let csv = std::fs::read_to_string(&q).unwrap();
    assert!(csv.starts_with("state,up,down,left,right\ns1,"), "{csv}");
    assert_eq!(csv.lines().count(), 10);
}

#[test]
fn the_first_actions_replay_the_refreshers_first_update() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "delivery-grid", "--first-actions", "right", "--steps", "1", "--out", &q, "--eval-episodes", "0"]);
    let csv = std::fs::read_to_string(&q).unwrap();
    assert_eq!(csv.lines().nth(1).unwrap(), "s1,0,0,0,-0.1", "{csv}");
}

#[test]
fn the_personality_workflow_learns_and_evaluates() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "personality", "--out", &q]);
    let out = ok(&["eval", "personality", &q]);
    assert!(out.contains("mean_return"), "{out}");
    let csv = std::fs::read_to_string(&q).unwrap();
    assert!(csv.starts_with("state,smile,hit,tell-joke,tickle\nhappy,"), "{csv}");
}

#[test]
fn the_same_seed_gives_byte_identical_q_table_files() {
    let d = tmp();
    for ext in ["csv", "json", "npy"] {
        let (a, b) = (path(&d, &format!("a.{ext}")), path(&d, &format!("b.{ext}")));
        ok(&["learn", "grid4x4", "--seed", "5", "--out", &a, "--eval-episodes", "0"]);
        ok(&["learn", "grid4x4", "--seed", "5", "--out", &b, "--eval-episodes", "0"]);
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "{ext} files differ");
    }
    let c = path(&d, "c.csv");
    ok(&["learn", "grid4x4", "--seed", "6", "--out", &c, "--eval-episodes", "0"]);
    assert_ne!(std::fs::read(path(&d, "a.csv")).unwrap(), std::fs::read(&c).unwrap());
}

#[test]
fn json_q_tables_carry_their_provenance() {
    let d = tmp();
    let q = path(&d, "q.json");
    ok(&["learn", "delivery-grid", "--seed", "3", "--episodes", "100", "--out", &q]);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&q).unwrap()).unwrap();
    assert_eq!(v["env"], "delivery-grid");
    assert_eq!(v["seed"], 3);
    assert_eq!(v["hyperparameters"]["alpha"], 0.1);
    assert_eq!(v["stats"]["episodes"], 100);
    // an explicit budget runs exactly that budget: no covering pass after it
    assert!(v["hyperparameters"].get("cover_visits").is_none(), "{v}");
    assert!(v["stats"].get("covering_pass").is_none(), "{v}");
    assert!(v["carrot_version"].is_string());
    // and it reads back for evaluation
    ok(&["eval", "delivery-grid", &q]);
}

#[test]
fn the_recipes_budget_is_followed_by_a_covering_pass_that_is_reported() {
    let d = tmp();
    let q = path(&d, "q.json");
    // the maze's recipe budget leaves pairs short of 30 visits: the covering pass's episodes are apart
    ok(&["learn", "grid4x4", "--seed", "3", "--out", &q]);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&q).unwrap()).unwrap();
    assert_eq!(v["hyperparameters"]["cover_visits"], 30, "{v}");
    assert_eq!(v["stats"]["episodes"], 1000, "{v}");
    assert!(v["stats"]["covering_pass"]["episodes"].as_u64().unwrap() > 0, "{v}");
}

#[test]
fn eval_names_what_does_not_match() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "personality", "--out", &q, "--episodes", "10"]);
    let o = carrot(&["eval", "delivery-grid", &q]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("does not fit") && e.contains("4 rows, the environment has 9 states"), "{e}");
}

#[test]
fn unknown_environments_are_usage_errors() {
    let o = carrot(&["learn", "no-such-env"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown environment 'no-such-env'"), "{}", stderr(&o));
    // a mistyped id names the closest one; the hint to list them is the CLI's own
    let o = carrot(&["learn", "FrozenLake-v2"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("unknown environment 'FrozenLake-v2' (did you mean 'FrozenLake-v1'?)"), "{e}");
    assert!(e.lines().last().is_some_and(|l| l == "hint: `carrot envs` lists the built-in environments"), "{e}");
}

#[test]
fn a_malformed_model_file_is_exit_code_3_with_its_location() {
    let d = tmp();
    let f = path(&d, "bad.course");
    std::fs::write(&f, "0 0 0 0 0.8 fine\n0 0 1 1 zero point two\n").unwrap();
    let o = carrot(&["check", &f]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("bad.course:2:"), "{}", stderr(&o));
}

#[test]
fn the_personality_example_checks_and_exports_its_rows_as_given() {
    let file = repo().join("examples/personality.course").display().to_string();
    let out = ok(&["check", &file]);
    assert!(out.contains("states       4"), "{out}");
    let exported = ok(&["export", "personality", "--format", "course"]);
    for row in [
        "0 0 0 0 0.8 It makes me happy when you smile",
        "0 0 2 2 0.2 Argh! Quit smiling at me!!!",
        "0 1 0 0 0.1 Oh, Im so happy I dont care if you hit me",
        "0 1 2 2 0.6 HEY!!! Quit hitting me",
        "0 1 1 1 0.3 Boo hoo, dont be hitting me",
    ] {
        assert!(exported.lines().any(|l| l == row), "missing {row:?} in\n{exported}");
    }
    for row in ["0 10", "1 -10", "2 -5", "3 0"] {
        assert!(exported.lines().any(|l| l == row), "missing reward row {row:?}");
    }
}

#[test]
fn every_builtin_exports_and_reads_back_to_the_same_summary() {
    let d = tmp();
    for env in ["delivery-grid", "grid4x4", "robot-nav", "personality"] {
        let before = json(&["check", env, "--json"]);
        for (fmt, ext) in [("course", "course"), ("toml", "toml")] {
            let f = path(&d, &format!("{env}.{ext}"));
            ok(&["export", env, "--format", fmt, "--out", &f]);
            let after = json(&["check", &f, "--json"]);
            for key in ["states", "actions", "transitions", "terminal_states", "reward_min", "reward_max", "discount"] {
                assert_eq!(before[key], after[key], "{env} via {fmt}: {key}");
            }
        }
    }
}

#[test]
fn envs_lists_one_line_per_builtin() {
    let out = ok(&["envs"]);
    for name in ["delivery-grid", "grid4x4", "robot-nav", "personality"] {
        assert!(out.lines().any(|l| l.starts_with(name)), "{name} missing from\n{out}");
    }
}

#[test]
fn every_subcommand_help_has_examples() {
    for cmd in ["learn", "eval", "show", "check", "envs", "export", "rollout"] {
        let out = ok(&[cmd, "--help"]);
        assert!(out.contains("Examples:"), "{cmd} --help has no examples");
    }
    assert!(ok(&["--help"]).contains("Exit codes:"));
}

#[test]
fn show_draws_the_policy_on_the_grid() {
    let d = tmp();
    let q = path(&d, "q.csv");
    ok(&["learn", "delivery-grid", "--out", &q]);
    let out = ok(&["show", &q, "--env", "delivery-grid"]);
    assert!(out.contains("→ → ↓"), "{out}");
    assert!(out.lines().last().unwrap().ends_with('G'), "{out}");
}

#[test]
fn npy_q_tables_have_a_numpy_header() {
    let d = tmp();
    let q = path(&d, "q.npy");
    ok(&["learn", "delivery-grid", "--out", &q, "--episodes", "10", "--eval-episodes", "0"]);
    let bytes = std::fs::read(&q).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let header = String::from_utf8_lossy(&bytes[10..128]);
    assert!(header.contains("'descr': '<f8'") && header.contains("(9, 4)"), "{header}");
    assert_eq!(bytes.len(), 128 + 9 * 4 * 8);
}

#[test]
fn the_personality_example_file_is_the_builtin_model() {
    let file = repo().join("examples/personality.course").display().to_string();
    let drop = "--drop=discount,names,percepts,texts";
    for fmt in ["gymnasium-json", "course"] {
        assert_eq!(
            ok(&["export", &file, "--format", fmt, drop]),
            ok(&["export", "personality", "--format", fmt, drop]),
            "{fmt}"
        );
    }
}

#[test]
fn every_example_file_checks() {
    for entry in std::fs::read_dir(repo().join("examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            continue; // examples/experiments holds `carrot compare` files, not models
        }
        let file = path.display().to_string();
        let out = ok(&["check", &file]);
        assert!(out.contains(": valid"), "{out}");
    }
}

#[test]
fn a_model_that_starts_in_a_terminal_state_is_refused_with_its_file() {
    let d = tmp();
    let f = path(&d, "t.course");
    std::fs::write(&f, "terminal: 1\nstart: 1\n0 0 1 0 1 go\n1 5\n").unwrap();
    let o = carrot(&["check", &f]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("t.course") && stderr(&o).contains("start state 1 is terminal"), "{}", stderr(&o));
}

#[test]
fn show_lists_a_tied_maximum_with_its_tied_actions_and_prints_an_untied_table_as_before() {
    let d = tmp();
    let q = path(&d, "q.csv");
    let row = |s: usize| format!("s{s},{},{},{},{}\n", s as f64 * 0.1, 1.0 + s as f64, -1.0, 0.5);
    let untied: String = std::iter::once("state,up,down,left,right\n".to_string()).chain((1..=9).map(row)).collect();
    std::fs::write(&q, &untied).unwrap();
    let out = ok(&["show", &q, "--env", "delivery-grid", "--color", "never"]);
    assert!(out.ends_with("Greedy policy (ties to the first action)\n↓ ↓ ↓\n↓ X ↓\n↓ ↓ G\n"), "{out}");
    // s1: up and right tie at the maximum; s5 (the hazard, a reset state) and s9 (the goal) tie too, but no action
    // is chosen there.
    let tied = untied.replace("s1,0.1,2,-1,0.5", "s1,2,1,-1,2").replace("s5,0.5,6,-1,0.5", "s5,0,0,0,0");
    std::fs::write(&q, &tied).unwrap();
    let out = ok(&["show", &q, "--env", "delivery-grid", "--color", "never"]);
    assert!(out.ends_with("↓ ↓ G\nTied maxima (drawn as the first; graded as uniformly random among them, as a greedy agent breaks ties):\n  s1  up, right\n"), "{out}");
    let out = ok(&["show", &q, "--color", "never"]);
    assert!(out.contains("Tied maxima") && out.contains("  s1  up, right\n  s5  up, down, left, right\n"), "{out}");
    let out = ok(&["show", &q, "--env", "delivery-grid", "--color", "always"]);
    assert!(out.ends_with("  s1  up, right\n"), "{out}");
}

#[test]
fn an_export_that_would_drop_a_field_is_refused_naming_it_unless_told_to_drop_it() {
    // gymnasium-json has no discount: written silently, the file would read back undiscounted
    let d = tmp();
    let out = path(&d, "m.json");
    let o = carrot(&["export", "forest", "--format", "gymnasium-json", "--out", &out]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("cannot say the model's discount 0.9"), "{}", stderr(&o));
    assert!(stderr(&o).contains("toml"), "{}", stderr(&o));
    assert!(!Path::new(&out).exists());
    ok(&["export", "forest", "--format", "gymnasium-json", "--drop", "discount,names", "--out", &out]);
    assert!(ok(&["check", &out]).contains("discount     1"), "{}", ok(&["check", &out]));
}

#[test]
fn every_model_export_reads_back_or_is_refused_before_writing() {
    let d = tmp();
    let formats = [("cassandra", "MDP"), ("npz", "npz"), ("gym-json", "json"), ("toml", "toml"), ("course", "txt")];
    let envs = [
        "delivery-grid",
        "grid4x4",
        "robot-nav",
        "personality",
        "forest",
        "FrozenLake-v1",
        "FrozenLake8x8-v1",
        "CliffWalking-v1",
        "Taxi-v3",
        "drone:preset=small,weather=calm,drones=0",
    ];
    for env in envs {
        for (format, ext) in formats {
            let out = path(&d, &format!("m.{ext}"));
            let _ = std::fs::remove_file(&out);
            let o = carrot(&["export", env, "--format", format, "--out", &out]);
            if !o.status.success() {
                // a format that cannot say what the model says refuses it, and writes nothing
                assert_eq!(o.status.code(), Some(3), "{env} {format}: {}", stderr(&o));
                assert!(!Path::new(&out).exists(), "{env} {format}: a refused export left a file");
                continue;
            }
            let back = carrot(&["check", &out]);
            assert!(back.status.success(), "{env} as {format} does not read back: {}", stderr(&back));
        }
    }
}
