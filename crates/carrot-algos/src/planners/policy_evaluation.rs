//! Policy evaluation: the value `v_π` of a fixed stationary policy
//! (Sutton & Barto §4.1; Puterman §6.2).
//!
//! `v_π` solves the linear system `(I - γ P_π) v = r_π`, where
//! `r_π(s) = Σ_a π(a|s) r(s, a)` and `P_π(s, s') = Σ_a π(a|s) Σ_{k: next_k = s', not terminating} p_k`.
//!
//! * [`PolicyEvaluation`] (a [`Planner`]; [`evaluate_exact`]
//!   is its thin wrapper without an observer) solves it directly (dense LU with partial pivoting)
//!   when at most [`DIRECT_LIMIT`] states are unknown, and otherwise by
//!   Gauss-Seidel sweeps that eliminate self-loops, to a relative accuracy of
//!   about 1e-12.
//! * [`IterativeEvaluation`] is the textbook iterative evaluation to a
//!   tolerance, with the same stopping bound as value iteration.
//!
//! **Discount 1.** The system is singular when the policy can stay forever
//! in a set of states without terminating. Such states are found by a graph
//! search first: if they collect no reward their value is 0; if they collect
//! only costs (negative reward) their value, and that of every state that
//! reaches them, is `-inf`; if they collect positive reward the value is
//! unbounded above and evaluation fails with [`PlanError::UnboundedValue`].

use std::collections::VecDeque;

use carrot_core::{Mdp, Observer};

use super::value_iteration::finish;
use super::StoppingRule;
use super::{
    check_tolerance, resolve_discount, sweep_in_place, sweep_jacobi, DivergenceGuard, PlanError, Planner, PolicyRef,
    Raw, Solution, Stop, Sweep, DONE,
};

/// Largest number of unknowns solved by dense LU; larger systems are solved iteratively.
pub const DIRECT_LIMIT: usize = 1000;

/// Relative accuracy of the iterative exact solver.
const EXACT_TOLERANCE: f64 = 1e-12;

/// Exact evaluation of a fixed stationary policy, as a planner (see the
/// module docs for the method and for discount 1).
///
/// Its [`Solution`] has `values = v_π`, [`Stop::Exact`], `iterations` the
/// sweeps of the large-system solver (0 for a direct solve), residual 0, and
/// `q`, `policy` the one-step lookahead of `v_π` and its greedy policy. The
/// sweep solver reports each sweep to the observer; a direct solve reports
/// nothing.
#[derive(Debug, Clone, Copy)]
pub struct PolicyEvaluation<'a> {
    /// The policy to evaluate.
    pub policy: PolicyRef<'a>,
    /// Override of the model's discount.
    pub discount: Option<f64>,
}

impl<'a> PolicyEvaluation<'a> {
    /// Evaluation of `policy` under the model's discount.
    pub fn new(policy: impl Into<PolicyRef<'a>>) -> PolicyEvaluation<'a> {
        PolicyEvaluation { policy: policy.into(), discount: None }
    }
}

impl Planner for PolicyEvaluation<'_> {
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        let gamma = resolve_discount(mdp, self.discount)?;
        let (values, iterations) = exact_values(mdp, self.policy, Some(gamma), observer)?;
        Ok(finish(mdp, gamma, values, iterations, 0.0, Stop::Exact))
    }
}

/// The exact value of `policy`: a thin wrapper of [`PolicyEvaluation`]
/// without an observer, kept for its many callers.
pub fn evaluate_exact<'a>(
    mdp: &Mdp,
    policy: impl Into<PolicyRef<'a>>,
    discount: Option<f64>,
) -> Result<Solution, PlanError> {
    PolicyEvaluation { policy: policy.into(), discount }.solve(mdp, &mut ())
}

/// `v_π` and the sweeps it took (0 for a direct solve): the values alone,
/// for policy iteration, which needs no Q-table per step.
pub(crate) fn exact_values<O: Observer + ?Sized>(
    mdp: &Mdp,
    policy: PolicyRef<'_>,
    discount: Option<f64>,
    observer: &mut O,
) -> Result<(Vec<f64>, u64), PlanError> {
    policy.check(mdp)?;
    let gamma = resolve_discount(mdp, discount)?;
    let raw = Raw::new(mdp);
    let n = mdp.num_states();
    // fixed[s]: the value of s is known (terminal, or settled by the discount-1 analysis).
    let mut fixed: Vec<bool> = mdp.terminal_states().to_vec();
    let mut values = vec![0.0; n];
    if gamma >= 1.0 {
        classify_improper(mdp, &raw, &policy, &mut fixed, &mut values)?;
    }
    let unknown: Vec<usize> = (0..n).filter(|&s| !fixed[s]).collect();
    let mut iterations = 0;
    if !unknown.is_empty() {
        let solved = if unknown.len() <= DIRECT_LIMIT { direct(&raw, &policy, gamma, &unknown, n) } else { None };
        match solved {
            Some(x) => {
                for (i, &s) in unknown.iter().enumerate() {
                    values[s] = x[i];
                }
            }
            None => iterations = gauss_seidel(&raw, &policy, gamma, &unknown, &mut values, observer)?,
        }
    }
    Ok((values, iterations))
}

/// Expected reward per step of `s` under the policy.
fn policy_reward(raw: &Raw<'_>, policy: &PolicyRef<'_>, s: usize) -> f64 {
    let mut r = 0.0;
    policy.for_each(s, |a, w| r += w * raw.reward[s * raw.num_actions + a]);
    r
}

/// Call `f(next, weight)` for every non-terminating outcome of the policy in `s`.
#[inline]
fn for_each_successor(raw: &Raw<'_>, policy: &PolicyRef<'_>, s: usize, mut f: impl FnMut(usize, f64)) {
    policy.for_each(s, |a, w| {
        let sa = s * raw.num_actions + a;
        let (lo, hi) = (raw.offsets[sa] as usize, raw.offsets[sa + 1] as usize);
        for k in lo..hi {
            let word = raw.next[k];
            if word & DONE == 0 {
                f((word & Mdp::NEXT_MASK) as usize, w * raw.prob[k]);
            }
        }
    });
}

/// With γ = 1: settle the states that never terminate under the policy.
#[allow(clippy::needless_range_loop)] // several arrays indexed by state
fn classify_improper(
    mdp: &Mdp,
    raw: &Raw<'_>,
    policy: &PolicyRef<'_>,
    fixed: &mut [bool],
    values: &mut [f64],
) -> Result<(), PlanError> {
    let n = mdp.num_states();
    // Reverse edges of the policy's chain, CSR.
    let mut count = vec![0usize; n + 1];
    let mut ends = vec![false; n];
    for s in 0..n {
        if fixed[s] {
            continue;
        }
        policy.for_each(s, |a, w| {
            if w <= 0.0 {
                return;
            }
            let sa = s * raw.num_actions + a;
            for k in raw.offsets[sa] as usize..raw.offsets[sa + 1] as usize {
                if raw.prob[k] > 0.0 {
                    if raw.next[k] & DONE != 0 {
                        ends[s] = true;
                    } else {
                        count[(raw.next[k] & Mdp::NEXT_MASK) as usize + 1] += 1;
                    }
                }
            }
        });
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut rev = vec![0u32; count[n]];
    for s in 0..n {
        if fixed[s] {
            continue;
        }
        policy.for_each(s, |a, w| {
            if w <= 0.0 {
                return;
            }
            let sa = s * raw.num_actions + a;
            for k in raw.offsets[sa] as usize..raw.offsets[sa + 1] as usize {
                if raw.prob[k] > 0.0 && raw.next[k] & DONE == 0 {
                    let t = (raw.next[k] & Mdp::NEXT_MASK) as usize;
                    rev[fill[t]] = s as u32;
                    fill[t] += 1;
                }
            }
        });
    }
    let spread = |seed: &mut Vec<bool>| {
        let mut queue: VecDeque<usize> = (0..n).filter(|&s| seed[s]).collect();
        while let Some(t) = queue.pop_front() {
            for &s in &rev[count[t]..count[t + 1]] {
                if !seed[s as usize] {
                    seed[s as usize] = true;
                    queue.push_back(s as usize);
                }
            }
        }
    };
    let mut can_end = ends;
    spread(&mut can_end);
    let mut unbounded = vec![false; n];
    for s in 0..n {
        if fixed[s] || can_end[s] {
            continue;
        }
        let r = policy_reward(raw, policy, s);
        if r > 0.0 {
            return Err(PlanError::UnboundedValue { state: s, reward: r });
        }
        if r < 0.0 {
            unbounded[s] = true;
        }
    }
    spread(&mut unbounded);
    for s in 0..n {
        if fixed[s] {
            continue;
        }
        if unbounded[s] {
            fixed[s] = true;
            values[s] = f64::NEG_INFINITY;
        } else if !can_end[s] {
            fixed[s] = true;
            values[s] = 0.0;
        }
    }
    Ok(())
}

/// Dense LU solve on the unknown states; `None` if the matrix is numerically singular.
fn direct(raw: &Raw<'_>, policy: &PolicyRef<'_>, gamma: f64, unknown: &[usize], n: usize) -> Option<Vec<f64>> {
    let m = unknown.len();
    let mut index = vec![usize::MAX; n];
    for (i, &s) in unknown.iter().enumerate() {
        index[s] = i;
    }
    let mut a = vec![0.0; m * m];
    let mut b = vec![0.0; m];
    for (i, &s) in unknown.iter().enumerate() {
        a[i * m + i] += 1.0;
        b[i] = policy_reward(raw, policy, s);
        for_each_successor(raw, policy, s, |t, p| {
            if index[t] != usize::MAX {
                a[i * m + index[t]] -= gamma * p;
            }
        });
    }
    lu_solve(&mut a, &mut b, m)?;
    Some(b)
}

/// Solve `A x = b` in place (A row-major m x m, overwritten; b becomes x) by
/// Gaussian elimination with partial pivoting. `None` when a pivot vanishes.
pub(crate) fn lu_solve(a: &mut [f64], b: &mut [f64], m: usize) -> Option<()> {
    for col in 0..m {
        let mut piv = col;
        for r in col + 1..m {
            if a[r * m + col].abs() > a[piv * m + col].abs() {
                piv = r;
            }
        }
        if a[piv * m + col].abs() <= 1e-13 || a[piv * m + col].is_nan() {
            return None;
        }
        if piv != col {
            for c in 0..m {
                a.swap(col * m + c, piv * m + c);
            }
            b.swap(col, piv);
        }
        let d = a[col * m + col];
        for r in col + 1..m {
            let f = a[r * m + col] / d;
            if f == 0.0 {
                continue;
            }
            a[r * m + col] = 0.0;
            let (top, bottom) = a.split_at_mut(r * m);
            let pivot_row = &top[col * m + col + 1..col * m + m];
            for (x, &y) in bottom[col + 1..m].iter_mut().zip(pivot_row) {
                *x -= f * y;
            }
            b[r] -= f * b[col];
        }
    }
    for col in (0..m).rev() {
        let mut x = b[col];
        for c in col + 1..m {
            x -= a[col * m + c] * b[c];
        }
        b[col] = x / a[col * m + col];
    }
    Some(())
}

/// Gauss-Seidel with self-loops eliminated, on the unknown states.
fn gauss_seidel<O: Observer + ?Sized>(
    raw: &Raw<'_>,
    policy: &PolicyRef<'_>,
    gamma: f64,
    unknown: &[usize],
    values: &mut [f64],
    observer: &mut O,
) -> Result<u64, PlanError> {
    let max_sweeps = 1_000_000u64;
    let mut delta = f64::INFINITY;
    for sweep in 1..=max_sweeps {
        delta = 0.0;
        let mut scale = 1.0f64;
        for &s in unknown {
            let mut sum = policy_reward(raw, policy, s);
            let mut diag = 0.0;
            for_each_successor(raw, policy, s, |t, p| {
                if t == s {
                    diag += p;
                } else {
                    sum += gamma * p * values[t];
                }
            });
            let new = sum / (1.0 - gamma * diag);
            delta = delta.max((new - values[s]).abs());
            scale = scale.max(new.abs());
            values[s] = new;
        }
        super::swept(observer, sweep, delta)?;
        if !delta.is_finite() {
            return Err(PlanError::NotConverged { iterations: sweep, residual: delta });
        }
        let bound = if gamma < 1.0 { (1.0 - gamma) / gamma } else { 1e-2 };
        if delta <= (EXACT_TOLERANCE * scale * bound).max(16.0 * f64::EPSILON * scale) {
            return Ok(sweep);
        }
    }
    Err(PlanError::NotConverged { iterations: max_sweeps, residual: delta })
}

/// Iterative policy evaluation to a tolerance (Sutton & Barto §4.1).
#[derive(Debug, Clone, PartialEq)]
pub struct IterativeEvaluation {
    /// ε: with γ < 1 the result is within ε/2 of `v_π` in the sup norm (default 1e-8).
    pub tolerance: f64,
    /// Sweep budget (default 100,000).
    pub max_iterations: u64,
    /// Jacobi (parallel) or Gauss-Seidel (in place, as in Sutton & Barto).
    pub sweep: Sweep,
    /// Override of the model's discount.
    pub discount: Option<f64>,
}

impl Default for IterativeEvaluation {
    fn default() -> Self {
        IterativeEvaluation {
            tolerance: super::DEFAULT_TOLERANCE,
            max_iterations: 100_000,
            sweep: Sweep::Jacobi,
            discount: None,
        }
    }
}

impl IterativeEvaluation {
    /// Evaluate `policy` from V = 0, reporting each sweep's residual; the
    /// [`Solution`]'s `q` and `policy` are the lookahead of the values and its greedy policy.
    pub fn evaluate<'a, O: Observer + ?Sized>(
        &self,
        mdp: &Mdp,
        policy: impl Into<PolicyRef<'a>>,
        observer: &mut O,
    ) -> Result<Solution, PlanError> {
        let policy = policy.into();
        policy.check(mdp)?;
        let gamma = resolve_discount(mdp, self.discount)?;
        check_tolerance(self.tolerance)?;
        let mut stop = StoppingRule::new(self.tolerance, gamma);
        let mut v = vec![0.0; mdp.num_states()];
        let mut scratch = vec![0.0; if self.sweep == Sweep::Jacobi { v.len() } else { 0 }];
        let mut guard = DivergenceGuard::new(mdp, gamma);
        let mut stopped = Stop::MaxIterations;
        let mut iterations = 0;
        let mut residual = f64::INFINITY;
        while iterations < self.max_iterations {
            residual = match self.sweep {
                Sweep::Jacobi => {
                    let r = policy_sweep_jacobi(mdp, gamma, &policy, &v, &mut scratch);
                    std::mem::swap(&mut v, &mut scratch);
                    r
                }
                Sweep::GaussSeidel => policy_sweep_gauss_seidel(mdp, gamma, &policy, &mut v),
            };
            iterations += 1;
            super::swept(observer, iterations, residual)?;
            guard.check(iterations, residual, &v)?;
            if let Some(rule) = stop.met_by(residual, &v) {
                stopped = Stop::Converged(rule);
                break;
            }
        }
        Ok(finish(mdp, gamma, v, iterations, residual, stopped))
    }
}

/// One Jacobi sweep of `T_π`, parallel over chunks; returns the residual.
pub(crate) fn policy_sweep_jacobi(mdp: &Mdp, gamma: f64, policy: &PolicyRef<'_>, v: &[f64], out: &mut [f64]) -> f64 {
    let raw = Raw::new(mdp);
    sweep_jacobi(v, out, None, |s| raw.policy_backup(s, gamma, v, policy))
}

/// One in-place sweep of `T_π`; returns the residual.
pub(crate) fn policy_sweep_gauss_seidel(mdp: &Mdp, gamma: f64, policy: &PolicyRef<'_>, v: &mut [f64]) -> f64 {
    let raw = Raw::new(mdp);
    sweep_in_place(v, |s, v| raw.policy_backup(s, gamma, v, policy))
}
