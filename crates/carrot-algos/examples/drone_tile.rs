//! Tile coding on the continuous drone against tabular Q-learning on the
//! discretized one, on the same city (docs/drone.md, "Beyond tabular").
//!
//! ```text
//! cargo run --release -p carrot-algos --example drone_tile -- [OPTIONS] [EPISODES] [EVAL] [seeds=K]
//! ```
//!
//! For each learner: delivery rate and mean return of the greedy policy
//! over EVAL evaluation episodes (default 1000) after EPISODES training
//! episodes (default 3000), and the wall time of the training; then the
//! value-iteration optimum of the discrete drone. With `seeds=K`, the
//! tile-coded learners' delivery rates over training seeds 0..K.

use std::time::Instant;

use carrot_algos::driver::{run_episodes, Acting, Agent, Budget, Run};
use carrot_algos::learners::{Exploration, QLearning, Settings, Simulation, TileCoded};
use carrot_algos::planners::{value_iteration, ValueIteration};
use carrot_core::{seeded, Env, Event, Experience, MdpEnv, Observer, Schedule, TimeLimit};
use carrot_envs::drone::continuous;

/// Counts deliveries and sums returns.
#[derive(Default)]
struct Tally {
    delivered: u64,
    episodes: u64,
    returns: f64,
}

impl Observer for Tally {
    fn observe(&mut self, e: &Event) {
        if let Event::Episode(s) = e {
            self.episodes += 1;
            self.returns += s.return_;
        }
    }
    fn step(&mut self, e: &Experience<'_>) {
        self.delivered += (e.text == "delivered") as u64;
    }
}

fn evaluate<E: Env, A: Agent>(env: &mut TimeLimit<E>, agent: &mut A, episodes: u64) -> (f64, f64) {
    let mut t = Tally::default();
    run_episodes(env, agent, &Run::new(Budget::Episodes(episodes)), &mut seeded(1000), &mut seeded(1001), &mut t)
        .unwrap();
    (t.delivered as f64 / t.episodes as f64, t.returns / t.episodes as f64)
}

fn settings() -> Settings {
    Settings {
        alpha: Schedule::constant(0.1),
        exploration: Exploration::EpsilonGreedy(Schedule::exponential(1.0, 0.998, 0.05)),
        initial_q: 0.0,
        ..Settings::default()
    }
}

/// Train `TileCoded<S>` from `seed` (agent) and `seed + 1` (environment): its greedy delivery rate and mean
/// return, the training's wall time and the number of weights.
fn train_tile<const S: bool>(options: &str, episodes: u64, eval: u64, seed: u64) -> (f64, f64, f64, usize) {
    let mut env = TimeLimit::new(continuous::simulator(options).unwrap());
    let s = settings();
    let t0 = Instant::now();
    let mut learner =
        <TileCoded<S> as carrot_algos::learners::Learner>::build(&s, env.spec(), Default::default(), None).unwrap();
    let run = Run::new(Budget::Episodes(episodes));
    run_episodes(&mut env, &mut learner, &run, &mut seeded(seed), &mut seeded(seed + 1), &mut ()).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let (rate, ret) = evaluate(&mut env, &mut learner.greedy(), eval);
    (rate, ret, wall, learner.weights().len())
}

fn tile<const S: bool>(name: &str, options: &str, episodes: u64, eval: u64) {
    let (rate, ret, wall, weights) = train_tile::<S>(options, episodes, eval, 0);
    println!(
        "{name:<38} delivered {:>5.1}%  mean return {ret:>7.2}  train {wall:>6.2} s  weights {}",
        100.0 * rate,
        weights
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = args.iter().find(|a| a.contains('=')).cloned().unwrap_or_else(|| "preset=small".into());
    let nums: Vec<u64> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let options = if options.starts_with("seeds=") { "preset=small".to_string() } else { options };
    let episodes = nums.first().copied().unwrap_or(3000);
    let eval = nums.get(1).copied().unwrap_or(1000);
    println!(
        "city {options}: {episodes} training episodes, {eval} greedy evaluation episodes (seeds 0, 1; eval 1000, 1001)"
    );
    tile::<false>("tile-q, continuous", &options, episodes, eval);
    tile::<true>("tile-sarsa, continuous", &options, episodes, eval);

    // Tabular Q-learning on the discretized index of the same continuous simulator.
    let s = settings();
    let mut sim =
        Simulation::new(continuous::simulator(&options).unwrap()).streams(seeded(0), seeded(1)).episodes(episodes);
    let t0 = Instant::now();
    let out = sim.learn::<QLearning>(&s).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let (rate, ret) = evaluate(sim.env_mut(), &mut Acting(&out.q), eval);
    println!(
        "{:<38} delivered {:>5.1}%  mean return {ret:>7.2}  train {wall:>6.2} s  cells {}",
        "q-learning, continuous, discretized",
        100.0 * rate,
        out.q.values().len()
    );

    // Tabular Q-learning on the discrete drone (its explicit model).
    let m = carrot_envs::make(&format!("drone:{options}")).unwrap();
    let t0 = Instant::now();
    let out = Simulation::new(MdpEnv::new(&m))
        .streams(seeded(0), seeded(1))
        .episodes(episodes)
        .learn::<QLearning>(&s)
        .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let (rate, ret) = evaluate(&mut MdpEnv::timed(&m), &mut Acting(&out.q), eval);
    println!(
        "{:<38} delivered {:>5.1}%  mean return {ret:>7.2}  train {wall:>6.2} s  cells {}",
        "q-learning, discrete drone",
        100.0 * rate,
        out.q.values().len()
    );

    // The optimum of the discrete drone, for scale.
    let solved = value_iteration(&m, &ValueIteration::default()).unwrap();
    let (rate, ret) = evaluate(&mut MdpEnv::timed(&m), &mut Acting(&solved.policy), eval);
    println!("{:<38} delivered {:>5.1}%  mean return {ret:>7.2}", "value iteration, discrete drone", 100.0 * rate);

    if let Some(k) = args.iter().find_map(|a| a.strip_prefix("seeds=").and_then(|k| k.parse::<u64>().ok())) {
        for (name, rates) in [
            ("tile-q", (0..k).map(|s| train_tile::<false>(&options, episodes, eval, 2 * s).0).collect::<Vec<_>>()),
            ("tile-sarsa", (0..k).map(|s| train_tile::<true>(&options, episodes, eval, 2 * s).0).collect()),
        ] {
            let min = rates.iter().copied().fold(1.0, f64::min);
            let mean = rates.iter().sum::<f64>() / k as f64;
            println!(
                "{name:<11} over {k} training seeds: delivered min {:.1}%, mean {:.1}%",
                100.0 * min,
                100.0 * mean
            );
        }
    }
}
