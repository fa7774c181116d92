//! Evaluation: rollouts that grade by execution, and exact grading against
//! the optimum.

pub mod grade;
pub mod rollout;

pub use rollout::{evaluate, evaluate_agent, evaluate_observed, replay_actions, EvalReport, Replay, ReturnStats};
