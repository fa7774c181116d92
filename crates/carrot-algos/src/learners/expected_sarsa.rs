//! Expected SARSA (Sutton & Barto §6.6): SARSA's target with the next
//! action averaged out under the behaviour policy.
//!
//! ```text
//! initialise Q(s, a) = q0 for all s, a
//! for each episode:
//!     S <- reset()
//!     repeat:
//!         A <- behaviour(S)                    (ε-greedy, softmax or UCB on Q(S, .))
//!         R, S', terminated, truncated <- step(A)
//!         Q(S, A) <- Q(S, A) + alpha [R + gamma Σ_a π(a|S') Q(S', a) - Q(S, A)]
//!                    (no bootstrap term when terminated; a truncation does bootstrap)
//!         S <- S'
//!     until terminated or truncated
//! ```
//! with `π` the behaviour policy as it stands at the next step: for
//! ε-greedy `Σ_a π(a|S') Q(S', a) = ε mean_a Q(S', a) + (1 - ε) max_a Q(S', a)`;
//! for softmax the Boltzmann weights; UCB counts as greedy. It draws nothing
//! beyond the behaviour's own draws.
//!
//! ```
//! use carrot_algos::learners::{ExpectedSarsa, Settings, Simulation};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(500)
//!     .learn::<ExpectedSarsa>(&Settings { alpha: carrot_core::Schedule::constant(0.5), ..Settings::default() })?;
//! assert_eq!(out.q.greedy_first(0), 3); // right, from s1
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::{LearnError, Learner, Settings, Tabular};
use crate::driver::{Agent, Clock};

/// Expected SARSA: the target is `R + γ Σ_a π(a|S') Q(S', a)`.
#[derive(Debug, Clone)]
pub struct ExpectedSarsa {
    t: Tabular,
}

impl Agent for ExpectedSarsa {
    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.t.choose(clock, obs, rng)
    }

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, _rng: &mut R) {
        let bootstrap = if e.terminated { 0.0 } else { self.t.gamma * self.t.expected_next(clock, e.next_obs) };
        let sa = e.obs * self.t.actions + e.action;
        let delta = e.reward + bootstrap - self.t.q.values()[sa];
        self.t.apply(clock, sa, delta);
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.t.finish(stats);
    }

    crate::learners::tabular::tabular_rows!();
}

impl Learner for ExpectedSarsa {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        Ok(ExpectedSarsa { t: Tabular::new(s, spec, observe, initial)? })
    }
    crate::learners::tabular::tabular_table!();
}
