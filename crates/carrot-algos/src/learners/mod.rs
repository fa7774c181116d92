//! Learners.

pub mod offline;
