//! Constant-α Monte Carlo prediction (Sutton & Barto §6.1, equation 6.1;
//! first-visit as in §5.1), with a constant or scheduled step size.
//!
//! ```text
//! initialise V(s) = v0 for all s
//! for each episode:
//!     generate S_0, A_0, R_1, ..., S_{T-1}, A_{T-1}, R_T, S_T following π
//!     G <- 0 if the episode terminated, V(S_T) if it was truncated
//!     for t = T-1 down to 0:
//!         G <- R_{t+1} + γ G
//!         if every-visit, or S_t does not occur in S_0 ... S_{t-1}:
//!             V(S_t) <- V(S_t) + α [G - V(S_t)]
//! ```
//!
//! `alpha = visits:1` is the sample average of the returns (first-visit MC
//! of §5.1). The updates are made at the step that ends the episode. An
//! episode longer than [`crate::learners::mc::MC_SEGMENT`] steps is learned
//! in segments of that many steps, each completed as if truncated where it
//! ends: this caps the memory an episode without an end can take.
//!
//! ```
//! use carrot_algos::prediction::{ConstantAlphaMc, Predictor, PredictSettings};
//! let m = carrot_envs::make("random-walk").unwrap();
//! let mc = ConstantAlphaMc::build(&PredictSettings::default(), &carrot_core::EnvSpec::of(&m)).unwrap();
//! assert_eq!(mc.values(), [0.0; 7]);
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience};

use super::{PredictError, PredictSettings, Predictor, Values};
use crate::driver::Clock;
use crate::learners::mc::MC_SEGMENT;
use crate::learners::Visits;

/// Constant-α Monte Carlo: `V(S_t) <- V(S_t) + α [G_t - V(S_t)]`.
#[derive(Debug, Clone)]
pub struct ConstantAlphaMc {
    t: Values,
    visits: Visits,
    /// `(S_t, R_{t+1})` of the episode so far.
    episode: Vec<(usize, f64)>,
    /// Per state: the segment it was last seen in and the step of its first visit there.
    first: Vec<(u64, usize)>,
    segment: u64,
}

impl ConstantAlphaMc {
    /// Learn from the recorded steps, the return completed with `tail`.
    fn learn_episode(&mut self, clock: &Clock, tail: f64) {
        self.segment += 1;
        if self.visits == Visits::First {
            for (t, &(s, _)) in self.episode.iter().enumerate() {
                if self.first[s].0 != self.segment {
                    self.first[s] = (self.segment, t);
                }
            }
        }
        let mut g = tail;
        for t in (0..self.episode.len()).rev() {
            let (s, r) = self.episode[t];
            g = r + self.t.gamma * g;
            if self.visits == Visits::Every || self.first[s].1 == t {
                let delta = g - self.t.v[s];
                self.t.apply(clock, s, delta);
            }
        }
        self.episode.clear();
    }
}

impl Predictor for ConstantAlphaMc {
    fn build(s: &PredictSettings, spec: &EnvSpec) -> Result<Self, PredictError> {
        let t = Values::new(s, spec)?;
        let first = if s.visits == Visits::First { vec![(0, 0); t.v.len()] } else { Vec::new() };
        Ok(ConstantAlphaMc { t, visits: s.visits, episode: Vec::new(), first, segment: 0 })
    }
    #[inline]
    fn start(&mut self, _clock: &Clock, _obs: usize) {
        self.episode.clear();
    }
    #[inline]
    fn update(&mut self, clock: &Clock, e: &Experience<'_>) {
        self.episode.push((e.obs, e.reward));
        if e.terminated {
            self.learn_episode(clock, 0.0);
        } else if e.truncated || self.episode.len() >= MC_SEGMENT {
            let tail = self.t.v[e.next_obs];
            self.learn_episode(clock, tail);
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
