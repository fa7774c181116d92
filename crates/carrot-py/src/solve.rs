//! `carrot.solve`: the CLI's planners (`carrot solve --method`), their
//! defaults taken from the planners' own `Default`s.

use std::sync::Arc;

use carrot_algos::planners::{
    FiniteHorizon, ModifiedPolicyIteration, Planner, PolicyIteration, Solution, Stop, Sweep, ValueIteration,
};
use carrot_core::{Mdp, Observer};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{Error, Result};
use crate::model::PyMdp;
use crate::signals::{watched, StopFlag};

/// One planner `carrot solve --method` names: its name, what it is, how to run it.
struct Method {
    name: &'static str,
    title: &'static str,
    run: fn(&Mdp, &Settings, &mut dyn Observer) -> std::result::Result<Solution, carrot_algos::planners::PlanError>,
}

/// What a caller may override; `None` takes the planner's default.
struct Settings {
    tolerance: Option<f64>,
    max_iterations: Option<u64>,
    sweeps: Option<u32>,
    discount: Option<f64>,
}

fn vi(
    m: &Mdp,
    s: &Settings,
    sweep: Sweep,
    o: &mut dyn Observer,
) -> std::result::Result<Solution, carrot_algos::planners::PlanError> {
    let d = ValueIteration::default();
    ValueIteration {
        tolerance: s.tolerance.unwrap_or(d.tolerance),
        max_iterations: s.max_iterations.unwrap_or(d.max_iterations),
        sweep,
        discount: s.discount,
        initial: None,
    }
    .solve(m, o)
}

/// The planners, in the order `carrot solve --help` lists them.
const METHODS: &[Method] = &[
    Method { name: "vi", title: "value iteration (Jacobi)", run: |m, s, o| vi(m, s, Sweep::Jacobi, o) },
    Method { name: "gs", title: "value iteration (Gauss-Seidel)", run: |m, s, o| vi(m, s, Sweep::GaussSeidel, o) },
    Method {
        name: "pi",
        title: "policy iteration",
        run: |m, s, o| {
            let d = PolicyIteration::default();
            PolicyIteration {
                max_iterations: s.max_iterations.unwrap_or(d.max_iterations),
                discount: s.discount,
                initial: None,
            }
            .solve(m, o)
        },
    },
    Method {
        name: "mpi",
        title: "modified policy iteration",
        run: |m, s, o| {
            let d = ModifiedPolicyIteration::default();
            ModifiedPolicyIteration {
                sweeps: s.sweeps.unwrap_or(d.sweeps),
                tolerance: s.tolerance.unwrap_or(d.tolerance),
                max_iterations: s.max_iterations.unwrap_or(d.max_iterations),
                sweep: d.sweep,
                discount: s.discount,
            }
            .solve(m, o)
        },
    },
];

/// The names `method=` takes.
pub fn method_names() -> Vec<&'static str> {
    METHODS.iter().map(|m| m.name).collect()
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
#[pyo3(signature = (model, method="vi", horizon=None, tolerance=None, max_iterations=None, sweeps=None, discount=None))]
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
) -> Result<Bound<'py, PyDict>> {
    if let Some(t) = tolerance {
        if !(t > 0.0 && t.is_finite()) {
            return Err(Error::Argument(format!("tolerance must be positive, found {t}")));
        }
    }
    if horizon == Some(0) {
        return Err(Error::Argument("the horizon must be at least 1 step (None: infinite)".into()));
    }
    let m = Arc::clone(&model.mdp);
    let settings = Settings { tolerance, max_iterations, sweeps, discount };
    let (title, sol) = match horizon {
        Some(h) => (
            "backward induction",
            watched(py, |stop| {
                FiniteHorizon { horizon: h, discount, keep_all_q: false }.solve(&m, &mut StopFlag(stop))
            })??,
        ),
        None => {
            let chosen = METHODS.iter().find(|x| x.name == method).ok_or_else(|| {
                Error::Argument(format!("unknown method '{method}': expected one of {}", method_names().join(", ")))
            })?;
            (chosen.title, watched(py, |stop| (chosen.run)(&m, &settings, &mut StopFlag(stop)))??)
        }
    };
    let values = m.values_in_convention(sol.discount, &sol.values);
    let start_value = carrot_algos::planners::start_value(&m, &values);
    let d = PyDict::new(py);
    let (s, a) = (m.num_states(), m.num_actions());
    d.set_item("V", PyArray1::from_vec(py, values))?;
    d.set_item("Q", PyArray1::from_slice(py, sol.q.values()).reshape([s, a])?)?;
    d.set_item("policy", PyArray1::from_vec(py, sol.policy.0.iter().map(|&x| x as i64).collect()))?;
    if let Some(t) = &sol.timed {
        let flat: Vec<i64> = t.policy.0.iter().flat_map(|row| row.iter().map(|&x| x as i64)).collect();
        d.set_item("timed_policy", PyArray1::from_vec(py, flat).reshape([t.policy.0.len(), s])?)?;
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
    d.set_item("discount", sol.discount)?;
    d.set_item("horizon", horizon)?;
    d.set_item("start_value", start_value)?;
    Ok(d)
}
