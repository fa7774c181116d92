//! Each learner's steps per second on FrozenLake 8x8 (`FrozenLake8x8-v1`,
//! slippery, 200-step time limit), single thread, default settings.
//!
//! `cargo bench -p carrot-algos --bench learners`; criterion reports the
//! time per 100,000 steps and the throughput in steps per second.

use carrot_algos::learners::{run_learner, with_learner, Budget, Learner, Run, Settings, WithLearner, LEARNERS};
use carrot_core::{seeded, EnvSpec, Mdp, MdpEnv, Observe};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

const STEPS: u64 = 100_000;

/// Run the learner it is given for [`STEPS`] steps.
struct Steps<'a>(&'a Mdp);

impl WithLearner for Steps<'_> {
    type Output = u64;
    fn run<L: Learner>(self, learner: L) -> u64 {
        let run = Run::new(Budget::Steps(STEPS));
        let (mut a, mut e) = (seeded(1), seeded(2));
        run_learner(learner, &mut MdpEnv::timed(self.0), &run, &mut a, &mut e, &mut ()).map_or(0, |o| o.steps)
    }
}

fn bench(c: &mut Criterion) {
    let m = carrot_envs::gym::make("FrozenLake8x8-v1").expect("a Gymnasium id").expect("a valid model");
    let spec = EnvSpec::of(&m);
    let settings = Settings::default();
    let mut group = c.benchmark_group("learners/FrozenLake8x8-v1");
    group.throughput(Throughput::Elements(STEPS));
    for info in LEARNERS {
        group.bench_function(info.name, |b| {
            b.iter(|| with_learner(info.name, &settings, &spec, Observe::State, None, Steps(&m)).map_or(0, |s| s))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
