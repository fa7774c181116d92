//! Finite-horizon backward induction (Puterman §4.5; Sutton & Barto §3.3 on
//! episodes with a time limit).
//!
//! With horizon `H` and `t` the number of steps already taken, an episode is
//! cut off (truncated) after step `H`, so `V_H ≡ 0` and for `t = H-1, ..., 0`:
//!
//! ```text
//! Q_t(s, a) = r(s, a) + γ Σ_k p_k (terminates(k) ? 0 : V_{t+1}(next_k))
//! V_t(s)    = 0 if s is terminal, else max_a Q_t(s, a)
//! π_t(s)    = the first a attaining the maximum
//! ```
//!
//! The optimal value under the time limit is `Σ_s start(s) V_0(s)`. This is
//! how an environment with a time limit (FrozenLake-v1: 100 steps) is graded:
//! the best any policy, even one that looks at the clock, can do in `H` steps.
//!
//! Like value iteration, each step of the induction is reported to the
//! observer as an [`Event::Sweep`](carrot_core::Event::Sweep): sweep `k` computes `V_{H-k}`, and its
//! residual is `||V_{H-k} - V_{H-k+1}||_∞`.

use carrot_core::{Mdp, Observer, QTable, TimedPolicy};
use rayon::prelude::*;

use super::{resolve_discount, PlanError, Planner, PolicyRef, Raw, Solution, Stop, Timed};

/// Backward induction's settings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FiniteHorizon {
    /// H, the number of steps (at least 1).
    pub horizon: u32,
    /// Override of the model's discount.
    pub discount: Option<f64>,
    /// Keep `Q_t` for every t (H tables) instead of only `Q_0`.
    pub keep_all_q: bool,
}

impl Planner for FiniteHorizon {
    /// Backward induction over `horizon` steps. The [`Solution`] holds
    /// `V_0`, `Q_0` and `π_0`, `iterations = H`, residual 0 and
    /// [`Stop::Exact`]; [`Solution::timed`] holds every step.
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        let gamma = resolve_discount(mdp, self.discount)?;
        if self.horizon == 0 {
            return Err(PlanError::InvalidSetting("the horizon must be at least 1 step".into()));
        }
        let h = self.horizon as usize;
        let ns = mdp.num_states();
        let raw = Raw::new(mdp);
        let mut values = vec![vec![0.0; ns]; h + 1];
        let mut actions = vec![vec![0usize; ns]; h];
        let mut q = Vec::new();
        for t in (0..h).rev() {
            let (now, later) = values.split_at_mut(t + 1);
            let next = &later[0];
            let residual = now[t]
                .par_iter_mut()
                .zip(actions[t].par_iter_mut())
                .enumerate()
                .map(|(s, (v, a))| {
                    let (best, arg) = raw.backup(s, gamma, next);
                    *v = best;
                    *a = arg;
                    (best - next[s]).abs()
                })
                .reduce(|| 0.0, f64::max);
            super::swept(observer, (h - t) as u64, residual)?;
            if self.keep_all_q || t == 0 {
                q.push(super::q_from_values(mdp, gamma, next));
            }
        }
        q.reverse();
        let first = q.first().cloned().ok_or_else(|| PlanError::InvalidSetting("no time step to plan".into()))?;
        Ok(Solution {
            values: values[0].clone(),
            q: first,
            policy: carrot_core::TabularPolicy(actions[0].clone()),
            iterations: self.horizon as u64,
            residual: 0.0,
            stop: Stop::Exact,
            discount: gamma,
            gain: None,
            timed: Some(Timed { horizon: self.horizon, values, q, policy: TimedPolicy(actions) }),
        })
    }
}

/// The exact value `V_0` of a stationary policy cut off after `horizon` steps.
pub fn evaluate_finite_horizon<'a>(
    mdp: &Mdp,
    policy: impl Into<PolicyRef<'a>>,
    horizon: u32,
    discount: Option<f64>,
) -> Result<Vec<f64>, PlanError> {
    let policy = policy.into();
    policy.check(mdp)?;
    let gamma = resolve_discount(mdp, discount)?;
    let raw = Raw::new(mdp);
    let mut v = vec![0.0; mdp.num_states()];
    let mut next = v.clone();
    for _ in 0..horizon {
        std::mem::swap(&mut v, &mut next);
        v.par_iter_mut().enumerate().for_each(|(s, x)| *x = raw.policy_backup(s, gamma, &next, &policy));
    }
    Ok(v)
}

/// The exact value `V_0` of a time-dependent policy over `horizon` steps
/// (past the policy's last row, its last row is used).
pub fn evaluate_timed(
    mdp: &Mdp,
    policy: &TimedPolicy,
    horizon: u32,
    discount: Option<f64>,
) -> Result<Vec<f64>, PlanError> {
    let gamma = resolve_discount(mdp, discount)?;
    if policy.0.is_empty() && horizon > 0 {
        return Err(PlanError::InvalidPolicy("the time-dependent policy has no rows".into()));
    }
    // Each row used is checked once, not once per step it is used.
    let used = policy.0.len().min(horizon as usize);
    for row in &policy.0[..used] {
        PolicyRef::Deterministic(row).check(mdp)?;
    }
    let raw = Raw::new(mdp);
    let mut v = vec![0.0; mdp.num_states()];
    let mut next = v.clone();
    for t in (0..horizon as usize).rev() {
        let p = PolicyRef::Deterministic(&policy.0[t.min(policy.0.len() - 1)]);
        std::mem::swap(&mut v, &mut next);
        v.par_iter_mut().enumerate().for_each(|(s, x)| *x = raw.policy_backup(s, gamma, &next, &p));
    }
    Ok(v)
}

/// The exact value `V_0` of a time-aware Q-table's greedy policy over
/// `horizon` steps, by backward induction: at step `t` the policy is
/// uniform over the maxima of row `t * S + s` ([`QTable::row_at`]; past the
/// table's own horizon, its last layer), as rollouts break its ties:
///
/// ```text
/// V_H ≡ 0,   V_t(s) = Σ_{a ∈ argmax Q_t(s, ·)} (1 / |argmax|) (r(s, a) + γ Σ_k p_k V_{t+1}(next_k))
/// ```
///
/// A table with no horizon is the stationary greedy policy.
pub fn evaluate_time_aware(mdp: &Mdp, q: &QTable, horizon: u32, discount: Option<f64>) -> Result<Vec<f64>, PlanError> {
    let ns = mdp.num_states();
    if q.states() != ns || q.actions() != mdp.num_actions() {
        return Err(PlanError::InvalidPolicy(format!(
            "the Q-table has {} states x {} actions per step, the model has {} states x {} actions",
            q.states(),
            q.actions(),
            ns,
            mdp.num_actions()
        )));
    }
    let gamma = resolve_discount(mdp, discount)?;
    let raw = Raw::new(mdp);
    let na = mdp.num_actions();
    let mut v = vec![0.0; ns];
    let mut next = v.clone();
    for t in (0..horizon as usize).rev() {
        std::mem::swap(&mut v, &mut next);
        v.par_iter_mut().enumerate().for_each(|(s, x)| {
            *x = 0.0;
            if mdp.is_terminal(s) {
                return;
            }
            let set = super::argmax_set(q.row(q.row_at(t, s)), 0.0);
            let w = 1.0 / set.len() as f64;
            for a in set {
                if let Some(qa) = raw.q(s * na + a, gamma, &next) {
                    *x += w * qa;
                }
            }
        });
    }
    Ok(v)
}
