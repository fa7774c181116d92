//! Planners: exact dynamic programming over an explicit [`Mdp`].
//!
//! Every planner works on the model's flat arrays and shares one backup:
//!
//! ```text
//! Q(s, a) = r(s, a) + γ Σ_k p_k · (terminates(k) ? 0 : V(next_k))
//! V(s)    = 0                       if s is terminal
//!         = max_a Q(s, a)           otherwise
//! ```
//!
//! where `r(s, a)` is [`Mdp::expected_reward`]. A pair with no outcome (only
//! possible in a terminal state) is skipped.
//!
//! * [`policy_evaluation`]: the value of a fixed policy, exactly (a linear
//!   solve) or iteratively to a tolerance.
//! * [`value_iteration`](mod@value_iteration): Jacobi (parallel, bit-identical whatever the thread
//!   count) and Gauss-Seidel sweeps, stopping on a residual bound that
//!   guarantees `||V - V*||_inf <= ε`; [`SpanValueIteration`], the option that
//!   stops on the span seminorm with MacQueen's bounds (the same guarantee,
//!   far fewer sweeps on fast-mixing models).
//! * [`policy_iteration`]: policy iteration and modified policy iteration.
//! * [`finite_horizon`]: backward induction under a time limit, with a policy
//!   that depends on the time step.
//!
//! **One shape.** Every planner implements [`Planner`]: a struct holds only
//! its settings (and, for [`PolicyEvaluation`], the policy), and
//! [`Planner::solve`] takes the model and an
//! [`Observer`] that receives one
//! [`Event::Sweep`](carrot_core::Event::Sweep) per sweep (per time step for
//! backward induction) and is asked after each one whether to stop
//! ([`PlanError::Stopped`]), and returns one [`Solution`]. Why a run stopped is
//! data ([`Stop`]); a problem whose values diverge is an error
//! ([`PlanError::Diverged`]), never an endless loop. The docs in
//! `docs/algorithms.md` state every update and stopping rule.

pub mod average_reward;
pub mod finite_horizon;
pub mod policy_evaluation;
pub mod policy_iteration;
pub mod value_iteration;

use carrot_core::{Mdp, Observer, QTable, TabularPolicy, TimedPolicy};
use rayon::prelude::*;
use thiserror::Error;

pub use average_reward::{AveragePolicyIteration, RelativeValueIteration};
pub use finite_horizon::{evaluate_finite_horizon, evaluate_time_aware, evaluate_timed, FiniteHorizon};
pub use policy_evaluation::{evaluate_exact, IterativeEvaluation, PolicyEvaluation};
pub use policy_iteration::{ModifiedPolicyIteration, PolicyIteration};
pub use value_iteration::{gauss_seidel_sweep, jacobi_sweep, SpanValueIteration, ValueIteration};

/// The default ε of the iterative planners (value iteration, modified policy
/// iteration, iterative evaluation): with γ < 1 a result within ε of the
/// fixed point (`carrot solve --tolerance` shows it as its default).
pub const DEFAULT_TOLERANCE: f64 = 1e-8;

/// The default partial evaluation sweeps per step of modified policy
/// iteration (`carrot solve --sweeps`).
pub const DEFAULT_MPI_SWEEPS: u32 = 5;

/// Why a planner failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// The values grow without bound (γ = 1 with a reward cycle that never ends).
    #[error(
        "values diverge: after {iteration} iterations V({state}) = {value} and still growing; {}",
        diverge_cause(*discount)
    )]
    Diverged {
        /// Sweep at which divergence was detected.
        iteration: u64,
        /// The state with the largest |V|.
        state: usize,
        /// Its value.
        value: f64,
        /// The discount of the run.
        discount: f64,
    },
    /// Under the evaluated policy a state never terminates and keeps
    /// collecting positive (or mixed-sign) reward, so with discount 1 its value is unbounded.
    #[error(
        "under this policy state {state} never terminates and collects reward {reward} per visit; \
         with discount 1 its value is unbounded"
    )]
    UnboundedValue {
        /// The state.
        state: usize,
        /// Its expected reward per step under the policy.
        reward: f64,
    },
    /// The observer asked the run to stop (Ctrl-C in the Python package).
    #[error("stopped by the caller after {iterations} sweeps")]
    Stopped {
        /// Sweeps done.
        iterations: u64,
    },
    /// An iterative solver did not reach its tolerance.
    #[error("policy evaluation did not converge: residual {residual} after {iterations} sweeps")]
    NotConverged {
        /// Sweeps done.
        iterations: u64,
        /// Last residual.
        residual: f64,
    },
    /// A policy of the wrong size, or with an action out of range or without outcomes.
    #[error("invalid policy: {0}")]
    InvalidPolicy(String),
    /// A setting out of range (tolerance, discount, horizon).
    #[error("invalid setting: {0}")]
    InvalidSetting(String),
    /// The average-reward criterion on a model whose episodes end.
    #[error(
        "the average-reward criterion needs a continuing model, and state {state} {}: use the discounted \
         criterion (the return of an episode)",
        if *.terminal { "is terminal" } else { "has an outcome that ends the episode" }
    )]
    NotContinuing {
        /// A state that is terminal or has an ending outcome.
        state: String,
        /// Whether the state is terminal (else one of its outcomes ends the episode).
        terminal: bool,
    },
    /// The average-reward criterion on a multichain model.
    #[error(
        "the model is multichain: {first} and {second} are two of {classes} closed classes of states ({why}), \
         so the long-run average reward depends on where a run starts; the average criterion needs a unichain model"
    )]
    Multichain {
        /// How many closed classes.
        classes: usize,
        /// The first class, by its first states.
        first: String,
        /// The second.
        second: String,
        /// Why they are closed.
        why: String,
    },
    /// Relative value iteration whose bounds on the gain stopped closing: the optimal gain is not one number.
    #[error(
        "the optimal average reward differs between states: after {iterations} sweeps it lies between {low} and \
         {high} and the bounds have stopped closing; the average criterion needs a unichain model"
    )]
    GainNotConstant {
        /// Sweeps done.
        iterations: u64,
        /// The lower bound on the gain.
        low: f64,
        /// The upper bound.
        high: f64,
    },
}

/// The stopping rule of the iterative planners (value iteration, modified
/// policy iteration, iterative policy evaluation); see `docs/algorithms.md`.
///
/// Let `δ_k = ||V_{k+1} - V_k||_∞` be a sweep's residual.
///
/// * 0 < γ < 1: stop when `δ_k < ε (1 - γ) / (2 γ)`; then
///   `||V_{k+1} - V*||_∞ ≤ γ/(1-γ) · δ_k < ε/2` (a guarantee).
/// * γ = 0: one sweep is exact.
/// * γ = 1: there is no contraction, and `δ_k < ε` alone can stop far from
///   `V*` (4.0e-7 with ε = 1e-8 on FrozenLake-v1, where the residual
///   shrinks by ρ ≈ 0.98 a sweep). The run stops when `δ_k < ε` *and* the
///   geometric estimate of the distance still to go, `δ_k · ρ/(1 - ρ)` with
///   `ρ = δ_k / δ_{k-1}` the observed rate, is below ε too (an estimate,
///   not a guarantee: exact once the rate has settled, as it does on
///   problems where every policy terminates), or when `δ_k` is at the
///   rounding level of the values (`δ_k ≤ 8 ε_mach · max|V|`), or 0.
#[derive(Debug, Clone)]
pub struct StoppingRule {
    tolerance: f64,
    gamma: f64,
    last: Option<f64>,
}

impl StoppingRule {
    /// The rule for tolerance ε and discount γ.
    pub fn new(tolerance: f64, gamma: f64) -> StoppingRule {
        StoppingRule { tolerance, gamma, last: None }
    }

    /// Whether the sweep that gave `residual` and `values` meets the rule
    /// (call once per sweep, in order).
    pub fn met(&mut self, residual: f64, values: &[f64]) -> bool {
        self.met_by(residual, values).is_some()
    }

    /// Which part of the rule the sweep that gave `residual` and `values`
    /// meets, if any (call once per sweep, in order).
    pub fn met_by(&mut self, residual: f64, values: &[f64]) -> Option<Converged> {
        let prev = self.last.replace(residual);
        if self.gamma < 1.0 {
            let ok = residual < ValueIteration::threshold(self.tolerance, self.gamma);
            return ok.then_some(if self.gamma <= 0.0 { Converged::OneSweep } else { Converged::Bound });
        }
        if residual == 0.0 {
            return Some(Converged::ZeroResidual);
        }
        // (a NaN residual never meets the rule)
        if residual.is_nan() || residual >= self.tolerance {
            return None;
        }
        let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if residual <= 8.0 * f64::EPSILON * scale {
            return Some(Converged::Rounding);
        }
        match prev {
            Some(p) if p > 0.0 && residual < p => {
                let rho = residual / p;
                (residual * rho / (1.0 - rho) < self.tolerance).then_some(Converged::Estimate)
            }
            _ => None,
        }
    }

    /// The rule in words, for reports: `residual < ε(1-γ)/(2γ) = 5.56e-10,
    /// so ||V - V*|| < ε/2 = 5.0e-9` and the like.
    pub fn describe(tolerance: f64, gamma: f64) -> String {
        if gamma <= 0.0 {
            "γ = 0: one sweep is exact".to_string()
        } else if gamma < 1.0 {
            format!(
                "residual < ε(1-γ)/(2γ) = {:.2e}, so ||V - V*|| < ε/2 = {:.1e}",
                ValueIteration::threshold(tolerance, gamma),
                tolerance / 2.0
            )
        } else {
            format!(
                "residual < ε = {tolerance:.1e} and estimated distance to V* residual·ρ/(1-ρ) < ε, \
                 ρ the last ratio of residuals (γ = 1: an estimate, no bound)"
            )
        }
    }

    /// What is known of `||V - V*||_∞` after a sweep with `residual`: the
    /// bound `γ/(1-γ) · residual` when γ < 1, nothing when γ = 1.
    pub fn error_bound(gamma: f64, residual: f64) -> Option<f64> {
        if gamma <= 0.0 {
            Some(0.0)
        } else if gamma < 1.0 {
            Some(gamma / (1.0 - gamma) * residual)
        } else {
            None
        }
    }
}

/// A planner: settings that turn a model into a [`Solution`].
///
/// Every planner of this module implements it, so a caller can run any of
/// them the same way and read one result type.
pub trait Planner {
    /// Plan on `mdp`, reporting every sweep to `observer` as an
    /// [`Event::Sweep`](carrot_core::Event::Sweep).
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError>;
}

/// Why values diverge, by discount: a reward cycle that never ends (γ = 1),
/// or rewards too large for floating point (γ < 1, where values are bounded
/// by max|r| / (1 - γ)).
fn diverge_cause(discount: f64) -> String {
    if discount >= 1.0 {
        "with discount 1 some policy collects reward forever without terminating (on a continuing model, \
         `--criterion average` plans for the average reward per step instead)"
            .to_string()
    } else {
        format!(
            "with discount {discount} the values are bounded by max|r|/(1-γ), so the rewards are too large \
             for floating point"
        )
    }
}

/// Why a planner stopped: the one answer every [`Solution`] carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// An iterative planner met its stopping rule, by the rule given.
    Converged(Converged),
    /// The iteration budget ran out first: the values are not within the tolerance.
    MaxIterations,
    /// The values are exact by construction, without a tolerance: backward
    /// induction over a horizon, or policy evaluation by a linear solve
    /// (dense LU, or its sweeps to a relative 1e-12 on large systems).
    Exact,
}

impl Stop {
    /// Whether the values can be used as the answer (converged or exact).
    pub fn is_done(&self) -> bool {
        !matches!(self, Stop::MaxIterations)
    }
}

/// Which stopping rule a converged run met (see [`StoppingRule`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Converged {
    /// 0 < γ < 1: the residual fell below `ε (1 - γ) / (2 γ)`, so
    /// `||V - V*||_∞ < ε/2` (a guarantee).
    Bound,
    /// γ = 0: one sweep is exact.
    OneSweep,
    /// γ = 1: a sweep changed no value.
    ZeroResidual,
    /// γ = 1: the residual is at the rounding level of the values.
    Rounding,
    /// γ = 1: the residual and the geometric estimate of the distance still
    /// to go are both below ε (an estimate, not a guarantee).
    Estimate,
    /// Policy iteration: an improvement step changed no action.
    PolicyStable,
    /// 0 < γ < 1, [`SpanValueIteration`]: the span of a sweep's change fell
    /// below `ε (1 - γ) / γ`, and the values are MacQueen's midpoint, so
    /// `||V - V*||_∞ < ε/2` (a guarantee).
    Span,
}

/// The order in which a sweep updates states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sweep {
    /// Every state from the previous sweep's values (parallel).
    #[default]
    Jacobi,
    /// In place, in state order, each update seeing the ones before it (sequential).
    GaussSeidel,
}

/// The result of every [`Planner`].
///
/// For backward induction ([`FiniteHorizon`]) `values`, `q` and `policy` are
/// those of the first step (`t = 0`) and [`Solution::timed`] holds the rest.
/// For [`PolicyEvaluation`] `values` is `v_π` and `q`, `policy` are its
/// one-step lookahead and greedy improvement.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// V, one value per state (0 in terminal states).
    pub values: Vec<f64>,
    /// Q computed from `values` by one backup (terminal rows are 0); for
    /// backward induction `Q_0`, computed from `V_1`.
    pub q: QTable,
    /// The greedy policy of `q`, ties going to the lowest action index
    /// (terminal states get action 0); policy iteration's own stable policy.
    pub policy: TabularPolicy,
    /// Sweeps (value iteration, iterative evaluation), improvement steps
    /// (policy iteration), time steps (backward induction), 0 for a direct solve.
    pub iterations: u64,
    /// The last residual `||V_{k+1} - V_k||_inf` (0 for policy iteration
    /// when stable and for exact solves).
    pub residual: f64,
    /// Why it stopped.
    pub stop: Stop,
    /// The discount used.
    pub discount: f64,
    /// The gain ρ, the average reward per step, under the average-reward
    /// criterion ([`RelativeValueIteration`]; `values` is then the bias);
    /// `None` for the discounted and total criteria.
    pub gain: Option<f64>,
    /// The time-dependent part of a finite-horizon solution (`None` for the
    /// stationary planners).
    pub timed: Option<Timed>,
}

/// What backward induction adds to a [`Solution`]: values and actions for every time step.
#[derive(Debug, Clone, PartialEq)]
pub struct Timed {
    /// H.
    pub horizon: u32,
    /// `values[t][s] = V_t(s)` for `t = 0..=H` (`values[H]` is all 0).
    pub values: Vec<Vec<f64>>,
    /// `q[t] = Q_t` for `t = 0..H` when [`FiniteHorizon::keep_all_q`], otherwise only `Q_0`.
    pub q: Vec<QTable>,
    /// `policy.0[t][s]`: the optimal action with `t` steps taken.
    pub policy: TimedPolicy,
}

impl Solution {
    /// The value under the model's start distribution.
    pub fn start_value(&self, mdp: &Mdp) -> f64 {
        start_value(mdp, &self.values)
    }
}

/// `Σ_s start(s) V(s)`.
pub fn start_value(mdp: &Mdp, values: &[f64]) -> f64 {
    mdp.start().iter().map(|&(s, p)| p * values.get(s as usize).copied().unwrap_or(0.0)).sum()
}

/// A stationary stochastic policy: for each state a distribution over
/// actions, stored sparsely (only actions with positive probability).
#[derive(Debug, Clone, PartialEq)]
pub struct StochasticPolicy {
    offsets: Vec<usize>,
    actions: Vec<u32>,
    probs: Vec<f64>,
}

impl StochasticPolicy {
    /// From one list of `(action, probability)` per state; each list must be
    /// non-empty and sum to 1 within 1e-9.
    pub fn from_rows(rows: &[Vec<(usize, f64)>], num_actions: usize) -> Result<StochasticPolicy, PlanError> {
        let mut p = StochasticPolicy { offsets: vec![0], actions: Vec::new(), probs: Vec::new() };
        for (s, row) in rows.iter().enumerate() {
            let mut sum = 0.0;
            for &(a, w) in row {
                if a >= num_actions || !w.is_finite() || w < 0.0 {
                    return Err(PlanError::InvalidPolicy(format!(
                        "state {s}: action {a} with probability {w} (the model has actions 0..{num_actions})"
                    )));
                }
                sum += w;
                if w > 0.0 {
                    p.actions.push(a as u32);
                    p.probs.push(w);
                }
            }
            if (sum - 1.0).abs() > 1e-9 {
                return Err(PlanError::InvalidPolicy(format!("state {s}: probabilities sum to {sum}, expected 1")));
            }
            p.offsets.push(p.actions.len());
        }
        Ok(p)
    }

    /// The greedy policy of a Q-table that is uniform over the tied maxima
    /// of each row: the exact counterpart of breaking ties at random.
    /// Values within `tie_tolerance · max(1, |max|)` of the row maximum count as tied
    /// (use 0 for exact ties only, as rollouts break them).
    pub fn uniform_greedy(q: &QTable, tie_tolerance: f64) -> StochasticPolicy {
        let mut p = StochasticPolicy { offsets: vec![0], actions: Vec::new(), probs: Vec::new() };
        for s in 0..q.rows() {
            let set = argmax_set(q.row(s), tie_tolerance);
            let w = 1.0 / set.len() as f64;
            for a in set {
                p.actions.push(a as u32);
                p.probs.push(w);
            }
            p.offsets.push(p.actions.len());
        }
        p
    }

    /// The deterministic policy as a distribution.
    pub fn from_deterministic(policy: &TabularPolicy) -> StochasticPolicy {
        StochasticPolicy {
            offsets: (0..=policy.0.len()).collect(),
            // An action past u32::MAX stays out of range rather than wrapping to a valid one.
            actions: policy.0.iter().map(|&a| u32::try_from(a).unwrap_or(u32::MAX)).collect(),
            probs: vec![1.0; policy.0.len()],
        }
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The `(action, probability)` pairs of state `s`.
    pub fn row(&self, s: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.offsets[s]..self.offsets[s + 1];
        self.actions[r.clone()].iter().zip(&self.probs[r]).map(|(&a, &w)| (a as usize, w))
    }
}

/// Acting by the distribution: one uniform draw per step, the first action
/// whose cumulative probability passes it (the last one, against rounding).
impl carrot_core::Policy for StochasticPolicy {
    #[inline]
    fn action<R: rand::Rng + ?Sized>(&self, obs: usize, _t: usize, rng: &mut R) -> usize {
        let r = self.offsets[obs]..self.offsets[obs + 1];
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for k in r.clone() {
            acc += self.probs[k];
            if u < acc {
                return self.actions[k] as usize;
            }
        }
        r.last().map_or(0, |k| self.actions[k] as usize)
    }
}

/// Indices within `tol · max(1, |max|)` of the row maximum (never empty for a non-empty row).
pub fn argmax_set(row: &[f64], tol: f64) -> Vec<usize> {
    let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // An infinite maximum has no slack (0 · inf would be NaN and tie nothing).
    let slack = if m.is_finite() { tol * m.abs().max(1.0) } else { 0.0 };
    let set: Vec<usize> = (0..row.len()).filter(|&a| row[a] >= m - slack).collect();
    if set.is_empty() {
        vec![0]
    } else {
        set
    }
}

/// A policy to evaluate: deterministic or stochastic, stationary.
#[derive(Debug, Clone, Copy)]
pub enum PolicyRef<'a> {
    /// One action per state.
    Deterministic(&'a [usize]),
    /// A distribution per state.
    Stochastic(&'a StochasticPolicy),
}

impl<'a> From<&'a TabularPolicy> for PolicyRef<'a> {
    fn from(p: &'a TabularPolicy) -> Self {
        PolicyRef::Deterministic(&p.0)
    }
}

impl<'a> From<&'a StochasticPolicy> for PolicyRef<'a> {
    fn from(p: &'a StochasticPolicy) -> Self {
        PolicyRef::Stochastic(p)
    }
}

impl PolicyRef<'_> {
    /// Number of states the policy covers.
    pub fn num_states(&self) -> usize {
        match self {
            PolicyRef::Deterministic(a) => a.len(),
            PolicyRef::Stochastic(p) => p.num_states(),
        }
    }

    /// Call `f(action, weight)` for every action taken in `s`.
    #[inline]
    pub fn for_each(&self, s: usize, mut f: impl FnMut(usize, f64)) {
        match self {
            PolicyRef::Deterministic(a) => f(a[s], 1.0),
            PolicyRef::Stochastic(p) => {
                for (a, w) in p.row(s) {
                    f(a, w)
                }
            }
        }
    }

    /// Check the size and that every action used in a non-terminal state exists and has outcomes.
    pub(crate) fn check(&self, mdp: &Mdp) -> Result<(), PlanError> {
        if self.num_states() != mdp.num_states() {
            return Err(PlanError::InvalidPolicy(format!(
                "the policy covers {} states, the model has {}",
                self.num_states(),
                mdp.num_states()
            )));
        }
        let mut bad = None;
        for s in 0..mdp.num_states() {
            if mdp.is_terminal(s) {
                continue;
            }
            self.for_each(s, |a, _| {
                if bad.is_none() && (a >= mdp.num_actions() || !mdp.has_outcomes(s, a)) {
                    bad = Some((s, a));
                }
            });
            if let Some((s, a)) = bad {
                return Err(PlanError::InvalidPolicy(format!(
                    "state {s}: action {a} does not exist or has no outcome (the model has actions 0..{})",
                    mdp.num_actions()
                )));
            }
        }
        Ok(())
    }
}

/// Value iteration with `settings` and no observer (a thin wrapper of
/// `settings.solve(mdp, &mut ())`, kept for its many callers).
pub fn value_iteration(mdp: &Mdp, settings: &ValueIteration) -> Result<Solution, PlanError> {
    settings.solve(mdp, &mut ())
}

pub(crate) const DONE: u32 = !Mdp::NEXT_MASK;

/// The flat arrays of a model, borrowed once for hot loops.
#[derive(Clone, Copy)]
pub(crate) struct Raw<'a> {
    pub offsets: &'a [u64],
    pub next: &'a [u32],
    pub prob: &'a [f64],
    pub reward: &'a [f64],
    pub terminal: &'a [bool],
    pub num_actions: usize,
}

impl<'a> Raw<'a> {
    pub fn new(mdp: &'a Mdp) -> Raw<'a> {
        Raw {
            offsets: mdp.offsets(),
            next: mdp.raw_next(),
            prob: mdp.probabilities(),
            reward: mdp.expected_rewards(),
            terminal: mdp.terminal_states(),
            num_actions: mdp.num_actions(),
        }
    }

    /// `Σ_k p_k (terminates(k) ? 0 : v(next_k))` over the outcomes of pair `sa`,
    /// summed in stored order; `None` for a pair without outcomes.
    #[inline(always)]
    pub fn expected_next(&self, sa: usize, v: &[f64]) -> Option<f64> {
        let lo = self.offsets[sa] as usize;
        let hi = self.offsets[sa + 1] as usize;
        if lo == hi {
            return None;
        }
        let mut acc = 0.0;
        for (&w, &p) in self.next[lo..hi].iter().zip(&self.prob[lo..hi]) {
            if w & DONE == 0 {
                acc += p * v[(w & Mdp::NEXT_MASK) as usize];
            }
        }
        Some(acc)
    }

    /// Q(s, a) from `v`; `None` for a pair without outcomes.
    #[inline(always)]
    pub fn q(&self, sa: usize, gamma: f64, v: &[f64]) -> Option<f64> {
        self.expected_next(sa, v).map(|e| self.reward[sa] + gamma * e)
    }

    /// `(max_a Q(s, a), first maximizing action)`; `(0, 0)` for terminal states.
    #[inline(always)]
    pub fn backup(&self, s: usize, gamma: f64, v: &[f64]) -> (f64, usize) {
        if self.terminal[s] {
            return (0.0, 0);
        }
        let (mut best, mut best_a, mut any) = (f64::NEG_INFINITY, 0, false);
        let base = s * self.num_actions;
        for a in 0..self.num_actions {
            if let Some(q) = self.q(base + a, gamma, v) {
                any = true;
                if q > best {
                    best = q;
                    best_a = a;
                }
            }
        }
        if !any {
            return (0.0, 0);
        }
        (best, best_a)
    }

    /// The value of `s` under a policy from `v` (0 for terminal states).
    #[inline(always)]
    pub fn policy_backup(&self, s: usize, gamma: f64, v: &[f64], policy: &PolicyRef<'_>) -> f64 {
        if self.terminal[s] {
            return 0.0;
        }
        let base = s * self.num_actions;
        let mut total = 0.0;
        policy.for_each(s, |a, w| {
            if let Some(q) = self.q(base + a, gamma, v) {
                total += w * q;
            }
        });
        total
    }
}

/// Q computed from V by one backup, as a table named like the model
/// (terminal rows are 0; pairs without outcomes are 0). In parallel over
/// chunks of states; each entry is one backup, so the table does not depend
/// on the number of threads.
pub fn q_from_values(mdp: &Mdp, discount: f64, values: &[f64]) -> QTable {
    let raw = Raw::new(mdp);
    let (ns, na) = (mdp.num_states(), mdp.num_actions());
    let mut q = QTable::new(ns, na, 0.0, mdp.shared_state_names().clone(), mdp.shared_action_names().clone());
    if na == 0 {
        return q;
    }
    q.values_mut().par_chunks_mut(CHUNK * na).enumerate().for_each(|(c, rows)| {
        for (i, row) in rows.chunks_mut(na).enumerate() {
            let s = c * CHUNK + i;
            if mdp.is_terminal(s) {
                continue;
            }
            for (a, x) in row.iter_mut().enumerate() {
                *x = raw.q(s * na + a, discount, values).unwrap_or(0.0);
            }
        }
    });
    q
}

/// The greedy policy of V (first maximizing action; action 0 in terminal
/// states), in parallel over states.
pub fn greedy_policy(mdp: &Mdp, discount: f64, values: &[f64]) -> TabularPolicy {
    let raw = Raw::new(mdp);
    TabularPolicy((0..mdp.num_states()).into_par_iter().map(|s| raw.backup(s, discount, values).1).collect())
}

pub(crate) fn resolve_discount(mdp: &Mdp, discount: Option<f64>) -> Result<f64, PlanError> {
    let g = discount.unwrap_or(mdp.discount());
    if !(0.0..=1.0).contains(&g) {
        return Err(PlanError::InvalidSetting(format!("the discount must be in [0, 1], found {g}")));
    }
    Ok(g)
}

/// The tolerance ε of an iterative planner: positive and finite.
pub(crate) fn check_tolerance(tolerance: f64) -> Result<(), PlanError> {
    if tolerance > 0.0 && tolerance.is_finite() {
        Ok(())
    } else {
        Err(PlanError::InvalidSetting(format!("the tolerance must be positive, found {tolerance}")))
    }
}

/// How many transitions ahead of the one being summed a Jacobi sweep asks
/// the cache for `V(next)`: the reads of `V` are scattered over the whole
/// vector, so waiting for each in turn would leave the memory idle.
pub(crate) const PREFETCH_AHEAD: usize = 96;

/// Ask the cache for `v[w & NEXT_MASK]` without waiting for it (a hint:
/// no effect on any value; nothing on targets without a prefetch instruction).
#[inline(always)]
pub(crate) fn prefetch(v: &[f64], w: u32) {
    #[cfg(target_arch = "x86_64")]
    {
        let p = v.as_ptr().wrapping_add((w & Mdp::NEXT_MASK) as usize);
        // SAFETY: a prefetch is a hint that reads nothing into the program and
        // cannot fault, whatever the address; SSE is part of every x86_64 target.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (v, w);
}

/// States per parallel chunk of a Jacobi sweep.
pub(crate) const CHUNK: usize = 4096;

/// One Jacobi sweep, `out[s] = update(s)` for every state, in parallel over
/// fixed chunks of states; `update` reads only the previous values `v`.
/// Returns the residual `max_s |out[s] - v[s]|`, which does not depend on the
/// number of threads (each value is one call, the residual a max).
///
/// With `reads: Some(raw)`, `update(s)` reads `v` at every outcome of every
/// action of `s` (a backup over all actions), and the sweep asks the cache
/// for those values [`PREFETCH_AHEAD`] transitions before they are summed:
/// at 1M states this halves a sweep's time (the reads of `V` are scattered
/// over 8 MB). A hint only: the values are the same bits either way.
#[inline]
pub(crate) fn sweep_jacobi(
    v: &[f64],
    out: &mut [f64],
    reads: Option<&Raw<'_>>,
    update: impl Fn(usize) -> f64 + Sync,
) -> f64 {
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let first = c * CHUNK;
            // The transitions of the chunk's states: [ahead, end) are still to prefetch.
            let (mut ahead, end) = match reads {
                Some(raw) => (
                    raw.offsets[first * raw.num_actions] as usize,
                    raw.offsets[(first + chunk.len()) * raw.num_actions] as usize,
                ),
                None => (0, 0),
            };
            let mut res = 0.0f64;
            for (i, x) in chunk.iter_mut().enumerate() {
                let s = first + i;
                if let Some(raw) = reads {
                    let upto = (raw.offsets[(s + 1) * raw.num_actions] as usize + PREFETCH_AHEAD).min(end);
                    for &w in &raw.next[ahead.min(upto)..upto] {
                        prefetch(v, w);
                    }
                    ahead = ahead.max(upto);
                }
                let new = update(s);
                res = res.max((new - v[s]).abs());
                *x = new;
            }
            res
        })
        .reduce(|| 0.0, f64::max)
}

/// One Gauss-Seidel sweep in place, in state order: `v[s] = update(s, v)`,
/// each update seeing the ones before it. Returns the residual
/// `max_s |V_new(s) - V_old(s)|`.
#[inline]
pub(crate) fn sweep_in_place(v: &mut [f64], update: impl Fn(usize, &[f64]) -> f64) -> f64 {
    let mut res = 0.0f64;
    for s in 0..v.len() {
        let new = update(s, v);
        res = res.max((new - v[s]).abs());
        v[s] = new;
    }
    res
}

pub(crate) fn max_abs_reward(mdp: &Mdp) -> f64 {
    let (lo, hi) = mdp.reward_range();
    lo.abs().max(hi.abs())
}

/// Detects values that grow without bound when γ = 1 (see `docs/algorithms.md`):
/// a residual that has not shrunk at all over a window of sweeps longer than
/// any path without repeated states, or a value past an absolute limit.
pub(crate) struct DivergenceGuard {
    window: u64,
    history: std::collections::VecDeque<f64>,
    limit: f64,
    active: bool,
    gamma: f64,
}

impl DivergenceGuard {
    pub fn new(mdp: &Mdp, gamma: f64) -> DivergenceGuard {
        let window = (2 * mdp.num_states() as u64).max(1000);
        DivergenceGuard {
            window,
            history: std::collections::VecDeque::new(),
            limit: 1e15 * max_abs_reward(mdp).max(1.0),
            active: gamma >= 1.0,
            gamma,
        }
    }

    /// Check after sweep `iteration` with residual `residual`.
    pub fn check(&mut self, iteration: u64, residual: f64, values: &[f64]) -> Result<(), PlanError> {
        let (state, value) = values.iter().enumerate().fold((0, 0.0f64), |(bs, bv), (s, &v)| {
            if v.abs() > bv.abs() || v.is_nan() {
                (s, v)
            } else {
                (bs, bv)
            }
        });
        if !value.is_finite() || value.abs() > self.limit || !residual.is_finite() {
            return Err(PlanError::Diverged { iteration, state, value, discount: self.gamma });
        }
        if !self.active {
            return Ok(());
        }
        self.history.push_back(residual);
        if self.history.len() as u64 > self.window {
            let old = self.history.pop_front().unwrap_or(0.0);
            if residual > 0.0 && residual >= old * (1.0 - 1e-12) {
                return Err(PlanError::Diverged { iteration, state, value, discount: self.gamma });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;

/// Report a sweep to `observer`, and stop if it asks ([`Observer::should_stop`]):
/// every planner's sweep ends here.
#[inline]
pub(crate) fn swept<O: carrot_core::Observer + ?Sized>(
    observer: &mut O,
    iteration: u64,
    residual: f64,
) -> Result<(), PlanError> {
    observer.observe(&carrot_core::Event::Sweep { iteration, residual });
    if observer.should_stop() {
        return Err(PlanError::Stopped { iterations: iteration });
    }
    Ok(())
}
