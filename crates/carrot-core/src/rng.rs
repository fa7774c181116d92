//! The random number generator every draw in carrot flows from.
//!
//! carrot uses PCG64 (the XSL-RR 128/64 generator, as in numpy's `PCG64`).
//! There are two ways to seed it, and both give the same type, so callers
//! are never generic over two generators:
//!
//! * [`seeded`] derives its state from a `u64` seed the way `rand` does
//!   (`SeedableRng::seed_from_u64`). This is carrot's default.
//! * [`numpy_seeded`] derives its state exactly as numpy does for
//!   `numpy.random.Generator(numpy.random.PCG64(numpy.random.SeedSequence(seed)))`,
//!   which is what Gymnasium's `env.reset(seed=seed)` builds
//!   (`gymnasium.utils.seeding.np_random`). With it, `rng.random::<f64>()`
//!   returns the same stream as numpy's `Generator.random()`.
//!
//! # Why the streams agree
//!
//! `rand_pcg::Lcg128Xsl64` and numpy's `pcg64` are the same generator: the
//! 128-bit LCG with multiplier `0x2360ed051fc65da44385df649fccf645` (the
//! PCG reference constant), the increment `(stream << 1) | 1`, the same
//! initialisation (`state = (initstate + increment) * M + increment`), and
//! both advance the state *before* applying the XSL-RR output function to
//! the new state. numpy's `random()` is `(next_u64 >> 11) * 2^-53`, which
//! is exactly `rand`'s `StandardUniform` for `f64`. What differs is only how
//! a seed becomes `(initstate, stream)`: numpy runs the seed through
//! `SeedSequence` (implemented here by [`SeedSequence`]) and takes four
//! 64-bit words `w`, with `initstate = w0 << 64 | w1` and `stream = w2 << 64 | w3`.
//!
//! Integer draws (`random_range`) are *not* numpy-compatible: numpy uses
//! its own bounded-integer algorithms. Only `random::<f64>()` is.

use rand::SeedableRng;

/// carrot's generator.
pub type CarrotRng = rand_pcg::Pcg64;

/// The generator for `seed` (rand's `seed_from_u64`; carrot's default).
pub fn seeded(seed: u64) -> CarrotRng {
    CarrotRng::seed_from_u64(seed)
}

/// The generator numpy builds for `Generator(PCG64(SeedSequence(seed)))`,
/// and Gymnasium for `reset(seed=seed)`.
///
/// ```
/// use rand::Rng;
/// let mut rng = carrot_core::rng::numpy_seeded(42);
/// // numpy.random.Generator(numpy.random.PCG64(numpy.random.SeedSequence(42))).random()
/// assert_eq!(rng.random::<f64>(), 0.7739560485559633);
/// ```
pub fn numpy_seeded(seed: u64) -> CarrotRng {
    let w = SeedSequence::new(seed).generate_state_u64::<4>();
    let initstate = (u128::from(w[0]) << 64) | u128::from(w[1]);
    let stream = (u128::from(w[2]) << 64) | u128::from(w[3]);
    CarrotRng::new(initstate, stream)
}

/// The stream an environment draws from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnvStream {
    /// carrot's own: PCG64 seeded from the seed with its bits mixed, apart from the agent's.
    #[default]
    Carrot,
    /// numpy's `Generator(PCG64(SeedSequence(seed)))`, as Gymnasium's `reset(seed=...)` makes it.
    Numpy,
}

/// The agent's and the environment's random streams for one seed: the one
/// split of a seed into the two streams every run draws from.
///
/// The agent's stream drives exploration and tie-breaking; the
/// environment's drives resets and transitions. Keeping them apart means a
/// remote program (which draws nothing here) sees the same agent choices,
/// and [`EnvStream::Numpy`] can reproduce Gymnasium's environment stream exactly.
///
/// ```
/// use carrot_core::rng::{streams, EnvStream};
/// use rand::Rng;
/// let (mut agent, mut env) = streams(7, EnvStream::Carrot);
/// assert_ne!(agent.random::<u64>(), env.random::<u64>());
/// ```
pub fn streams(seed: u64, env: EnvStream) -> (CarrotRng, CarrotRng) {
    let agent = seeded(seed);
    let env = match env {
        EnvStream::Carrot => seeded(seed ^ 0x9e37_79b9_7f4a_7c15),
        EnvStream::Numpy => numpy_seeded(seed),
    };
    (agent, env)
}

const POOL_SIZE: usize = 4;
const INIT_A: u32 = 0x43b0_d7e5;
const MULT_A: u32 = 0x931e_8875;
const INIT_B: u32 = 0x8b51_f9dd;
const MULT_B: u32 = 0x58f3_8ded;
const MIX_MULT_L: u32 = 0xca01_f9dd;
const MIX_MULT_R: u32 = 0x4973_f715;
const XSHIFT: u32 = 16;

/// numpy's `SeedSequence` for an integer seed with no spawn key: it hashes
/// the seed's 32-bit words into a pool of four words, from which any number
/// of well-mixed state words can be drawn.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SeedSequence {
    pool: [u32; POOL_SIZE],
}

fn hashmix(value: u32, hash_const: &mut u32) -> u32 {
    let mut value = value ^ *hash_const;
    *hash_const = hash_const.wrapping_mul(MULT_A);
    value = value.wrapping_mul(*hash_const);
    value ^ (value >> XSHIFT)
}

fn mix(x: u32, y: u32) -> u32 {
    let r = MIX_MULT_L.wrapping_mul(x).wrapping_sub(MIX_MULT_R.wrapping_mul(y));
    r ^ (r >> XSHIFT)
}

impl SeedSequence {
    /// The sequence for the integer entropy `seed`.
    pub fn new(seed: u64) -> SeedSequence {
        // numpy splits the integer into little-endian 32-bit words; 0 is one word.
        let (lo, hi) = (seed as u32, (seed >> 32) as u32);
        let entropy: &[u32] = if hi == 0 { &[lo] } else { &[lo, hi] };
        let mut pool = [0u32; POOL_SIZE];
        let mut hash_const = INIT_A;
        for (i, slot) in pool.iter_mut().enumerate() {
            *slot = hashmix(entropy.get(i).copied().unwrap_or(0), &mut hash_const);
        }
        for src in 0..POOL_SIZE {
            for dst in 0..POOL_SIZE {
                if src != dst {
                    let h = hashmix(pool[src], &mut hash_const);
                    pool[dst] = mix(pool[dst], h);
                }
            }
        }
        // An entropy longer than the pool would be mixed in here; a u64 never is.
        SeedSequence { pool }
    }

    /// `generate_state(n, np.uint32)`.
    pub fn generate_state_u32(&self, n: usize) -> Vec<u32> {
        let mut hash_const = INIT_B;
        (0..n)
            .map(|i| {
                let mut v = self.pool[i % POOL_SIZE] ^ hash_const;
                hash_const = hash_const.wrapping_mul(MULT_B);
                v = v.wrapping_mul(hash_const);
                v ^ (v >> XSHIFT)
            })
            .collect()
    }

    /// `generate_state(N, np.uint64)`: pairs of 32-bit words, low word first.
    pub fn generate_state_u64<const N: usize>(&self) -> [u64; N] {
        let w = self.generate_state_u32(2 * N);
        let mut out = [0u64; N];
        for (i, o) in out.iter_mut().enumerate() {
            *o = u64::from(w[2 * i]) | (u64::from(w[2 * i + 1]) << 32);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, RngCore};

    // Reference numbers produced with numpy 2.4.6 (Python 3.11):
    //   ss = numpy.random.SeedSequence(seed)
    //   ss.generate_state(4, numpy.uint64)
    //   numpy.random.PCG64(numpy.random.SeedSequence(seed)).random_raw(2)
    //   g = numpy.random.Generator(numpy.random.PCG64(numpy.random.SeedSequence(seed)))
    //   [repr(g.random()) for _ in range(4)]
    // gymnasium 1.4.0's seeding.np_random(42) gives the same stream as seed 42.
    struct Reference {
        seed: u64,
        state: [u64; 4],
        raw: [u64; 2],
        uniform: [f64; 4],
    }

    const REFERENCES: [Reference; 5] = [
        Reference {
            seed: 0,
            state: [0xdb2cd7e7b0f478be, 0xabf4641a2c71ba49, 0x20c6ed6d9d7b8d41, 0x2c4099de223c39d4],
            raw: [0xa30febcfd9c2825f, 0x4510bdf882d9d721],
            uniform: [0.6369616873214543, 0.2697867137638703, 0.04097352393619469, 0.016527635528529094],
        },
        Reference {
            seed: 1,
            state: [0x672d8ee56d6791ff, 0x8ae19ca14eb1072c, 0x4915796d1322fc4a, 0xd0cc2bdcaba049bd],
            raw: [0x8306bdf37922e4ff, 0xf35196bbc152a866],
            uniform: [0.5118216247002567, 0.9504636963259353, 0.14415961271963373, 0.9486494471372439],
        },
        Reference {
            seed: 42,
            state: [0x9f1e2e6dcd540ab7, 0xd57873dc79fb94b6, 0x7d282a1b64d420b7, 0x336579714692d5ff],
            raw: [0xc621fbcd16d92688, 0x705a5661a791ffc1],
            uniform: [0.7739560485559633, 0.4388784397520523, 0.8585979199113825, 0.6973680290593639],
        },
        Reference {
            seed: (1 << 32) + 5,
            state: [0xf9c15bd6e249d9ac, 0xb2021b4036320ed7, 0x9388b47fe6dcf739, 0x5eeba8d9ad6439e1],
            raw: [0xc6323ec321deb8d1, 0x78814821c73a0583],
            uniform: [0.7742041803738812, 0.47072268318809307, 0.6958803443421149, 0.8165376458429717],
        },
        Reference {
            seed: u64::MAX,
            state: [0xaebca151928cad0d, 0x119c30448638dc7a, 0x1bbb155659e642a7, 0xa76b11e3e8c4a8f6],
            raw: [0xae163a7a8c47568f, 0xd86659f5f3382359],
            uniform: [0.6800266789616931, 0.8453117585624743, 0.007403081599260064, 0.8945681264391473],
        },
    ];

    #[test]
    fn seed_sequence_matches_numpy() {
        for r in &REFERENCES {
            assert_eq!(SeedSequence::new(r.seed).generate_state_u64::<4>(), r.state, "seed {}", r.seed);
        }
    }

    #[test]
    fn raw_outputs_match_numpy_pcg64() {
        for r in &REFERENCES {
            let mut rng = numpy_seeded(r.seed);
            assert_eq!([rng.next_u64(), rng.next_u64()], r.raw, "seed {}", r.seed);
        }
    }

    #[test]
    fn uniform_stream_matches_numpy_generator_random() {
        for r in &REFERENCES {
            let mut rng = numpy_seeded(r.seed);
            let got: Vec<f64> = (0..4).map(|_| rng.random::<f64>()).collect();
            assert_eq!(got, r.uniform, "seed {}", r.seed);
        }
    }

    #[test]
    fn default_seeding_is_unchanged_and_differs_from_numpy() {
        let a = seeded(7).next_u64();
        assert_eq!(a, CarrotRng::seed_from_u64(7).next_u64());
        assert_ne!(a, numpy_seeded(7).next_u64());
    }
}
