//! [`Policy`]: a rule that picks an action for an observation.

use rand::Rng;

use crate::qtable::QTable;

/// Picks an action for observation `obs` at time step `t` of an episode.
pub trait Policy {
    /// The action to take.
    fn action<R: Rng + ?Sized>(&self, obs: usize, t: usize, rng: &mut R) -> usize;
}

/// The greedy policy of a Q-table, ties broken at random; a time-aware
/// table ([`QTable::with_horizon`]) reads the row of step `t`.
impl Policy for QTable {
    #[inline]
    fn action<R: Rng + ?Sized>(&self, obs: usize, t: usize, rng: &mut R) -> usize {
        self.greedy(self.row_at(t, obs), rng)
    }
}

/// A deterministic stationary policy: one action per state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TabularPolicy(pub Vec<usize>);

impl Policy for TabularPolicy {
    #[inline]
    fn action<R: Rng + ?Sized>(&self, obs: usize, _t: usize, _rng: &mut R) -> usize {
        self.0[obs]
    }
}

/// A deterministic policy that depends on the time step (finite horizons):
/// `actions[t][s]`; past the last step the last row is used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TimedPolicy(pub Vec<Vec<usize>>);

impl Policy for TimedPolicy {
    #[inline]
    fn action<R: Rng + ?Sized>(&self, obs: usize, t: usize, _rng: &mut R) -> usize {
        let row = t.min(self.0.len().saturating_sub(1));
        self.0[row][obs]
    }
}

/// Uniformly random actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RandomPolicy(pub usize);

impl Policy for RandomPolicy {
    #[inline]
    fn action<R: Rng + ?Sized>(&self, _obs: usize, _t: usize, rng: &mut R) -> usize {
        rng.random_range(0..self.0)
    }
}
