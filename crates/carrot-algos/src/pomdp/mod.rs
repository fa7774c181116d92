//! Planning over beliefs: a model whose outcomes carry percepts, seen as a
//! partially observable MDP.
//!
//! # The view
//!
//! A [`Pomdp`] is built from an [`Mdp`] whose outcomes carry percepts (a
//! Cassandra `.POMDP` file, a course file with percepts). The outcomes of
//! `(s, a)` are joint draws of the next state and the percept, so the view
//! holds, in flat CSR arrays indexed by `s * A + a`,
//!
//! ```text
//! P(s', o | s, a)   the outcomes that do not terminate: next state, percept, probability
//! R(s, a)           the expected reward of the pair (terminating outcomes included)
//! b0                the model's start distribution (Cassandra's `start:`)
//! ```
//!
//! For a Cassandra file `P(s', o | s, a) = T(s'|s,a) O(o|s',a)`; a course
//! file may make the percept depend on `s` too, and nothing here assumes it
//! does not. An outcome that terminates pays its reward and ends the
//! episode: it carries no future value and no belief, so a belief's
//! successors have total probability below one when the episode can end.
//! A pair with no outcome pays 0 and ends.
//!
//! # The belief update
//!
//! ```text
//! b'(s') = Σ_s b(s) P(s', o | s, a) / P(o | b, a),   P(o | b, a) = Σ_s' Σ_s b(s) P(s', o | s, a)
//! ```
//!
//! which is `b'(s') ∝ O(o|s',a) Σ_s T(s'|s,a) b(s)` when the percept depends
//! on `s'` and `a` only. [`Belief`] is sparse (the states of positive
//! probability, in increasing order); [`Successors`] computes the successors
//! of a belief under one action for every percept at once, into buffers it
//! keeps, so the solvers' inner loops allocate nothing.
//!
//! # Solvers
//!
//! * [`bounds`]: QMDP and the fast informed bound (upper bounds), the blind
//!   policies (a lower bound).
//! * [`backup`]: the point-based backup of a set of α-vectors at a belief.
//! * [`agent`]: the belief-tracking agent that acts by a set of α-vectors
//!   in the one episode loop; [`policy_value`]: that policy's exact value
//!   on the beliefs it reaches.
//! * [`pbvi`]: point-based value iteration over beliefs reached from `b0`
//!   (a lower bound), [`hsvi`]: heuristic search value iteration with a
//!   sawtooth upper bound (both bounds, refined until their gap at `b0` is
//!   below a target), [`exact`]: incremental pruning with linear-program
//!   pruning, for small problems.
//!
//! Every result is a [`Bounds`] report: the lower and upper value at `b0`,
//! the gap, and why the run stopped ([`PomdpStop`]). Values are in the
//! rewards as received (`V`), whatever the model's reward convention.

pub mod agent;
pub mod backup;
pub mod bounds;
pub mod exact;
pub mod hsvi;
pub mod pbvi;
pub mod policy_value;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use carrot_core::{Mdp, Names};
use thiserror::Error;

pub use agent::BeliefAgent;
pub use backup::{AlphaSet, Backup};
pub use bounds::{
    blind_lower_bound, blind_lower_bound_within, fast_informed_bound, fast_informed_bound_within, qmdp, qmdp_within,
    StateActionBound,
};
pub use exact::{ExactSolution, IncrementalPruning};
pub use hsvi::{Hsvi, HsviSolution};
pub use pbvi::{Pbvi, PbviSolution};
pub use policy_value::{alpha_policy_value, PolicyValue, DEFAULT_MAX_POLICY_ENTRIES};

/// Largest `percepts x states` of a model the belief solvers accept: the
/// successors of a belief are computed into one dense buffer of this many
/// `f64` (512 MiB at the cap).
pub const MAX_SUCCESSOR_CELLS: usize = 1 << 26;

/// Why a belief solver could not run or failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PomdpError {
    /// The model's outcomes carry no percepts: it is fully observed.
    #[error("the model has no percepts: it is fully observed (solve it as an MDP)")]
    NoPercepts,
    /// The bounds need `0 <= γ < 1`.
    #[error("belief solvers need a discount in [0, 1), found {0} (a POMDP's values are bounded only when γ < 1)")]
    Discount(f64),
    /// `percepts x states` exceeds [`MAX_SUCCESSOR_CELLS`].
    #[error(
        "{percepts} percepts x {states} states = {cells} cells exceeds the belief solvers' cap of {cap} \
         (MAX_SUCCESSOR_CELLS)"
    )]
    TooLarge {
        /// Number of percepts.
        percepts: usize,
        /// Number of states.
        states: usize,
        /// Their product.
        cells: usize,
        /// The cap.
        cap: usize,
    },
    /// A reward or probability is not finite.
    #[error("the model has a reward that is not finite at state {state}, action {action}")]
    NotFinite {
        /// The state.
        state: usize,
        /// The action.
        action: usize,
    },
    /// A linear program of the exact solver failed.
    #[error("a linear program of incremental pruning failed")]
    Lp(#[source] microlp::Error),
    /// A belief given by the caller is not a distribution over the model's states.
    #[error("not a belief over {states} states: {why}")]
    BadBelief {
        /// Number of states.
        states: usize,
        /// What is wrong.
        why: &'static str,
    },
    /// A policy of α-vectors holds none.
    #[error("the set of α-vectors is empty: it is no policy")]
    NoAlphas,
    /// An α-vector's action is not one of the model's.
    #[error("an α-vector has action {action}, and the model has actions 0..{actions}")]
    AlphaAction {
        /// The action.
        action: usize,
        /// Number of actions.
        actions: usize,
    },
    /// A set of α-vectors does not fit the model.
    #[error("α-vectors of {found} entries do not fit a model of {states} states")]
    AlphaShape {
        /// Entries found per vector.
        found: usize,
        /// States of the model.
        states: usize,
    },
}

/// Why a belief solver stopped, as data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PomdpStop {
    /// The gap between the bounds at the start belief is at most the target.
    Converged,
    /// The time budget ran out.
    TimeBudget,
    /// The iteration budget (trials, rounds or epochs) ran out.
    IterationBudget,
    /// The method gives its bound in one pass (QMDP, the fast informed bound).
    Done,
    /// The belief set is full and a round did not raise the bound at `b0` (PBVI).
    NoProgress,
    /// The bounds reached their size cap (HSVI's `MAX_BOUND_ENTRIES`).
    SizeLimit,
    /// The caller's interrupt flag was raised (Ctrl-C).
    Interrupted,
}

impl PomdpStop {
    /// Its name in reports and JSON.
    pub fn name(self) -> &'static str {
        match self {
            PomdpStop::Converged => "converged",
            PomdpStop::TimeBudget => "time-budget",
            PomdpStop::IterationBudget => "iteration-budget",
            PomdpStop::Done => "done",
            PomdpStop::NoProgress => "no-progress",
            PomdpStop::SizeLimit => "size-limit",
            PomdpStop::Interrupted => "interrupted",
        }
    }
}

/// What every belief solver reports: its bounds at the start belief.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// A value no greater than the optimum at `b0` (`-inf` when the method gives none).
    pub lower: f64,
    /// A value no smaller than the optimum at `b0` (`+inf` when the method gives none).
    pub upper: f64,
    /// Why the run stopped.
    pub stop: PomdpStop,
    /// Trials (HSVI), rounds (PBVI) or epochs (exact) run.
    pub iterations: u64,
}

impl Bounds {
    /// `upper - lower`.
    pub fn gap(&self) -> f64 {
        self.upper - self.lower
    }
}

/// A budget: at most `max_iterations` iterations, no work started after
/// `deadline`, and none once `interrupt` is raised.
///
/// The solvers ask [`Budget::spent`] between iterations and [`Budget::now`]
/// inside them (at each step of an HSVI trial, between PBVI's sweeps,
/// between the linear programs of incremental pruning), so a deadline or
/// an interrupt stops them within a step, with the bounds they hold (every
/// bound holds at every step).
#[derive(Debug, Clone, Copy, Default)]
pub struct Budget<'a> {
    /// The instant after which no new iteration starts.
    pub deadline: Option<Instant>,
    /// Iterations (trials, rounds, epochs) at most.
    pub max_iterations: Option<u64>,
    /// Raised by the caller (a Ctrl-C handler) to stop the run.
    pub interrupt: Option<&'a AtomicBool>,
}

impl Budget<'_> {
    /// Why to stop before iteration `done + 1`, if the budget is spent.
    pub fn spent(&self, done: u64) -> Option<PomdpStop> {
        if self.max_iterations.is_some_and(|m| done >= m) {
            return Some(PomdpStop::IterationBudget);
        }
        self.now()
    }
    /// Why to stop now, inside an iteration: the interrupt or the deadline.
    #[inline]
    pub fn now(&self) -> Option<PomdpStop> {
        if self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            return Some(PomdpStop::Interrupted);
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            return Some(PomdpStop::TimeBudget);
        }
        None
    }
}

/// A belief: the states of positive probability in increasing order, with
/// their probabilities (summing to one).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Belief {
    states: Vec<u32>,
    probs: Vec<f64>,
}

impl Belief {
    /// The belief of a dense distribution (entries of 0 are dropped).
    pub fn from_dense(dense: &[f64]) -> Result<Belief, PomdpError> {
        let bad = |why| PomdpError::BadBelief { states: dense.len(), why };
        if dense.iter().any(|p| !p.is_finite() || *p < 0.0) {
            return Err(bad("an entry is negative or not finite"));
        }
        let total: f64 = dense.iter().sum();
        if (total - 1.0).abs() > 1e-6 {
            return Err(bad("the entries do not sum to 1"));
        }
        let mut b = Belief::default();
        for (s, &p) in dense.iter().enumerate() {
            if p > 0.0 {
                b.states.push(s as u32);
                b.probs.push(p / total);
            }
        }
        Ok(b)
    }
    /// The belief of the model's start distribution.
    pub fn start(pomdp: &Pomdp) -> Belief {
        pomdp.start.clone()
    }
    /// The states of positive probability, increasing.
    pub fn states(&self) -> &[u32] {
        &self.states
    }
    /// Their probabilities.
    pub fn probs(&self) -> &[f64] {
        &self.probs
    }
    /// `(state, probability)` pairs.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.states.iter().map(|&s| s as usize).zip(self.probs.iter().copied())
    }
    /// The dense distribution over `n` states.
    pub fn dense(&self, n: usize) -> Vec<f64> {
        let mut d = vec![0.0; n];
        for (s, p) in self.iter() {
            d[s] = p;
        }
        d
    }
    /// `Σ_s b(s) v(s)`.
    #[inline]
    pub fn dot(&self, v: &[f64]) -> f64 {
        let mut sum = 0.0;
        for (&s, &p) in self.states.iter().zip(&self.probs) {
            sum += p * v[s as usize];
        }
        sum
    }
    /// Σ |b(s) - c(s)|.
    pub fn l1(&self, other: &Belief) -> f64 {
        let (mut i, mut j, mut d) = (0, 0, 0.0);
        while i < self.states.len() || j < other.states.len() {
            let si = self.states.get(i).copied().unwrap_or(u32::MAX);
            let sj = other.states.get(j).copied().unwrap_or(u32::MAX);
            if si == sj {
                d += (self.probs[i] - other.probs[j]).abs();
                i += 1;
                j += 1;
            } else if si < sj {
                d += self.probs[i];
                i += 1;
            } else {
                d += other.probs[j];
                j += 1;
            }
        }
        d
    }
    fn clear(&mut self) {
        self.states.clear();
        self.probs.clear();
    }
}

/// A model with percepts, as a POMDP (see the module documentation).
#[derive(Debug, Clone)]
pub struct Pomdp {
    states: usize,
    actions: usize,
    percepts: usize,
    discount: f64,
    /// `s * A + a` -> the range of its continuing outcomes.
    offsets: Vec<usize>,
    next: Vec<u32>,
    percept: Vec<u32>,
    prob: Vec<f64>,
    /// `s * A + a` -> expected reward.
    reward: Vec<f64>,
    start: Belief,
    state_names: Names,
    action_names: Names,
    percept_names: Names,
}

impl Pomdp {
    /// The POMDP of `mdp` at discount `discount` (the model's own when `None`).
    pub fn new(mdp: &Mdp, discount: Option<f64>) -> Result<Pomdp, PomdpError> {
        let percepts = mdp.num_percepts().ok_or(PomdpError::NoPercepts)?;
        let discount = discount.unwrap_or(mdp.discount());
        if !(0.0..1.0).contains(&discount) {
            return Err(PomdpError::Discount(discount));
        }
        let (ns, na) = (mdp.num_states(), mdp.num_actions());
        let cells = percepts.saturating_mul(ns);
        if cells > MAX_SUCCESSOR_CELLS {
            return Err(PomdpError::TooLarge { percepts, states: ns, cells, cap: MAX_SUCCESSOR_CELLS });
        }
        let mut offsets = Vec::with_capacity(ns * na + 1);
        offsets.push(0);
        let continuing = (0..mdp.num_transitions()).filter(|&k| !mdp.terminates(k)).count();
        let mut next = Vec::with_capacity(continuing);
        let mut percept = Vec::with_capacity(continuing);
        let mut prob = Vec::with_capacity(continuing);
        let mut reward = Vec::with_capacity(ns * na);
        for s in 0..ns {
            for a in 0..na {
                let r = mdp.expected_reward(s, a);
                if !r.is_finite() {
                    return Err(PomdpError::NotFinite { state: s, action: a });
                }
                reward.push(r);
                for k in mdp.range(s, a) {
                    if mdp.terminates(k) || mdp.probabilities()[k] <= 0.0 {
                        continue;
                    }
                    next.push(mdp.next_state(k) as u32);
                    // Every outcome of a model with percepts has one.
                    percept.push(mdp.percept(k).unwrap_or(0).min(percepts.saturating_sub(1)) as u32);
                    prob.push(mdp.probabilities()[k]);
                }
                offsets.push(next.len());
            }
        }
        let start = Belief::from_dense(&mdp.start_dense())
            .map_err(|_| PomdpError::BadBelief { states: ns, why: "the start distribution is not one" })?;
        Ok(Pomdp {
            states: ns,
            actions: na,
            percepts,
            discount,
            offsets,
            next,
            percept,
            prob,
            reward,
            start,
            state_names: mdp.shared_state_names().clone(),
            action_names: mdp.shared_action_names().clone(),
            percept_names: mdp.shared_percept_names().clone(),
        })
    }
    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.states
    }
    /// Number of actions.
    pub fn num_actions(&self) -> usize {
        self.actions
    }
    /// Number of percepts.
    pub fn num_percepts(&self) -> usize {
        self.percepts
    }
    /// The discount γ.
    pub fn discount(&self) -> f64 {
        self.discount
    }
    /// The start belief.
    pub fn start(&self) -> &Belief {
        &self.start
    }
    /// State names.
    pub fn state_names(&self) -> &Names {
        &self.state_names
    }
    /// Action names.
    pub fn action_names(&self) -> &Names {
        &self.action_names
    }
    /// Percept names.
    pub fn percept_names(&self) -> &Names {
        &self.percept_names
    }
    /// `R(s, a)`.
    #[inline]
    pub fn reward(&self, s: usize, a: usize) -> f64 {
        self.reward[s * self.actions + a]
    }
    /// The continuing outcomes of `(s, a)`: `(next state, percept, probability)`.
    #[inline]
    pub fn outcomes(&self, s: usize, a: usize) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        let i = s * self.actions + a;
        (self.offsets[i]..self.offsets[i + 1])
            .map(move |k| (self.next[k] as usize, self.percept[k] as usize, self.prob[k]))
    }
    #[inline]
    fn range(&self, s: usize, a: usize) -> std::ops::Range<usize> {
        let i = s * self.actions + a;
        self.offsets[i]..self.offsets[i + 1]
    }
    /// `Σ_s b(s) R(s, a)`.
    #[inline]
    pub fn belief_reward(&self, b: &Belief, a: usize) -> f64 {
        let mut r = 0.0;
        for (s, p) in b.iter() {
            r += p * self.reward[s * self.actions + a];
        }
        r
    }
    /// The smallest and largest `R(s, a)`.
    pub fn reward_range(&self) -> (f64, f64) {
        self.reward.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| (lo.min(r), hi.max(r)))
    }
}

/// The successors of a belief under one action, for every percept at once,
/// computed into buffers kept between calls (nothing is allocated once they
/// have grown to the model's size).
#[derive(Debug, Clone)]
pub struct Successors {
    states: usize,
    /// `o * S + s'` -> unnormalised mass.
    mass: Vec<f64>,
    /// The states touched per percept.
    touched: Vec<Vec<u32>>,
    /// `P(o | b, a)`.
    p_obs: Vec<f64>,
}

impl Successors {
    /// Buffers for `pomdp`.
    pub fn new(pomdp: &Pomdp) -> Successors {
        Successors {
            states: pomdp.states,
            mass: vec![0.0; pomdp.states * pomdp.percepts],
            touched: vec![Vec::new(); pomdp.percepts],
            p_obs: vec![0.0; pomdp.percepts],
        }
    }
    /// Compute the successors of `b` under `a`.
    pub fn expand(&mut self, pomdp: &Pomdp, b: &Belief, a: usize) {
        let ns = self.states;
        for (o, t) in self.touched.iter_mut().enumerate() {
            for &s in t.iter() {
                self.mass[o * ns + s as usize] = 0.0;
            }
            t.clear();
        }
        for (s, p) in b.iter() {
            for k in pomdp.range(s, a) {
                let (n, o) = (pomdp.next[k] as usize, pomdp.percept[k] as usize);
                let cell = &mut self.mass[o * ns + n];
                if *cell == 0.0 {
                    self.touched[o].push(n as u32);
                }
                *cell += p * pomdp.prob[k];
            }
        }
        for (o, t) in self.touched.iter_mut().enumerate() {
            t.sort_unstable();
            self.p_obs[o] = t.iter().map(|&s| self.mass[o * ns + s as usize]).sum();
        }
    }
    /// `P(o | b, a)` of the last expansion.
    #[inline]
    pub fn prob(&self, o: usize) -> f64 {
        self.p_obs[o]
    }
    /// The successor for percept `o` of the last expansion, into `out`
    /// (empty when `P(o | b, a) = 0`).
    pub fn belief(&self, o: usize, out: &mut Belief) {
        out.clear();
        let p = self.p_obs[o];
        if p <= 0.0 {
            return;
        }
        for &s in &self.touched[o] {
            let m = self.mass[o * self.states + s as usize];
            if m > 0.0 {
                out.states.push(s);
                out.probs.push(m / p);
            }
        }
    }
}

/// `τ(b, a, o)`, the belief after doing `a` in `b` and sensing `o`, and
/// `P(o | b, a)`; `None` when `o` cannot be sensed (or the episode always ends).
pub fn update(pomdp: &Pomdp, b: &Belief, a: usize, o: usize) -> Option<(Belief, f64)> {
    let mut succ = Successors::new(pomdp);
    succ.expand(pomdp, b, a);
    let mut out = Belief::default();
    succ.belief(o, &mut out);
    (!out.states.is_empty()).then(|| (out, succ.prob(o)))
}

#[cfg(test)]
mod tests;
