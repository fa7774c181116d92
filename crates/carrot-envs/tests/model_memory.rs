//! Building the drone's explicit model peaks near the model's own size (its
//! own test binary, because it follows the heap with a global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Tracking;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        PEAK.fetch_max(live, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Tracking = Tracking;

#[test]
fn building_the_drones_model_peaks_at_most_at_1_3_times_the_model() {
    let d = carrot_envs::drone::from_spec("drone:preset=small").unwrap().unwrap();
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let m = d.model().unwrap();
    let peak = PEAK.load(Ordering::Relaxed) - before;
    let names: usize = m.state_names().iter().map(|n| std::mem::size_of::<String>() + n.capacity()).sum();
    let model = m.memory_bytes() + names;
    eprintln!("building peaked at {peak} B, {:.2}x the model ({model} B)", peak as f64 / model as f64);
    assert!(m.num_transitions() > 100_000, "a model too small to tell: {} transitions", m.num_transitions());
    assert!(peak as f64 <= 1.3 * model as f64, "peak {peak} B for a model of {model} B");
}
