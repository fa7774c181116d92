//! SARSA: on-policy TD control (Sutton & Barto §6.4).
//!
//! ```text
//! initialise Q(s, a) = q0 for all s, a
//! for each episode:
//!     S <- reset();  A <- behaviour(S)          (ε-greedy, softmax or UCB on Q(S, .))
//!     repeat:
//!         R, S', terminated, truncated <- step(A)
//!         if terminated:
//!             Q(S, A) <- Q(S, A) + alpha [R - Q(S, A)]                        (nothing is chosen)
//!         else:
//!             A' <- behaviour(S')
//!             Q(S, A) <- Q(S, A) + alpha [R + gamma Q(S', A') - Q(S, A)]
//!             (a truncated step bootstraps the same way; its A' is drawn and then dropped)
//!         S <- S';  A <- A'
//!     until terminated or truncated
//! ```
//!
//! `A'` is chosen in [`Agent::update`] from the agent's stream and returned
//! by the next [`Agent::act`], so the action the target used is the action
//! taken.
//!
//! ```
//! use carrot_algos::learners::{Sarsa, Settings, Simulation};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(500)
//!     .learn::<Sarsa>(&Settings { alpha: carrot_core::Schedule::constant(0.5), ..Settings::default() })?;
//! assert_eq!(out.q.greedy_first(0), 3); // right, from s1
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::tabular::NextAction;
use super::{LearnError, Learner, Settings, Tabular};
use crate::driver::{Agent, Clock};

/// SARSA: the target is `R + γ Q(S', A')` with `A'` the action taken next.
#[derive(Debug, Clone)]
pub struct Sarsa {
    t: Tabular,
    next: NextAction,
}

impl Agent for Sarsa {
    #[inline]
    fn start<R: Rng + ?Sized>(&mut self, _clock: &Clock, _obs: usize, _rng: &mut R) {
        self.next.clear();
    }

    crate::learners::tabular::next_action_act!();

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, rng: &mut R) {
        let na = self.t.actions;
        let bootstrap = self.next.sarsa_bootstrap(&mut self.t, clock, e, rng);
        let sa = e.obs * na + e.action;
        let delta = e.reward + bootstrap - self.t.q.values()[sa];
        self.t.apply(clock, sa, delta);
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.next.clear();
        self.t.finish(stats);
    }

    crate::learners::tabular::tabular_rows!();
}

impl Learner for Sarsa {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        Ok(Sarsa { t: Tabular::new(s, spec, observe, initial)?, next: NextAction::default() })
    }
    crate::learners::tabular::tabular_table!();
}
