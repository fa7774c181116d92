//! Quick bounds: QMDP and the fast informed bound (upper), the blind
//! policies (lower).
//!
//! ```text
//! QMDP   Q(s,a) = R(s,a) + γ Σ_{s',o} P(s',o|s,a) max_a' Q(s',a')
//! FIB    Q(s,a) = R(s,a) + γ Σ_o max_a' Σ_{s'} P(s',o|s,a) Q(s',a')
//! blind  α_a(s) = R(s,a) + γ Σ_{s',o} P(s',o|s,a) α_a(s')
//! ```
//!
//! QMDP is the value of knowing the state from the next step on; the fast
//! informed bound (Hauskrecht 2000) lets the agent see only the next
//! percept, so `V* <= FIB <= QMDP <= the fully observed value`. The blind
//! policy `a` repeats `a` for ever whatever it senses, so each `α_a` is the
//! value of a policy and `max_a b · α_a <= V*(b)`.
//!
//! Each is iterated (Jacobi sweeps, each state one fixed sequential sum, in
//! parallel: the same bits whatever the thread count) until the residual
//! `r` of a sweep is below the tolerance, and is then moved by
//! `γ r / (1 - γ)`, the bound on its distance to the fixed point, up for the
//! upper bounds and down for the lower one: the results are bounds however
//! early the sweeps stop.

use rayon::prelude::*;

use super::{AlphaSet, Belief, Budget, Pomdp};

/// Most sweeps any of the quick bounds makes.
pub const MAX_SWEEPS: u64 = 100_000;

/// A bound given by one vector per action: `V(b) = max_a b · Q(·, a)`.
#[derive(Debug, Clone, PartialEq)]
pub struct StateActionBound {
    /// `Q(s, a)` at `s * A + a`.
    pub q: Vec<f64>,
    /// Actions.
    pub actions: usize,
    /// Sweeps made.
    pub sweeps: u64,
    /// The residual of the last sweep.
    pub residual: f64,
}

impl StateActionBound {
    /// `max_a b · Q(·, a)`.
    pub fn value(&self, b: &Belief) -> f64 {
        (0..self.actions)
            .map(|a| b.iter().map(|(s, p)| p * self.q[s * self.actions + a]).sum::<f64>())
            .fold(f64::NEG_INFINITY, f64::max)
    }
    /// `max_a Q(s, a)` for every state: the bound's values at the corners of the simplex.
    pub fn corners(&self) -> Vec<f64> {
        self.q.chunks(self.actions.max(1)).map(|r| r.iter().copied().fold(f64::NEG_INFINITY, f64::max)).collect()
    }
    /// The bound as α-vectors, one per action.
    pub fn alphas(&self, states: usize) -> AlphaSet {
        let mut set = AlphaSet::new(states);
        let mut v = vec![0.0; states];
        for a in 0..self.actions {
            for (s, x) in v.iter_mut().enumerate() {
                *x = self.q[s * self.actions + a];
            }
            set.push(a, &v);
        }
        set
    }
}

/// Iterate `sweep` (new Q of one state from the old Q) to `tolerance`, or
/// until `budget` says stop (a deadline, an interrupt: asked after each
/// sweep but the first), then shift by `sign * γ r / (1 - γ)`.
fn iterate<F>(pomdp: &Pomdp, tolerance: f64, sign: f64, budget: &Budget<'_>, sweep: F) -> StateActionBound
where
    F: Fn(&[f64], usize, &mut [f64], &mut Vec<f64>) + Sync,
{
    let (ns, na, g) = (pomdp.num_states(), pomdp.num_actions(), pomdp.discount());
    let mut q: Vec<f64> = (0..ns * na).map(|i| pomdp.reward[i]).collect();
    let mut new = q.clone();
    let mut sweeps = 0;
    let mut residual = f64::INFINITY;
    // With γ = 0 one sweep is exact.
    while sweeps < MAX_SWEEPS {
        new.par_chunks_mut(na.max(1)).enumerate().for_each_init(Vec::new, |buf, (s, row)| sweep(&q, s, row, buf));
        residual = q.iter().zip(&new).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        std::mem::swap(&mut q, &mut new);
        sweeps += 1;
        if residual <= tolerance || g == 0.0 || budget.now().is_some() {
            break;
        }
    }
    let slack = if g == 0.0 { 0.0 } else { g * residual / (1.0 - g) };
    for x in &mut q {
        *x += sign * slack;
    }
    StateActionBound { q, actions: na, sweeps, residual }
}

/// QMDP's `Q(s, a)`, an upper bound.
pub fn qmdp(pomdp: &Pomdp, tolerance: f64) -> StateActionBound {
    qmdp_within(pomdp, tolerance, &Budget::default())
}

/// [`qmdp`], its sweeps stopped early by `budget` (still an upper bound).
pub fn qmdp_within(pomdp: &Pomdp, tolerance: f64, budget: &Budget<'_>) -> StateActionBound {
    let (na, g) = (pomdp.num_actions(), pomdp.discount());
    iterate(pomdp, tolerance, 1.0, budget, |q, s, row, _| {
        for (a, out) in row.iter_mut().enumerate() {
            let mut v = 0.0;
            for (n, _, p) in pomdp.outcomes(s, a) {
                v += p * q[n * na..(n + 1) * na].iter().copied().fold(f64::NEG_INFINITY, f64::max);
            }
            *out = pomdp.reward(s, a) + g * v;
        }
    })
}

/// The fast informed bound's `Q(s, a)`, an upper bound no larger than QMDP's.
pub fn fast_informed_bound(pomdp: &Pomdp, tolerance: f64) -> StateActionBound {
    fast_informed_bound_within(pomdp, tolerance, &Budget::default())
}

/// [`fast_informed_bound`], its sweeps stopped early by `budget` (still an upper bound).
pub fn fast_informed_bound_within(pomdp: &Pomdp, tolerance: f64, budget: &Budget<'_>) -> StateActionBound {
    let (na, no, g) = (pomdp.num_actions(), pomdp.num_percepts(), pomdp.discount());
    iterate(pomdp, tolerance, 1.0, budget, |q, s, row, buf| {
        buf.resize(no * na, 0.0);
        for (a, out) in row.iter_mut().enumerate() {
            buf.fill(0.0);
            let mut seen = false;
            for (n, o, p) in pomdp.outcomes(s, a) {
                seen = true;
                for (x, &qn) in buf[o * na..(o + 1) * na].iter_mut().zip(&q[n * na..(n + 1) * na]) {
                    *x += p * qn;
                }
            }
            // A percept that never follows (s, a) adds max_a' 0 = 0.
            let v: f64 = if seen {
                buf.chunks(na).map(|r| r.iter().copied().fold(f64::NEG_INFINITY, f64::max)).sum()
            } else {
                0.0
            };
            *out = pomdp.reward(s, a) + g * v;
        }
    })
}

/// The blind policies' values, one α-vector per action: a lower bound.
pub fn blind_lower_bound(pomdp: &Pomdp, tolerance: f64) -> AlphaSet {
    blind_lower_bound_within(pomdp, tolerance, &Budget::default())
}

/// [`blind_lower_bound`], its sweeps stopped early by `budget` (still a lower bound).
pub fn blind_lower_bound_within(pomdp: &Pomdp, tolerance: f64, budget: &Budget<'_>) -> AlphaSet {
    let (ns, na, g) = (pomdp.num_states(), pomdp.num_actions(), pomdp.discount());
    let b = iterate(pomdp, tolerance, -1.0, budget, |q, s, row, _| {
        for (a, out) in row.iter_mut().enumerate() {
            let mut v = 0.0;
            for (n, _, p) in pomdp.outcomes(s, a) {
                v += p * q[n * na + a];
            }
            *out = pomdp.reward(s, a) + g * v;
        }
    });
    b.alphas(ns)
}
