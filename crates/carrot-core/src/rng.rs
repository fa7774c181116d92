//! The random number generator every draw in carrot flows from.
//!
//! carrot uses PCG64 (the XSL-RR 128/64 generator, as in numpy's `PCG64`).
//! [`seeded`] derives its state from a `u64` seed.

use rand::SeedableRng;

/// carrot's generator.
pub type CarrotRng = rand_pcg::Pcg64;

/// The generator for `seed`.
pub fn seeded(seed: u64) -> CarrotRng {
    CarrotRng::seed_from_u64(seed)
}
