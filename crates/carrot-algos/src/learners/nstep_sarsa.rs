//! n-step SARSA (Sutton & Barto §7.2): SARSA's target with `n` rewards
//! before the bootstrap.
//!
//! ```text
//! initialise Q(s, a) = q0 for all s, a
//! for each episode:
//!     S_0 <- reset();  A_0 <- behaviour(S_0)        (ε-greedy, softmax or UCB on Q(S, .))
//!     for t = 0, 1, 2, ...:
//!         R_{t+1}, S_{t+1}, terminated, truncated <- step(A_t)
//!         if not terminated: A_{t+1} <- behaviour(S_{t+1})      (nothing is chosen when terminated)
//!         tau <- t - n + 1
//!         for each tau' the step makes due (tau' = tau when it is >= 0; every pending
//!         tau' from the oldest on when the episode ends here):
//!             G <- Σ_{i = tau'+1 .. t+1} gamma^(i - tau' - 1) R_i
//!             G <- G + gamma^(t + 1 - tau') Q(S_{t+1}, A_{t+1})     (not when terminated)
//!             Q(S_tau', A_tau') <- Q(S_tau', A_tau') + alpha [G - Q(S_tau', A_tau')]
//!     until terminated or truncated
//! ```
//!
//! A pair is updated once `n` rewards after it are known, and every pair
//! still waiting is updated at the end of the episode: when it terminated,
//! with the rewards alone (the Monte Carlo tail); when it was truncated (a
//! time limit, or the end of a step budget), completing the return with
//! `Q(S_{t+1}, A_{t+1})`, the target policy's value of the last state, for
//! the `A_{t+1}` drawn there. `n = 1` is SARSA. The window holds at most
//! `n` pairs, and `n` is at most [`super::MAX_N`].
//!
//! ```
//! use carrot_algos::learners::{NStepSarsa, Settings, Simulation};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(500)
//!     .learn::<NStepSarsa>(&Settings { n: 3, alpha: carrot_core::Schedule::constant(0.5), ..Settings::default() })?;
//! assert_eq!(out.q.greedy_first(0), 3); // right, from s1
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use std::collections::VecDeque;

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::tabular::NextAction;
use super::{check_n, LearnError, Learner, Settings, Tabular};
use crate::driver::{Agent, Clock};

/// n-step SARSA: `n` rewards, then `γ^n Q(S_{t+n}, A_{t+n})`.
#[derive(Debug, Clone)]
pub struct NStepSarsa {
    t: Tabular,
    n: usize,
    /// `(S_k * actions + A_k, R_{k+1})` of the pairs not yet updated, oldest first.
    window: VecDeque<(usize, f64)>,
    next: NextAction,
}

impl NStepSarsa {
    /// Update the oldest pair of the window, bootstrapping from the pair `boot` (none: terminated).
    #[inline]
    fn update_oldest(&mut self, clock: &Clock, boot: Option<usize>) {
        let mut g = boot.map_or(0.0, |sa| self.t.q.values()[sa]);
        for &(_, r) in self.window.iter().rev() {
            g = r + self.t.gamma * g;
        }
        if let Some((sa, _)) = self.window.pop_front() {
            let delta = g - self.t.q.values()[sa];
            self.t.apply(clock, sa, delta);
        }
    }
}

impl Agent for NStepSarsa {
    #[inline]
    fn start<R: Rng + ?Sized>(&mut self, _clock: &Clock, _obs: usize, _rng: &mut R) {
        self.next.clear();
        self.window.clear();
    }

    crate::learners::tabular::next_action_act!();

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, rng: &mut R) {
        let na = self.t.actions;
        self.window.push_back((e.obs * na + e.action, e.reward));
        let boot = self.next.choose_after(&mut self.t, clock, e, rng).map(|a| e.next_obs * na + a);
        if e.terminated || e.truncated {
            while !self.window.is_empty() {
                self.update_oldest(clock, boot);
            }
        } else if self.window.len() >= self.n {
            self.update_oldest(clock, boot);
        }
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.next.clear();
        self.t.finish(stats);
    }

    crate::learners::tabular::tabular_rows!();
}

impl Learner for NStepSarsa {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        check_n(s.n)?;
        let t = Tabular::new(s, spec, observe, initial)?;
        Ok(NStepSarsa { t, n: s.n, window: VecDeque::with_capacity(s.n), next: NextAction::default() })
    }
    crate::learners::tabular::tabular_table!();
}
