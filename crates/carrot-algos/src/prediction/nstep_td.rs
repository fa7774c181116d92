//! n-step TD (Sutton & Barto §7.1, n-step TD for estimating `v_π`).
//!
//! ```text
//! initialise V(s) = v0 for all s
//! for each episode:
//!     S_0 <- reset()
//!     for t = 0, 1, 2, ...:
//!         A_t <- π(S_t);  R_{t+1}, S_{t+1}, terminated, truncated <- step(A_t)
//!         tau <- t - n + 1
//!         for each tau' the step makes due (tau' = tau when it is >= 0; every pending
//!         tau' from the oldest on when the episode ends here):
//!             G <- Σ_{i = tau'+1 .. t+1} γ^(i - tau' - 1) R_i
//!             G <- G + γ^(t + 1 - tau') V(S_{t+1})          (not when terminated)
//!             V(S_tau') <- V(S_tau') + α [G - V(S_tau')]
//!     until terminated or truncated
//! ```
//!
//! A state is updated once `n` rewards after it are known; at the end of an
//! episode every state still waiting is updated, with the rewards alone when
//! it terminated (the Monte Carlo tail) and completed with `V(S_T)` when it
//! was truncated. `n = 1` is TD(0). The window holds at most `n` states, and
//! `n` is at most [`crate::learners::MAX_N`].
//!
//! ```
//! use carrot_algos::prediction::{NStepTd, Predictor, PredictSettings};
//! let m = carrot_envs::make("random-walk:states=19,left=-1").unwrap();
//! let s = PredictSettings { n: 4, ..PredictSettings::default() };
//! assert_eq!(NStepTd::build(&s, &carrot_core::EnvSpec::of(&m)).unwrap().values().len(), 21);
//! ```

use std::collections::VecDeque;

use carrot_core::{EnvSpec, EpisodeStats, Experience};

use super::{PredictError, PredictSettings, Predictor, Values};
use crate::driver::Clock;

/// n-step TD: `n` rewards, then `γ^n V(S_{t+n})`.
#[derive(Debug, Clone)]
pub struct NStepTd {
    t: Values,
    n: usize,
    /// `(S_k, R_{k+1})` of the states not yet updated, oldest first.
    window: VecDeque<(usize, f64)>,
}

impl NStepTd {
    /// Update the oldest state of the window, bootstrapping from `boot` (none: terminated).
    #[inline]
    fn update_oldest(&mut self, clock: &Clock, boot: Option<usize>) {
        let mut g = boot.map_or(0.0, |s| self.t.v[s]);
        for &(_, r) in self.window.iter().rev() {
            g = r + self.t.gamma * g;
        }
        if let Some((s, _)) = self.window.pop_front() {
            let delta = g - self.t.v[s];
            self.t.apply(clock, s, delta);
        }
    }
}

impl Predictor for NStepTd {
    fn build(s: &PredictSettings, spec: &EnvSpec) -> Result<Self, PredictError> {
        let t = Values::new(s, spec)?;
        Ok(NStepTd { t, n: s.n, window: VecDeque::with_capacity(s.n) })
    }
    #[inline]
    fn start(&mut self, _clock: &Clock, _obs: usize) {
        self.window.clear();
    }
    #[inline]
    fn update(&mut self, clock: &Clock, e: &Experience<'_>) {
        self.window.push_back((e.obs, e.reward));
        let boot = (!e.terminated).then_some(e.next_obs);
        if e.terminated || e.truncated {
            while !self.window.is_empty() {
                self.update_oldest(clock, boot);
            }
        } else if self.window.len() >= self.n {
            self.update_oldest(clock, boot);
        }
    }
    fn finish(&mut self, stats: &mut EpisodeStats) {
        self.t.finish(stats);
    }
    fn values(&self) -> &[f64] {
        &self.t.v
    }
    fn into_values(self) -> Vec<f64> {
        self.t.v
    }
}
