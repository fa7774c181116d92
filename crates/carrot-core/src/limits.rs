//! Caps on the sizes a model may declare, checked before anything is sized
//! by them (see docs/formats.md, "Limits"). Each is raisable by an
//! environment variable.

/// The default cap on a model's (state, action) pairs: `states x actions`.
/// Each pair costs at least 16 bytes (its offset and its reward) before any
/// outcome, so 2^27 pairs is 2 GiB; a file of a few megabytes that declares
/// a million states and a million actions is refused here rather than
/// aborting the process on an allocation of terabytes.
pub const MAX_PAIRS: usize = 1 << 27;

/// The environment variable that raises (or lowers) [`MAX_PAIRS`].
pub const MAX_PAIRS_VAR: &str = "CARROT_MAX_MODEL_PAIRS";

/// The cap in force: [`MAX_PAIRS_VAR`] when it holds a number, else [`MAX_PAIRS`].
pub fn max_pairs() -> usize {
    std::env::var(MAX_PAIRS_VAR).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(MAX_PAIRS)
}
