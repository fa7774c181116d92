//! α-vectors and the point-based backup.
//!
//! A set of α-vectors `Γ` stands for the value function
//! `V(b) = max_{α ∈ Γ} Σ_s b(s) α(s)`; each vector carries the action that
//! starts the conditional plan it is the value of. The backup of `Γ` at a
//! belief `b` is the vector of the best one-step plan at `b`:
//!
//! ```text
//! g(a, o, α)(s) = Σ_{s'} P(s', o | s, a) α(s')
//! α_{a,o}       = argmax_{α ∈ Γ} b · g(a, o, α)
//! a*            = argmax_a  b · R(·, a) + γ Σ_o b · g(a, o, α_{a,o})
//! backup(s)     = R(s, a*) + γ Σ_o g(a*, o, α_{a*,o})(s)
//! ```
//!
//! When every vector of `Γ` is the value of some plan (a lower bound), so is
//! the backup. Ties go to the first action and the first vector.

use super::{Belief, Pomdp, PomdpError};

/// A set of α-vectors over `S` states, flat (`n x S`), each with its action.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AlphaSet {
    states: usize,
    values: Vec<f64>,
    actions: Vec<u32>,
}

impl AlphaSet {
    /// An empty set over `states` states.
    pub fn new(states: usize) -> AlphaSet {
        AlphaSet { states, values: Vec::new(), actions: Vec::new() }
    }
    /// A set from flat values (`actions.len() x states`).
    pub fn from_flat(states: usize, values: Vec<f64>, actions: Vec<u32>) -> Result<AlphaSet, PomdpError> {
        if values.len() != actions.len() * states {
            return Err(PomdpError::AlphaShape { found: values.len() / actions.len().max(1), states });
        }
        Ok(AlphaSet { states, values, actions })
    }
    /// Number of vectors.
    pub fn len(&self) -> usize {
        self.actions.len()
    }
    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.states
    }
    /// Vector `i`.
    #[inline]
    pub fn vector(&self, i: usize) -> &[f64] {
        &self.values[i * self.states..(i + 1) * self.states]
    }
    /// The action of vector `i`.
    #[inline]
    pub fn action(&self, i: usize) -> usize {
        self.actions[i] as usize
    }
    /// The flat values, vector after vector.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
    /// The actions, one per vector.
    pub fn actions(&self) -> &[u32] {
        &self.actions
    }
    /// Add a vector.
    pub fn push(&mut self, action: usize, v: &[f64]) {
        debug_assert_eq!(v.len(), self.states);
        self.values.extend_from_slice(v);
        self.actions.push(action as u32);
    }
    /// `max_i b · α_i` and the first `i` attaining it (`-inf`, 0 when empty).
    #[inline]
    pub fn value(&self, b: &Belief) -> (f64, usize) {
        let mut best = (f64::NEG_INFINITY, 0);
        for i in 0..self.len() {
            let v = b.dot(self.vector(i));
            if v > best.0 {
                best = (v, i);
            }
        }
        best
    }
    /// Keep the vectors for which `keep(i)` is true, in order.
    pub fn retain(&mut self, mut keep: impl FnMut(usize) -> bool) {
        let ns = self.states;
        let mut w = 0;
        for i in 0..self.len() {
            if keep(i) {
                if w != i {
                    self.values.copy_within(i * ns..(i + 1) * ns, w * ns);
                    self.actions[w] = self.actions[i];
                }
                w += 1;
            }
        }
        self.values.truncate(w * ns);
        self.actions.truncate(w);
    }
    /// Remove exact duplicates and vectors pointwise dominated by another
    /// (`β >= α` everywhere; of equal vectors the first is kept).
    pub fn prune_dominated(&mut self) {
        let n = self.len();
        let mut dead = vec![false; n];
        for i in 0..n {
            if dead[i] {
                continue;
            }
            for j in 0..n {
                if i == j || dead[j] {
                    continue;
                }
                let (vi, vj) = (self.vector(i), self.vector(j));
                // j dominates i: vj >= vi everywhere; equal vectors: the later one goes
                if vj.iter().zip(vi).all(|(x, y)| x >= y) && (vj != vi || j < i) {
                    dead[i] = true;
                    break;
                }
            }
        }
        self.retain(|i| !dead[i]);
    }
}

/// The point-based backup, with its buffers (kept between calls).
#[derive(Debug, Clone)]
pub struct Backup {
    /// The flattened outcomes of `b` under one action: percept, next state, `b(s) p`.
    w_obs: Vec<u32>,
    w_next: Vec<u32>,
    w_mass: Vec<f64>,
    /// Per percept: `b · g(a, o, α)` of the vector at hand.
    acc: Vec<f64>,
    best_val: Vec<f64>,
    /// `a * O + o` -> the index of the best vector.
    best_idx: Vec<u32>,
    /// The backed-up vector.
    out: Vec<f64>,
}

impl Backup {
    /// Buffers for `pomdp`.
    pub fn new(pomdp: &Pomdp) -> Backup {
        let no = pomdp.num_percepts();
        Backup {
            w_obs: Vec::new(),
            w_next: Vec::new(),
            w_mass: Vec::new(),
            acc: vec![0.0; no],
            best_val: vec![0.0; no],
            best_idx: vec![0; no * pomdp.num_actions()],
            out: vec![0.0; pomdp.num_states()],
        }
    }
    /// Back `gamma` up at `b`: returns the action and the value at `b` of the
    /// new vector, which [`Backup::vector`] then holds. `gamma` must not be empty.
    pub fn backup(&mut self, pomdp: &Pomdp, b: &Belief, gamma: &AlphaSet) -> (usize, f64) {
        let (na, no, disc) = (pomdp.num_actions(), pomdp.num_percepts(), pomdp.discount());
        let mut best = (0, f64::NEG_INFINITY);
        for a in 0..na {
            self.w_obs.clear();
            self.w_next.clear();
            self.w_mass.clear();
            for (s, p) in b.iter() {
                for k in pomdp.range(s, a) {
                    self.w_obs.push(pomdp.percept[k]);
                    self.w_next.push(pomdp.next[k]);
                    self.w_mass.push(p * pomdp.prob[k]);
                }
            }
            self.best_val.fill(f64::NEG_INFINITY);
            let idx = &mut self.best_idx[a * no..(a + 1) * no];
            idx.fill(0);
            for i in 0..gamma.len() {
                let alpha = gamma.vector(i);
                self.acc.fill(0.0);
                for ((&o, &n), &m) in self.w_obs.iter().zip(&self.w_next).zip(&self.w_mass) {
                    self.acc[o as usize] += m * alpha[n as usize];
                }
                for ((&v, best), j) in self.acc.iter().zip(self.best_val.iter_mut()).zip(idx.iter_mut()) {
                    if v > *best {
                        *best = v;
                        *j = i as u32;
                    }
                }
            }
            let future: f64 = self.best_val.iter().map(|&v| if v.is_finite() { v } else { 0.0 }).sum();
            let q = pomdp.belief_reward(b, a) + disc * future;
            if q > best.1 {
                best = (a, q);
            }
        }
        let a = best.0;
        let idx = &self.best_idx[a * no..(a + 1) * no];
        for s in 0..pomdp.num_states() {
            let mut v = 0.0;
            for k in pomdp.range(s, a) {
                v += pomdp.prob[k] * gamma.vector(idx[pomdp.percept[k] as usize] as usize)[pomdp.next[k] as usize];
            }
            self.out[s] = pomdp.reward(s, a) + disc * v;
        }
        best
    }
    /// The vector of the last backup.
    pub fn vector(&self) -> &[f64] {
        &self.out
    }
}
