//! The library the CLI stands on (`carrot-lab`) gives what the CLI gives:
//! the same tables, the same evaluation keys, the same experiment files.

mod util;

use std::path::Path;

use carrot_lab::experiment::{run_one, summarize, Experiment};
use carrot_lab::{learn, LearnOptions};
use util::{ok, path, stderr, tmp};

fn model(spec: &str) -> carrot_lab::Model {
    carrot_lab::model::resolve(spec, &Default::default()).unwrap()
}

fn bits(q: &carrot_core::QTable) -> Vec<u64> {
    q.values().iter().map(|v| v.to_bits()).collect()
}

#[test]
fn learn_gives_the_bit_identical_table_of_carrot_learn() {
    let cases: [(&str, &[&str], LearnOptions); 4] = [
        ("delivery-grid", &[], LearnOptions::default()),
        (
            "FrozenLake-v1",
            &["--episodes", "800", "--algorithm", "sarsa-lambda", "--alpha", "0.2"],
            LearnOptions {
                episodes: Some(800),
                algorithm: Some("sarsa-lambda".into()),
                alpha: Some("0.2".into()),
                ..Default::default()
            },
        ),
        (
            "frozen-lake:map=4x4,slippery=false",
            &["--steps", "3000", "--decay-per", "step", "--rng", "numpy", "--time-limit", "40"],
            LearnOptions {
                steps: Some(3000),
                decay_per: Some(carrot_lab::options::DecayPerKind::Step),
                rng: carrot_lab::options::RngKind::Numpy,
                time_limit: Some(40),
                ..Default::default()
            },
        ),
        (
            "robot-nav",
            &["--episodes", "300", "--start", "exploring", "--algorithm", "dyna-q"],
            LearnOptions {
                episodes: Some(300),
                start: Some(carrot_lab::options::StartKind::Exploring),
                algorithm: Some("dyna-q".into()),
                ..Default::default()
            },
        ),
    ];
    for (env, flags, opts) in cases {
        for seed in [0u64, 7] {
            let d = tmp();
            let out = path(&d, "q.npy");
            let seed_text = seed.to_string();
            let mut args = vec!["learn", env, "--seed", &seed_text, "--out", &out, "--progress", "none", "-q"];
            args.extend_from_slice(flags);
            ok(&args);
            let cli = carrot_formats::qtable_io::read_qtable(Path::new(&out)).unwrap();
            let learned = learn(&model(env), &opts, seed).unwrap();
            assert_eq!(bits(&learned.q), bits(&cli), "{env} {flags:?} seed {seed}");
            assert_eq!(learned.summary["seed"], seed);
            let episodes = learned.summary["stats"]["episodes"].as_u64().unwrap();
            assert_eq!(learned.episodes.len() as u64, episodes);
        }
    }
}

#[test]
fn learn_options_read_from_json_match_the_flags_of_the_same_names() {
    let opts: LearnOptions = serde_json::from_value(serde_json::json!({
        "algorithm": "expected-sarsa", "episodes": 200, "alpha": 0.3, "epsilon": "const:0.2", "gamma": 0.95
    }))
    .unwrap();
    let d = tmp();
    let out = path(&d, "q.npy");
    ok(&[
        "learn",
        "grid4x4",
        "--algorithm",
        "expected-sarsa",
        "--episodes",
        "200",
        "--alpha",
        "0.3",
        "--epsilon",
        "const:0.2",
        "--gamma",
        "0.95",
        "--seed",
        "3",
        "--out",
        &out,
        "-q",
    ]);
    let cli = carrot_formats::qtable_io::read_qtable(Path::new(&out)).unwrap();
    assert_eq!(bits(&learn(&model("grid4x4"), &opts, 3).unwrap().q), bits(&cli));
}

#[test]
fn evaluate_gives_the_object_of_carrot_eval_json() {
    for env in ["delivery-grid", "personality", "FrozenLake-v1"] {
        let d = tmp();
        let q = path(&d, "q.csv");
        ok(&["learn", env, "--episodes", "300", "--out", &q, "-q"]);
        // compared as text: the bytes `carrot eval --json` prints
        let cli = ok(&["eval", env, &q, "--episodes", "200", "--seed", "4", "--json"]);
        let table = carrot_formats::qtable_io::read_qtable(Path::new(&q)).unwrap();
        let lib = carrot_lab::evaluate(&model(env), &table, 200, 4).unwrap();
        assert_eq!(format!("{}\n", serde_json::to_string_pretty(&lib).unwrap()), cli, "{env}");
    }
}

const EXPERIMENT: &str = r#"
envs = ["delivery-grid", "grid4x4"]
seeds = "0..2"
episodes = 150
metrics_every = 50

[[config]]
algorithm = "q-learning"
alpha = [0.1, 0.5]

[[config]]
name = "sarsa fixed"
algorithm = "sarsa"
epsilon = "const:0.1"
"#;

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.strip_prefix(dir).unwrap().display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn run_one_and_summarize_write_the_bytes_of_carrot_compare() {
    let d = tmp();
    let file = d.path().join("exp.toml");
    std::fs::write(&file, EXPERIMENT).unwrap();
    let cli_out = d.path().join("cli");
    ok(&["compare", file.to_str().unwrap(), "--out", cli_out.to_str().unwrap(), "--progress", "none"]);

    let exp = Experiment::from_toml_str(EXPERIMENT, Path::new("")).unwrap();
    let runs = exp.runs();
    assert_eq!(runs.len(), 2 * 3 * 2);
    let ids: std::collections::BTreeSet<&str> = runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids.len(), runs.len(), "run ids are distinct");
    // A label with a space and an `=` gets its safe form and a stable hash (one directory per label).
    assert_eq!(
        runs[0].id,
        format!("delivery-grid/{}/seed-0", carrot_lab::experiment::dir_name("q-learning alpha=0.1"))
    );
    assert!(runs[0].id.starts_with("delivery-grid/q-learning_alpha_0.1-"), "{}", runs[0].id);
    let lib_out = d.path().join("lib");
    for r in &runs {
        run_one(&exp, r, &lib_out).unwrap();
    }
    summarize(&exp, &lib_out).unwrap();
    let (cli, lib) = (files(&cli_out), files(&lib_out));
    assert_eq!(cli.iter().map(|f| &f.0).collect::<Vec<_>>(), lib.iter().map(|f| &f.0).collect::<Vec<_>>());
    for ((name, a), (_, b)) in cli.iter().zip(&lib) {
        assert!(a == b, "{name} differs");
    }
}

#[test]
fn an_experiment_reads_the_same_from_json_as_from_toml() {
    let toml_exp = Experiment::from_toml_str(EXPERIMENT, Path::new("")).unwrap();
    let value: toml::Value = toml::from_str(EXPERIMENT).unwrap();
    let json_exp = Experiment::from_json(&serde_json::to_value(value).unwrap()).unwrap();
    assert_eq!(toml_exp.runs(), json_exp.runs());
    assert_eq!(toml_exp.configs, json_exp.configs);
    assert_eq!(toml_exp.seeds, json_exp.seeds);
}

#[test]
fn a_relative_model_path_in_an_experiment_is_found_from_its_base_dir() {
    let d = tmp();
    ok(&["export", "delivery-grid", "--format", "toml", "--out", &path(&d, "dg.toml")]);
    let text = "envs = [\"dg.toml\"]\n[[config]]\nalgorithm = \"sarsa\"\n";
    let exp = Experiment::from_toml_str(text, d.path()).unwrap();
    assert_eq!(exp.envs[0].mdp.num_states(), model("delivery-grid").mdp.num_states());
    let e = Experiment::from_toml_str(text, Path::new("/nonexistent")).unwrap_err();
    assert_eq!(e.kind(), carrot_lab::ErrorKind::Usage, "{e}");
}

#[test]
fn compare_resolves_a_relative_model_path_from_the_experiment_files_directory_not_the_current_one() {
    let d = tmp();
    let exp_dir = d.path().join("exp");
    let elsewhere = d.path().join("elsewhere");
    std::fs::create_dir_all(&exp_dir).unwrap();
    std::fs::create_dir_all(&elsewhere).unwrap();
    ok(&["export", "delivery-grid", "--format", "toml", "--out", &exp_dir.join("dg.toml").display().to_string()]);
    let file = exp_dir.join("e.toml");
    std::fs::write(&file, "envs = [\"dg.toml\"]\nseeds = [0]\nepisodes = 5\n[[config]]\nalgorithm = \"sarsa\"\n")
        .unwrap();
    let compare = |cwd: &Path, file: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_carrot"))
            .current_dir(cwd)
            .args(["compare", &file.display().to_string(), "--progress", "none"])
            .output()
            .unwrap()
    };
    // Run from another directory, which has no dg.toml: the file's directory is where it is found.
    let o = compare(&elsewhere, &file);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(exp_dir.join("e-results/summary.csv").exists());
    // A relative path given from the current directory resolves the same.
    let o = compare(d.path(), Path::new("exp/e.toml"));
    assert!(o.status.success(), "{}", stderr(&o));
    // No fallback: a model only in the current directory is not found, and the error names both the path and
    // the directory it was resolved from.
    std::fs::rename(exp_dir.join("dg.toml"), elsewhere.join("dg.toml")).unwrap();
    let o = compare(&elsewhere, &file);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains(&exp_dir.join("dg.toml").display().to_string()), "{err}");
    assert!(err.contains(&format!("resolved from {}", exp_dir.display())), "{err}");
}
