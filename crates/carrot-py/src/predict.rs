//! `carrot.predict`: a policy's values estimated from experience (`carrot
//! predict`), beside the exact `V^π`, with numpy arrays out. The run is
//! [`carrot_lab::prediction::predict`], the one the CLI drives.

use std::sync::Arc;

use carrot_algos::learners::Traces;
use carrot_algos::planners::StochasticPolicy;
use carrot_core::{EnvSpec, Schedule, TabularPolicy};
use carrot_lab::policy::LoadedPolicy;
use carrot_lab::prediction::PredictOptions;
use carrot_lab::recipes::recipe_for;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::error::{Error, Result};
use crate::model::PyMdp;
use crate::signals::{watched, StopFlag};

/// The policy to estimate: S actions, S x A probabilities, or (neither) the uniform random policy.
fn policy(
    m: &carrot_core::Mdp,
    actions: Option<PyReadonlyArray1<'_, i64>>,
    probabilities: Option<PyReadonlyArray2<'_, f64>>,
) -> Result<LoadedPolicy> {
    let (s, a) = (m.num_states(), m.num_actions());
    match (actions, probabilities) {
        (None, None) => Ok(LoadedPolicy::uniform(s, a)?),
        (Some(p), None) => {
            let p = p.as_array();
            if p.len() != s {
                return Err(Error::Argument(format!("policy: expected S = {s} actions, found {}", p.len())));
            }
            let acts = p
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    usize::try_from(x).ok().filter(|&x| x < a).ok_or_else(|| {
                        Error::Argument(format!("policy: action {x} in state {i} is out of range 0..{a}"))
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            Ok(LoadedPolicy::Deterministic(TabularPolicy(acts)))
        }
        (None, Some(p)) => {
            let p = p.as_array();
            if p.dim() != (s, a) {
                return Err(Error::Argument(format!(
                    "policy: probabilities must be S x A = ({s}, {a}), found {:?}",
                    p.dim()
                )));
            }
            let rows: Vec<Vec<(usize, f64)>> = p
                .rows()
                .into_iter()
                .map(|r| r.iter().copied().enumerate().filter(|&(_, w)| w != 0.0).collect())
                .collect();
            Ok(LoadedPolicy::Stochastic(StochasticPolicy::from_rows(&rows, a)?))
        }
        (Some(_), Some(_)) => Err(Error::Argument("give one policy: actions or probabilities".into())),
    }
}

/// Estimate a policy's values on `model` for every combination of the
/// `alpha`, `n` and `lam` lists (see ``carrot.predict``).
#[pyfunction]
#[pyo3(signature = (
    model, algorithm, alpha, n, lam, episodes, runs, seed, rng, first_visit, replacing_traces,
    initial_v, discount, metrics_every, snapshot_every, time_limit, actions=None, probabilities=None
))]
#[allow(clippy::too_many_arguments)]
pub fn _predict<'py>(
    py: Python<'py>,
    model: &PyMdp,
    algorithm: String,
    alpha: Vec<String>,
    n: Vec<usize>,
    lam: Vec<f64>,
    episodes: u64,
    runs: u64,
    seed: u64,
    rng: &str,
    first_visit: bool,
    replacing_traces: bool,
    initial_v: f64,
    discount: Option<f64>,
    metrics_every: u64,
    snapshot_every: u64,
    time_limit: Option<u32>,
    actions: Option<PyReadonlyArray1<'py, i64>>,
    probabilities: Option<PyReadonlyArray2<'py, f64>>,
) -> Result<Bound<'py, PyDict>> {
    let m = Arc::clone(&model.mdp);
    let policy = policy(&m, actions, probabilities)?;
    let alpha = alpha
        .iter()
        .map(|a| a.parse::<Schedule>().map_err(|e| Error::Argument(format!("alpha={a}: {e}"))))
        .collect::<Result<Vec<_>>>()?;
    // An α of 0 learns nothing: a sweep whose axis starts at 0 (as Figure 7.2's does) skips it.
    let alpha: Vec<Schedule> = alpha.into_iter().filter(|a| a.range() != (0.0, 0.0)).collect();
    if alpha.is_empty() {
        return Err(Error::Argument("alpha: every value is 0, which learns nothing".into()));
    }
    let rng = rng.parse().map_err(|e| Error::Argument(format!("rng={rng}: {e}")))?;
    let opts = PredictOptions {
        algorithm: algorithm.clone(),
        alpha,
        n,
        lambda: lam,
        first_visit,
        traces: if replacing_traces { Traces::Replacing } else { Traces::Accumulating },
        initial_v,
        gamma: discount,
        episodes,
        runs,
        metrics_every,
        snapshot_every,
        seed,
        rng,
    };
    // the time limit of the CLI's `carrot predict`: given, else the model's, else its recipe's
    let (limit, _) = carrot_lab::recipes::time_limit(time_limit, &EnvSpec::of(&m), &recipe_for(&model.spec, Some(&m)));
    let result = watched(py, |stop| carrot_lab::prediction::predict(&m, &policy, &opts, limit, &mut StopFlag(stop)))??;
    let d = PyDict::new(py);
    d.set_item("algorithm", &algorithm)?;
    d.set_item("policy", policy.kind())?;
    d.set_item("episodes", result.episodes)?;
    d.set_item("runs", result.runs)?;
    d.set_item("time_limit", limit)?;
    d.set_item("exact", result.exact.clone().map(|v| PyArray1::from_vec(py, v)))?;
    let configs = PyList::empty(py);
    for r in &result.results {
        let c = PyDict::new(py);
        let s = &r.config.settings;
        c.set_item("alpha", carrot_lab::prediction::alpha_text(&s.alpha))?;
        c.set_item("n", r.config.shows_n.then_some(s.n))?;
        c.set_item("lambda", r.config.shows_lambda.then_some(s.lambda))?;
        c.set_item("values", PyArray1::from_vec(py, r.values.clone()))?;
        c.set_item("episodes", PyArray1::from_vec(py, r.curve.iter().map(|c| c.0).collect()))?;
        c.set_item("rms", PyArray1::from_vec(py, r.curve.iter().map(|c| c.1).collect()))?;
        c.set_item("mean_rms", r.mean_rms)?;
        configs.append(c)?;
    }
    d.set_item("configs", configs)?;
    if let Some(snaps) = &result.snapshots {
        let k = snaps.episodes.len();
        let v: Bound<'py, PyArray2<f64>> = PyArray1::from_vec(py, snaps.values.clone()).reshape([k, m.num_states()])?;
        d.set_item("snapshots", v)?;
        d.set_item("snapshot_episodes", PyArray1::from_vec(py, snaps.episodes.clone()))?;
    }
    Ok(d)
}
