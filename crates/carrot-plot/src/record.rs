//! Observers that collect what the pictures need from a run: the metrics
//! of each episode, and how often each state (and state-action pair) was
//! visited.

use carrot_core::{Event, Experience, Observer};

use crate::data::EpisodeMetrics;

/// Collects an [`EpisodeMetrics`] per finished episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MetricsRecorder {
    /// The episodes so far.
    pub episodes: Vec<EpisodeMetrics>,
}

impl Observer for MetricsRecorder {
    fn observe(&mut self, event: &Event) {
        if let Event::Episode(stats) = event {
            self.episodes.push(EpisodeMetrics::from(stats));
        }
    }
}

/// Counts visits: each state acted in, each (state, action) taken, and the
/// state each episode ended in. Sized for `states` x `actions` up front;
/// indices past them are not counted.
#[derive(Debug, Clone, PartialEq)]
pub struct VisitCounter {
    actions: usize,
    /// Visits per state.
    pub states: Vec<u64>,
    /// Visits per (state, action), row-major.
    pub pairs: Vec<u64>,
}

impl VisitCounter {
    /// Counters for `states` states and `actions` actions.
    pub fn new(states: usize, actions: usize) -> VisitCounter {
        VisitCounter { actions, states: vec![0; states], pairs: vec![0; states.saturating_mul(actions)] }
    }
    /// The state counts as numbers, for a heatmap.
    pub fn state_values(&self) -> Vec<f64> {
        self.states.iter().map(|&c| c as f64).collect()
    }
    /// The pair counts as numbers, for a heatmap.
    pub fn pair_values(&self) -> Vec<f64> {
        self.pairs.iter().map(|&c| c as f64).collect()
    }
}

impl Observer for VisitCounter {
    #[inline]
    fn step(&mut self, e: &Experience<'_>) {
        if let Some(c) = self.states.get_mut(e.state) {
            *c += 1;
        }
        if e.action < self.actions {
            if let Some(c) = self.pairs.get_mut(e.state * self.actions + e.action) {
                *c += 1;
            }
        }
        if e.terminated || e.truncated {
            if let Some(c) = self.states.get_mut(e.next_state) {
                *c += 1;
            }
        }
    }
}
