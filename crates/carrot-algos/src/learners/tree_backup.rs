//! n-step Tree Backup (Sutton & Barto §7.5): the off-policy n-step return
//! without importance sampling, here with the greedy target policy
//! (uniform over tied maxima), so that `n = 1` is Q-learning.
//!
//! ```text
//! initialise Q(s, a) = q0 for all s, a
//! for each episode:
//!     S_0 <- reset()
//!     for t = 0, 1, 2, ...:
//!         A_t <- behaviour(S_t)                      (ε-greedy, softmax or UCB on Q(S, .))
//!         R_{t+1}, S_{t+1}, terminated, truncated <- step(A_t)
//!         for each tau the step makes due (tau = t - n + 1 when it is >= 0; every pending
//!         tau from the oldest on when the episode ends here):
//!             G <- R_{t+1}                                          if terminated
//!                  R_{t+1} + gamma Σ_a π(a|S_{t+1}) Q(S_{t+1}, a)   otherwise (truncated too)
//!             for k = t down to tau + 1:
//!                 G <- R_k + gamma [Σ_{a != A_k} π(a|S_k) Q(S_k, a) + π(A_k|S_k) G]
//!             Q(S_tau, A_tau) <- Q(S_tau, A_tau) + alpha [G - Q(S_tau, A_tau)]
//!     until terminated or truncated
//! ```
//! with `π` greedy: `π(a|s) = 1/c` for each of the `c` actions tied at
//! `max_a Q(s, a)`, else 0. So `Σ_a π(a|s) Q(s, a) = max_a Q(s, a)`, and a
//! step whose action was not greedy cuts the tree there.
//!
//! A truncated episode (a time limit, or the end of a step budget)
//! completes every pending return with `max_a Q(S_{t+1}, a)`, the target's
//! value of the last state; a terminated one with nothing. It draws nothing
//! beyond the behaviour's own draws. The window holds at most `n` pairs,
//! and `n` is at most [`super::MAX_N`].
//!
//! ```
//! use carrot_algos::learners::{Settings, Simulation, TreeBackup};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(500)
//!     .learn::<TreeBackup>(&Settings { n: 3, alpha: carrot_core::Schedule::constant(0.5), ..Settings::default() })?;
//! assert_eq!(out.q.greedy_first(0), 3); // right, from s1
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use std::collections::VecDeque;

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::tabular::max_ties;
use super::{check_n, LearnError, Learner, Settings, Tabular};
use crate::driver::{Agent, Clock};

/// n-step Tree Backup with the greedy target policy.
#[derive(Debug, Clone)]
pub struct TreeBackup {
    t: Tabular,
    n: usize,
    /// `(S_k * actions + A_k, R_{k+1})` of the pairs not yet updated, oldest first.
    window: VecDeque<(usize, f64)>,
}

impl TreeBackup {
    /// Update the oldest pair of the window; `last` is `S_{t+1}` (none: terminated).
    #[inline]
    fn update_oldest(&mut self, clock: &Clock, last: Option<usize>) {
        let (na, gamma) = (self.t.actions, self.t.gamma);
        let len = self.window.len();
        let Some(&(_, r_last)) = self.window.back() else { return };
        let mut g = r_last + last.map_or(0.0, |s| gamma * self.t.max(s));
        for j in (1..len).rev() {
            let (sa, _) = self.window[j];
            let r = self.window[j - 1].1;
            let s = sa / na;
            let (max, ties) = max_ties(self.t.q.row(s));
            let expected = if self.t.q.values()[sa] >= max { ((ties - 1) as f64 * max + g) / ties as f64 } else { max };
            g = r + gamma * expected;
        }
        if let Some((sa, _)) = self.window.pop_front() {
            let delta = g - self.t.q.values()[sa];
            self.t.apply(clock, sa, delta);
        }
    }
}

impl Agent for TreeBackup {
    #[inline]
    fn start<R: Rng + ?Sized>(&mut self, _clock: &Clock, _obs: usize, _rng: &mut R) {
        self.window.clear();
    }

    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.t.choose(clock, obs, rng)
    }

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, _rng: &mut R) {
        self.window.push_back((e.obs * self.t.actions + e.action, e.reward));
        let last = (!e.terminated).then_some(e.next_obs);
        if e.terminated || e.truncated {
            while !self.window.is_empty() {
                self.update_oldest(clock, last);
            }
        } else if self.window.len() >= self.n {
            self.update_oldest(clock, last);
        }
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.t.finish(stats);
    }

    crate::learners::tabular::tabular_rows!();
}

impl Learner for TreeBackup {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        check_n(s.n)?;
        let t = Tabular::new(s, spec, observe, initial)?;
        Ok(TreeBackup { t, n: s.n, window: VecDeque::with_capacity(s.n) })
    }
    crate::learners::tabular::tabular_table!();
}
