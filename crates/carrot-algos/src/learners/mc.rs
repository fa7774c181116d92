//! Monte Carlo control (Sutton & Barto §5.4, on-policy, with a constant or
//! scheduled step size): each pair moves towards the return that followed
//! it, with first-visit or every-visit averaging.
//!
//! ```text
//! initialise Q(s, a) = q0 for all s, a
//! for each episode:
//!     generate S_0, A_0, R_1, ..., S_{T-1}, A_{T-1}, R_T, S_T with the behaviour
//!     (ε-greedy, softmax or UCB on Q(S, .)), recording each step
//!     G <- 0                                          if the episode terminated
//!          Σ_a π(a|S_T) Q(S_T, a)                     if it was truncated
//!     for t = T-1 down to 0:
//!         G <- R_{t+1} + gamma G
//!         if every-visit, or (S_t, A_t) does not occur in S_0 A_0 ... S_{t-1} A_{t-1}:
//!             Q(S_t, A_t) <- Q(S_t, A_t) + alpha [G - Q(S_t, A_t)]
//! ```
//! with `π` the behaviour policy (on-policy control learns its own
//! values): `ε mean_a Q + (1 - ε) max_a Q` for ε-greedy. `alpha =
//! visits:1` is the sample average of the returns.
//!
//! The updates are made at the step that ends the episode. A truncated
//! episode (a time limit, or the end of a step budget) completes the return
//! with the behaviour's value of the last state; a terminated one does
//! not. An episode longer than [`MC_SEGMENT`] steps is learned in segments
//! of that many steps, each completed as if it were truncated where it
//! ends (first visits counted within the segment): this caps the memory an
//! episode without an end can take. The buffers are reused: after the
//! longest episode, nothing is allocated.
//!
//! ```
//! use carrot_algos::learners::{MonteCarlo, Settings, Simulation, Visits};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(1000)
//!     .learn::<MonteCarlo>(&Settings { visits: Visits::First, ..Settings::default() })?;
//! assert_eq!(out.q.greedy_first(0), 3); // right, from s1
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::{LearnError, Learner, Settings, Tabular, Visits};
use crate::driver::{Agent, Clock};

/// The most steps Monte Carlo control holds before it learns from them
/// (the end of an episode, or of a segment of a longer one). Raise it here
/// for longer whole-episode returns.
pub const MC_SEGMENT: usize = 1 << 22;

/// Monte Carlo control, first-visit or every-visit.
#[derive(Debug, Clone)]
pub struct MonteCarlo {
    t: Tabular,
    visits: Visits,
    /// `(S_t * actions + A_t, R_{t+1})` of the episode so far.
    episode: Vec<(usize, f64)>,
    /// Per pair: the segment it was last seen in and the step of its first visit there.
    first: Vec<(u64, usize)>,
    segment: u64,
}

impl MonteCarlo {
    /// Learn from the recorded steps, the return completed with `tail`.
    fn learn_episode(&mut self, clock: &Clock, tail: f64) {
        self.segment += 1;
        if self.visits == Visits::First {
            for (t, &(sa, _)) in self.episode.iter().enumerate() {
                if self.first[sa].0 != self.segment {
                    self.first[sa] = (self.segment, t);
                }
            }
        }
        let mut g = tail;
        for t in (0..self.episode.len()).rev() {
            let (sa, r) = self.episode[t];
            g = r + self.t.gamma * g;
            if self.visits == Visits::Every || self.first[sa].1 == t {
                let delta = g - self.t.q.values()[sa];
                self.t.apply(clock, sa, delta);
            }
        }
        self.episode.clear();
    }
}

impl Agent for MonteCarlo {
    #[inline]
    fn start<R: Rng + ?Sized>(&mut self, _clock: &Clock, _obs: usize, _rng: &mut R) {
        self.episode.clear();
    }

    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.t.choose(clock, obs, rng)
    }

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, _rng: &mut R) {
        self.episode.push((e.obs * self.t.actions + e.action, e.reward));
        if e.terminated {
            self.learn_episode(clock, 0.0);
        } else if e.truncated || self.episode.len() >= MC_SEGMENT {
            let tail = self.t.expected_next(clock, e.next_obs);
            self.learn_episode(clock, tail);
        }
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.t.finish(stats);
    }

    fn rows(&self) -> Option<usize> {
        Some(self.t.rows())
    }

    fn add_row(&mut self, name: String) {
        self.t.add_row(name);
        self.first.resize(self.t.q.values().len(), (0, 0));
    }
}

impl Learner for MonteCarlo {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        let t = Tabular::new(s, spec, observe, initial)?;
        let first = if s.visits == Visits::First { vec![(0, 0); t.q.values().len()] } else { Vec::new() };
        Ok(MonteCarlo { t, visits: s.visits, episode: Vec::new(), first, segment: 0 })
    }
    crate::learners::tabular::tabular_table!();
}
