//! The planners `carrot solve` and `carrot.solve` run: one table of
//! methods ([`PlanMethod`]), what `auto` stands for on a model, and one way
//! to run each, with the same defaults from the CLI and from Python.

use carrot_algos::planners::{
    AveragePolicyIteration, ModifiedPolicyIteration, PlanError, PolicyIteration, RelativeValueIteration, Solution,
    SpanValueIteration, Sweep, ValueIteration,
};
use carrot_core::{Mdp, Observer};

pub use crate::options::{Criterion, PlanMethod};

/// From this many states on, `auto` stops value iteration by the span rule when
/// 0 < γ < 1 and no outcome ends an episode (where the span rule saves sweeps: 29 instead of 427
/// on a random 1M-state model at γ = 0.95); below it, and otherwise, by the residual rule.
pub const SPAN_FROM_STATES: usize = 100_000;

/// What a solve may set; `None` takes the default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanSettings {
    /// ε: with γ < 1 the result is within ε of V* (the planners' default, 1e-8).
    pub tolerance: Option<f64>,
    /// Budget of sweeps (vi, gs, mpi, span) or improvement steps (pi); the planners' defaults: 100,000 and 10,000.
    pub max_iterations: Option<u64>,
    /// Partial evaluation sweeps per step of mpi (default 5).
    pub sweeps: Option<u32>,
    /// γ, instead of the model's.
    pub discount: Option<f64>,
}

impl PlanMethod {
    /// The method `auto` stands for on `m` at discount `gamma`, and why, when it is not plain vi.
    pub fn resolve(self, m: &Mdp, gamma: f64) -> (PlanMethod, Option<String>) {
        if self != PlanMethod::Auto {
            return (self, None);
        }
        let ends = (0..m.num_transitions()).any(|k| m.terminates(k));
        if m.num_states() >= SPAN_FROM_STATES && gamma > 0.0 && gamma < 1.0 && !ends {
            let why = format!(
                "method: the span rule, chosen for {} states at γ = {gamma} with no episode end (the same guarantee in fewer sweeps; --method vi for the residual rule)",
                m.num_states()
            );
            return (PlanMethod::Span, Some(why));
        }
        (PlanMethod::Vi, None)
    }

    /// What the report calls it.
    pub fn title(self) -> &'static str {
        match self {
            PlanMethod::Vi | PlanMethod::Auto => "value iteration (Jacobi)",
            PlanMethod::Span => "value iteration (Jacobi, span rule)",
            PlanMethod::Gs => "value iteration (Gauss-Seidel)",
            PlanMethod::Pi => "policy iteration",
            PlanMethod::Mpi => "modified policy iteration",
        }
    }

    /// Run it on `m` (`auto` runs as vi: [`PlanMethod::resolve`] it first),
    /// reporting every sweep to `observer`, which may stop it.
    pub fn solve<O: Observer + ?Sized>(
        self,
        m: &Mdp,
        settings: &PlanSettings,
        observer: &mut O,
    ) -> Result<Solution, PlanError> {
        // Every default is the planner's own.
        let (vd, pd, md) = (ValueIteration::default(), PolicyIteration::default(), ModifiedPolicyIteration::default());
        let vi = |sweep| ValueIteration {
            tolerance: settings.tolerance.unwrap_or(vd.tolerance),
            max_iterations: settings.max_iterations.unwrap_or(vd.max_iterations),
            sweep,
            discount: settings.discount,
            initial: None,
        };
        match self {
            PlanMethod::Vi | PlanMethod::Auto => vi(Sweep::Jacobi).solve(m, observer),
            PlanMethod::Span => SpanValueIteration(vi(Sweep::Jacobi)).solve(m, observer),
            PlanMethod::Gs => vi(Sweep::GaussSeidel).solve(m, observer),
            PlanMethod::Pi => PolicyIteration {
                max_iterations: settings.max_iterations.unwrap_or(pd.max_iterations),
                discount: settings.discount,
                initial: None,
            }
            .solve(m, observer),
            PlanMethod::Mpi => ModifiedPolicyIteration {
                sweeps: settings.sweeps.unwrap_or(md.sweeps),
                tolerance: settings.tolerance.unwrap_or(md.tolerance),
                max_iterations: settings.max_iterations.unwrap_or(md.max_iterations),
                sweep: md.sweep,
                discount: settings.discount,
            }
            .solve(m, observer),
        }
    }
}

/// The average-reward criterion on `m` by `method`: relative value
/// iteration (`auto`, `vi`) or policy iteration (`pi`), with the tolerance
/// and budget of `settings` (their own defaults otherwise; `sweeps` and
/// `discount` do not apply), reporting every sweep or improvement step to
/// `observer`. [`Solution::gain`] is the gain and [`Solution::values`] the bias.
pub fn solve_average<O: Observer + ?Sized>(
    m: &Mdp,
    method: PlanMethod,
    settings: &PlanSettings,
    observer: &mut O,
) -> Result<Solution, PlanError> {
    match method {
        PlanMethod::Auto | PlanMethod::Vi => {
            let d = RelativeValueIteration::default();
            RelativeValueIteration {
                tolerance: settings.tolerance.unwrap_or(d.tolerance),
                max_iterations: settings.max_iterations.unwrap_or(d.max_iterations),
                tau: d.tau,
            }
            .solve(m, observer)
        }
        PlanMethod::Pi => {
            let d = AveragePolicyIteration::default();
            AveragePolicyIteration {
                max_iterations: settings.max_iterations.unwrap_or(d.max_iterations),
                tolerance: settings.tolerance.map_or(d.tolerance, |t| t.min(d.tolerance)),
            }
            .solve(m, observer)
        }
        other => Err(PlanError::InvalidSetting(format!(
            "method {other} does not apply to the average criterion: vi (relative value iteration) or pi (policy iteration)"
        ))),
    }
}

/// What the report calls the average criterion's `method`.
pub fn average_title(method: PlanMethod) -> &'static str {
    match method {
        PlanMethod::Pi => "policy iteration (average reward)",
        _ => "relative value iteration",
    }
}
