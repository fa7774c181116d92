//! TD(λ) (Sutton & Barto §12.2, tabular, with accumulating traces by
//! default; replacing traces as an option).
//!
//! ```text
//! initialise V(s) = v0 for all s
//! for each episode:
//!     S <- reset();  e(s) = 0 for all s
//!     repeat:
//!         A <- π(S);  R, S', terminated, truncated <- step(A)
//!         δ <- R + γ V(S') - V(S)                         (V(S') taken as 0 when terminated)
//!         e(S) <- e(S) + 1   (accumulating)   or   e(S) <- 1   (replacing)
//!         for every s with a trace:  V(s) <- V(s) + α δ e(s);  e(s) <- γ λ e(s)
//!         S <- S'
//!     until terminated or truncated
//! ```
//!
//! Traces are a list of the active ones (see
//! [`crate::learners::tabular::Eligibility`]): a step costs the states with
//! a trace, never a sweep of all states; a trace below
//! [`crate::learners::tabular::TRACE_MIN`] is dropped. λ = 0 is TD(0);
//! λ = 1 with accumulating traces is every-visit Monte Carlo done online.
//!
//! ```
//! use carrot_algos::prediction::{Predictor, PredictSettings, TdLambda};
//! let m = carrot_envs::make("random-walk").unwrap();
//! let s = PredictSettings { lambda: 0.8, ..PredictSettings::default() };
//! assert_eq!(TdLambda::build(&s, &carrot_core::EnvSpec::of(&m)).unwrap().values().len(), 7);
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience};

use super::{PredictError, PredictSettings, Predictor, Values};
use crate::driver::Clock;
use crate::learners::tabular::Eligibility;

/// TD(λ): the TD error spread over the states by eligibility traces.
#[derive(Debug, Clone)]
pub struct TdLambda {
    t: Values,
    lambda: f64,
    traces: Eligibility,
}

impl Predictor for TdLambda {
    fn build(s: &PredictSettings, spec: &EnvSpec) -> Result<Self, PredictError> {
        let t = Values::new(s, spec)?;
        let traces = Eligibility::new(s.traces, t.v.len());
        Ok(TdLambda { t, lambda: s.lambda, traces })
    }
    #[inline]
    fn start(&mut self, _clock: &Clock, _obs: usize) {
        self.traces.clear();
    }
    #[inline]
    fn update(&mut self, clock: &Clock, e: &Experience<'_>) {
        let delta = e.reward + self.t.gamma * self.t.next_value(e) - self.t.v[e.obs];
        self.t.alpha(clock, e.obs);
        self.traces.visit(e.obs);
        let decay = self.t.gamma * self.lambda;
        let mut v = std::mem::take(&mut self.t.v);
        let t = &self.t;
        self.traces.apply(&mut v, |p| t.alpha_of(clock, p) * delta, decay);
        self.t.v = v;
        self.t.td(delta);
        if e.terminated || e.truncated {
            self.traces.clear();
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
