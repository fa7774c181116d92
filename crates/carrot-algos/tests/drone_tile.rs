//! Function approximation on the continuous drone (docs/drone.md): the
//! tile-coded learners, built by name like every learner and run by the
//! one episode loop, learn a policy that delivers on the small city.

use carrot_algos::driver::{run_episodes, Budget, Run};
use carrot_algos::learners::{
    run_learner, with_learner, Exploration, LearnOutcome, Learner, Settings, TileSarsa, WithLearner,
};
use carrot_core::{seeded, Env, Event, Experience, Observe, Observer, QTable, Schedule, TimeLimit};
use carrot_envs::drone::continuous;

/// Counts deliveries and episodes.
#[derive(Default)]
struct Tally {
    delivered: u64,
    episodes: u64,
}

impl Observer for Tally {
    fn observe(&mut self, e: &Event) {
        self.episodes += matches!(e, Event::Episode(_)) as u64;
    }
    fn step(&mut self, e: &Experience<'_>) {
        self.delivered += (e.text == "delivered") as u64;
    }
}

/// The settings of the comparison in docs/drone.md.
fn settings() -> Settings {
    Settings {
        alpha: Schedule::constant(0.1),
        exploration: Exploration::EpsilonGreedy(Schedule::exponential(1.0, 0.998, 0.05)),
        ..Settings::default()
    }
}

#[test]
fn tile_coded_sarsa_delivers_in_at_least_90_percent_of_greedy_episodes_on_the_continuous_small_city() {
    let mut env = TimeLimit::new(continuous::simulator("preset=small").unwrap());
    let mut learner = TileSarsa::build(&settings(), env.spec(), Observe::State, None).unwrap();
    let run = Run::new(Budget::Episodes(20_000));
    run_episodes(&mut env, &mut learner, &run, &mut seeded(0), &mut seeded(1), &mut ()).unwrap();
    // 8 tilings of 10 x 10 cells x 3 levels x 4 headings x 3 speeds x 3 weathers x 1 address, 7 actions.
    assert_eq!(learner.weights().len(), 8 * 10 * 10 * 3 * 4 * 3 * 3 * 7);
    let mut tally = Tally::default();
    let eval = Run::new(Budget::Episodes(500));
    run_episodes(&mut env, &mut learner.greedy(), &eval, &mut seeded(1000), &mut seeded(1001), &mut tally).unwrap();
    let rate = tally.delivered as f64 / tally.episodes as f64;
    eprintln!("tile-sarsa on the continuous small city: delivered {:.1}% of 500 greedy episodes", 100.0 * rate);
    assert_eq!(tally.episodes, 500);
    assert!(rate >= 0.9, "delivered {rate}");
}

/// Learn in the continuous small city with the learner given by name.
struct Continuous(u64);

impl WithLearner for Continuous {
    type Output = LearnOutcome;
    fn run<L: Learner>(self, learner: L) -> LearnOutcome {
        let mut env = TimeLimit::new(continuous::simulator("preset=small").unwrap());
        let run = Run::new(Budget::Episodes(self.0));
        run_learner(learner, &mut env, &run, &mut seeded(0), &mut seeded(1), &mut ()).unwrap()
    }
}

#[test]
fn the_registry_builds_tile_sarsa_for_the_continuous_drone_as_the_type_does() {
    let env = continuous::simulator("preset=small").unwrap();
    let by_name = with_learner("tile-sarsa", &settings(), env.spec(), Observe::State, None, Continuous(300)).unwrap();
    let direct = Continuous(300).run(TileSarsa::build(&settings(), env.spec(), Observe::State, None).unwrap());
    let bits = |q: &QTable| q.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&by_name.q), bits(&direct.q));
    assert_eq!(by_name.returns, direct.returns);
    // The table is the snapshot over the discretized states: one row per state of the discrete drone.
    assert_eq!(by_name.q.rows(), env.drone().num_states());
    // and it learned something: some row moved from the initial 0
    assert!(by_name.q.values().iter().any(|&v| v != 0.0));
}

#[test]
fn the_large_city_s_joint_tiling_is_refused_over_the_cap_before_any_weight_is_allocated() {
    let mut env = TimeLimit::new(continuous::simulator("preset=large").unwrap());
    let learner = carrot_algos::learners::TileQ::build(&settings(), env.spec(), Observe::State, None).unwrap();
    let e = run_learner(learner, &mut env, &Run::new(Budget::Episodes(1)), &mut seeded(0), &mut seeded(1), &mut ())
        .unwrap_err();
    // 8 tilings x 33 x 33 cells x 5 levels x 8 headings x 5 speeds x 3 weathers x 3 addresses x 7 actions.
    let text = e.to_string();
    assert!(text.contains("109771200") && text.contains("CARROT_MAX_TABLE_CELLS"), "{text}");
}

#[test]
fn a_second_run_goes_on_from_the_weights_of_the_first_and_the_greedy_agent_refuses_another_space() {
    let mut env = TimeLimit::new(continuous::simulator("preset=small").unwrap());
    let mut learner = TileSarsa::build(&settings(), env.spec(), Observe::State, None).unwrap();
    let run = Run::new(Budget::Episodes(50));
    run_episodes(&mut env, &mut learner, &run, &mut seeded(0), &mut seeded(1), &mut ()).unwrap();
    let after_one = learner.weights().to_vec();
    run_episodes(&mut env, &mut learner, &run, &mut seeded(2), &mut seeded(3), &mut ()).unwrap();
    // the second run changed the weights it had, rather than starting again from q0
    let moved_back_to_zero = learner.weights().iter().zip(&after_one).filter(|(w, a)| **w == 0.0 && **a != 0.0).count();
    assert_eq!(moved_back_to_zero, 0);
    assert_ne!(learner.weights(), &after_one[..]);
    // Its greedy policy acts only in the feature space it learned in.
    let m = carrot_envs::make("drone").unwrap();
    let e = run_episodes(
        &mut carrot_core::MdpEnv::timed(&m),
        &mut learner.greedy(),
        &Run::new(Budget::Episodes(1)),
        &mut seeded(0),
        &mut seeded(1),
        &mut (),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            carrot_algos::driver::RunError::Features(carrot_core::FeatureError::Mismatch { learned: 7, shown: 0 })
        ),
        "{e}"
    );
}
