//! Learning on a built-in simulator (an environment with no explicit
//! model: `drone:preset=medium|large`, `drone-continuous`): the default
//! learner and budget.
//!
//! A table over a simulator's index is too large to fill in a run of
//! seconds (`drone:preset=medium`: 5.8 M pairs) or to hold at all
//! (`preset=large`: 278.7 M cells, over the table cap), so on a simulator
//! that shows features ([`carrot_core::Env::feature_space`]) the default
//! learner is [`DEFAULT_SIMULATOR_ALGORITHM`], tile-coded Q-learning over
//! them; `--algorithm` chooses another. The budget is the recipe's
//! ([`crate::recipes::SIMULATOR`]).

use crate::options::LearnOptions;

/// The learner a simulator with features learns with unless told otherwise.
pub const DEFAULT_SIMULATOR_ALGORITHM: &str = "tile-q";

/// `opts` for a run on a simulator: the default learner is
/// [`DEFAULT_SIMULATOR_ALGORITHM`] when the simulator shows features.
pub fn options_for(opts: &LearnOptions, shows_features: bool) -> LearnOptions {
    let mut opts = opts.clone();
    if opts.algorithm.is_none() && shows_features {
        opts.algorithm = Some(DEFAULT_SIMULATOR_ALGORITHM.to_string());
    }
    opts
}
