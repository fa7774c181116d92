//! Double Q-learning (van Hasselt 2010; Sutton & Barto §6.7): two tables,
//! each updated towards the other's value of its own greedy action, which
//! removes Q-learning's maximisation bias.
//!
//! ```text
//! initialise QA(s, a) = QB(s, a) = q0 for all s, a
//! for each episode:
//!     S <- reset()
//!     repeat:
//!         A <- behaviour(S) on QA(S, .) + QB(S, .)     (ε-greedy, softmax or UCB)
//!         R, S', terminated, truncated <- step(A)
//!         Z ~ U[0, 1)
//!         if Z < 0.5:
//!             A* <- argmax_a QA(S', a)                  (ties at random)
//!             QA(S, A) <- QA(S, A) + alpha [R + gamma QB(S', A*) - QA(S, A)]
//!         else:
//!             B* <- argmax_a QB(S', a)                  (ties at random)
//!             QB(S, A) <- QB(S, A) + alpha [R + gamma QA(S', B*) - QB(S, A)]
//!         (no bootstrap term, and no argmax drawn, when terminated; a truncation does bootstrap)
//!         S <- S'
//!     until terminated or truncated
//! ```
//!
//! The learned table is `(QA + QB) / 2`, kept up to date at every update;
//! the behaviour acts on it, which orders and ties the actions exactly as
//! `QA + QB` does. A given initial table starts both `QA` and `QB`. With a
//! learning rate counted per visit, a pair's count is its updates in either
//! table.
//!
//! ```
//! use carrot_algos::learners::{DoubleQ, Settings, Simulation};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(500)
//!     .learn::<DoubleQ>(&Settings { alpha: carrot_core::Schedule::constant(0.5), ..Settings::default() })?;
//! assert_eq!(out.q.greedy_first(0), 3); // right, from s1
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::{argmax_random_ties, EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::{LearnError, Learner, Settings, Tabular};
use crate::driver::{Agent, Clock};

/// Double Q-learning: two tables, the output is their mean.
#[derive(Debug, Clone)]
pub struct DoubleQ {
    /// The mean `(QA + QB) / 2`, with the rate, discount and exploration.
    t: Tabular,
    qa: Vec<f64>,
    qb: Vec<f64>,
}

impl DoubleQ {
    /// `QA` and `QB`, each `rows x actions`, row-major.
    pub fn tables(&self) -> (&[f64], &[f64]) {
        (&self.qa, &self.qb)
    }
}

impl Agent for DoubleQ {
    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.t.choose(clock, obs, rng)
    }

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, rng: &mut R) {
        let na = self.t.actions;
        let z: f64 = rng.random();
        let (own, other) = if z < 0.5 { (&mut self.qa, &self.qb) } else { (&mut self.qb, &self.qa) };
        let bootstrap = if e.terminated {
            0.0
        } else {
            let row = e.next_obs * na;
            let best = argmax_random_ties(&own[row..row + na], rng);
            self.t.gamma * other[row + best]
        };
        let sa = e.obs * na + e.action;
        let delta = e.reward + bootstrap - own[sa];
        let alpha = self.t.alpha(clock, sa);
        own[sa] += alpha * delta;
        self.t.td(delta);
        self.t.q.values_mut()[sa] = 0.5 * (self.qa[sa] + self.qb[sa]);
    }

    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.t.finish(stats);
    }

    fn rows(&self) -> Option<usize> {
        Some(self.t.rows())
    }

    fn add_row(&mut self, name: String) {
        self.t.add_row(name);
        let v = self.t.initial();
        self.qa.resize(self.t.q.values().len(), v);
        self.qb.resize(self.t.q.values().len(), v);
    }
}

impl Learner for DoubleQ {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        let t = Tabular::new(s, spec, observe, initial)?;
        let qa = t.q.values().to_vec();
        Ok(DoubleQ { qb: qa.clone(), qa, t })
    }
    crate::learners::tabular::tabular_table!();
}
