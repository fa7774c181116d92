//! Prediction on Sutton & Barto's random walk: known values, and the rules
//! that must agree with each other.

use carrot_core::{seeded, MdpEnv, RandomPolicy, Schedule, TabularPolicy};

use super::*;
use crate::driver::Budget;
use crate::learners::Visits;

fn walk(spec: &str) -> carrot_core::Mdp {
    carrot_envs::make(spec).unwrap()
}

fn run<L: Predictor>(s: &PredictSettings, m: &carrot_core::Mdp, episodes: u64, seed: u64) -> Vec<f64> {
    let run = Run::new(Budget::Episodes(episodes));
    predict::<L, _, _, _, _, _>(
        s,
        &RandomPolicy(2),
        &mut MdpEnv::timed(m),
        &run,
        &mut seeded(seed),
        &mut seeded(99),
        &mut (),
    )
    .unwrap()
    .values
}

fn settings(alpha: f64) -> PredictSettings {
    PredictSettings { alpha: Schedule::constant(alpha), ..PredictSettings::default() }
}

#[test]
fn td0_on_example_6_2_settles_near_the_true_values_one_sixth_to_five_sixths() {
    let m = walk("random-walk");
    let s = settings(0.01);
    let v = run::<TdZero>(&s, &m, 5000, 0);
    for (k, x) in v.iter().enumerate().take(6).skip(1) {
        assert!((x - k as f64 / 6.0).abs() < 0.03, "V({k}) = {x} ({v:?})");
    }
    assert_eq!((v[0], v[6]), (0.0, 0.0), "terminal ends are never updated");
}

#[test]
fn the_sample_average_of_first_visit_returns_is_the_mean_return() {
    // visits:1 is the sample average: after every episode, V(C) is the fraction of episodes that ended right.
    let m = walk("random-walk");
    let s = PredictSettings { alpha: Schedule::visits(1.0), visits: Visits::First, ..settings(1.0) };
    let mut rights = 0u32;
    let mut obs = |e: &carrot_core::Event| {
        if let carrot_core::Event::Episode(st) = e {
            rights += (st.final_state == 6) as u32;
        }
    };
    let runs = Run::new(Budget::Episodes(400));
    let out = predict::<ConstantAlphaMc, _, _, _, _, _>(
        &s,
        &RandomPolicy(2),
        &mut MdpEnv::timed(&m),
        &runs,
        &mut seeded(3),
        &mut seeded(4),
        &mut obs,
    )
    .unwrap();
    assert!((out.values[3] - rights as f64 / 400.0).abs() < 1e-12, "{} vs {rights}/400", out.values[3]);
}

#[test]
fn one_step_td_and_td_lambda_at_zero_are_td0_bit_for_bit() {
    let m = walk("random-walk:states=19,left=-1");
    let td0 = run::<TdZero>(&settings(0.2), &m, 50, 7);
    let n1 = run::<NStepTd>(&PredictSettings { n: 1, ..settings(0.2) }, &m, 50, 7);
    let l0 = run::<TdLambda>(&PredictSettings { lambda: 0.0, ..settings(0.2) }, &m, 50, 7);
    assert_eq!(td0, n1);
    assert_eq!(td0, l0);
    assert_ne!(td0, vec![0.0; 21]);
}

#[test]
fn an_n_longer_than_every_episode_makes_n_step_td_monte_carlo_from_the_oldest_state_on() {
    // With no bootstrap, each update's target is the return; MC makes the same updates newest first,
    // so the two agree exactly when no state repeats, as on a deterministic walk to the right.
    let m = walk("random-walk");
    let right = TabularPolicy(vec![1; 7]);
    let go = |s: &PredictSettings, mc: bool| {
        let run = Run::new(Budget::Episodes(3));
        let mut env = MdpEnv::timed(&m);
        let (mut a, mut e) = (seeded(0), seeded(1));
        if mc {
            predict::<ConstantAlphaMc, _, _, _, _, _>(s, &right, &mut env, &run, &mut a, &mut e, &mut ())
                .unwrap()
                .values
        } else {
            predict::<NStepTd, _, _, _, _, _>(s, &right, &mut env, &run, &mut a, &mut e, &mut ()).unwrap().values
        }
    };
    let s = PredictSettings { n: 1000, ..settings(0.5) };
    let (td, mc) = (go(&s, false), go(&s, true));
    assert_eq!(td, mc);
    // C, D, E each saw the return 1 three times: 1 - 0.5^3
    assert_eq!(&td[3..6], [0.875, 0.875, 0.875]);
}

#[test]
fn accumulating_traces_with_lambda_one_and_gamma_one_make_the_monte_carlo_target_online() {
    // On a walk straight to the right each state is visited once, so TD(1)'s online updates sum to the
    // MC update of each state: V(s) <- V(s) + α (G - V(s)) with G = 1, for α small enough not to interact.
    let m = walk("random-walk");
    let right = TabularPolicy(vec![1; 7]);
    let s = PredictSettings { lambda: 1.0, ..settings(0.1) };
    let out = predict::<TdLambda, _, _, _, _, _>(
        &s,
        &right,
        &mut MdpEnv::timed(&m),
        &Run::new(Budget::Episodes(1)),
        &mut seeded(0),
        &mut seeded(1),
        &mut (),
    )
    .unwrap();
    // All δ are 0 until the last step, whose δ = 1 reaches C, D, E with trace 1.
    assert_eq!(&out.values[3..6], [0.1, 0.1, 0.1]);
    assert_eq!(out.values[2], 0.0, "B was never visited");
}

#[test]
fn bad_settings_are_typed_errors() {
    let spec = carrot_core::EnvSpec::of(&walk("random-walk"));
    assert!(matches!(TdZero::build(&settings(0.0), &spec), Err(PredictError::Config(SettingError::Alpha { .. }))));
    assert!(matches!(
        TdZero::build(&PredictSettings { initial_v: f64::NAN, ..settings(0.1) }, &spec),
        Err(PredictError::InitialV(_))
    ));
    assert!(matches!(
        NStepTd::build(&PredictSettings { n: 0, ..settings(0.1) }, &spec),
        Err(PredictError::Config(SettingError::NTooLarge { .. }))
    ));
    struct Named;
    impl WithPredictor for Named {
        type Output = usize;
        fn run<L: Predictor>(self, p: L) -> usize {
            p.values().len()
        }
    }
    for info in PREDICTORS {
        assert_eq!(with_predictor(info.name, &settings(0.1), &spec, Named).unwrap(), 7, "{}", info.name);
    }
    let e = with_predictor("td1", &settings(0.1), &spec, Named).unwrap_err();
    assert!(e.to_string().contains("td0, nstep-td, mc, td-lambda"), "{e}");
}

#[test]
fn the_snapshot_is_the_estimate_as_one_column_named_v() {
    let m = walk("random-walk");
    let spec = carrot_core::EnvSpec::of(&m);
    let p = RandomPolicy(2);
    let agent =
        Predicting::new(&p, TdZero::build(&PredictSettings { initial_v: 0.5, ..settings(0.1) }, &spec).unwrap(), &spec);
    let q = agent.snapshot().unwrap();
    assert_eq!((q.rows(), q.actions(), q.action_names()), (7, 1, &["V".to_string()][..]));
    assert_eq!(q.row_names()[3], "C");
    assert_eq!(q.values(), [0.5; 7]);
}
