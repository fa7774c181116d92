//! Caps on the sizes a model may declare, checked before anything is sized
//! by them (see docs/formats.md, "Limits"). Each is raisable by an
//! environment variable.

/// The default cap on a model's (state, action) pairs: `states x actions`.
/// Each pair costs at least 28 bytes (its offset, its reward and an
/// outcome), so 2^27 pairs is at least 3.5 GiB (a model as carrot holds it
/// costs about 87 bytes a pair with one outcome each); a file of a few megabytes that declares
/// a million states and a million actions is refused here rather than
/// aborting the process on an allocation of terabytes.
pub const MAX_PAIRS: usize = 1 << 27;

/// The environment variable that raises (or lowers) [`MAX_PAIRS`].
pub const MAX_PAIRS_VAR: &str = "CARROT_MAX_MODEL_PAIRS";

/// The cap in force: [`MAX_PAIRS_VAR`] when it holds a number, else [`MAX_PAIRS`].
pub fn max_pairs() -> usize {
    std::env::var(MAX_PAIRS_VAR).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(MAX_PAIRS)
}

/// The least a model costs per (state, action) pair: its offset and its
/// reward (16 bytes) and one outcome (12 bytes).
pub const MIN_BYTES_PER_PAIR: u128 = 28;

/// The memory a model may be sized to, in bytes: unlimited unless the
/// caller (the CLI, the Python package) says what the process may use
/// ([`set_memory_budget`]). The core reads no system state itself.
static MEMORY_BUDGET: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(u64::MAX);

/// Say how much memory the process may use (what the system, the
/// address-space limit and the cgroup leave): from then on,
/// [`crate::mdp::check_size`] refuses a model whose pairs alone
/// ([`MIN_BYTES_PER_PAIR`] each) would not fit, before anything is sized.
pub fn set_memory_budget(bytes: u64) {
    MEMORY_BUDGET.store(bytes, std::sync::atomic::Ordering::Relaxed);
}

/// The budget set by [`set_memory_budget`] (`u64::MAX` if none).
pub fn memory_budget() -> u64 {
    MEMORY_BUDGET.load(std::sync::atomic::Ordering::Relaxed)
}

/// A byte count in MiB or GiB, for messages: `512 MiB`, `1.5 GiB`.
pub fn mib(b: u128) -> String {
    if b >= 1 << 30 {
        format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64)
    } else {
        format!("{} MiB", b.div_ceil(1 << 20))
    }
}
