//! Value iteration (Sutton & Barto §4.4; Puterman §6.3).
//!
//! Each sweep applies the Bellman optimality backup to every state:
//! `V_{k+1}(s) = max_a [ r(s, a) + γ Σ_k p_k V_k(next_k) ]` (no bootstrap
//! through a terminating outcome, 0 in terminal states).
//!
//! * [`Sweep::Jacobi`]: every state reads the previous sweep's values. The
//!   states are split into chunks handled in parallel by rayon; each state's
//!   value is one fixed sequential sum, so the result is bit-identical
//!   whatever the number of threads.
//! * [`Sweep::GaussSeidel`]: in place, in state order (sequential).
//!
//! **Stopping rule.** With γ < 1 a run stops after the first sweep whose
//! residual `||V_{k+1} - V_k||_inf` is below `ε (1 - γ) / (2 γ)`; then
//! `||V_{k+1} - V*||_inf <= ε / 2` and the greedy policy is ε-optimal
//! (Puterman Thm 6.3.1; Williams & Baird 1993). The Gauss-Seidel operator is
//! also a γ-contraction in the sup norm (Puterman §6.3.3), so the same bound
//! holds for its residual. With γ = 1 there is no such bound: the run stops
//! when the residual and the estimated distance still to go are both below ε
//! ([`StoppingRule`]), and a residual that stops shrinking while values grow
//! is reported as [`PlanError::Diverged`].
//!
//! **The span rule** ([`SpanValueIteration`], an option; Puterman §6.6.3,
//! the rule pymdptoolbox's `ValueIteration` uses). With `d = V_{k+1} - V_k`,
//! MacQueen's bounds `V_{k+1} + γ/(1-γ) min d <= V* <= V_{k+1} + γ/(1-γ) max d`
//! hold for a chain whose rows of P sum to 1. A terminating outcome is an
//! outcome into an absorbing state of value 0 whose change is always 0, so
//! on a model with terminating outcomes (or terminal states) `min d` and
//! `max d` take that 0 in, and the bounds hold again. The run stops after
//! the first Jacobi sweep whose span `max d - min d` is below
//! `ε (1 - γ) / γ` and returns the midpoint
//! `V_{k+1} + γ/(1-γ) (max d + min d) / 2` in every non-terminal state, so
//! again `||V - V*||_inf < ε / 2`. The span shrinks with the mixing of the
//! chain, not only with γ: on the random 100k-state model of the benchmarks
//! (γ 0.95) it needs 28 sweeps where the residual rule needs 428; on a model
//! whose episodes end, the 0 of the absorbing state keeps the span near the
//! residual and it saves little. The values differ from the residual rule's
//! by less than ε, which is why it is an option and not the default.

use carrot_core::{Mdp, Observer, TabularPolicy};

use rayon::prelude::*;

use super::{
    check_tolerance, greedy_policy, q_from_values, resolve_discount, sweep_in_place, sweep_jacobi, Converged,
    DivergenceGuard, PlanError, Planner, Raw, Solution, Stop, StoppingRule, Sweep, CHUNK, DONE,
};

/// Value iteration's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueIteration {
    /// ε: the guaranteed bound on `||V - V*||_inf` when γ < 1 (default 1e-8).
    pub tolerance: f64,
    /// Sweep budget (default 100,000).
    pub max_iterations: u64,
    /// Jacobi (parallel) or Gauss-Seidel.
    pub sweep: Sweep,
    /// Override of the model's discount.
    pub discount: Option<f64>,
    /// Initial values (default all 0); terminal states are forced to 0.
    pub initial: Option<Vec<f64>>,
}

impl Default for ValueIteration {
    fn default() -> Self {
        ValueIteration {
            tolerance: super::DEFAULT_TOLERANCE,
            max_iterations: 100_000,
            sweep: Sweep::Jacobi,
            discount: None,
            initial: None,
        }
    }
}

impl ValueIteration {
    /// The residual below which a run stops: `ε (1 - γ) / (2 γ)` for
    /// 0 < γ < 1, ε for γ = 1, infinity for γ = 0 (one sweep is exact).
    pub fn threshold(tolerance: f64, discount: f64) -> f64 {
        if discount <= 0.0 {
            f64::INFINITY
        } else if discount >= 1.0 {
            tolerance
        } else {
            tolerance * (1.0 - discount) / (2.0 * discount)
        }
    }

    /// Run value iteration on `mdp`, reporting every sweep to `observer`.
    ///
    /// [`Planner::solve`] is this method; it is callable without the trait in scope.
    pub fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        self.iterate(mdp, observer, false)
    }

    /// The one loop of value iteration, stopping by the residual rule, or
    /// by the span rule when `span` (see the [module documentation](self)).
    fn iterate<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O, span: bool) -> Result<Solution, PlanError> {
        let gamma = resolve_discount(mdp, self.discount)?;
        check_tolerance(self.tolerance)?;
        // Whether the model has the absorbing state of value 0 (terminal states or terminating outcomes).
        let absorbing = span && {
            check_span_rule(gamma, self.sweep)?;
            mdp.terminal_states().contains(&true) || mdp.raw_next().par_iter().any(|&w| w & DONE != 0)
        };
        let span_threshold = self.tolerance * (1.0 - gamma) / gamma;
        let n = mdp.num_states();
        let mut v = match &self.initial {
            Some(init) if init.len() != n => {
                return Err(PlanError::InvalidSetting(format!(
                    "initial values have {} entries, the model has {n} states",
                    init.len()
                )))
            }
            Some(init) => match init.iter().position(|x| !x.is_finite()) {
                Some(s) => {
                    return Err(PlanError::InvalidSetting(format!(
                        "initial value of state {s} is {}, not a finite number",
                        init[s]
                    )))
                }
                None => init.clone(),
            },
            None => vec![0.0; n],
        };
        for (s, x) in v.iter_mut().enumerate() {
            if mdp.is_terminal(s) {
                *x = 0.0;
            }
        }
        let mut stop = StoppingRule::new(self.tolerance, gamma);
        let mut guard = DivergenceGuard::new(mdp, gamma);
        let mut scratch = if self.sweep == Sweep::Jacobi { vec![0.0; n] } else { Vec::new() };
        let mut iterations = 0;
        let mut residual = f64::INFINITY;
        let mut stopped = Stop::MaxIterations;
        while iterations < self.max_iterations {
            let mut change = (0.0, 0.0);
            residual = match self.sweep {
                Sweep::Jacobi => {
                    let r = jacobi_sweep(mdp, gamma, &v, &mut scratch);
                    if span {
                        change = change_range(mdp, &v, &scratch);
                        if absorbing {
                            change = (change.0.min(0.0), change.1.max(0.0));
                        }
                    }
                    std::mem::swap(&mut v, &mut scratch);
                    r
                }
                Sweep::GaussSeidel => gauss_seidel_sweep(mdp, gamma, &mut v),
            };
            iterations += 1;
            super::swept(observer, iterations, residual)?;
            guard.check(iterations, residual, &v)?;
            if span {
                let (lo, hi) = change;
                if hi - lo < span_threshold {
                    // MacQueen's midpoint: V + γ/(1-γ) (min d + max d) / 2 in every non-terminal state.
                    let shift = gamma / (1.0 - gamma) * (lo + hi) / 2.0;
                    for (s, x) in v.iter_mut().enumerate() {
                        if !mdp.is_terminal(s) {
                            *x += shift;
                        }
                    }
                    stopped = Stop::Converged(Converged::Span);
                    break;
                }
            } else if let Some(rule) = stop.met_by(residual, &v) {
                stopped = Stop::Converged(rule);
                break;
            }
        }
        Ok(finish(mdp, gamma, v, iterations, residual, stopped))
    }
}

/// Value iteration stopped by the span rule: MacQueen's bounds and their
/// midpoint (see the [module documentation](self)). An option beside
/// [`ValueIteration`], whose settings it takes; the same loop and sweeps,
/// fewer of them on models whose chains mix fast.
///
/// It needs 0 < γ < 1 and Jacobi sweeps (else [`PlanError::InvalidSetting`]
/// says which is missing).
///
/// ```
/// use carrot_algos::planners::{Converged, SpanValueIteration, Stop, ValueIteration};
///
/// let m = carrot_envs::generate::random(1000, 4, 6, 1).unwrap();
/// let exact = ValueIteration::default().solve(&m, &mut ()).unwrap();
/// let span = SpanValueIteration(ValueIteration::default()).solve(&m, &mut ()).unwrap();
/// assert_eq!(span.stop, Stop::Converged(Converged::Span));
/// assert!(span.iterations < exact.iterations);
/// let gap = span.values.iter().zip(&exact.values).fold(0.0f64, |g, (a, b)| g.max((a - b).abs()));
/// assert!(gap < 1e-8);
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpanValueIteration(pub ValueIteration);

impl SpanValueIteration {
    /// Run value iteration on `mdp` until the span rule is met, reporting every sweep to `observer`.
    ///
    /// [`Planner::solve`] is this method; it is callable without the trait in scope.
    pub fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        self.0.iterate(mdp, observer, true)
    }
}

impl Planner for SpanValueIteration {
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        SpanValueIteration::solve(self, mdp, observer)
    }
}

/// Whether MacQueen's bounds hold under `gamma` and `sweep`.
fn check_span_rule(gamma: f64, sweep: Sweep) -> Result<(), PlanError> {
    if !(gamma > 0.0 && gamma < 1.0) {
        return Err(PlanError::InvalidSetting(format!("the span rule needs a discount in (0, 1), found {gamma}")));
    }
    if sweep != Sweep::Jacobi {
        return Err(PlanError::InvalidSetting("the span rule needs Jacobi sweeps".into()));
    }
    Ok(())
}

/// `(min d, max d)` of `d = new - old` over the non-terminal states, in parallel
/// (order-free: a min and a max).
fn change_range(mdp: &Mdp, old: &[f64], new: &[f64]) -> (f64, f64) {
    let terminal = mdp.terminal_states();
    new.par_chunks(CHUNK)
        .zip(old.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, (n, o))| {
            let mut range = (f64::INFINITY, f64::NEG_INFINITY);
            for (i, (a, b)) in n.iter().zip(o).enumerate() {
                if !terminal[c * CHUNK + i] {
                    let d = a - b;
                    range = (range.0.min(d), range.1.max(d));
                }
            }
            range
        })
        .reduce(|| (f64::INFINITY, f64::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)))
}

impl Planner for ValueIteration {
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        ValueIteration::solve(self, mdp, observer)
    }
}

pub(crate) fn finish(mdp: &Mdp, gamma: f64, values: Vec<f64>, iterations: u64, residual: f64, stop: Stop) -> Solution {
    let q = q_from_values(mdp, gamma, &values);
    let policy: TabularPolicy = greedy_policy(mdp, gamma, &values);
    Solution { values, q, policy, iterations, residual, stop, discount: gamma, gain: None, timed: None }
}

/// One Jacobi sweep: `out[s] = max_a Q(s, a)` from `v`, in parallel over
/// chunks of states. Returns the residual `max_s |out[s] - v[s]|`. The result
/// does not depend on the number of threads.
///
/// `v` and `out` must both have one entry per state.
pub fn jacobi_sweep(mdp: &Mdp, gamma: f64, v: &[f64], out: &mut [f64]) -> f64 {
    let raw = Raw::new(mdp);
    sweep_jacobi(v, out, Some(&raw), |s| raw.backup(s, gamma, v).0)
}

/// One Gauss-Seidel sweep in place, in state order. Returns the residual
/// `max_s |V_new(s) - V_old(s)|`.
pub fn gauss_seidel_sweep(mdp: &Mdp, gamma: f64, v: &mut [f64]) -> f64 {
    let raw = Raw::new(mdp);
    sweep_in_place(v, |s, v| raw.backup(s, gamma, v).0)
}
