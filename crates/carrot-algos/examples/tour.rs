//! carrot from Rust, without the CLI: build a model, solve it, learn it
//! with two algorithms, and grade what they learned against the optimum.
//!
//! `cargo run -p carrot-algos --example tour`

use carrot_algos::evaluation::grade::Optimum;
use carrot_algos::learners::{Budget, Exploration, QLearning, Run, Sarsa, Settings, Simulation};
use carrot_algos::planners::{value_iteration, ValueIteration};
use carrot_core::{seeded, MdpBuilder, MdpEnv, OutcomeSpec, Schedule};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A corridor of 5 cells: left/right, -1 per move, +10 for reaching the right end (terminal).
    let n = 5;
    let mut b = MdpBuilder::new(n, 2);
    for s in 0..n - 1 {
        let left = s.saturating_sub(1);
        b.outcome(s, 0, OutcomeSpec::new(left, 1.0, -1.0));
        let right = s + 1;
        let reward = if right == n - 1 { 10.0 } else { -1.0 };
        b.outcome(s, 1, OutcomeSpec::new(right, 1.0, reward));
    }
    b.terminal(n - 1).discount(0.9).action_names(vec!["left".into(), "right".into()]);
    let m = b.build()?;

    // Plan: V*, Q* and the optimal policy.
    let solved = value_iteration(&m, &ValueIteration::default())?;
    println!("V* = {:?}", solved.values.iter().map(|v| (v * 1000.0).round() / 1000.0).collect::<Vec<_>>());

    // Learn with Q-learning and SARSA, same settings, same seeds.
    let settings = Settings {
        alpha: Schedule::constant(0.5),
        exploration: Exploration::EpsilonGreedy(Schedule::exponential(1.0, 0.95, 0.05)),
        ..Settings::default()
    };
    let run = Run::new(Budget::Episodes(200));
    let optimum = Optimum::compute(&m, m.max_steps())?;
    for (name, q) in [
        (
            "q-learning",
            Simulation::new(MdpEnv::new(&m))
                .streams(seeded(1), seeded(2))
                .run(run.clone())
                .learn::<QLearning>(&settings)?
                .q,
        ),
        (
            "sarsa",
            Simulation::new(MdpEnv::new(&m))
                .streams(seeded(1), seeded(2))
                .run(run.clone())
                .learn::<Sarsa>(&settings)?
                .q,
        ),
    ] {
        let grade = optimum.grade_q_table(&m, &q)?;
        println!(
            "{name:>10}: ratio {:.4}, optimal actions {:.0}%",
            grade.ratio.unwrap_or(f64::NAN),
            100.0 * grade.optimal_action_share
        );
        assert!(grade.ratio.is_some_and(|r| r > 0.999), "{name} did not learn the corridor");
    }
    Ok(())
}
