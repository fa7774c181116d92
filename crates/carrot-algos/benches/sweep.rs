//! One Jacobi value-iteration sweep on random sparse MDPs of 10k, 100k and
//! 1M states (4 actions, 6 successors per pair), built by the seeded
//! generator so that other toolkits can be benchmarked on identical models.

use carrot_algos::planners::jacobi_sweep;
use carrot_envs::generate::random;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn sweep(c: &mut Criterion) {
    let mut group = c.benchmark_group("vi_sweep");
    for states in [10_000usize, 100_000, 1_000_000] {
        let mdp = random(states, 4, 6, 42).expect("valid sizes");
        if states == 1_000_000 {
            group.sample_size(10);
            eprintln!(
                "1M-state model: {} transitions, {} bytes, {:.2} bytes per transition",
                mdp.num_transitions(),
                mdp.memory_bytes(),
                mdp.memory_bytes() as f64 / mdp.num_transitions() as f64
            );
        }
        group.throughput(Throughput::Elements(mdp.num_transitions() as u64));
        let gamma = mdp.discount();
        let mut v = vec![0.0; states];
        let mut out = vec![0.0; states];
        // start from a non-trivial V
        for _ in 0..3 {
            jacobi_sweep(&mdp, gamma, &v, &mut out);
            std::mem::swap(&mut v, &mut out);
        }
        group.bench_with_input(BenchmarkId::from_parameter(states), &states, |b, _| {
            b.iter(|| jacobi_sweep(&mdp, gamma, &v, &mut out))
        });
    }
    group.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
