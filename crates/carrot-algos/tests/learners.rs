//! The learners of `learners::registry`: convergence to within 1% of the
//! optimum on delivery-grid and FrozenLake-v1, SARSA against Q-learning on
//! CliffWalking (Sutton & Barto Example 6.6), Double Q-learning against
//! the maximisation bias (Example 6.7), and determinism.
//!
//! Settings that converge on FrozenLake-v1 (γ 1, 100 steps, slippery):
//! learning uses γ = 0.99 or 0.999 (at γ = 1 every action from the start
//! state is worth the same without the time limit, so the greedy choice
//! there is arbitrary), and a learning rate counted per visit,
//! `α = 1 / n^0.6` (a Robbins–Monro rate: constant rates leave too much
//! noise to separate actions 0.014 apart). The on-policy learners learn the
//! values of the policy they follow, so they need it nearly greedy at the
//! end: they start optimistic (Q0 = 1, the largest return) with ε = 0.001.

use carrot_algos::evaluation::grade::Optimum;
use carrot_algos::learners::{
    run_learner, with_learner, Budget, Exploration, LearnOutcome, Learner, Run, Settings, Traces, Visits, WithLearner,
    LEARNERS,
};
use carrot_core::{
    seeded, EnvSpec, Event, Experience, Mdp, MdpBuilder, MdpEnv, Observe, Observer, OutcomeSpec, QTable, Schedule,
};

/// Run a learner, built by name, for `episodes` from `seed`, telling `observer` everything.
struct Learn<'a, O: ?Sized> {
    m: &'a Mdp,
    episodes: u64,
    seed: u64,
    observer: &'a mut O,
}

impl<O: Observer + ?Sized> WithLearner for Learn<'_, O> {
    type Output = LearnOutcome;
    fn run<L: Learner>(self, learner: L) -> LearnOutcome {
        let run = Run::new(Budget::Episodes(self.episodes));
        let (mut a, mut e) = (seeded(self.seed), seeded(self.seed + 1000));
        run_learner(learner, &mut MdpEnv::timed(self.m), &run, &mut a, &mut e, self.observer).unwrap()
    }
}

fn learn_observed<O: Observer + ?Sized>(
    name: &str,
    s: &Settings,
    m: &Mdp,
    episodes: u64,
    seed: u64,
    observer: &mut O,
) -> LearnOutcome {
    with_learner(name, s, &EnvSpec::of(m), Observe::State, None, Learn { m, episodes, seed, observer }).unwrap()
}

fn learn(name: &str, s: &Settings, m: &Mdp, episodes: u64, seed: u64) -> LearnOutcome {
    learn_observed(name, s, m, episodes, seed, &mut ())
}

fn frozen_lake() -> Mdp {
    carrot_envs::gym::make("FrozenLake-v1").unwrap().unwrap()
}

fn epsilon(s: Schedule) -> Exploration {
    Exploration::EpsilonGreedy(s)
}

/// The settings the FrozenLake runs share: α = 1/n^0.6, ε = max(0.05, 0.9995^episode).
fn frozen(gamma: f64) -> Settings {
    Settings {
        alpha: "visits:1:0.6".parse().unwrap(),
        gamma: Some(gamma),
        exploration: epsilon(Schedule::exponential(1.0, 0.9995, 0.05)),
        ..Settings::default()
    }
}

/// Optimistic and nearly greedy: Q0 = 1, ε = 0.001.
fn optimistic(gamma: f64) -> Settings {
    Settings { initial_q: 1.0, exploration: epsilon(Schedule::constant(0.001)), ..frozen(gamma) }
}

/// `name` with `settings` for `episodes` reaches ratio >= 0.99 from each seed
/// on FrozenLake-v1, and with α 0.5 in 300 episodes on delivery-grid.
fn converges(name: &str, settings: Settings, episodes: u64, seeds: std::ops::Range<u64>) {
    let d = carrot_envs::delivery::delivery_grid();
    let quick = Settings { alpha: Schedule::constant(0.5), ..settings.clone() };
    let quick = Settings { gamma: None, initial_q: 0.0, exploration: Settings::default().exploration, ..quick };
    let opt = Optimum::compute(&d, d.max_steps()).unwrap();
    for seed in 0..3 {
        let out = learn(name, &quick, &d, 300, seed);
        let ratio = opt.grade_q_table(&d, &out.q).unwrap().ratio.unwrap();
        assert!(ratio >= 0.99, "{name} on delivery-grid, seed {seed}: ratio {ratio}");
    }
    let m = frozen_lake();
    let opt = Optimum::compute(&m, m.max_steps()).unwrap();
    for seed in seeds {
        let out = learn(name, &settings, &m, episodes, seed);
        let ratio = opt.grade_q_table(&m, &out.q).unwrap().ratio.unwrap();
        eprintln!("{name} on FrozenLake-v1, {episodes} episodes, seed {seed}: ratio {ratio:.4}");
        assert!(ratio >= 0.99, "{name} on FrozenLake-v1, seed {seed}: ratio {ratio}");
    }
}

#[test]
fn q_learning_converges_on_delivery_grid_and_frozen_lake() {
    converges("q-learning", frozen(0.99), 20_000, 0..3);
}

#[test]
fn sarsa_converges_on_delivery_grid_and_frozen_lake() {
    converges("sarsa", optimistic(0.99), 20_000, 0..3);
}

#[test]
fn expected_sarsa_converges_on_delivery_grid_and_frozen_lake() {
    converges("expected-sarsa", optimistic(0.99), 20_000, 0..3);
}

#[test]
fn double_q_converges_on_delivery_grid_and_frozen_lake() {
    let s = Settings {
        alpha: "visits:1:0.5".parse().unwrap(),
        exploration: epsilon(Schedule::exponential(1.0, 0.9995, 0.1)),
        ..frozen(0.99)
    };
    converges("double-q", s, 30_000, 0..3);
}

#[test]
fn nstep_sarsa_converges_on_delivery_grid_and_frozen_lake() {
    converges("nstep-sarsa", Settings { n: 4, ..frozen(0.999) }, 30_000, 0..3);
}

#[test]
fn tree_backup_converges_on_delivery_grid_and_frozen_lake() {
    converges("tree-backup", Settings { n: 4, ..frozen(0.99) }, 20_000, 0..3);
}

#[test]
fn sarsa_lambda_converges_on_delivery_grid_and_frozen_lake() {
    converges("sarsa-lambda", Settings { lambda: 0.5, traces: Traces::Replacing, ..optimistic(0.99) }, 20_000, 0..3);
}

#[test]
fn q_lambda_converges_on_delivery_grid_and_frozen_lake() {
    converges("q-lambda", Settings { lambda: 0.9, traces: Traces::Replacing, ..frozen(0.99) }, 20_000, 0..3);
}

#[test]
fn accumulating_traces_converge_on_delivery_grid_and_frozen_lake() {
    converges("q-lambda", Settings { lambda: 0.9, traces: Traces::Accumulating, ..frozen(0.99) }, 20_000, 0..2);
}

#[test]
fn first_visit_monte_carlo_converges_on_delivery_grid_and_frozen_lake() {
    let s = Settings {
        visits: Visits::First,
        alpha: "visits:1:0.5".parse().unwrap(),
        exploration: epsilon(Schedule::exponential(1.0, 0.9997, 0.05)),
        ..frozen(0.999)
    };
    converges("mc", s, 60_000, 0..2);
}

#[test]
fn every_visit_monte_carlo_converges_on_delivery_grid() {
    let d = carrot_envs::delivery::delivery_grid();
    let s = Settings { visits: Visits::Every, alpha: Schedule::constant(0.5), ..Settings::default() };
    for seed in 0..3 {
        let q = learn("mc", &s, &d, 300, seed).q;
        let ratio = Optimum::compute(&d, None).unwrap().grade_q_table(&d, &q).unwrap().ratio.unwrap();
        assert!(ratio >= 0.99, "seed {seed}: ratio {ratio}");
    }
}

#[test]
fn dyna_q_converges_on_delivery_grid_and_frozen_lake() {
    let s = Settings {
        planning_steps: 2,
        alpha: "visits:1:0.5".parse().unwrap(),
        exploration: epsilon(Schedule::exponential(1.0, 0.9995, 0.1)),
        ..frozen(0.99)
    };
    converges("dyna-q", s, 30_000, 0..3);
}

// ---------------------------------------------------------------- CliffWalking

const COLS: usize = 12;

/// The greedy path from the start (bottom left) to the goal, at most 100 moves.
fn greedy_path(m: &Mdp, q: &QTable) -> Vec<usize> {
    let mut s = 36;
    let mut path = vec![s];
    while s != 47 && path.len() <= 100 {
        let k = m.range(s, q.greedy_first(s)).start;
        s = m.next_state(k);
        path.push(s);
    }
    path
}

/// ε = 0.1 fixed, γ = 1, as in the book, and the rate `alpha`.
fn cliff_settings(alpha: f64) -> Settings {
    Settings {
        alpha: Schedule::constant(alpha),
        gamma: Some(1.0),
        exploration: epsilon(Schedule::constant(0.1)),
        ..Settings::default()
    }
}

fn cliff_walking() -> Mdp {
    carrot_envs::gym::make("CliffWalking-v1").unwrap().unwrap()
}

/// The book's paths are those the tables settle on; α = 0.1 lets them
/// settle in 500 episodes (with the book's α = 0.5 the last updates leave
/// SARSA's start state pointing into the wall in some seeds).
#[test]
fn sarsa_greedy_path_walks_away_from_the_cliff_and_q_learning_along_its_edge() {
    let m = cliff_walking();
    let s = cliff_settings(0.1);
    for seed in 0..10 {
        // Q-learning's greedy path is the optimal one: up, 11 moves along row 2 (next to the cliff), down.
        let qp = greedy_path(&m, &learn("q-learning", &s, &m, 500, seed).q);
        assert_eq!(qp.len(), 14, "Q-learning's greedy path from seed {seed}: {qp:?}");
        assert!(qp[1..13].iter().all(|&s| s / COLS == 2), "Q-learning's path from seed {seed} leaves the edge: {qp:?}");
        // SARSA's reaches the goal without walking next to the cliff between start and goal columns.
        let sp = greedy_path(&m, &learn("sarsa", &s, &m, 500, seed).q);
        assert_eq!(*sp.last().unwrap(), 47, "SARSA's greedy path from seed {seed} does not reach the goal: {sp:?}");
        let along_edge = sp.iter().filter(|&&s| s / COLS == 2 && (1..COLS - 1).contains(&(s % COLS))).count();
        assert_eq!(along_edge, 0, "SARSA's path from seed {seed} walks along the cliff: {sp:?}");
        assert!(sp.len() > qp.len(), "SARSA's safe path is longer than the optimal one");
    }
}

/// Figure 6.4's online returns, with the book's α = 0.5: Q-learning, walking
/// the edge while exploring, falls off the cliff and earns less.
#[test]
fn q_learning_earns_less_online_than_sarsa_on_cliff_walking() {
    let m = cliff_walking();
    let s = cliff_settings(0.5);
    let later = |o: &LearnOutcome| {
        let bins = &o.returns.bins()[100..];
        bins.iter().map(|b| b.sum).sum::<f64>() / bins.iter().map(|b| b.episodes).sum::<u64>() as f64
    };
    let seeds = 10;
    let (mut online_sarsa, mut online_q) = (0.0, 0.0);
    for seed in 0..seeds {
        online_sarsa += later(&learn("sarsa", &s, &m, 500, seed)) / seeds as f64;
        online_q += later(&learn("q-learning", &s, &m, 500, seed)) / seeds as f64;
    }
    eprintln!(
        "online return per episode, episodes 101-500, {seeds} seeds: SARSA {online_sarsa:.1}, Q-learning {online_q:.1}"
    );
    // The book's figure: about -25 for SARSA, about -50 for Q-learning.
    assert!(online_q < online_sarsa - 10.0, "online return: Q-learning {online_q}, SARSA {online_sarsa}");
    assert!((-40.0..-15.0).contains(&online_sarsa), "SARSA's online return {online_sarsa}");
    assert!((-80.0..-35.0).contains(&online_q), "Q-learning's online return {online_q}");
}

// ------------------------------------------------------------ maximisation bias

/// Example 6.7: A (state 0) and B (state 1), terminal state 2. Ten actions
/// everywhere: in A, actions 0-4 are `right` (to the end, reward 0) and 5-9
/// `left` (to B, reward 0), so a random action goes left half the time as in
/// the book; every action in B ends the episode with a reward drawn from a
/// discretised N(-0.1, 1): `-0.1 + (k - 4) / sqrt(2)` with `k ~ Binomial(8, 1/2)`.
fn maximisation_bias() -> Mdp {
    let mut b = MdpBuilder::new(3, 10);
    for a in 0..10 {
        b.outcome(0, a, OutcomeSpec::new(if a < 5 { 2 } else { 1 }, 1.0, 0.0));
        let mut c = 1.0;
        for k in 0..=8u32 {
            b.outcome(1, a, OutcomeSpec::new(2, c / 256.0, -0.1 + (k as f64 - 4.0) / 2f64.sqrt()));
            c = c * (8 - k) as f64 / (k + 1) as f64;
        }
    }
    b.terminal(2).start(vec![(0, 1.0)]).discount(1.0);
    b.build().unwrap()
}

/// Counts, per episode, the runs that went left from A.
struct Left(Vec<u32>);

impl Observer for Left {
    fn step(&mut self, e: &Experience<'_>) {
        if e.t == 0 && e.action >= 5 {
            self.0[e.episode as usize] += 1;
        }
    }
    fn observe(&mut self, _event: &Event) {}
}

#[test]
fn double_q_learning_goes_left_far_less_often_than_q_learning() {
    let m = maximisation_bias();
    let s = Settings {
        alpha: Schedule::constant(0.1),
        gamma: Some(1.0),
        exploration: epsilon(Schedule::constant(0.1)),
        ..Settings::default()
    };
    let (runs, episodes) = (1000u64, 300u64);
    let share = |name: &str| {
        let mut left = Left(vec![0; episodes as usize]);
        for seed in 0..runs {
            learn_observed(name, &s, &m, episodes, seed, &mut left);
        }
        left.0.iter().map(|&c| c as f64 / runs as f64).collect::<Vec<_>>()
    };
    let (q, dq) = (share("q-learning"), share("double-q"));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let peak = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let (q_early, dq_early) = (mean(&q[..50]), mean(&dq[..50]));
    let (q_late, dq_late) = (mean(&q[250..]), mean(&dq[250..]));
    eprintln!(
        "left from A: Q-learning peak {:.3}, episodes 1-50 {q_early:.3}, 251-300 {q_late:.3}; \
         Double Q peak {:.3}, 1-50 {dq_early:.3}, 251-300 {dq_late:.3}",
        peak(&q),
        peak(&dq),
    );
    // The book: Q-learning goes left far more than the optimal 5% early on.
    assert!(peak(&q) > 0.4 && q_early > 0.2, "Q-learning: peak {}, early {q_early}", peak(&q));
    // Double Q-learning: far less often, and near 5-10% once it has learned.
    assert!(dq_early < 0.6 * q_early, "early: Double Q {dq_early}, Q-learning {q_early}");
    assert!(peak(&dq) < 0.7 * peak(&q), "peaks: Double Q {}, Q-learning {}", peak(&dq), peak(&q));
    assert!((0.03..0.12).contains(&dq_late), "Double Q late {dq_late}");
    assert!(q_late > dq_late, "late: Q-learning {q_late}, Double Q {dq_late}");
}

#[test]
fn tile_coding_without_features_is_tabular_q_learning_and_sarsa_bit_for_bit() {
    // One tiling of the observation index: each tile a state, the weights the Q-table.
    let bits = |q: &QTable| q.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let m = frozen_lake();
    for (tile, tabular, s) in [("tile-q", "q-learning", frozen(0.99)), ("tile-sarsa", "sarsa", optimistic(0.99))] {
        let (a, b) = (learn(tile, &s, &m, 2000, 7), learn(tabular, &s, &m, 2000, 7));
        assert_eq!(bits(&a.q), bits(&b.q), "{tile} against {tabular}");
        assert_eq!(a.returns, b.returns, "{tile} against {tabular}");
    }
}

// ----------------------------------------------------------------- determinism

#[test]
fn every_learner_gives_bit_identical_tables_for_a_seed_and_different_ones_for_another() {
    let m = frozen_lake();
    let s = Settings { planning_steps: 3, ..Settings::default() };
    let bits = |q: &QTable| q.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    for info in LEARNERS {
        let a = learn(info.name, &s, &m, 300, 3);
        let b = learn(info.name, &s, &m, 300, 3);
        let c = learn(info.name, &s, &m, 300, 4);
        assert_eq!(bits(&a.q), bits(&b.q), "{}", info.name);
        assert_eq!(a.returns, b.returns, "{}", info.name);
        assert_ne!(bits(&a.q), bits(&c.q), "{}", info.name);
    }
}

// ------------------------------------------------------- terminated, truncated

/// One state that pays 1 per step forever, γ 0.5, under a time limit of `limit`.
fn endless(limit: u32) -> Mdp {
    let mut b = MdpBuilder::new(1, 1);
    b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 1.0)).discount(0.5).max_steps(Some(limit));
    b.build().unwrap()
}

/// One step paying 1 into a terminal state, γ 0.5.
fn one_step() -> Mdp {
    let mut b = MdpBuilder::new(2, 1);
    b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 1.0)).terminal(1).discount(0.5);
    b.build().unwrap()
}

#[test]
fn every_learner_bootstraps_at_a_truncation_and_not_at_a_termination() {
    let s = Settings {
        alpha: Schedule::constant(0.5),
        exploration: epsilon(Schedule::constant(0.0)),
        ..Settings::default()
    };
    for info in LEARNERS {
        // Cut every 1 or 3 steps by the time limit: Q -> 1 / (1 - 0.5) = 2, the value without the limit.
        for limit in [1, 3] {
            let q = learn(info.name, &s, &endless(limit), 300, 0).q.get(0, 0);
            assert!((q - 2.0).abs() < 1e-6, "{} under a time limit of {limit}: Q = {q}", info.name);
        }
        // Cut by a step budget in the middle of an episode (a limit of 1000, a budget of 5 steps),
        // starting from the true value 2: bootstrapping at the cut leaves it exactly there.
        let m = endless(1000);
        let from_two = Settings { initial_q: 2.0, ..s.clone() };
        let run = Run::new(Budget::Steps(5));
        let out =
            with_learner(info.name, &from_two, &EnvSpec::of(&m), Observe::State, None, Under { m: &m, run }).unwrap();
        assert_eq!((out.steps, out.terminated), (5, 0));
        let q = out.q.get(0, 0);
        assert!((q - 2.0).abs() < 1e-12, "{} cut by the step budget: Q = {q}", info.name);
        // Terminating: Q -> 1.
        let q = learn(info.name, &s, &one_step(), 300, 0).q.get(0, 0);
        assert!((q - 1.0).abs() < 1e-6, "{} terminating: Q = {q}", info.name);
    }
}

/// Run a learner under `run`.
struct Under<'a> {
    m: &'a Mdp,
    run: Run,
}

impl WithLearner for Under<'_> {
    type Output = LearnOutcome;
    fn run<L: Learner>(self, learner: L) -> LearnOutcome {
        run_learner(learner, &mut MdpEnv::timed(self.m), &self.run, &mut seeded(0), &mut seeded(1), &mut ()).unwrap()
    }
}

/// A run in two stretches of one [`carrot_algos::learners::Session`].
struct InStretches<'a> {
    m: &'a Mdp,
    first: u64,
    total: u64,
}

impl WithLearner for InStretches<'_> {
    type Output = LearnOutcome;
    fn run<L: Learner>(self, learner: L) -> LearnOutcome {
        let (mut a, mut e) = (seeded(3), seeded(1003));
        let mut env = MdpEnv::timed(self.m);
        let mut session = carrot_algos::learners::Session::new(learner);
        session.run(&mut env, &Run::new(Budget::Episodes(self.first)), &mut a, &mut e, &mut ()).unwrap();
        assert_eq!(session.done().episodes, self.first);
        session.run(&mut env, &Run::new(Budget::Episodes(self.total)), &mut a, &mut e, &mut ()).unwrap();
        session.finish()
    }
}

#[test]
fn every_learner_run_in_two_stretches_learns_the_same_bits_as_in_one() {
    let m = carrot_envs::gym::frozen_lake(&Default::default()).unwrap();
    for info in LEARNERS {
        let settings = Settings::default();
        let spec = EnvSpec::of(&m);
        let whole = with_learner(
            info.name,
            &settings,
            &spec,
            Observe::State,
            None,
            Learn { m: &m, episodes: 300, seed: 3, observer: &mut () },
        )
        .unwrap();
        let split = with_learner(
            info.name,
            &settings,
            &spec,
            Observe::State,
            None,
            InStretches { m: &m, first: 120, total: 300 },
        )
        .unwrap();
        assert_eq!((split.episodes, split.steps), (whole.episodes, whole.steps), "{}", info.name);
        assert_eq!(split.returns, whole.returns, "{}", info.name);
        let bits = |q: &QTable| {
            (0..q.rows()).flat_map(|s| q.row(s).iter().map(|v| v.to_bits()).collect::<Vec<_>>()).collect::<Vec<_>>()
        };
        assert_eq!(bits(&split.q), bits(&whole.q), "{}", info.name);
    }
}
