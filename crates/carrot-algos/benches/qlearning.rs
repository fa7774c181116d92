//! Q-learning steps per second on the refresher's grids, single thread.
//!
//! `cargo bench -p carrot-algos --bench qlearning`; criterion reports the
//! time per 100,000 steps, so steps/s = 1e5 / time.

use carrot_algos::learners::{Budget, QLearning};
use carrot_core::{seeded, MdpEnv, Schedule};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};

const STEPS: u64 = 100_000;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("qlearning");
    group.throughput(Throughput::Elements(STEPS));
    for (name, mdp) in
        [("delivery-grid", carrot_envs::delivery::delivery_grid()), ("grid4x4", carrot_envs::grid4x4::grid4x4())]
    {
        let learner = QLearning {
            budget: Budget::Steps(STEPS),
            epsilon: Schedule { start: 1.0, min: 0.05, decay: 0.99 },
            ..QLearning::default()
        };
        group.bench_function(name, |b| {
            b.iter_batched(
                || (seeded(1), seeded(2)),
                |(mut a, mut e)| {
                    let mut env = MdpEnv::new(&mdp);
                    learner.learn(&mut env, None, &mut a, &mut e, &mut ()).map(|o| o.steps)
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
