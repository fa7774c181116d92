//! The native module of the Python package `carrot` (`carrot._carrot`).
//!
//! Python sees models ([`model::PyMdp`]), the planners ([`solve`]), the
//! learners and grading ([`learn`]), a simulator for the Gymnasium side
//! ([`sim`]) and any Gymnasium environment as a carrot [`carrot_core::Env`]
//! ([`pyenv`]). The package's Python layer (`python/carrot/`) turns
//! pymdptoolbox's and Gymnasium's shapes into these calls and holds the
//! docstrings users read.
//!
//! Long work runs with the GIL released (`Python::detach`), and the episode
//! loop's observer asks Python for pending signals between episodes, so
//! Ctrl-C stops a run within one episode (and within about 100 ms).

pub mod error;
pub mod learn;
pub mod model;
pub mod policy;
pub mod predict;
pub mod pyenv;
pub mod show;
pub mod signals;
pub mod sim;
pub mod solve;

use pyo3::prelude::*;

/// carrot's native module: use it through the `carrot` package.
#[pymodule]
fn _carrot(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // models too large for the process's memory are refused before they are sized
    carrot_lab::memory::set_core_budget();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<model::PyMdp>()?;
    m.add_class::<sim::Simulator>()?;
    m.add_class::<sim::BuiltinSimulator>()?;
    m.add_function(wrap_pyfunction!(sim::_learn_sim, m)?)?;
    m.add_function(wrap_pyfunction!(_make_any, m)?)?;
    m.add_function(wrap_pyfunction!(_simulators, m)?)?;
    m.add_function(wrap_pyfunction!(make, m)?)?;
    m.add_function(wrap_pyfunction!(builtins, m)?)?;
    m.add_function(wrap_pyfunction!(formats, m)?)?;
    m.add_function(wrap_pyfunction!(_check_size, m)?)?;
    m.add_function(wrap_pyfunction!(_identify, m)?)?;
    m.add_function(wrap_pyfunction!(solve::_solve, m)?)?;
    m.add_function(wrap_pyfunction!(solve::_solve_beliefs, m)?)?;
    m.add_function(wrap_pyfunction!(policy::_evaluate_policy, m)?)?;
    m.add_function(wrap_pyfunction!(predict::_predict, m)?)?;
    m.add_function(wrap_pyfunction!(show::_svg_grid, m)?)?;
    m.add_function(wrap_pyfunction!(show::_svg_curve, m)?)?;
    m.add("METHODS", solve::method_names())?;
    m.add(
        "PREDICTORS",
        carrot_algos::prediction::PREDICTORS
            .iter()
            .map(|p| (p.name, p.summary, p.settings.to_vec()))
            .collect::<Vec<_>>(),
    )?;
    m.add("BELIEF_METHODS", solve::belief_method_names())?;
    m.add("ALGORITHMS", carrot_algos::learners::LEARNERS.iter().map(|l| (l.name, l.summary)).collect::<Vec<_>>())?;
    // One tuple per hyperparameter (the keyword's name, its value's name, default, range, who reads it,
    // help): the Python layer validates nothing of its own and writes `carrot.learn`'s docstring from it.
    m.add(
        "HYPERPARAMETERS",
        carrot_lab::options::HYPERPARAMETERS
            .iter()
            .map(|h| (h.name, h.value_name, h.default, h.range, h.readers(), h.help))
            .collect::<Vec<_>>(),
    )?;
    m.add("EVAL_EPISODES", carrot_lab::grading::DEFAULT_EVAL_RUN_EPISODES)?;
    m.add_class::<learn::PyExperiment>()?;
    m.add_function(wrap_pyfunction!(learn::_learn_model, m)?)?;
    m.add_function(wrap_pyfunction!(learn::_learn_env, m)?)?;
    m.add_function(wrap_pyfunction!(learn::_evaluate, m)?)?;
    m.add("CarrotError", py.get_type::<error::CarrotError>())?;
    m.add("ModelError", py.get_type::<error::ModelError>())?;
    m.add("FormatError", py.get_type::<error::FormatError>())?;
    m.add("EnvironmentError", py.get_type::<error::EnvironmentError>())?;
    m.add("PlanError", py.get_type::<error::PlanError>())?;
    m.add("LearnError", py.get_type::<error::LearnError>())?;
    Ok(())
}

/// The model a built-in name (with options) or a model file names, as the
/// CLI's ENV argument with `--rewards`, `--terminal` and `--time-limit`.
#[pyfunction]
#[pyo3(signature = (spec, rewards=None, terminal=Vec::new(), time_limit=None))]
fn make(
    py: Python<'_>,
    spec: String,
    rewards: Option<std::path::PathBuf>,
    terminal: Vec<String>,
    time_limit: Option<u32>,
) -> error::Result<model::PyMdp> {
    let opts = carrot_lab::model::ModelOptions { rewards, terminal, time_limit, base_dir: None };
    // Reading a file may wait with no deadline (a FIFO no process writes): Ctrl-C still returns.
    let m = signals::watched_detached(py, move || carrot_lab::model::resolve(&spec, &opts))??;
    Ok(model::PyMdp::new(m.mdp, m.name))
}

/// What `spec` names, as `carrot.make` returns it: `(model, None)`, or
/// `(None, simulator)` where the registry builds a simulator (no model).
#[pyfunction]
#[pyo3(signature = (spec, rewards, terminal, time_limit))]
fn _make_any(
    py: Python<'_>,
    spec: String,
    rewards: Option<std::path::PathBuf>,
    terminal: Vec<String>,
    time_limit: Option<u32>,
) -> error::Result<(Option<model::PyMdp>, Option<sim::BuiltinSimulator>)> {
    let opts = carrot_lab::model::ModelOptions { rewards, terminal, time_limit, base_dir: None };
    let r = signals::watched_detached(py, move || carrot_lab::model::resolve_env(&spec, &opts))??;
    Ok(match r {
        carrot_lab::model::Resolved::Model(m) => (Some(model::PyMdp::new(m.mdp, m.name)), None),
        carrot_lab::model::Resolved::Simulator(s) => (None, Some(sim::BuiltinSimulator { sim: *s })),
    })
}

/// The built-ins that are simulators only (no explicit model: `drone-continuous`).
#[pyfunction]
fn _simulators() -> Vec<&'static str> {
    carrot_envs::registry::builtins()
        .iter()
        .filter(|b| b.forms == carrot_envs::registry::Forms::Simulator)
        .map(|b| b.name)
        .collect()
}

/// The built-in environments: (name, summary, options) as `carrot envs` lists them.
#[pyfunction]
fn builtins() -> Vec<(&'static str, &'static str, &'static str)> {
    carrot_envs::registry::builtins().iter().map(|b| (b.name, b.summary, b.options)).collect()
}

/// The model formats: (name, extensions, summary, writable).
#[pyfunction]
fn formats() -> Vec<(&'static str, Vec<&'static str>, &'static str, bool)> {
    carrot_formats::FORMATS.iter().map(|f| (f.name, f.extensions.to_vec(), f.summary, f.write.is_some())).collect()
}

/// Whether a model of `states` x `actions` fits carrot's caps
/// (`carrot_core::mdp::check_size`: at most `MAX_STATES` states and
/// `CARROT_MAX_MODEL_PAIRS` pairs): `carrot.ModelError` if not. The Python
/// layer asks before it stages any array for the model.
#[pyfunction]
fn _check_size(states: usize, actions: usize) -> error::Result<()> {
    carrot_core::mdp::check_size(states, actions)?;
    Ok(())
}

/// The built-in whose model has `model`'s dynamics, if it has a recipe
/// (`carrot_lab::recipes::identify`): `"Taxi-v4"`, `"frozen-lake:slippery=false"`...
#[pyfunction]
fn _identify(model: &model::PyMdp) -> Option<&'static str> {
    carrot_lab::recipes::identify(&model.mdp)
}
