//! Value iteration to its guarantee ε/2 by the span rule (`SpanValueIteration`)
//! on the benchmarks' random model, from the library: build, solve, extract Q*
//! and the policy. Prints one JSON line with the sweeps and the seconds.
//!
//! `cargo run --release -p carrot-algos --example span_solve -- STATES [SEED]`
//! (the model is `carrot generate random --states STATES --actions 4
//! --successors 6 --seed SEED`, seed 1 by default; bench/run.sh runs it).

use std::time::Instant;

use carrot_algos::planners::{SpanValueIteration, ValueIteration};

fn main() {
    let mut args = std::env::args().skip(1);
    let states: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let built = Instant::now();
    let m = carrot_envs::generate::random(states, 4, 6, seed).expect("a valid size");
    let build_s = built.elapsed().as_secs_f64();
    let started = Instant::now();
    let sol = SpanValueIteration(ValueIteration::default()).solve(&m, &mut ()).expect("the span rule applies");
    let solve_s = started.elapsed().as_secs_f64();
    println!(
        "{{\"states\": {states}, \"sweeps\": {}, \"stop\": \"{:?}\", \"build_seconds\": {build_s:.3}, \"solve_seconds\": {solve_s:.3}}}",
        sol.iterations, sol.stop
    );
}
