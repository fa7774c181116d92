//! carrot's algorithms: planners (explicit models), learners (sampled
//! experience) and evaluation (rollouts and exact grading), all acting
//! through one episode loop ([`driver::run_episodes`]).
//!
//! Algorithms never depend on concrete environments: they take an
//! [`carrot_core::Mdp`] or any [`carrot_core::Env`].

pub mod driver;
pub mod evaluation;
pub mod learners;
pub mod planners;
pub mod pomdp;
