//! Q-learning against the refresher's worked example and closed forms.

use carrot_algos::learners::{
    run_learner, Budget, Exploration, LearnOutcome, Learner, QLearning, Run, Settings, Simulation,
};
use carrot_core::{
    seeded, Env, EnvError, EnvSpec, Mdp, MdpBuilder, MdpEnv, Observe, OutcomeSpec, QTable, Reset, Schedule, Step,
    TimeLimit,
};
use rand::Rng;

/// Q-learning's settings and run, as the tests write them.
struct QL {
    settings: Settings,
    run: Run,
}

impl Default for QL {
    fn default() -> QL {
        QL { settings: Settings::default(), run: Run::new(Budget::Episodes(1000)) }
    }
}

impl QL {
    fn budget(mut self, b: Budget) -> QL {
        self.run.budget = b;
        self
    }
    fn alpha(mut self, a: f64) -> QL {
        self.settings.alpha = Schedule::constant(a);
        self
    }
    fn epsilon(mut self, e: Schedule) -> QL {
        self.settings.exploration = Exploration::EpsilonGreedy(e);
        self
    }
    fn learn<E: Env>(
        &self,
        env: &mut E,
        initial: Option<QTable>,
        a: &mut carrot_core::CarrotRng,
        e: &mut carrot_core::CarrotRng,
    ) -> Result<LearnOutcome, carrot_algos::learners::LearnError> {
        // The environment's own time limit, else 1000 steps (Q-learning's old default cap).
        let limit = env.spec().max_steps.or(Some(1000));
        let mut env = TimeLimit::with_limit(env, limit);
        let learner = QLearning::build(&self.settings, env.spec(), self.run.observe, initial)?;
        run_learner(learner, &mut env, &self.run, a, e, &mut ())
    }
}

fn delivery() -> Mdp {
    carrot_envs::delivery::delivery_grid()
}

fn one_step_right() -> QL {
    let mut l = QL::default().budget(Budget::Steps(1));
    l.run.script = vec![3];
    l
}

fn learn(l: &QL, m: &Mdp, initial: Option<QTable>, seed: u64) -> LearnOutcome {
    let mut env = MdpEnv::new(m);
    l.learn(&mut env, initial, &mut seeded(seed), &mut seeded(seed + 1000)).unwrap()
}

#[test]
fn the_first_update_from_s1_taking_right_gives_minus_0_1() {
    let m = delivery();
    assert_eq!(m.state_names()[0], "s1");
    assert_eq!(m.action_names()[3], "right");
    let out = learn(&one_step_right(), &m, None, 0);
    assert_eq!(out.steps, 1);
    assert!((out.q.get(0, 3) - -0.1).abs() < 1e-15, "{}", out.q.get(0, 3));
    // nothing else moved
    let moved = out.q.values().iter().filter(|&&v| v != 0.0).count();
    assert_eq!(moved, 1);
}

#[test]
fn the_second_episode_update_goes_from_minus_0_19_to_minus_0_271() {
    let m = delivery();
    let mut q = QTable::new(9, 4, 0.0, m.state_names().to_vec(), m.action_names().to_vec());
    q.set(0, 3, -0.19); // the table after episode 1; max_a Q(s2, a) = 0
    let out = learn(&one_step_right(), &m, Some(q), 0);
    assert!((out.q.get(0, 3) - -0.271).abs() < 1e-12, "{}", out.q.get(0, 3));
}

#[test]
fn converges_to_the_optimal_q_values_and_goes_around_the_hazard() {
    let m = delivery();
    // Q-learning is off-policy: a fully exploring behaviour learns Q*.
    let l = QL::default().alpha(0.5).epsilon(Schedule::constant(1.0)).budget(Budget::Episodes(3000));
    let out = learn(&l, &m, None, 7);
    // Q*(s1, right) = -1 - 0.9 - 0.81 + 0.729 * 10 = 4.58
    assert!((out.q.get(0, 3) - 4.58).abs() < 1e-3, "{}", out.q.get(0, 3));
    let q_star = carrot_algos::planners::value_iteration(&m, &Default::default()).unwrap().q;
    let reachable = m.reachable();
    for s in (0..9).filter(|&s| reachable[s] && !m.is_terminal(s)) {
        for a in 0..4 {
            let (got, want) = (out.q.get(s, a), q_star.get(s, a));
            assert!((got - want).abs() < 1e-3, "Q({s},{a}) = {got}, Q* = {want}");
        }
    }
    // the greedy path from s1 reaches the goal in 4 moves and never enters s5
    let mut s = 0;
    for _ in 0..4 {
        let k = m.range(s, out.q.greedy_first(s)).start;
        assert_ne!(m.reward(s * 4 + out.q.greedy_first(s), k), -10.0, "walked into the hazard from {s}");
        s = m.next_state(k);
    }
    assert_eq!(m.state_names()[s], "s9");
}

#[test]
fn the_same_seed_gives_identical_tables_and_another_seed_does_not() {
    let m = delivery();
    let l = QL::default().budget(Budget::Episodes(50));
    let a = learn(&l, &m, None, 3);
    let b = learn(&l, &m, None, 3);
    let c = learn(&l, &m, None, 4);
    let bits = |q: &QTable| q.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.q), bits(&b.q));
    assert_eq!(a.returns, b.returns);
    assert_ne!(bits(&a.q), bits(&c.q));
}

#[test]
fn a_long_runs_statistics_stay_within_their_bound_and_count_every_episode() {
    use carrot_core::returns::{CURVE_BINS, LAST};
    let m = delivery();
    let episodes = 5 * CURVE_BINS as u64 + 3;
    let out = learn(&QL::default().budget(Budget::Episodes(episodes)), &m, None, 1);
    assert_eq!(out.returns.episodes(), episodes);
    assert!(out.returns.bins().len() <= CURVE_BINS, "{} bins", out.returns.bins().len());
    assert_eq!(out.returns.bins().iter().map(|b| b.episodes).sum::<u64>(), episodes);
    assert_eq!(out.returns.latest().count(), LAST);
    // The same run, recorded episode by episode, has the same last-100 mean.
    let mut all = Vec::new();
    let mut rec = |e: &carrot_core::Event| {
        if let carrot_core::Event::Episode(s) = e {
            all.push(s.return_)
        }
    };
    let l = QL::default().budget(Budget::Episodes(episodes));
    let again = Simulation::new(MdpEnv::new(&m))
        .time_limit(m.max_steps().or(Some(1000)))
        .streams(seeded(1), seeded(1001))
        .run(l.run.clone())
        .observer(&mut rec)
        .learn::<QLearning>(&l.settings)
        .unwrap();
    assert_eq!(again.returns, out.returns);
    let tail = &all[all.len() - LAST..];
    assert_eq!(all.len() as u64, episodes);
    assert_eq!(out.returns.mean_last().to_bits(), (tail.iter().sum::<f64>() / LAST as f64).to_bits());
}

/// One state that pays 1 per step forever; a time limit of 1 step.
fn loop_with_time_limit() -> Mdp {
    let mut b = MdpBuilder::new(1, 1);
    b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 1.0)).discount(0.5).max_steps(Some(1));
    b.build().unwrap()
}

#[test]
fn truncation_bootstraps_and_termination_does_not() {
    let l = QL::default().alpha(0.5).epsilon(Schedule::constant(0.0)).budget(Budget::Episodes(200));
    // truncated every step: Q -> 1 / (1 - 0.5) = 2
    let out = learn(&l, &loop_with_time_limit(), None, 0);
    assert!((out.q.get(0, 0) - 2.0).abs() < 1e-9, "{}", out.q.get(0, 0));
    assert_eq!(out.terminated, 0);
    // terminating: Q -> 1
    let mut b = MdpBuilder::new(2, 1);
    b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 1.0)).terminal(1).discount(0.5);
    let out = learn(&l, &b.build().unwrap(), None, 0);
    assert!((out.q.get(0, 0) - 1.0).abs() < 1e-9);
    assert_eq!(out.terminated, 200);
}

#[test]
fn epsilon_decays_per_episode_by_default() {
    let m = delivery();
    let l = QL::default().epsilon(Schedule::exponential(1.0, 0.5, 0.1)).budget(Budget::Episodes(3));
    let out = learn(&l, &m, None, 0);
    assert_eq!(out.final_epsilon, 0.25);
}

#[test]
fn learning_over_percepts_keys_the_table_on_percepts() {
    let m = carrot_envs::personality::personality();
    let mut l = QL::default().budget(Budget::Episodes(20));
    l.run.observe = Observe::Percept;
    let out = learn(&l, &m, None, 0);
    assert_eq!(out.q.rows(), 4);
    assert_eq!(out.q.row_names(), ["smile", "cry", "glare", "snore"]);
}

#[test]
fn bad_hyperparameters_and_scripts_are_errors_not_panics() {
    let m = delivery();
    let mut env = MdpEnv::new(&m);
    // alpha 0 is allowed (no update); outside [0, 1] is an error
    let l = QL::default().alpha(1.5);
    let e = l.learn(&mut env, None, &mut seeded(0), &mut seeded(1)).unwrap_err();
    assert!(e.to_string().contains("learning rate"), "{e}");
    let q = QL::default().alpha(0.0).learn(&mut env, None, &mut seeded(0), &mut seeded(1)).unwrap().q;
    assert!(q.values().iter().all(|&v| v == 0.0));
    let mut l = QL::default();
    l.run.script = vec![9];
    let e = l.learn(&mut env, None, &mut seeded(0), &mut seeded(1)).unwrap_err();
    assert!(e.to_string().contains("scripted action 9"), "{e}");
}

/// An environment that declares 2 states and then reports state 5.
struct Liar(EnvSpec, usize);

impl Env for Liar {
    fn spec(&self) -> &EnvSpec {
        &self.0
    }
    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> Result<Reset, EnvError> {
        Ok(Reset { state: 0, percept: None })
    }
    fn step<R: Rng + ?Sized>(&mut self, _action: usize, _rng: &mut R) -> Result<Step, EnvError> {
        Ok(Step { state: self.1, percept: None, reward: 1.0, terminated: false, truncated: false })
    }
}

fn liar(actions: usize, next: usize) -> Liar {
    let spec = EnvSpec {
        states: Some(2),
        actions,
        percepts: None,
        state_names: vec![].into(),
        action_names: vec![].into(),
        percept_names: vec![].into(),
        discount: 0.9,
        max_steps: None,
    };
    Liar(spec, next)
}

#[test]
fn an_observation_past_the_declared_count_is_an_error_not_a_panic() {
    let l = QL::default().budget(Budget::Steps(3));
    let mut env = liar(2, 5);
    let e = l.learn(&mut env, None, &mut seeded(0), &mut seeded(1)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "environment failed during episode 0, step 0: observation 5 is out of range: the environment declared 0..2"
    );
    let mut env = liar(0, 1);
    let e = l.learn(&mut env, None, &mut seeded(0), &mut seeded(1)).unwrap_err();
    assert_eq!(e.to_string(), "the environment has no actions");
}

#[test]
fn a_replay_of_actions_visits_the_states_gymnasium_visits() {
    // gymnasium 1.4.0, numpy 2.4.6:
    //   env = gym.make("FrozenLake-v1"); env.reset(seed=0)
    //   then step(2) x 6, resetting without a seed whenever terminated or truncated.
    let m = carrot_envs::gym::make("FrozenLake-v1").unwrap().unwrap();
    let mut rng = carrot_core::rng::numpy_seeded(0);
    let replay = carrot_algos::evaluation::replay_actions(&mut MdpEnv::timed(&m), &[2; 6], &mut rng).unwrap();
    assert_eq!(replay.states, [0, 4, 8, 12, 0, 0, 1, 1]);
}
