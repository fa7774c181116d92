//! The drone simulator allocates nothing per step (its own test binary,
//! because it counts allocations with a global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use carrot_core::{seeded, Env};
use rand::Rng;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_simulator_allocates_nothing_per_step() {
    let mut sim = carrot_envs::drone::simulator("preset=medium").unwrap();
    let (mut env_rng, mut pick) = (seeded(1), seeded(2));
    sim.reset(&mut env_rng).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(before > 0, "the counting allocator is not in use");
    let mut steps = 0u64;
    let mut ended = 0u64;
    while steps < 100_000 {
        let step = sim.step(pick.random_range(0..7), &mut env_rng).unwrap();
        steps += 1;
        if step.terminated {
            ended += 1;
            sim.reset(&mut env_rng).unwrap();
        }
    }
    assert_eq!(ALLOCATIONS.load(Ordering::Relaxed) - before, 0, "allocations in {steps} steps");
    assert!(ended > 100, "only {ended} episodes ended");
}
