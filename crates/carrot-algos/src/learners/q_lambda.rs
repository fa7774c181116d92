//! Watkins's Q(λ) (Sutton & Barto, 1st ed. §7.6; 2nd ed. §12.10): Q-learning's
//! TD error spread over the pairs visited since the last exploratory
//! action.
//!
//! ```text
//! initialise Q(s, a) = q0 for all s, a
//! for each episode:
//!     e(s, a) <- 0 for all s, a
//!     S <- reset();  A <- behaviour(S)              (ε-greedy, softmax or UCB on Q(S, .))
//!     repeat:
//!         R, S', terminated, truncated <- step(A)
//!         if terminated: delta <- R - Q(S, A)                         (nothing is chosen)
//!         else:          A' <- behaviour(S');  delta <- R + gamma max_a Q(S', a) - Q(S, A)
//!         e(S, A) <- 1              (replacing traces)
//!                    e(S, A) + 1    (accumulating traces)
//!         for every pair (s, a) with a trace:
//!             Q(s, a) <- Q(s, a) + alpha delta e(s, a)
//!             e(s, a) <- gamma lambda e(s, a)   if A' is greedy in S' (ties count as greedy)
//!                        0                      otherwise
//!         S <- S';  A <- A'
//!     until terminated or truncated
//! ```
//!
//! Whether `A'` is greedy is judged on `Q(S', .)` before the update, with
//! `delta`. A truncated step (a time limit, or the end of a step budget)
//! bootstraps with `max_a Q(S', a)`, which completes every traced pair's
//! return with the target's value of the last state; a terminated one does
//! not bootstrap. The traces end with the episode. Only the pairs with a
//! trace are touched (a list, not a sweep of `S x A`); a trace below
//! [`super::tabular::TRACE_MIN`] is dropped. Under a rate counted per
//! visit, `alpha` is each traced pair's own rate at its own visit count. `A'` is chosen in [`Agent::update`] and returned by the next
//! [`Agent::act`]. λ = 0 is Q-learning (with the draws of SARSA's order).
//!
//! ```
//! use carrot_algos::learners::{QLambda, Settings, Simulation};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(500)
//!     .learn::<QLambda>(&Settings { lambda: 0.8, alpha: carrot_core::Schedule::constant(0.3), ..Settings::default() })?;
//! assert_eq!(out.q.greedy_first(0), 3); // right, from s1
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::explore::Explorer;
use super::tabular::{Eligibility, NextAction};
use super::{LearnError, Learner, Settings, Tabular};
use crate::driver::{Agent, Clock};

/// Watkins's Q(λ) with replacing or accumulating traces.
#[derive(Debug, Clone)]
pub struct QLambda {
    t: Tabular,
    lambda: f64,
    traces: Eligibility,
    next: NextAction,
}

impl Agent for QLambda {
    #[inline]
    fn start<R: Rng + ?Sized>(&mut self, _clock: &Clock, _obs: usize, _rng: &mut R) {
        self.next.clear();
        self.traces.clear();
    }

    crate::learners::tabular::next_action_act!();

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, rng: &mut R) {
        let na = self.t.actions;
        let (bootstrap, greedy) = match self.next.choose_after(&mut self.t, clock, e, rng) {
            Some(next) => (self.t.gamma * self.t.max(e.next_obs), Explorer::is_greedy(self.t.q.row(e.next_obs), next)),
            None => (0.0, false),
        };
        let sa = e.obs * na + e.action;
        let delta = e.reward + bootstrap - self.t.q.values()[sa];
        let decay = if greedy { self.t.gamma * self.lambda } else { 0.0 };
        self.t.apply_traces(clock, &mut self.traces, sa, delta, decay);
        if e.terminated || e.truncated {
            self.traces.clear();
        }
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.next.clear();
        self.traces.clear();
        self.t.finish(stats);
    }

    fn rows(&self) -> Option<usize> {
        Some(self.t.rows())
    }

    fn add_row(&mut self, name: String) {
        self.t.add_row(name);
        self.traces.grow(self.t.q.values().len());
    }
}

impl Learner for QLambda {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        let t = Tabular::new(s, spec, observe, initial)?;
        let traces = Eligibility::new(s.traces, t.q.values().len());
        Ok(QLambda { t, lambda: s.lambda, traces, next: NextAction::default() })
    }
    crate::learners::tabular::tabular_table!();
}
