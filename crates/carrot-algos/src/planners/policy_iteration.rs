//! Policy iteration and modified policy iteration (Sutton & Barto §4.3,
//! §4.6; Puterman §6.4, §6.5).
//!
//! **Policy iteration** alternates exact evaluation of `π_k`
//! ([`evaluate_exact`](super::evaluate_exact)) with greedy improvement
//! `π_{k+1}(s) ∈ argmax_a Q_{π_k}(s, a)`, keeping the current action unless
//! another is better by more than a relative 1e-12 (so rounding cannot make
//! it cycle). It stops when no action changes; the values are then exact.
//!
//! **Modified policy iteration** replaces exact evaluation by `m` sweeps of
//! `T_π` after each greedy backup: `V ← (T_π)^m T V`. It stops on the same
//! residual bound as value iteration, applied to the greedy backup's residual
//! `||T V - V||_inf < ε (1 - γ) / (2 γ)`.

use carrot_core::{Mdp, Observer, TabularPolicy};
use rayon::prelude::*;

use super::policy_evaluation::{exact_values, policy_sweep_gauss_seidel, policy_sweep_jacobi};
use super::value_iteration::{finish, ValueIteration};
use super::{
    check_tolerance, resolve_discount, Converged, DivergenceGuard, PlanError, Planner, PolicyRef, Raw, Solution, Stop,
    StoppingRule, Sweep, CHUNK,
};

/// Policy iteration's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyIteration {
    /// Improvement-step budget (default 10,000).
    pub max_iterations: u64,
    /// Override of the model's discount.
    pub discount: Option<f64>,
    /// The starting policy (default: greedy with respect to V = 0, i.e. the
    /// best immediate reward). With γ = 1 an improper start is allowed when
    /// improper policies only collect costs; when such a start leaves states
    /// worth -∞ that no single improvement can rescue (a slippery world where
    /// every action risks the improper region), the default start is instead
    /// value iteration's greedy policy, which is proper.
    pub initial: Option<TabularPolicy>,
}

impl Default for PolicyIteration {
    fn default() -> Self {
        PolicyIteration { max_iterations: 10_000, discount: None, initial: None }
    }
}

impl PolicyIteration {
    /// Run policy iteration; each improvement step reports
    /// `max_s |V_{π_{k}}(s) - V_{π_{k-1}}(s)|` as its residual.
    ///
    /// [`Planner::solve`] is this method; it is callable without the trait in scope.
    pub fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        let gamma = resolve_discount(mdp, self.discount)?;
        let raw = Raw::new(mdp);
        let n = mdp.num_states();
        let zeros = vec![0.0; n];
        let mut policy = match &self.initial {
            Some(p) => p.clone(),
            None => TabularPolicy((0..n).map(|s| raw.backup(s, gamma, &zeros).1).collect()),
        };
        let mut previous = zeros;
        let mut iterations = 0;
        let mut stopped = Stop::MaxIterations;
        let values = loop {
            let v = match exact_values(mdp, (&policy).into(), Some(gamma), &mut ()) {
                Ok((v, _)) => v,
                Err(PlanError::UnboundedValue { state, .. }) => {
                    return Err(PlanError::Diverged {
                        iteration: iterations,
                        state,
                        value: f64::INFINITY,
                        discount: gamma,
                    })
                }
                Err(e) => return Err(e),
            };
            iterations += 1;
            let residual =
                v.iter().zip(&previous).map(|(a, b)| if a == b { 0.0 } else { (a - b).abs() }).fold(0.0, f64::max);
            super::swept(observer, iterations, residual)?;
            let changed = improve(&raw, gamma, &v, &mut policy.0);
            let stuck = changed == 0 && v.iter().any(|x| x.is_infinite());
            previous = v;
            if stuck && self.initial.is_none() && iterations == 1 {
                // Restart from a proper policy: value iteration's greedy one.
                let vi = ValueIteration { discount: Some(gamma), ..ValueIteration::default() }.solve(mdp, &mut ())?;
                policy = vi.policy;
                continue;
            }
            if changed == 0 {
                stopped = Stop::Converged(Converged::PolicyStable);
                break previous;
            }
            if iterations >= self.max_iterations {
                break previous;
            }
        };
        if let Some((state, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(PlanError::Diverged { iteration: iterations, state, value, discount: gamma });
        }
        let mut sol = finish(mdp, gamma, values, iterations, 0.0, stopped);
        sol.policy = policy;
        Ok(sol)
    }
}

/// Greedy improvement in place; returns how many states changed action.
fn improve(raw: &Raw<'_>, gamma: f64, v: &[f64], policy: &mut [usize]) -> usize {
    let na = raw.num_actions;
    policy
        .par_iter_mut()
        .enumerate()
        .map(|(s, cur)| {
            if raw.terminal[s] {
                return 0;
            }
            let mut best = f64::NEG_INFINITY;
            let mut best_a = *cur;
            for a in 0..na {
                if let Some(q) = raw.q(s * na + a, gamma, v) {
                    if q > best {
                        best = q;
                        best_a = a;
                    }
                }
            }
            let current = raw.q(s * na + *cur, gamma, v).unwrap_or(f64::NEG_INFINITY);
            let slack = 1e-12 * best.abs().max(1.0);
            if current >= best - slack || best_a == *cur {
                0
            } else {
                *cur = best_a;
                1
            }
        })
        .sum()
}

/// Modified policy iteration's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ModifiedPolicyIteration {
    /// m: partial evaluation sweeps after each greedy backup (default 5; 0 is value iteration).
    pub sweeps: u32,
    /// ε, with the value-iteration bound (default 1e-8).
    pub tolerance: f64,
    /// Improvement-step budget (default 100,000).
    pub max_iterations: u64,
    /// How the partial evaluation sweeps run.
    pub sweep: Sweep,
    /// Override of the model's discount.
    pub discount: Option<f64>,
}

impl Default for ModifiedPolicyIteration {
    fn default() -> Self {
        ModifiedPolicyIteration {
            sweeps: super::DEFAULT_MPI_SWEEPS,
            tolerance: super::DEFAULT_TOLERANCE,
            max_iterations: 100_000,
            sweep: Sweep::Jacobi,
            discount: None,
        }
    }
}

impl ModifiedPolicyIteration {
    /// Run modified policy iteration from V = 0; each step reports the greedy backup's residual.
    ///
    /// [`Planner::solve`] is this method; it is callable without the trait in scope.
    pub fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        let gamma = resolve_discount(mdp, self.discount)?;
        check_tolerance(self.tolerance)?;
        let mut stop = StoppingRule::new(self.tolerance, gamma);
        let raw = Raw::new(mdp);
        let n = mdp.num_states();
        let mut v = vec![0.0; n];
        let mut next = vec![0.0; n];
        let mut actions = vec![0usize; n];
        let mut guard = DivergenceGuard::new(mdp, gamma);
        let mut iterations = 0;
        let mut residual = f64::INFINITY;
        let mut stopped = Stop::MaxIterations;
        while iterations < self.max_iterations {
            residual = greedy_sweep(&raw, gamma, &v, &mut next, &mut actions);
            std::mem::swap(&mut v, &mut next);
            iterations += 1;
            super::swept(observer, iterations, residual)?;
            guard.check(iterations, residual, &v)?;
            if let Some(rule) = stop.met_by(residual, &v) {
                stopped = Stop::Converged(rule);
                break;
            }
            let policy = PolicyRef::Deterministic(&actions);
            for _ in 0..self.sweeps {
                match self.sweep {
                    Sweep::Jacobi => {
                        policy_sweep_jacobi(mdp, gamma, &policy, &v, &mut next);
                        std::mem::swap(&mut v, &mut next);
                    }
                    Sweep::GaussSeidel => {
                        policy_sweep_gauss_seidel(mdp, gamma, &policy, &mut v);
                    }
                }
            }
        }
        Ok(finish(mdp, gamma, v, iterations, residual, stopped))
    }
}

impl Planner for PolicyIteration {
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        PolicyIteration::solve(self, mdp, observer)
    }
}

impl Planner for ModifiedPolicyIteration {
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        ModifiedPolicyIteration::solve(self, mdp, observer)
    }
}

/// `out = T v` with the first maximizing actions, in parallel; returns the residual.
fn greedy_sweep(raw: &Raw<'_>, gamma: f64, v: &[f64], out: &mut [f64], actions: &mut [usize]) -> f64 {
    out.par_chunks_mut(CHUNK)
        .zip(actions.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (vals, acts))| {
            let mut res = 0.0f64;
            for (i, (x, a)) in vals.iter_mut().zip(acts.iter_mut()).enumerate() {
                let s = c * CHUNK + i;
                let (new, best) = raw.backup(s, gamma, v);
                res = res.max((new - v[s]).abs());
                *x = new;
                *a = best;
            }
            res
        })
        .reduce(|| 0.0, f64::max)
}
