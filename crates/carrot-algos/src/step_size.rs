//! [`StepSize`], a learning-rate schedule with its visit counts, and
//! [`TdErrors`], an episode's mean |TD error|: what the learners' Q-tables
//! ([`crate::learners::Tabular`]) and the predictors' V-tables
//! ([`crate::prediction::Values`]) share, written once.

use carrot_core::{EpisodeValue, Per, Schedule};

use crate::driver::Clock;

/// α as a schedule, with a visit count per cell when the schedule counts
/// visits (`visits:1`, the sample average), the episode's value when it is
/// counted per episode, and the last α used (for the episode's statistics).
#[derive(Debug, Clone)]
pub struct StepSize {
    schedule: Schedule,
    visits: Vec<u64>,
    /// A rate counted per episode, at the episode in hand (once per
    /// episode, not once per update).
    episode: EpisodeValue,
    last: f64,
}

impl StepSize {
    /// `schedule` over `cells` cells (pairs of a Q-table, states of a V-table).
    pub fn new(schedule: Schedule, cells: usize) -> StepSize {
        let visits = if schedule.counts_visits() { vec![0; cells] } else { Vec::new() };
        StepSize { schedule, visits, episode: EpisodeValue::new(&schedule), last: schedule.value(1) }
    }

    /// α for an update of `cell`, counting the visit when α is counted per visit.
    #[inline(always)]
    pub fn next(&mut self, clock: &Clock, cell: usize) -> f64 {
        if self.schedule.per == Per::Episode {
            self.last = self.episode.at(&self.schedule, clock.episode);
            return self.last;
        }
        let n = match self.visits.get_mut(cell) {
            Some(n) => {
                *n += 1;
                *n
            }
            None => 0,
        };
        self.last = self.schedule.at(clock.episode, clock.total_steps, n);
        self.last
    }

    /// α for `cell` at its visits so far (no visit counted).
    #[inline(always)]
    pub fn at(&self, clock: &Clock, cell: usize) -> f64 {
        self.schedule.at(clock.episode, clock.total_steps, self.visits.get(cell).copied().unwrap_or(0))
    }

    /// The last α used.
    pub fn last(&self) -> f64 {
        self.last
    }

    /// The table grew to `cells` cells: new cells start with no visit.
    pub fn grow(&mut self, cells: usize) {
        if !self.visits.is_empty() || self.schedule.counts_visits() {
            self.visits.resize(cells, 0);
        }
    }
}

/// The TD errors of an episode, for its mean |TD error|.
#[derive(Debug, Clone, Default)]
pub struct TdErrors {
    sum: f64,
    count: u64,
}

impl TdErrors {
    /// Record one TD error.
    #[inline(always)]
    pub fn record(&mut self, delta: f64) {
        self.sum += delta.abs();
        self.count += 1;
    }

    /// The episode's mean |TD error| (0 with none), counting afresh.
    pub fn take_mean(&mut self) -> f64 {
        let mean = if self.count == 0 { 0.0 } else { self.sum / self.count as f64 };
        *self = TdErrors::default();
        mean
    }
}
