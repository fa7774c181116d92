//! TD(0) (Sutton & Barto §6.1, tabular TD(0) for estimating `v_π`).
//!
//! ```text
//! initialise V(s) = v0 for all s
//! for each episode:
//!     S <- reset()
//!     repeat:
//!         A <- π(S);  R, S', terminated, truncated <- step(A)
//!         V(S) <- V(S) + α [R + γ V(S') - V(S)]        (V(S') taken as 0 when terminated)
//!         S <- S'
//!     until terminated or truncated
//! ```
//!
//! A truncated step (a time limit) bootstraps from `V(S')`.
//!
//! ```
//! use carrot_algos::prediction::{Predictor, PredictSettings, TdZero};
//! let m = carrot_envs::make("random-walk").unwrap();
//! let td = TdZero::build(&PredictSettings::default(), &carrot_core::EnvSpec::of(&m)).unwrap();
//! assert_eq!(td.values().len(), 7);
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience};

use super::{PredictError, PredictSettings, Predictor, Values};
use crate::driver::Clock;

/// TD(0): `V(S) <- V(S) + α [R + γ V(S') - V(S)]`.
#[derive(Debug, Clone)]
pub struct TdZero {
    t: Values,
}

impl Predictor for TdZero {
    fn build(s: &PredictSettings, spec: &EnvSpec) -> Result<Self, PredictError> {
        Ok(TdZero { t: Values::new(s, spec)? })
    }
    #[inline]
    fn update(&mut self, clock: &Clock, e: &Experience<'_>) {
        let delta = e.reward + self.t.gamma * self.t.next_value(e) - self.t.v[e.obs];
        self.t.apply(clock, e.obs, delta);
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
