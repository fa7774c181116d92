//! Through the one episode loop on FrozenLake 8x8 (`FrozenLake8x8-v1`,
//! slippery, 200-step time limit), single thread: an environment step (a
//! uniformly random policy, which learns nothing, so the time is the
//! loop's and the model's), and greedy evaluation rollouts of a solved
//! policy (`evaluation::evaluate`).
//!
//! `cargo bench -p carrot-algos --bench episode`; criterion reports the
//! time per 100,000 steps (per 10,000 episodes for the rollouts).

use carrot_algos::driver::{run_episodes, Acting, Budget, Run};
use carrot_algos::evaluation::evaluate;
use carrot_algos::planners::ValueIteration;
use carrot_core::{seeded, MdpEnv, RandomPolicy};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

const STEPS: u64 = 100_000;
const EPISODES: u64 = 10_000;

fn bench(c: &mut Criterion) {
    let m = carrot_envs::gym::make("FrozenLake8x8-v1").expect("a Gymnasium id").expect("a valid model");
    let mut group = c.benchmark_group("episode/FrozenLake8x8-v1");
    group.throughput(Throughput::Elements(STEPS));
    let policy = RandomPolicy(m.num_actions());
    group.bench_function("env step (random policy)", |b| {
        b.iter(|| {
            let run = Run::new(Budget::Steps(STEPS));
            let (mut a, mut e) = (seeded(1), seeded(2));
            run_episodes(&mut MdpEnv::timed(&m), &mut Acting(&policy), &run, &mut a, &mut e, &mut ())
                .map_or(0, |s| s.steps)
        })
    });
    let solved = ValueIteration { discount: Some(0.99), ..Default::default() }.solve(&m, &mut ()).expect("solvable");
    group.throughput(Throughput::Elements(EPISODES));
    group.bench_function("evaluation rollouts (optimal policy)", |b| {
        b.iter(|| {
            let run = Run::new(Budget::Episodes(EPISODES));
            let (mut a, mut e) = (seeded(1), seeded(2));
            evaluate(&mut MdpEnv::timed(&m), &solved.policy, &run, &mut a, &mut e, |_, r| r > 0.0)
                .map_or(0.0, |r| r.mean_return)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
