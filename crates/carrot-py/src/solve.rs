//! `carrot.solve`: the CLI's planners (`carrot solve --method`), run by
//! `carrot_lab::planning` with the CLI's defaults.

use std::sync::Arc;

use carrot_algos::planners::{FiniteHorizon, Planner, Stop};
use carrot_lab::planning::{Criterion, PlanMethod, PlanSettings};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{Error, Result};
use crate::model::PyMdp;
use crate::signals::{watched, StopFlag};

/// The names `method=` takes: `carrot solve --method`'s.
pub fn method_names() -> Vec<&'static str> {
    PlanMethod::ALL.iter().map(|c| c.name).collect()
}

/// The name a stopping reason has in `carrot solve --json` (`termination`).
fn stop_name(stop: Stop) -> &'static str {
    match stop {
        Stop::Converged(_) => "converged",
        Stop::MaxIterations => "max-iterations",
        Stop::Exact => "exact",
    }
}

/// Plan on `model`; the Python wrapper `carrot.solve` documents the arguments.
#[pyfunction]
#[pyo3(signature = (model, method="auto", horizon=None, tolerance=None, max_iterations=None, sweeps=None, discount=None, criterion="discounted"))]
#[allow(clippy::too_many_arguments)]
pub fn _solve<'py>(
    py: Python<'py>,
    model: &PyMdp,
    method: &str,
    horizon: Option<u32>,
    tolerance: Option<f64>,
    max_iterations: Option<u64>,
    sweeps: Option<u32>,
    discount: Option<f64>,
    criterion: &str,
) -> Result<Bound<'py, PyDict>> {
    let criterion: Criterion = criterion.parse().map_err(|e| Error::Argument(format!("criterion: {e}")))?;
    if criterion == Criterion::Average && (horizon.is_some() || discount.is_some()) {
        return Err(Error::Argument(
            "criterion=\"average\" is the long-run average: horizon and discount do not apply".into(),
        ));
    }
    if let Some(t) = tolerance {
        if !(t > 0.0 && t.is_finite()) {
            return Err(Error::Argument(format!("tolerance must be positive, found {t}")));
        }
    }
    if horizon == Some(0) {
        return Err(Error::Argument("the horizon must be at least 1 step (None: infinite)".into()));
    }
    let m = Arc::clone(&model.mdp);
    // the horizon's policy (an action per state and step) must fit in memory, as the CLI checks
    carrot_lab::grading::check_horizon(&m, horizon).map_err(carrot_lab::LabError::from)?;
    let settings = PlanSettings { tolerance, max_iterations, sweeps, discount };
    let mut chosen = None;
    let (title, sol) = match horizon {
        None if criterion == Criterion::Average => {
            let method: PlanMethod = method.parse().map_err(|e| Error::Argument(format!("method: {e}")))?;
            let solved =
                watched(py, |stop| carrot_lab::planning::solve_average(&m, method, &settings, &mut StopFlag(stop)))??;
            (carrot_lab::planning::average_title(method), solved)
        }
        Some(h) => (
            "backward induction",
            watched(py, |stop| {
                FiniteHorizon { horizon: h, discount, keep_all_q: false }.solve(&m, &mut StopFlag(stop))
            })??,
        ),
        None => {
            let asked: PlanMethod = method.parse().map_err(|e| Error::Argument(format!("method: {e}")))?;
            let (method, why) = asked.resolve(&m, discount.unwrap_or(m.discount()));
            chosen = why;
            (method.title(), watched(py, |stop| method.solve(&m, &settings, &mut StopFlag(stop)))??)
        }
    };
    // The bias of the average criterion is reported as it is; V in the model's convention.
    let values =
        if sol.gain.is_some() { sol.values.clone() } else { m.values_in_convention(sol.discount, &sol.values) };
    let start_value = carrot_algos::planners::start_value(&m, &values);
    let d = PyDict::new(py);
    let (s, a) = (m.num_states(), m.num_actions());
    d.set_item("V", PyArray1::from_vec(py, values))?;
    d.set_item("Q", PyArray1::from_slice(py, sol.q.values()).reshape([s, a])?)?;
    d.set_item("policy", PyArray1::from_vec(py, sol.policy.0.iter().map(|&x| x as i64).collect()))?;
    if let Some(t) = &sol.timed {
        let flat: Vec<i64> = t.policy.0.iter().flat_map(|row| row.iter().map(|&x| x as i64)).collect();
        d.set_item("timed_policy", PyArray1::from_vec(py, flat).reshape([t.policy.0.len(), s])?)?;
        // pymdptoolbox's FiniteHorizon shapes: V S x (H + 1) (column t: t steps taken), policy S x H
        let steps = t.values.len();
        let by_step: Vec<Vec<f64>> = t.values.iter().map(|v| m.values_in_convention(sol.discount, v)).collect();
        let table: Vec<f64> = (0..s).flat_map(|st| by_step.iter().map(move |v| v[st])).collect();
        d.set_item("V_table", PyArray1::from_vec(py, table).reshape([s, steps])?)?;
        let policy: Vec<i64> = (0..s).flat_map(|st| t.policy.0.iter().map(move |row| row[st] as i64)).collect();
        d.set_item("policy_table", PyArray1::from_vec(py, policy).reshape([s, t.policy.0.len()])?)?;
    }
    d.set_item("stop", stop_name(sol.stop))?;
    d.set_item(
        "converged_by",
        match sol.stop {
            Stop::Converged(c) => Some(format!("{c:?}")),
            _ => None,
        },
    )?;
    d.set_item("iterations", sol.iterations)?;
    d.set_item("residual", sol.residual)?;
    d.set_item("method", title)?;
    d.set_item("method_chosen", chosen)?;
    d.set_item("discount", sol.discount)?;
    d.set_item("horizon", horizon)?;
    d.set_item("start_value", start_value)?;
    d.set_item("criterion", criterion.name())?;
    d.set_item("gain", sol.gain)?;
    Ok(d)
}

/// The names `belief_method=` takes: `carrot solve --belief-method`'s.
pub fn belief_method_names() -> Vec<&'static str> {
    carrot_lab::pomdp::BeliefMethod::ALL.iter().map(|c| c.name).collect()
}

/// Plan over beliefs on `model`, a model with percepts; the Python wrapper
/// `carrot.solve` documents the arguments.
#[pyfunction]
#[pyo3(signature = (model, method="auto", gap=None, time_budget=None, max_iterations=None, discount=None, tolerance=None))]
#[allow(clippy::too_many_arguments)]
pub fn _solve_beliefs<'py>(
    py: Python<'py>,
    model: &PyMdp,
    method: &str,
    gap: Option<f64>,
    time_budget: Option<f64>,
    max_iterations: Option<u64>,
    discount: Option<f64>,
    tolerance: Option<f64>,
) -> Result<Bound<'py, PyDict>> {
    use carrot_lab::pomdp::{BeliefMethod, BeliefSettings};
    let method: BeliefMethod = method.parse().map_err(|e| Error::Argument(format!("belief_method: {e}")))?;
    let defaults = BeliefSettings::default();
    let settings = BeliefSettings {
        method,
        gap: gap.unwrap_or(defaults.gap),
        seconds: time_budget.unwrap_or(defaults.seconds),
        max_iterations,
        discount,
        tolerance: tolerance.unwrap_or(defaults.tolerance),
    };
    for (name, v) in [("gap", settings.gap), ("time_budget", settings.seconds), ("tolerance", settings.tolerance)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::Argument(format!("{name} must be positive, found {v}")));
        }
    }
    let m = Arc::clone(&model.mdp);
    let r = watched(py, |stop| carrot_lab::pomdp::solve_interruptible(&m, &settings, Some(stop)))??;
    let d = PyDict::new(py);
    let (n, s) = (r.alphas.len(), r.alphas.num_states());
    d.set_item("alphas", PyArray1::from_slice(py, r.alphas.values()).reshape([n, s])?)?;
    d.set_item("alpha_actions", PyArray1::from_vec(py, r.alphas.actions().iter().map(|&a| a as i64).collect()))?;
    d.set_item("start_belief", PyArray1::from_slice(py, &r.start))?;
    d.set_item("lower", r.lower)?;
    d.set_item("upper", r.upper)?;
    d.set_item("gap", r.gap())?;
    d.set_item("target_gap", r.target_gap)?;
    d.set_item("stop", r.stop.name())?;
    d.set_item("iterations", r.iterations)?;
    d.set_item("seconds", r.seconds)?;
    d.set_item("method", r.method.name())?;
    d.set_item("discount", r.discount)?;
    d.set_item("upper_points", r.upper_points)?;
    d.set_item("beliefs", r.beliefs)?;
    d.set_item("model", "pomdp")?;
    Ok(d)
}
