//! [`TimeAware`]: an environment whose observations carry the clock, so
//! that a table over them learns `Q_t(s, a)`, the values of a time limit's
//! time-dependent optimum, with any tabular learner unchanged.
//!
//! Under a time limit of `H` steps the observation of state (or percept)
//! `o` of `N` after `t` steps is the index `t * N + o`, `t` in `0..H` (the
//! steps taken; `H - t` steps are left): `H * N` observations in all, the
//! rows of a time-aware [`QTable`] in the same order. The
//! step that reaches the limit ends the episode as *terminated*: in the
//! model with the clock in its states, running out of time is an end (the
//! value of no steps left is 0), so a learner does not bootstrap there; its
//! next observation is the last layer's, never acted in.
//!
//! The clock may count only the last `L` steps ([`TimeAware::layered`]):
//! then the observation is `l * N + o` with `l = max(t - (H - L), 0)`,
//! layer 0 standing for every step with `L` or more steps left, and layer
//! `l >= 1` for `L - l` steps left. Layer 0 learns from most steps, as a
//! table over states alone does, and the last `L - 1` steps, where the time
//! left changes what is best, each have their own. The table learned is
//! written out per step all the same ([`TimeAware::table`] copies layer 0
//! into every step before the last `L - 1`), so its layout does not depend
//! on `L`.

use rand::Rng;

use crate::env::{Env, EnvSpec, Observe, Reset, Step};
use crate::error::EnvError;
use crate::names::Names;
use crate::qtable::{check_shape, QTable, TableError};

/// Why an environment cannot be made time-aware.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TimeAwareError {
    /// No time limit: no clock to observe.
    #[error("learning that knows the clock needs a time limit, and the environment has none (give --time-limit N)")]
    NoTimeLimit,
    /// The environment does not count its observations.
    #[error("learning that knows the clock needs an environment that counts its states")]
    Uncounted,
    /// A table learned in the environment does not have its shape.
    #[error("the table learned has another shape than the time-aware observations: {0}")]
    Table(#[source] TableError),
    /// The table over (steps, observations) is past the cap on cells.
    #[error("a time-aware table of {horizon} steps x {observations} observations: {source}")]
    TooLarge {
        /// The horizon.
        horizon: u32,
        /// Observations per step.
        observations: usize,
        /// The cap's error.
        #[source]
        source: TableError,
    },
}

/// `env` with the steps taken in its observations (see the module
/// documentation). Built off ([`TimeAware::off`]) it passes everything
/// through unchanged, so that one run can be either without a second type.
#[derive(Debug, Clone)]
pub struct TimeAware<E> {
    env: E,
    spec: EnvSpec,
    /// Observations per step (`N`); 0 when off.
    per_step: usize,
    horizon: u32,
    /// Layers `L` (the last `L - 1` steps have their own; `L = H`: every step).
    layers: u32,
    /// Rewrite the percept (observing percepts) rather than the state.
    percept: bool,
    t: u32,
    on: bool,
}

impl<E: Env> TimeAware<E> {
    /// `env` observed with its clock, under its spec's time limit, for a
    /// learner that observes `observe`. Its spec counts `H * N`
    /// observations (each layer named as the environment names its
    /// observations, when it does) and
    /// shows no features (the clock is in the index only).
    pub fn new(env: E, observe: Observe) -> Result<TimeAware<E>, TimeAwareError> {
        let limit = env.spec().max_steps;
        TimeAware::with_limit(env, limit, observe)
    }

    /// [`TimeAware::new`] under `limit` steps per episode instead of the
    /// spec's (as [`crate::TimeLimit::with_limit`]; `None` is an error).
    pub fn with_limit(env: E, limit: Option<u32>, observe: Observe) -> Result<TimeAware<E>, TimeAwareError> {
        TimeAware::layered(env, limit, None, observe)
    }

    /// [`TimeAware::with_limit`] with a clock of `layers` layers (`None`, or
    /// more than the limit: one per step); see the module documentation.
    /// The observations are `L * N`; the table written out still has one
    /// layer per step.
    pub fn layered(
        env: E,
        limit: Option<u32>,
        layers: Option<u32>,
        observe: Observe,
    ) -> Result<TimeAware<E>, TimeAwareError> {
        let inner = env.spec();
        let horizon = limit.filter(|&h| h > 0).ok_or(TimeAwareError::NoTimeLimit)?;
        let layers = layers.unwrap_or(horizon).clamp(1, horizon);
        let percept = observe == Observe::Percept && inner.percepts.is_some();
        let per_step = observe.count(inner).ok_or(TimeAwareError::Uncounted)?;
        // The table written out has a layer per step: that is the shape to check.
        check_shape((horizon as usize).saturating_mul(per_step), inner.actions.max(1))
            .map_err(|source| TimeAwareError::TooLarge { horizon, observations: per_step, source })?;
        let rows = (layers as usize).saturating_mul(per_step);
        check_shape(rows, inner.actions.max(1)).map_err(|source| TimeAwareError::TooLarge {
            horizon,
            observations: per_step,
            source,
        })?;
        let mut spec = inner.clone();
        spec.max_steps = Some(horizon);
        let names = |names: &Names| -> Names {
            if names.is_empty() {
                return Names::default();
            }
            (0..layers).flat_map(|_| names.iter().cloned()).collect::<Vec<_>>().into()
        };
        if percept {
            spec.percepts = Some(rows);
            spec.percept_names = names(&inner.percept_names);
        } else {
            spec.states = Some(rows);
            spec.state_names = names(&inner.state_names);
        }
        Ok(TimeAware { env, spec, per_step, horizon, layers, percept, t: 0, on: true })
    }

    /// `env` unchanged: observations, flags and features pass through.
    pub fn off(env: E) -> TimeAware<E> {
        let spec = env.spec().clone();
        TimeAware { env, spec, per_step: 0, horizon: 0, layers: 0, percept: false, t: 0, on: false }
    }

    /// The horizon when on (`None`: off).
    pub fn horizon(&self) -> Option<u32> {
        self.on.then_some(self.horizon)
    }

    /// `q`, learned over this environment's observations, as the
    /// time-aware table it is ([`QTable::with_horizon`]); unchanged when off.
    /// With fewer layers than steps, layer 0 is copied into every step
    /// before the last `L - 1`.
    pub fn table(&self, q: QTable) -> Result<QTable, TimeAwareError> {
        let Some(h) = self.horizon() else {
            return Ok(q);
        };
        let (n, a) = (self.per_step, q.actions());
        let want = self.layers as usize * n;
        if q.rows() != want {
            return Err(TimeAwareError::Table(TableError::Values { rows: want, actions: a, found: q.values().len() }));
        }
        if self.layers == h {
            return q.with_horizon(h).map_err(TimeAwareError::Table);
        }
        let mut values = Vec::with_capacity(h as usize * n * a);
        let mut names = Vec::with_capacity(h as usize * n);
        for t in 0..h {
            let first = self.layer(t) * n;
            values.extend_from_slice(&q.values()[first * a..(first + n) * a]);
            names.extend_from_slice(&q.row_names()[first..first + n]);
        }
        QTable::from_values(h as usize * n, a, values, names, q.action_names().to_vec())
            .and_then(|q| q.with_horizon(h))
            .map_err(TimeAwareError::Table)
    }

    /// The layer of step `t`: `max(t - (H - L), 0)`, at most `L - 1`.
    #[inline]
    fn layer(&self, t: u32) -> usize {
        t.saturating_sub(self.horizon - self.layers).min(self.layers.saturating_sub(1)) as usize
    }

    /// The observation of `o` after `t` steps: `l * N + o` for its layer
    /// `l` (`t` itself with a layer per step).
    #[inline]
    pub fn index(&self, t: u32, o: usize) -> usize {
        self.layer(t) * self.per_step + o
    }

    /// Pass observations through unchanged from now on (`false`), or add
    /// the clock again (`true`; only for one built on): to run a time-aware
    /// table's own policy, which reads the clock itself, in the same
    /// environment. The spec stays the time-aware one.
    pub fn set_clock(&mut self, on: bool) {
        self.on = on && self.per_step > 0;
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.env
    }

    /// Unwrap.
    pub fn into_inner(self) -> E {
        self.env
    }
}

impl<E: Env> Env for TimeAware<E> {
    fn spec(&self) -> &EnvSpec {
        if self.on {
            &self.spec
        } else {
            self.env.spec()
        }
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Reset, EnvError> {
        // At t = 0 the index is the observation itself.
        self.t = 0;
        self.env.reset(rng)
    }

    #[inline(always)]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Result<Step, EnvError> {
        let mut step = self.env.step(action, rng)?;
        if !self.on {
            return Ok(step);
        }
        self.t = self.t.saturating_add(1);
        if self.t >= self.horizon {
            step.terminated = true;
            step.truncated = false;
        }
        if self.percept {
            step.percept = step.percept.map(|p| self.index(self.t, p));
        } else {
            step.state = self.index(self.t, step.state);
        }
        Ok(step)
    }

    #[inline]
    fn text(&self) -> &str {
        self.env.text()
    }

    fn feature_space(&self) -> Option<&crate::FeatureSpace> {
        if self.on {
            None
        } else {
            self.env.feature_space()
        }
    }

    #[inline]
    fn features(&self, out: &mut [f64]) {
        if !self.on {
            self.env.features(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{seeded, MdpBuilder, MdpEnv, OutcomeSpec, TimeLimit};

    /// A ring of 3 states, one action moving on by one, under a limit of 4.
    fn ring() -> crate::Mdp {
        let mut b = MdpBuilder::new(3, 1);
        for s in 0..3 {
            b.outcome(s, 0, OutcomeSpec::new((s + 1) % 3, 1.0, 1.0));
        }
        b.state_names(vec!["a".into(), "b".into(), "c".into()]).max_steps(Some(4));
        b.build().unwrap()
    }

    #[test]
    fn the_observation_after_t_steps_is_t_times_the_states_plus_the_state() {
        let m = ring();
        let env = TimeAware::new(MdpEnv::new(&m), Observe::State).unwrap();
        assert_eq!(env.spec().states, Some(12));
        assert_eq!(env.spec().state_names[4], "b");
        let mut env = TimeLimit::new(env);
        let mut rng = seeded(0);
        for _ in 0..2 {
            assert_eq!(env.reset(&mut rng).unwrap().state, 0);
            let mut seen = Vec::new();
            loop {
                let st = env.step(0, &mut rng).unwrap();
                let inner = env.inner().inner().state();
                // the index is t * S + s, and it decodes back
                let t = seen.len() + 1;
                assert_eq!(st.state, t.min(3) * 3 + inner, "step {t}");
                assert_eq!((st.state % 3, st.state / 3), (inner, t.min(3)));
                seen.push(st.state);
                if st.terminated || st.truncated {
                    // the limit is an end of the clocked model, not a cut
                    assert!(st.terminated && !st.truncated && t == 4);
                    break;
                }
            }
            assert_eq!(seen, [4, 8, 9, 10]);
        }
        // off, nothing changes
        let mut off = TimeLimit::new(TimeAware::off(MdpEnv::new(&m)));
        off.reset(&mut rng).unwrap();
        assert_eq!(off.spec().states, Some(3));
        let states: Vec<_> = (0..4).map(|_| off.step(0, &mut rng).unwrap()).collect();
        assert_eq!(states.iter().map(|s| s.state).collect::<Vec<_>>(), [1, 2, 0, 1]);
        assert!(states[3].truncated && !states[3].terminated);
    }

    #[test]
    fn a_clock_of_fewer_layers_shares_the_first_and_writes_every_step() {
        let m = ring();
        // H = 4, L = 2: steps 0..=2 are layer 0 (2 or more steps left), step 3 layer 1
        let env = TimeAware::layered(MdpEnv::new(&m), Some(4), Some(2), Observe::State).unwrap();
        assert_eq!(env.spec().states, Some(6));
        assert_eq!((0..5).map(|t| env.index(t, 1)).collect::<Vec<_>>(), [1, 1, 1, 4, 4]);
        let q = QTable::from_values(6, 1, (0..6).map(f64::from).collect(), vec![], vec![]).unwrap();
        let full = env.table(q).unwrap();
        assert_eq!((full.horizon(), full.rows()), (Some(4), 12));
        assert_eq!(full.values(), [0., 1., 2., 0., 1., 2., 0., 1., 2., 3., 4., 5.]);
        assert_eq!(full.get(full.row_at(3, 2), 0), 5.0);
    }

    #[test]
    fn no_time_limit_and_too_large_are_errors() {
        let mut m = ring();
        m.set_max_steps(None);
        assert_eq!(TimeAware::new(MdpEnv::new(&m), Observe::State).unwrap_err(), TimeAwareError::NoTimeLimit);
        m.set_max_steps(Some(u32::MAX));
        assert!(matches!(
            TimeAware::new(MdpEnv::new(&m), Observe::State).unwrap_err(),
            TimeAwareError::TooLarge { .. }
        ));
    }
}
