//! What goes wrong in a run is a typed error, with the library's error as its source.

use carrot_algos::learners::{LearnError, SettingError};
use carrot_lab::{learn, ErrorKind, LabError, LearnOptions};

fn model(spec: &str) -> carrot_lab::Model {
    carrot_lab::model::resolve(spec, &Default::default()).unwrap()
}

#[test]
fn a_learner_setting_out_of_range_is_a_typed_setting_error() {
    let opts = LearnOptions { alpha: Some("1.5".into()), episodes: Some(5), ..Default::default() };
    let e = learn(&model("delivery-grid"), &opts, 0).unwrap_err();
    assert!(matches!(&e, LabError::Learn(LearnError::Config(SettingError::Alpha { lo, .. })) if *lo == 1.5), "{e:?}");
    assert_eq!(e.to_string(), "the learning rate alpha must be in [0, 1], found 1.5");
    assert_eq!(e.kind(), ErrorKind::Usage);
    let opts = LearnOptions { lambda: Some(2.0), algorithm: Some("q-lambda".into()), ..Default::default() };
    let e = learn(&model("delivery-grid"), &opts, 0).unwrap_err();
    assert!(matches!(&e, LabError::Learn(LearnError::Config(SettingError::Lambda(l))) if *l == 2.0), "{e:?}");
}

#[test]
fn an_unknown_environment_suggests_the_closest_builtin() {
    let e = carrot_lab::model::resolve("delivery-gird", &Default::default()).unwrap_err();
    assert!(matches!(&e, LabError::UnknownEnvironment { hint: Some("delivery-grid"), .. }), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Usage);
    let e = carrot_lab::model::resolve("frozen-lake:mapp=4x4", &Default::default()).unwrap_err();
    assert!(matches!(&e, LabError::Env(carrot_envs::EnvsError::UnknownOption { hint: Some("map"), .. })), "{e:?}");
}

#[test]
fn a_step_budget_of_zero_or_two_budgets_are_usage_errors_and_zero_episodes_learn_nothing() {
    let m = model("grid4x4");
    let zero = LearnOptions { steps: Some(0), ..Default::default() };
    assert!(matches!(learn(&m, &zero, 0), Err(LabError::EmptyBudget)));
    let none = LearnOptions { episodes: Some(0), initial_q: Some(0.5), ..Default::default() };
    let l = learn(&m, &none, 0).unwrap();
    assert!(l.episodes.is_empty() && l.q.values().iter().all(|&v| v == 0.5));
    let both = LearnOptions { episodes: Some(3), steps: Some(3), ..Default::default() };
    assert!(matches!(learn(&m, &both, 0), Err(LabError::TwoBudgets)));
}

#[test]
fn a_run_stopped_by_its_observer_is_interrupted_after_the_episode_in_progress() {
    struct StopAt(u64, u64);
    impl carrot_core::Observer for StopAt {
        fn observe(&mut self, e: &carrot_core::Event) {
            if let carrot_core::Event::Episode(_) = e {
                self.0 += 1;
            }
        }
        fn should_stop(&self) -> bool {
            self.0 >= self.1
        }
    }
    let opts = LearnOptions { episodes: Some(100), ..Default::default() };
    let e = carrot_lab::learn_observed(&model("delivery-grid"), &opts, 0, &mut StopAt(0, 3)).unwrap_err();
    assert!(matches!(e, LabError::Interrupted { episodes: 3, .. }), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Interrupted);
}

#[test]
fn an_experiment_config_with_an_unknown_key_names_the_config_and_the_key() {
    use carrot_lab::experiment::Experiment;
    let text = "envs = [\"delivery-grid\"]\n[[config]]\nalgorithm = \"sarsa\"\n[[config]]\nalpah = 0.1\n";
    let e = Experiment::from_toml_named(text, "x.toml", std::path::Path::new("")).unwrap_err();
    assert!(matches!(&e, LabError::ExperimentConfig { index: 2, .. }), "{e:?}");
    assert!(e.to_string().starts_with("x.toml: config 2: unknown field `alpah`"), "{e}");
    assert_eq!(e.kind(), ErrorKind::Input);
    let json = serde_json::json!({"envs": ["delivery-grid"], "seeds": "0..100000", "config": [{"alpha": [0.1, 0.2]}]});
    let e = Experiment::from_json(&json).unwrap_err();
    assert!(matches!(&e, LabError::ExperimentTooLarge { runs: 200_000, .. }), "{e:?}");
    let e = Experiment::from_json(&serde_json::json!({"envs": [], "config": []})).unwrap_err();
    assert!(matches!(&e, LabError::ExperimentEmpty { .. }), "{e:?}");
}

#[test]
fn a_seed_range_past_the_cap_is_refused_before_it_is_expanded() {
    use carrot_lab::training::{parse_seeds, MAX_SEEDS};
    // 2^64 - 1 seeds would be 128 EiB of seeds if the range were collected first
    let e = parse_seeds("0..18446744073709551615").unwrap_err();
    assert!(matches!(e, LabError::TooManySeeds { max: MAX_SEEDS, .. }), "{e:?}");
    assert_eq!(parse_seeds("3..6").unwrap(), [3, 4, 5]);
    assert!(matches!(parse_seeds("5..5"), Err(LabError::NoSeeds { .. })));
}
