//! Evaluation: rollouts and exact grading.

pub mod grade;
