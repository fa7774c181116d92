//! Dyna-Q (Sutton & Barto §8.2): Q-learning plus planning updates replayed
//! from a learned model.
//!
//! ```text
//! initialise Q(s, a) = q0 and Model(s, a) = none for all s, a
//! for each episode:
//!     S <- reset()
//!     repeat:
//!         A <- behaviour(S)                         (ε-greedy, softmax or UCB on Q(S, .))
//!         R, S', terminated, truncated <- step(A)
//!         Q(S, A) <- Q(S, A) + alpha [R + gamma max_a Q(S', a) - Q(S, A)]
//!                    (no bootstrap term when terminated; a truncation does bootstrap)
//!         Model(S, A) <- (R, S', terminated)        (the last outcome observed)
//!         repeat planning_steps times:
//!             (s, a) <- uniform among the pairs observed so far (agent's stream)
//!             (r, s', term) <- Model(s, a)
//!             Q(s, a) <- Q(s, a) + alpha [r + gamma max_a' Q(s', a') - Q(s, a)]
//!                        (no bootstrap term when term)
//!         S <- S'
//!     until terminated or truncated
//! ```
//!
//! The model keeps `terminated` and not `truncated`: a time limit is not
//! part of the dynamics, so a planning update from a pair last seen at a
//! truncation bootstraps. Planning updates count as visits for a learning
//! rate counted per visit, and as updates in the episode's mean |TD
//! error|. `planning_steps = 0` is Q-learning. The model has one entry per
//! pair of the table.
//!
//! ```
//! use carrot_algos::learners::{DynaQ, Settings, Simulation};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m))
//!     .seed(0)
//!     .episodes(100)
//!     .learn::<DynaQ>(&Settings { planning_steps: 5, alpha: carrot_core::Schedule::constant(0.5), ..Settings::default() })?;
//! let grade = carrot_algos::evaluation::grade::grade_q_table(&m, &out.q, None).unwrap();
//! assert!(grade.ratio.unwrap() > 0.99); // its greedy policy is optimal
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::{EnvSpec, EpisodeStats, Experience, Observe, QTable};
use rand::Rng;

use super::{LearnError, Learner, Settings, Tabular};
use crate::driver::{Agent, Clock};

/// What the model remembers of a pair: the last reward, next observation and whether it terminated.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Seen {
    reward: f64,
    next: usize,
    terminated: bool,
}

/// Dyna-Q: Q-learning with `planning_steps` model updates per real step.
#[derive(Debug, Clone)]
pub struct DynaQ {
    t: Tabular,
    planning_steps: usize,
    /// Per pair, the last outcome observed.
    model: Vec<Option<Seen>>,
    /// The pairs observed so far, in the order first seen.
    observed: Vec<usize>,
}

impl DynaQ {
    #[inline]
    fn q_update(&mut self, clock: &Clock, sa: usize, seen: Seen) {
        let bootstrap = if seen.terminated { 0.0 } else { self.t.gamma * self.t.max(seen.next) };
        let delta = seen.reward + bootstrap - self.t.q.values()[sa];
        self.t.apply(clock, sa, delta);
    }
}

impl Agent for DynaQ {
    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.t.choose(clock, obs, rng)
    }

    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, e: &Experience<'_>, rng: &mut R) {
        let sa = e.obs * self.t.actions + e.action;
        let seen = Seen { reward: e.reward, next: e.next_obs, terminated: e.terminated };
        self.q_update(clock, sa, seen);
        if self.model[sa].replace(seen).is_none() {
            self.observed.push(sa);
        }
        for _ in 0..self.planning_steps {
            let pick = self.observed[rng.random_range(0..self.observed.len())];
            if let Some(seen) = self.model[pick] {
                self.q_update(clock, pick, seen);
            }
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
        self.model.resize(self.t.q.values().len(), None);
    }
}

impl Learner for DynaQ {
    fn build(s: &Settings, spec: &EnvSpec, observe: Observe, initial: Option<QTable>) -> Result<Self, LearnError> {
        crate::learners::check_planning_steps(s.planning_steps)?;
        let t = Tabular::new(s, spec, observe, initial)?;
        let pairs = t.q.values().len();
        Ok(DynaQ { t, planning_steps: s.planning_steps, model: vec![None; pairs], observed: Vec::with_capacity(pairs) })
    }
    crate::learners::tabular::tabular_table!();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planning_steps_past_the_cap_are_refused_before_the_run() {
        let spec = EnvSpec::of(&one_state_model());
        let s = Settings { planning_steps: 1 << 62, ..Settings::default() };
        let Err(e) = DynaQ::build(&s, &spec, Observe::State, None) else { panic!("accepted") };
        assert!(e.to_string().contains("planning_steps (--planning-steps) must be in 0..=10000"), "{e}");
        let s = Settings { planning_steps: crate::learners::MAX_PLANNING_STEPS, ..Settings::default() };
        assert!(DynaQ::build(&s, &spec, Observe::State, None).is_ok());
    }

    fn one_state_model() -> carrot_core::Mdp {
        let mut b = carrot_core::MdpBuilder::new(1, 1);
        b.outcome(0, 0, carrot_core::OutcomeSpec::new(0, 1.0, 1.0)).max_steps(Some(3));
        b.build().unwrap()
    }
}
