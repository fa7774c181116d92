//! `carrot.learn`, `carrot.evaluate` and the experiment grid: `carrot_lab`'s
//! runs (the CLI's recipes, defaults and files), with numpy arrays out.
//!
//! Options come from Python as one JSON object whose keys are `carrot
//! learn`'s flags with `_` for `-` ([`carrot_lab::LearnOptions`]): nothing
//! here knows a default.

use std::path::PathBuf;
use std::sync::Arc;

use carrot_core::QTable;
use carrot_formats::metrics::{EpisodeMetrics, METRICS_COLUMNS};
use carrot_lab::experiment::Experiment;
use carrot_lab::{LearnOptions, Model};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::PyMdp;
use crate::pyenv::{Interrupt, PyEnv};
use crate::signals::{watched, StopFlag};

/// `LearnOptions` from the JSON object the Python layer built from keywords.
pub(crate) fn options(json: &str) -> Result<LearnOptions> {
    serde_json::from_str(json).map_err(|e| Error::Argument(format!("learn options: {}", options_error(json, &e))))
}

/// What is wrong with the options' JSON: a non-finite number (Python's
/// `json.dumps` writes `NaN` and `Infinity`, which JSON has not) is named
/// with its option, other errors are serde_json's.
fn options_error(json: &str, e: &serde_json::Error) -> String {
    let line = json.lines().nth(e.line().saturating_sub(1)).unwrap_or("");
    let at = line.char_indices().nth(e.column().saturating_sub(1)).map_or("", |(i, _)| &line[i..]);
    let found = ["NaN", "-Infinity", "Infinity"].into_iter().find(|t| at.starts_with(t));
    match found {
        Some(t) => {
            let before = &line[..line.len() - at.len()];
            let negative = before.ends_with('-');
            let key = before.rsplit_once("\":").and_then(|(k, _)| k.rsplit_once('"')).map_or("an option", |(_, k)| k);
            let value = match t {
                "NaN" => "nan",
                "Infinity" if !negative => "inf",
                _ => "-inf",
            };
            format!("{key} must be a finite number, found {value}")
        }
        None => e.to_string(),
    }
}

/// A run's error in Python's words: the errors whose text names a flag of
/// `carrot learn` name the keyword of `carrot.learn` instead (chosen by
/// variant, never by text); every other error is itself.
pub(crate) fn in_python_words(e: carrot_lab::LabError) -> Error {
    use carrot_lab::LabError as E;
    match e {
        E::Schedule { flag, source } => Error::Argument(format!("{flag}=: {source}")),
        E::NoTimeLimit => Error::Argument(
            "this model has no terminal state, so an episode without a time limit never ends: give time_limit=N".into(),
        ),
        E::StartNeedsModel => {
            Error::Argument("start='uniform' or 'exploring' needs an explicit model (a carrot.Mdp or a file)".into())
        }
        E::EmptyBudget => Error::Argument("steps= must be at least 1".into()),
        E::Unread { name, why } => Error::Argument(format!("{name}= {why}")),
        e => Error::Lab(e),
    }
}

/// The model behind a Python `Mdp`, under the name that picks its recipe.
fn lab_model(m: &PyMdp) -> Model {
    Model { mdp: std::sync::Arc::clone(&m.mdp), name: m.spec.clone() }
}

/// A Q-table as an S x A numpy array (H x S x A, `q[t, s, a]`, for a time-aware one).
fn q_array<'py>(py: Python<'py>, q: &QTable) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_slice(py, q.values());
    Ok(match q.horizon() {
        Some(h) => flat.reshape([h as usize, q.states(), q.actions()])?.into_any(),
        None => flat.reshape([q.rows(), q.actions()])?.into_any(),
    })
}

/// The metrics, one numpy array per column of `carrot learn --metrics`.
fn metrics_dict<'py>(py: Python<'py>, rows: &[EpisodeMetrics]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: fn(&EpisodeMetrics) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    for name in METRICS_COLUMNS {
        match name {
            "episode" => d.set_item(name, PyArray1::from_vec(py, rows.iter().map(|m| m.episode).collect()))?,
            "return" => d.set_item(name, col(|m| m.return_))?,
            "length" => d.set_item(name, PyArray1::from_vec(py, rows.iter().map(|m| m.length).collect()))?,
            "epsilon" => d.set_item(name, col(|m| m.epsilon))?,
            "alpha" => d.set_item(name, col(|m| m.alpha))?,
            "mean_abs_td" => d.set_item(name, col(|m| m.mean_abs_td))?,
            "terminated" => d.set_item(name, PyArray1::from_vec(py, rows.iter().map(|m| m.terminated).collect()))?,
            "truncated" => d.set_item(name, PyArray1::from_vec(py, rows.iter().map(|m| m.truncated).collect()))?,
            "greedy_value" => d.set_item(name, col(|m| m.greedy_value.unwrap_or(f64::NAN)))?,
            // NaN where the episode took no action (it began in a terminal state).
            "first_action" => d.set_item(name, col(|m| m.first_action.map_or(f64::NAN, |a| a as f64)))?,
            _ => {}
        }
    }
    Ok(d)
}

pub(crate) fn learned_dict<'py>(
    py: Python<'py>,
    seed: u64,
    q: &QTable,
    rows: &[EpisodeMetrics],
    summary: &serde_json::Value,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("seed", seed)?;
    d.set_item("q", q_array(py, q)?)?;
    d.set_item("metrics", metrics_dict(py, rows)?)?;
    d.set_item("summary", summary.to_string())?;
    Ok(d)
}

/// Learn on an explicit model, one run per seed (in parallel, each the run
/// `carrot learn --seed SEED` makes): a list of dicts with `seed`, `q`,
/// `metrics` and `summary` (JSON text).
#[pyfunction]
pub fn _learn_model<'py>(
    py: Python<'py>,
    model: &PyMdp,
    options_json: &str,
    seeds: Vec<u64>,
) -> Result<Vec<Bound<'py, PyDict>>> {
    let opts = options(options_json)?;
    let m = lab_model(model);
    let runs = watched(py, |stop| {
        let one = |&seed: &u64| carrot_lab::learn_observed(&m, &opts, seed, &mut StopFlag(stop));
        match seeds.as_slice() {
            // one seed runs on the watched thread itself, no pool in between
            [seed] => vec![one(seed)],
            _ => seeds.par_iter().map(one).collect::<Vec<_>>(),
        }
    })?;
    let mut out = Vec::with_capacity(runs.len());
    for (seed, r) in seeds.iter().zip(runs) {
        let l = r.map_err(in_python_words)?;
        out.push(learned_dict(py, *seed, &l.q, &l.episodes, &l.summary)?);
    }
    Ok(out)
}

/// Learn in a Gymnasium environment with Discrete spaces, in process: the
/// loop calls its `reset` and `step` with the GIL held. `model`, when the
/// environment publishes one (its `P`, or a carrot environment's model),
/// picks the recipe: that of the built-in with the same dynamics
/// (`carrot_lab::recipes::identify`), else the one `name` names.
#[pyfunction]
#[pyo3(signature = (env, name, states, actions, time_limit, options_json, seed, model=None))]
#[allow(clippy::too_many_arguments)]
pub fn _learn_env<'py>(
    py: Python<'py>,
    env: Bound<'py, PyAny>,
    name: &str,
    states: usize,
    actions: usize,
    time_limit: Option<u32>,
    options_json: &str,
    seed: u64,
    model: Option<PyRef<'py, PyMdp>>,
) -> Result<Bound<'py, PyDict>> {
    let opts = options(options_json)?;
    let name = model.as_ref().and_then(|m| carrot_lab::recipes::identify(&m.mdp)).unwrap_or(name);
    let mut env = PyEnv::new(env, states, actions, 1.0, time_limit, seed)?;
    let spec = carrot_core::Env::spec(&env).clone();
    let plan = carrot_lab::training::Plan::new(&opts, name, None, &spec).map_err(in_python_words)?;
    let files = carrot_lab::training::Outputs { record: true, ..Default::default() };
    let mut interrupt = Interrupt::default();
    let r = carrot_lab::training::run_seed(&mut env, None, &plan, &files, seed, &mut interrupt);
    if let Some(e) = env.take_error().or_else(|| interrupt.take()) {
        return Err(Error::Python(e));
    }
    let r = r?;
    let summary = r.json(&plan, None);
    Ok(learned_dict(py, seed, &r.outcome.q, &r.episodes, &summary)?)
}

/// Run a greedy evaluation and the exact grade of `q` on `model`: the
/// object `carrot eval --json` prints, as JSON text.
#[pyfunction]
pub fn _evaluate(
    py: Python<'_>,
    model: &PyMdp,
    q: numpy::PyReadonlyArray2<'_, f64>,
    episodes: u64,
    seed: u64,
) -> Result<String> {
    let (rows, cols) = q.as_array().dim();
    let m = &model.mdp;
    let table = QTable::from_values(
        rows,
        cols,
        q.as_array().iter().copied().collect(),
        m.state_names().iter().take(rows).cloned().collect::<Vec<_>>(),
        m.action_names().to_vec(),
    )
    .map_err(|e| Error::Argument(format!("q: {e}")))?;
    let lm = lab_model(model);
    let v =
        watched(py, |stop| carrot_lab::grading::evaluate_observed(&lm, &table, episodes, seed, &mut StopFlag(stop)))??;
    Ok(v.to_string())
}

/// An experiment grid (`carrot compare`'s EXPERIMENT.toml, or its JSON
/// form), run by run: what `carrot.experiments.run` drives locally or on Ray.
#[pyclass(name = "Experiment", module = "carrot._carrot", frozen)]
pub struct PyExperiment {
    experiment: Arc<Experiment>,
}

#[pymethods]
impl PyExperiment {
    /// Read a grid from TOML text (relative paths against `base_dir`).
    #[staticmethod]
    fn from_toml(text: &str, name: &str, base_dir: PathBuf) -> Result<PyExperiment> {
        Ok(PyExperiment { experiment: Arc::new(Experiment::from_toml_named(text, name, &base_dir)?) })
    }

    /// Read a grid from its JSON form (the TOML file's keys); relative model
    /// paths are found from `base_dir`.
    #[staticmethod]
    fn from_json(text: &str, base_dir: PathBuf) -> Result<PyExperiment> {
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| Error::Argument(format!("grid: {e}")))?;
        Ok(PyExperiment { experiment: Arc::new(Experiment::from_json_in(&v, &base_dir)?) })
    }

    /// The grid's name.
    #[getter]
    fn name(&self) -> &str {
        &self.experiment.name
    }

    /// Every run: a list of dicts with `index`, `id`, `env`, `config`, `seed`.
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let e = &self.experiment;
        e.runs()
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let d = PyDict::new(py);
                d.set_item("index", i)?;
                d.set_item("id", &r.id)?;
                d.set_item("env", &e.envs[r.env].name)?;
                d.set_item("config", &e.configs[r.config].label)?;
                d.set_item("seed", r.seed)?;
                Ok(d)
            })
            .collect()
    }

    /// Whether run `index` has its files under `out` (a finished run: both are written atomically).
    fn finished(&self, index: usize, out: PathBuf) -> Result<bool> {
        let run = self.run(index)?;
        Ok(run.q_file(&out).exists() && run.metrics_file(&out).exists())
    }

    /// Run run `index` and write its files under `out` (the bytes `carrot
    /// compare` writes for it): a dict with `id`, `q_file`, `metrics_file`.
    fn run_one<'py>(&self, py: Python<'py>, index: usize, out: PathBuf) -> Result<Bound<'py, PyDict>> {
        let run = self.run(index)?;
        let e = Arc::clone(&self.experiment);
        let r = watched(py, |stop| {
            let plan = e.prepare(&run, &out)?;
            carrot_lab::experiment::run_planned(&e, &run, &plan, &out, &mut StopFlag(stop))
        })??;
        let d = PyDict::new(py);
        d.set_item("id", &r.spec.id)?;
        d.set_item("q_file", r.q_file)?;
        d.set_item("metrics_file", r.metrics_file)?;
        Ok(d)
    }

    /// Rank the finished runs under `out` and write the summary files there
    /// (as `carrot compare` does): the ranking as text.
    fn summarize(&self, py: Python<'_>, out: PathBuf) -> Result<String> {
        let e = Arc::clone(&self.experiment);
        let s = py.detach(|| carrot_lab::experiment::summarize(&e, &out))?;
        Ok(s.text())
    }
}

impl PyExperiment {
    fn run(&self, index: usize) -> Result<carrot_lab::experiment::RunSpec> {
        let runs = self.experiment.runs();
        let n = runs.len();
        runs.into_iter()
            .nth(index)
            .ok_or_else(|| Error::Argument(format!("run {index} is out of range: the grid has {n} runs")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_option_is_named_with_its_option() {
        let text = "{\"alpha\": NaN, \"episodes\": 3}";
        let e = serde_json::from_str::<LearnOptions>(text).unwrap_err();
        assert_eq!(options_error(text, &e), "alpha must be a finite number, found nan");
        let text = "{\"episodes\": 3, \"epsilon\": -Infinity}";
        let e = serde_json::from_str::<LearnOptions>(text).unwrap_err();
        assert_eq!(options_error(text, &e), "epsilon must be a finite number, found -inf");
    }
}
