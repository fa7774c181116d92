//! Q-learning, exactly as the refresher defines it.
//!
//! ```text
//! initialise Q(s, a) = q0 for all s, a
//! for each episode:
//!     S <- reset()
//!     repeat:
//!         Z ~ U[0, 1);  A <- random action if Z < eps_t, else argmax_a Q(S, a)  (ties at random)
//!         R, S', terminated, truncated <- step(A)
//!         Q(S, A) <- Q(S, A) + alpha [R + gamma max_a Q(S', a) - Q(S, A)]
//!                    (no bootstrap term when S' is terminal; a truncation does bootstrap)
//!         S <- S'
//!     until terminated or truncated
//! ```
//! with `eps_t = max(eps_min, eps0 * decay^t)`, where `t` counts episodes by
//! default (steps with a schedule counted `@step`).
//!
//! ```
//! use carrot_algos::learners::{Budget, QLearning, Run, Settings, Simulation};
//! use carrot_core::MdpEnv;
//!
//! // The refresher's first update: from s1, right, into s2 paying -1.
//! let m = carrot_envs::delivery::delivery_grid();
//! let run = Run { script: vec![3], ..Run::new(Budget::Steps(1)) };
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .run(run)
//!     .learn::<QLearning>(&Settings::default())?;
//! assert!((out.q.get(0, 3) - -0.1).abs() < 1e-15);
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::{LearnError, Learner, Settings, Tabular};
use crate::driver::{Agent, Clock};

/// Q-learning: off-policy TD control with the greedy target `max_a Q(S', a)`.
#[derive(Debug, Clone)]
pub struct QLearning {
    t: Tabular,
}

impl Agent for QLearning {
    #[inline(always)]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.t.choose(clock, obs, rng)
    }

    #[inline(always)]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, _rng: &mut R) {
        let bootstrap = if e.terminated { 0.0 } else { self.t.gamma * self.t.max(e.next_obs) };
        let sa = e.obs * self.t.actions + e.action;
        let delta = e.reward + bootstrap - self.t.q.values()[sa];
        self.t.apply(clock, sa, delta);
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.t.finish(stats);
    }

    crate::learners::tabular::tabular_rows!();
}

impl Learner for QLearning {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        Ok(QLearning { t: Tabular::new(s, spec, observe, initial)? })
    }
    crate::learners::tabular::tabular_table!();
}
