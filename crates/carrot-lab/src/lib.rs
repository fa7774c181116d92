//! What one run of carrot is: recipes, settings, training, grading and
//! experiment grids, shared by the CLI and the Python package.
//!
//! * [`model::resolve`]: a registry name with options or a model file, as a [`model::Model`].
//! * [`LearnOptions`] and [`learn`]: `carrot learn`'s run, bit for bit.
//! * [`evaluate`]: `carrot eval --json`'s object.
//! * [`prediction::predict`]: `carrot predict`'s runs and sweeps.
//! * [`experiment`]: `carrot compare`'s grids, run by run.
//! * [`recipes`], [`options`], [`training`], [`grading`]: the pieces they are made of.
//!
//! ```
//! let model = carrot_lab::model::resolve("delivery-grid", &Default::default()).unwrap();
//! let opts = carrot_lab::LearnOptions { episodes: Some(50), ..Default::default() };
//! let learned = carrot_lab::learn(&model, &opts, 0).unwrap();
//! assert_eq!(learned.episodes.len(), 50);
//! let eval = carrot_lab::evaluate(&model, &learned.q, 100, 0).unwrap();
//! assert!(eval["mean_return"].is_number());
//! ```
//!
//! This crate never prints and knows nothing of terminals or exit codes; its
//! errors are one enum, [`LabError`], whose [`LabError::kind`] says what
//! class of failure each is.

#![warn(missing_docs)]

pub mod delivery;
pub mod error;
pub mod experiment;
pub mod grading;
pub mod memory;
pub mod model;
pub mod options;
pub mod planning;
pub mod policy;
pub mod pomdp;
pub mod prediction;
pub mod recipes;
pub mod simulator;
pub mod training;

use carrot_core::{Observer, QTable};
use carrot_formats::metrics::EpisodeMetrics;

pub use error::{ErrorKind, LabError};
pub use grading::evaluate;
pub use model::Model;
pub use options::{LearnOptions, LearnerOptions};

/// What [`learn`] produced.
#[derive(Debug, Clone)]
pub struct Learned {
    /// The learned table (the bytes `carrot learn --out` writes for the same options and seed).
    pub q: QTable,
    /// Every episode's metrics, the rows of `carrot learn --metrics`.
    pub episodes: Vec<EpisodeMetrics>,
    /// The run's summary: the object `carrot learn --json` prints (metadata,
    /// evaluation, grade, coverage, seconds), without the names of files.
    pub summary: serde_json::Value,
}

/// Learn on `model` with `opts` and `seed` (which stands for `opts.seed`):
/// the run of `carrot learn MODEL --seed SEED` with the same options, which
/// gives the bit-identical table.
pub fn learn(model: &Model, opts: &LearnOptions, seed: u64) -> Result<Learned, LabError> {
    learn_observed(model, opts, seed, &mut ())
}

/// [`learn`], with an observer that sees every event and can stop the run
/// (an interrupted run is [`LabError::Interrupted`]).
pub fn learn_observed<P: Observer>(
    model: &Model,
    opts: &LearnOptions,
    seed: u64,
    observer: &mut P,
) -> Result<Learned, LabError> {
    // The time limit is the model's as well, as when the command line loads a model with --time-limit.
    let limited;
    let mdp = match opts.time_limit {
        Some(limit) => {
            let mut m = (*model.mdp).clone();
            m.set_max_steps(if limit == 0 { None } else { Some(limit) });
            limited = m;
            &limited
        }
        None => model.mdp.as_ref(),
    };
    let plan = training::Plan::new(opts, &model.name, Some(mdp), &carrot_core::EnvSpec::of(mdp))?;
    let files = training::Outputs { record: true, ..Default::default() };
    let run = training::run_seed(plan.model_env(mdp), Some(mdp), &plan, &files, seed, observer)?;
    let summary = run.json(&plan, Some(mdp));
    Ok(Learned { q: run.outcome.q, episodes: run.episodes, summary })
}
