//! Errors of the core: a model that breaks an invariant, an environment that fails.

use thiserror::Error;

/// A model that breaks one of [`crate::Mdp`]'s invariants.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// No states or no actions.
    #[error("a model needs at least one state and one action (found {states} states, {actions} actions)")]
    Empty {
        /// States given.
        states: usize,
        /// Actions given.
        actions: usize,
    },
    /// More states or pairs than the flat layout can index.
    #[error("model too large: {states} states x {actions} actions (at most 2^31-1 states)")]
    TooLarge {
        /// States given.
        states: usize,
        /// Actions given.
        actions: usize,
    },
    /// More (state, action) pairs than the cap in force ([`crate::limits::MAX_PAIRS`]).
    #[error(
        "model too large: {states} states x {actions} actions is more than the cap of {cap} pairs \
         (MAX_PAIRS); raise it with {}=N",
        crate::limits::MAX_PAIRS_VAR
    )]
    TooManyPairs {
        /// States given.
        states: usize,
        /// Actions given.
        actions: usize,
        /// The cap in force.
        cap: usize,
    },
    /// A model whose size cannot fit in the memory the process may use
    /// ([`crate::limits::set_memory_budget`]).
    #[error(
        "{what} needs at least {} of memory, and the process may use {} (what the system, the \
         address-space limit and the cgroup leave)",
        crate::limits::mib(*need),
        crate::limits::mib(*have)
    )]
    OutOfMemory {
        /// What is sized (`3 states x 2 actions`).
        what: String,
        /// Bytes needed at least.
        need: u128,
        /// Bytes the process may use.
        have: u128,
    },
    /// A state index past the end.
    #[error("{what} is state {state}, but the model has states 0..{states}")]
    StateOutOfRange {
        /// What held the index.
        what: String,
        /// The index.
        state: usize,
        /// Number of states.
        states: usize,
    },
    /// A percept index past the end.
    #[error("percept {percept} is out of range: the model has percepts 0..{percepts}")]
    PerceptOutOfRange {
        /// The index.
        percept: usize,
        /// Number of percepts.
        percepts: usize,
    },
    /// A probability that is NaN, infinite or outside [0, 1].
    #[error("state {state}, action {action}: probability {prob} is not in [0, 1]")]
    BadProbability {
        /// State.
        state: usize,
        /// Action.
        action: usize,
        /// The probability.
        prob: f64,
    },
    /// The outcomes of a pair do not sum to 1.
    #[error("state {state}, action {action}: probabilities sum to {sum}, expected 1 (within 1e-9)")]
    ProbabilitiesDoNotSumToOne {
        /// State.
        state: usize,
        /// Action.
        action: usize,
        /// Their sum.
        sum: f64,
    },
    /// Non-terminal pairs with no outcome.
    #[error("{} (state, action) pairs have no transition and their state is not terminal: {}", .0.len(), fmt_pairs(.0))]
    MissingPairs(Vec<(usize, usize)>),
    /// A NaN or infinite reward.
    #[error("state {state}, action {action}: reward is not a finite number")]
    NonFiniteReward {
        /// State.
        state: usize,
        /// Action.
        action: usize,
    },
    /// Start distribution empty or not summing to 1.
    #[error("the start distribution must be non-negative and sum to 1 (found {0})")]
    StartDistribution(f64),
    /// The start distribution puts the agent in a terminal state, where no
    /// action can be taken.
    #[error("start state {state} is terminal: an episode starting there could take no action")]
    TerminalStart {
        /// The state.
        state: usize,
    },
    /// Discount outside [0, 1].
    #[error("the discount must be in [0, 1], found {0}")]
    Discount(f64),
    /// The wrong number of names.
    #[error("expected {expected} {what} names, found {found}")]
    NameCount {
        /// What is named.
        what: &'static str,
        /// How many there should be.
        expected: usize,
        /// How many there are.
        found: usize,
    },
    /// Two states or actions share a name.
    #[error("{what} name {name:?} is used twice")]
    DuplicateName {
        /// What is named.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// Arrays of the wrong shape.
    #[error("{0}")]
    Shape(String),
}

fn fmt_pairs(pairs: &[(usize, usize)]) -> String {
    let shown: Vec<String> = pairs.iter().take(20).map(|(s, a)| format!("({s}, {a})")).collect();
    let more = if pairs.len() > 20 { format!(" and {} more", pairs.len() - 20) } else { String::new() };
    format!("{}{}", shown.join(" "), more)
}

/// A failure of an environment while it is being run (a crashed program, a
/// broken message). Models in memory never fail.
#[derive(Debug, Error)]
#[error("{message}")]
pub struct EnvError {
    /// What went wrong, with its context.
    pub message: String,
}

impl EnvError {
    /// An error with this message.
    pub fn new(message: impl Into<String>) -> EnvError {
        EnvError { message: message.into() }
    }
}
