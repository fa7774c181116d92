//! `carrot learn --from LOG`: offline learning from a training set (in progress).

use crate::app::LearnArgs;
use crate::error::{CliError, Result};

/// How to learn from a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum OfflineMethod {
    /// Batch Q-learning: replay the log until the Q-values stop changing.
    #[default]
    Batch,
    /// Certainty equivalence: the maximum-likelihood model from the counts, then value iteration.
    Model,
}

pub fn run(_args: &LearnArgs) -> Result<()> {
    Err(CliError::runtime("not yet implemented"))
}
