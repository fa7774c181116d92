//! [`Observer`]: how long-running work reports progress without printing.
//!
//! Learners and planners push [`Event`]s into an observer; the CLI turns them
//! into a progress bar or JSON lines. Every method has a no-op default, and
//! `()` is the observer that ignores everything.

/// Statistics of one finished episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStats {
    /// Episode number, from 0.
    pub episode: u64,
    /// Steps taken in the episode.
    pub steps: u64,
    /// Steps taken so far in the whole run.
    pub total_steps: u64,
    /// Undiscounted return.
    pub return_: f64,
    /// Discounted return.
    pub discounted_return: f64,
    /// ε in force at the end of the episode.
    pub epsilon: f64,
    /// Ended in a terminal transition.
    pub terminated: bool,
    /// Cut short by a time limit.
    pub truncated: bool,
}

/// Something that happened during a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A learner finished an episode.
    Episode(EpisodeStats),
    /// A planner finished a sweep.
    Sweep {
        /// Sweep number, from 1.
        iteration: u64,
        /// `max_s |V_new(s) - V_old(s)|`.
        residual: f64,
    },
}

/// Receives events. Implement only what you need.
pub trait Observer {
    /// Called for every event.
    fn observe(&mut self, _event: &Event) {}
}

impl Observer for () {}

impl<F: FnMut(&Event)> Observer for F {
    fn observe(&mut self, event: &Event) {
        self(event)
    }
}
