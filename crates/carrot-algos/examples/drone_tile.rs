//! Tile coding on the continuous drone against tabular Q-learning on the
//! discretized one, on the same city (docs/drone.md, "Beyond tabular").
//!
//! ```text
//! cargo run --release -p carrot-algos --example drone_tile -- [OPTIONS] [EPISODES] [EVAL]
//! ```
//!
//! For each learner: delivery rate and mean return of the greedy policy
//! over EVAL evaluation episodes (default 1000) after EPISODES training
//! episodes (default 3000), and the wall time of the training.

use std::time::Instant;

use carrot_algos::driver::{run_episodes, Acting, Agent, Budget, Run};
use carrot_algos::learners::{learn, Exploration, QLearning, Settings, TileCoded};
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

fn tile<const S: bool>(name: &str, options: &str, episodes: u64, eval: u64) {
    let mut env = TimeLimit::new(continuous::simulator(options).unwrap());
    let s = settings();
    let t0 = Instant::now();
    let mut learner =
        <TileCoded<S> as carrot_algos::learners::Learner>::build(&s, env.spec(), Default::default(), None).unwrap();
    run_episodes(
        &mut env,
        &mut learner,
        &Run::new(Budget::Episodes(episodes)),
        &mut seeded(0),
        &mut seeded(1),
        &mut (),
    )
    .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let (rate, ret) = evaluate(&mut env, &mut learner.greedy(), eval);
    println!(
        "{name:<38} delivered {:>5.1}%  mean return {ret:>7.2}  train {wall:>6.2} s  weights {}",
        100.0 * rate,
        learner.weights().len()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = args.iter().find(|a| a.contains('=')).cloned().unwrap_or_else(|| "preset=small".into());
    let nums: Vec<u64> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let episodes = nums.first().copied().unwrap_or(3000);
    let eval = nums.get(1).copied().unwrap_or(1000);
    println!(
        "city {options}: {episodes} training episodes, {eval} greedy evaluation episodes (seeds 0, 1; eval 1000, 1001)"
    );
    tile::<false>("tile-q, continuous", &options, episodes, eval);
    tile::<true>("tile-sarsa, continuous", &options, episodes, eval);

    // Tabular Q-learning on the discretized index of the same continuous simulator.
    let s = settings();
    let mut env = TimeLimit::new(continuous::simulator(&options).unwrap());
    let t0 = Instant::now();
    let out = learn::<QLearning, _, _, _, _>(
        &s,
        &mut env,
        &Run::new(Budget::Episodes(episodes)),
        None,
        &mut seeded(0),
        &mut seeded(1),
        &mut (),
    )
    .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let (rate, ret) = evaluate(&mut env, &mut Acting(&out.q), eval);
    println!(
        "{:<38} delivered {:>5.1}%  mean return {ret:>7.2}  train {wall:>6.2} s  cells {}",
        "q-learning, continuous, discretized",
        100.0 * rate,
        out.q.values().len()
    );

    // Tabular Q-learning on the discrete drone (its explicit model).
    let m = carrot_envs::make(&format!("drone:{options}")).unwrap().unwrap();
    let t0 = Instant::now();
    let out = learn::<QLearning, _, _, _, _>(
        &s,
        &mut MdpEnv::timed(&m),
        &Run::new(Budget::Episodes(episodes)),
        None,
        &mut seeded(0),
        &mut seeded(1),
        &mut (),
    )
    .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let (rate, ret) = evaluate(&mut MdpEnv::timed(&m), &mut Acting(&out.q), eval);
    println!(
        "{:<38} delivered {:>5.1}%  mean return {ret:>7.2}  train {wall:>6.2} s  cells {}",
        "q-learning, discrete drone",
        100.0 * rate,
        out.q.values().len()
    );
}
