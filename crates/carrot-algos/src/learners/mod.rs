//! Learners: algorithms that learn a Q-table from sampled experience.
//!
//! * [`qlearning`]: Q-learning, exactly the refresher's algorithm.
//! * [`offline`]: learning from a logged training set.

pub mod offline;
pub mod qlearning;

pub use qlearning::{Budget, DecayPer, LearnError, LearnOutcome, QLearning};
