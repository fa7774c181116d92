//! `carrot.evaluate_policy`: the exact value of a policy (`carrot
//! evaluate-policy`), deterministic, stochastic or time-dependent, with
//! numpy arrays in and out.

use std::sync::Arc;

use carrot_algos::planners::{
    evaluate_exact, evaluate_finite_horizon, evaluate_timed, start_value, PolicyRef, StochasticPolicy,
};
use carrot_core::{TabularPolicy, TimedPolicy};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{Error, Result};
use crate::model::PyMdp;

/// A policy as numpy gives it.
enum Given {
    /// One action per state.
    Actions(Vec<usize>),
    /// One row of S probabilities per state.
    Probabilities(Vec<Vec<(usize, f64)>>),
    /// `actions[t][s]`.
    Timed(Vec<Vec<usize>>),
}

fn action(a: i64, states: &str, actions: usize) -> Result<usize> {
    usize::try_from(a)
        .ok()
        .filter(|&a| a < actions)
        .ok_or_else(|| Error::Argument(format!("policy: action {a} in {states} is out of range 0..{actions}")))
}

/// The exact value of `policy` on `model`: ``actions`` (S ints),
/// ``probabilities`` (S x A floats) or ``timed`` (H x S ints, the action after
/// t steps); `horizon` H steps or None (infinite).
#[pyfunction]
#[pyo3(signature = (model, horizon, discount=None, actions=None, probabilities=None, timed=None))]
pub fn _evaluate_policy<'py>(
    py: Python<'py>,
    model: &PyMdp,
    horizon: Option<u32>,
    discount: Option<f64>,
    actions: Option<PyReadonlyArray1<'py, i64>>,
    probabilities: Option<PyReadonlyArray2<'py, f64>>,
    timed: Option<PyReadonlyArray2<'py, i64>>,
) -> Result<Bound<'py, PyDict>> {
    let m = Arc::clone(&model.mdp);
    let (s, a) = (m.num_states(), m.num_actions());
    let given = match (actions, probabilities, timed) {
        (Some(p), None, None) => {
            let p = p.as_array();
            if p.len() != s {
                return Err(Error::Argument(format!("policy: expected S = {s} actions, found {}", p.len())));
            }
            Given::Actions(
                p.iter().enumerate().map(|(i, &x)| action(x, &format!("state {i}"), a)).collect::<Result<_>>()?,
            )
        }
        (None, Some(p), None) => {
            let p = p.as_array();
            if p.dim() != (s, a) {
                return Err(Error::Argument(format!(
                    "policy: probabilities must be S x A = ({s}, {a}), found {:?}",
                    p.dim()
                )));
            }
            Given::Probabilities(
                p.rows()
                    .into_iter()
                    .map(|r| r.iter().copied().enumerate().filter(|&(_, w)| w != 0.0).collect())
                    .collect(),
            )
        }
        (None, None, Some(p)) => {
            let p = p.as_array();
            if p.ncols() != s || p.nrows() == 0 {
                return Err(Error::Argument(format!(
                    "policy: a time-dependent policy must be H x S = (H, {s}) with H >= 1, found {:?}",
                    p.dim()
                )));
            }
            Given::Timed(
                p.rows()
                    .into_iter()
                    .enumerate()
                    .map(|(t, r)| r.iter().map(|&x| action(x, &format!("step {t}"), a)).collect::<Result<Vec<_>>>())
                    .collect::<Result<_>>()?,
            )
        }
        _ => return Err(Error::Argument("give one policy: actions, probabilities or a timed policy".into())),
    };
    let kind = match &given {
        Given::Actions(_) => "policy",
        Given::Probabilities(_) => "stochastic policy",
        Given::Timed(_) => "time-dependent policy",
    };
    let values = py.detach(|| -> Result<Vec<f64>> {
        let v = match (given, horizon) {
            (Given::Timed(t), Some(h)) => evaluate_timed(&m, &TimedPolicy(t), h, discount)?,
            (Given::Timed(t), None) => {
                return Err(Error::Argument(format!(
                    "a time-dependent policy ({} steps) needs a horizon: give horizon=H",
                    t.len()
                )))
            }
            (Given::Actions(p), h) => run(&m, (&TabularPolicy(p)).into(), h, discount)?,
            (Given::Probabilities(rows), h) => {
                let p = StochasticPolicy::from_rows(&rows, a)?;
                run(&m, (&p).into(), h, discount)?
            }
        };
        Ok(v)
    })?;
    let gamma = discount.unwrap_or(m.discount());
    let values = m.values_in_convention(gamma, &values);
    let d = PyDict::new(py);
    d.set_item("start_value", start_value(&m, &values))?;
    d.set_item("V", numpy::PyArray1::from_vec(py, values))?;
    d.set_item("horizon", horizon)?;
    d.set_item("discount", gamma)?;
    d.set_item("policy", kind)?;
    d.set_item("reward_paid", m.reward_timing().name())?;
    Ok(d)
}

fn run(
    m: &carrot_core::Mdp,
    p: PolicyRef<'_>,
    horizon: Option<u32>,
    discount: Option<f64>,
) -> std::result::Result<Vec<f64>, carrot_algos::planners::PlanError> {
    match horizon {
        Some(h) => evaluate_finite_horizon(m, p, h, discount),
        None => evaluate_exact(m, p, discount).map(|v| v.values),
    }
}
