//! Built-in environments and the registry of their names.
//!
//! Every environment here is an explicit [`carrot_core::Mdp`], so that one
//! object serves planners (which read the model) and learners (which sample
//! it through [`carrot_core::MdpEnv`]). The drone also comes as a
//! simulator ([`drone::DroneSim`]) for presets too large for a model.
//!
//! | name            | module          | what it is                                              |
//! |-----------------|-----------------|---------------------------------------------------------|
//! | `delivery-grid` | [`delivery`]    | the refresher's 3x3 delivery gridworld                  |
//! | `grid4x4`       | [`grid4x4`]     | the 4x4 gridworld of the refresher's 16 x 4 Q-table     |
//! | `robot-nav`     | [`robot_nav`]   | robot navigation on Russell & Norvig's 4x3 world        |
//! | `personality`   | [`personality`] | the course's Agent_with_Personality, with percepts      |
//! | `drone`         | [`drone`]       | the refresher's drone delivery: city, battery, weather  |
//! | `random-walk`   | [`random_walk`] | Sutton & Barto's random walk (Example 6.2, Figure 7.2)  |
//!
//! The grids are built with [`carrot_core::GridWorld`], the one definition
//! of grid movement that map files use too.
//!
//! A *spec* names an environment and its options:
//! `robot-nav:slip=0.1,step_reward=-0.02`. [`make`] builds it, [`builtins`]
//! lists every name (see [`registry`]). A mistyped name or option is an
//! [`EnvsError`] that names the closest known one.
//!
//! ```
//! use carrot_envs::{make, EnvsError};
//!
//! let lake = make("frozen-lake:map=8x8,slippery=false")?;
//! assert_eq!((lake.num_states(), lake.num_actions(), lake.max_steps()), (64, 4, Some(200)));
//! assert_eq!(make("FrozenLake8x8-v1")?.num_states(), 64); // Gymnasium's id
//!
//! let e = make("FrozenLake-v2").unwrap_err();
//! assert!(matches!(e, EnvsError::UnknownEnv { hint: Some("FrozenLake-v1"), .. }));
//! let e = make("frozen-lake:slipery=false").unwrap_err();
//! assert!(e.to_string().contains("did you mean `slippery`?"), "{e}");
//! # Ok::<(), EnvsError>(())
//! ```
//!
//! Examples that use the built-ins with carrot's algorithms live above
//! this crate: `crates/carrot-algos/examples/drone_bench.rs` (the drone's
//! figures) and `crates/carrot-lab/examples/gym_export.rs` (a Gymnasium
//! environment's model and a replayed trajectory as JSON, for the
//! differential test against Gymnasium).

pub mod delivery;
pub mod drone;
pub mod error;
pub mod generate;
pub mod grid4x4;
pub mod gym;
pub mod options;
pub mod personality;
pub mod random_walk;
pub mod registry;
pub mod robot_nav;
pub mod simulator;

pub use registry::{builtins, make, make_env, Builtin, EnvInfo, EnvsError, Made, Options, Sim};

#[cfg(test)]
pub(crate) mod testutil {
    use carrot_core::Mdp;

    /// The outcomes of `(s, a)` as `(next, prob, reward, terminated)`.
    pub fn outcomes(m: &Mdp, s: usize, a: usize) -> Vec<(usize, f64, f64, bool)> {
        m.outcomes(s, a).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect()
    }

    /// Q* by value iteration, indexed `s * A + a` (0 for terminal states).
    pub fn optimal_q(m: &Mdp) -> Vec<f64> {
        let (ns, na) = (m.num_states(), m.num_actions());
        let mut v = vec![0.0; ns];
        let mut q = vec![0.0; ns * na];
        for _ in 0..100_000 {
            for s in 0..ns {
                for a in 0..na {
                    q[s * na + a] = if m.is_terminal(s) {
                        0.0
                    } else {
                        m.outcomes(s, a)
                            .map(|o| o.prob * (o.reward + if o.terminated { 0.0 } else { m.discount() * v[o.next] }))
                            .sum()
                    };
                }
            }
            let mut delta: f64 = 0.0;
            for s in 0..ns {
                let best = q[s * na..(s + 1) * na].iter().copied().fold(f64::NEG_INFINITY, f64::max);
                delta = delta.max((best - v[s]).abs());
                v[s] = best;
            }
            if delta < 1e-13 {
                break;
            }
        }
        q
    }
}
