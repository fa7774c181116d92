//! Figures for the drone environment: states per preset, simulator steps
//! per second, the explicit model's size and one value-iteration sweep,
//! and tabular Q-learning against the value-iteration optimum.
//!
//! ```text
//! cargo run --release -p carrot-algos --example drone_bench -- [SPEC_OPTIONS] [STEPS] [ALPHA]
//! ```
//!
//! `SPEC_OPTIONS` are the drone options of the model to solve and learn
//! (default `preset=medium`), `STEPS` the Q-learning budget in steps
//! (default 200,000,000), `ALPHA` its learning-rate schedule (default
//! `poly:1:0.6:0.01@visit`, α = max(0.01, 1 / (1 + n)^0.6) for the n-th update of a pair).

use std::time::Instant;

use carrot_algos::learners::{Exploration, QLearning, Settings, Simulation};
use carrot_algos::planners::{jacobi_sweep, start_value, IterativeEvaluation, ValueIteration};
use carrot_core::{seeded, Env, Schedule, TabularPolicy, TimeLimit};
use carrot_envs::drone::{self, Drone};
use carrot_envs::Options;
use rand::Rng;

fn drone_of(options: &str) -> Drone {
    drone::from_options(&Options::parse("drone", options).expect("options parse")).expect("a valid drone")
}

/// Peak resident memory of this process, from /proc (Linux), in MiB.
fn peak_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn mib(bytes: usize) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = args.first().cloned().unwrap_or_else(|| "preset=medium".to_string());
    let budget: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200_000_000);
    let alpha: Schedule = args.get(2).map_or("poly:1:0.6:0.01@visit", |s| s.as_str()).parse().expect("a schedule");

    println!("## states per preset");
    for preset in ["small", "medium", "large"] {
        let d = drone_of(&format!("preset={preset}"));
        println!("{preset:>6}: {:>11} states, digits (x y z h v b w p d) {:?}", d.num_states(), d.radix());
    }

    println!("\n## simulator, uniformly random actions, under the time limit");
    for preset in ["small", "medium", "large"] {
        let mut env = TimeLimit::new(drone_of(&format!("preset={preset}")).simulator());
        let (mut er, mut ar) = (seeded(1), seeded(2));
        let n = 20_000_000u64;
        let t = Instant::now();
        env.reset(&mut er).expect("reset");
        let mut sum = 0.0;
        for _ in 0..n {
            let s = env.step(ar.random_range(0..7), &mut er).expect("step");
            sum += s.reward;
            if s.terminated || s.truncated {
                env.reset(&mut er).expect("reset");
            }
        }
        let secs = t.elapsed().as_secs_f64();
        println!(
            "{preset:>6}: {:.1} M steps/s ({n} steps in {secs:.2} s; mean reward {:.3})",
            n as f64 / secs / 1e6,
            sum / n as f64
        );
    }

    println!("\n## explicit model of {options}");
    let d = drone_of(&options);
    let t = Instant::now();
    let transitions = d.count_transitions();
    println!("{} states, {transitions} transitions (counted in {:.2} s)", d.num_states(), t.elapsed().as_secs_f64());
    let t = Instant::now();
    let m = match d.model() {
        Ok(m) => m,
        Err(e) => {
            println!("no explicit model: {e}");
            return;
        }
    };
    println!(
        "built in {:.2} s: model {:.0} MiB, peak resident {:.0} MiB",
        t.elapsed().as_secs_f64(),
        mib(m.memory_bytes()),
        peak_mib().unwrap_or(f64::NAN)
    );
    let gamma = m.discount();
    let v0 = vec![0.0; m.num_states()];
    let mut out = vec![0.0; m.num_states()];
    jacobi_sweep(&m, gamma, &v0, &mut out);
    let t = Instant::now();
    let sweeps = 5;
    let mut v = v0;
    for _ in 0..sweeps {
        jacobi_sweep(&m, gamma, &v, &mut out);
        std::mem::swap(&mut v, &mut out);
    }
    println!(
        "one value-iteration sweep (Jacobi, {} cores): {:.1} ms",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        t.elapsed().as_secs_f64() * 1e3 / sweeps as f64
    );
    let t = Instant::now();
    let vi = ValueIteration { tolerance: 1e-6, ..Default::default() };
    let sol = vi.solve(&m, &mut ()).expect("value iteration");
    let optimum = sol.start_value(&m);
    println!(
        "value iteration: {} sweeps in {:.2} s, V*(start) = {optimum:.3}",
        sol.iterations,
        t.elapsed().as_secs_f64()
    );

    println!("\n## Q-learning on the simulator, {budget} steps, alpha {alpha}");
    let settings = Settings {
        alpha,
        exploration: Exploration::EpsilonGreedy(Schedule::exponential(1.0, 0.9999, 0.02)),
        ..Settings::default()
    };
    let mut sim = Simulation::new(d.clone().simulator()).streams(seeded(3), seeded(4)).steps(budget);
    let t = Instant::now();
    let outcome = sim.learn::<QLearning>(&settings).expect("learning");
    let secs = t.elapsed().as_secs_f64();
    println!(
        "{} episodes, {} steps in {secs:.1} s ({:.1} M steps/s), Q-table {:.0} MiB, peak resident {:.0} MiB",
        outcome.episodes,
        outcome.steps,
        outcome.steps as f64 / secs / 1e6,
        mib(outcome.q.values().len() * 8),
        peak_mib().unwrap_or(f64::NAN)
    );
    let policy = TabularPolicy((0..m.num_states()).map(|s| outcome.q.greedy_first(s)).collect());
    let eval = IterativeEvaluation { tolerance: 1e-6, ..Default::default() };
    let value = eval.evaluate(&m, &policy, &mut ()).expect("policy evaluation");
    let learned = start_value(&m, &value.values);
    println!(
        "greedy policy: V(start) = {learned:.3} against V*(start) = {optimum:.3}: {:.1}% of the optimum",
        100.0 * learned / optimum
    );
}
