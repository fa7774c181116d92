//! [`Transition`]: one logged step of experience, the row of a training set.
//!
//! A training set is what an agent gets by calling an environment: for each
//! episode, for each time step `t`, the state it was in, the action it took
//! and what came back. Learners that work offline (from a log rather than
//! from a live environment) take a slice of these.

/// One step of one episode, as logged.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    /// The episode number (0-based).
    pub episode: u64,
    /// The time step within the episode (0-based).
    pub t: u64,
    /// The state the action was taken in.
    pub state: usize,
    /// The action taken.
    pub action: usize,
    /// The reward received.
    pub reward: f64,
    /// The state entered.
    pub next_state: usize,
    /// The percept sensed on entering, if the environment has percepts.
    pub percept: Option<usize>,
    /// The episode ended inside the MDP: no bootstrap from `next_state`.
    pub terminated: bool,
    /// The episode was cut short from outside (a time limit): bootstrap.
    pub truncated: bool,
    /// The output text of the transition ("" when none).
    pub text: String,
}
