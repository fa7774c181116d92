//! The exact value of an α-vector policy: the belief-tracking agent of
//! [`super::agent`] evaluated on the beliefs it reaches.
//!
//! From the start belief, the beliefs the policy reaches are explored
//! breadth first; each is a node with the policy's action `a(b)`, its
//! reward `b · R(·, a)` and its successors `τ(b, a, o)` with probability
//! `P(o | b, a)`. Beliefs that agree entry by entry once rounded to a grid
//! of 2^-40 are one node (the same belief reached by different paths
//! differs only in the last bits of its floating-point entries; beliefs
//! that run to certainty meet there too). When the
//! exploration closes, the nodes are the policy's finite-state controller
//! and its value is that of a finite Markov chain; otherwise it stops at
//! `max_entries` belief entries, and every belief beyond is given the
//! bounds every policy's value lies in,
//! `[min(0, R_min) / (1 - γ), max(0, R_max) / (1 - γ)]`. The value at the
//! nodes is then iterated (`V(b) = b · R(·, a) + γ Σ_o P(o | b, a) V(τ)`)
//! from both ends of that interval until a sweep's residual `r` is below
//! the tolerance, and moved out by `γ r / (1 - γ)`: the result is an
//! interval holding the policy's infinite-horizon discounted value at the
//! start belief, a point (to the tolerance) when the exploration closed.

use std::collections::HashMap;

use super::{AlphaSet, Belief, Pomdp, PomdpError, Successors};

/// Most belief entries the exploration holds, unless told otherwise (2^22:
/// about 100 MiB with the map's keys).
pub const DEFAULT_MAX_POLICY_ENTRIES: usize = 1 << 22;

/// The grid beliefs are rounded to, to tell whether two are one node.
const GRID: f64 = (1u64 << 40) as f64;

/// The value of an α-vector policy at the start belief, as an interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyValue {
    /// At most the policy's value.
    pub lower: f64,
    /// At least the policy's value.
    pub upper: f64,
    /// Beliefs explored (the controller's nodes when closed).
    pub nodes: usize,
    /// Whether every reachable belief was explored (the value is exact to the tolerance).
    pub closed: bool,
    /// Sweeps of the evaluation.
    pub sweeps: u64,
}

impl PolicyValue {
    /// `upper - lower`.
    pub fn width(&self) -> f64 {
        self.upper - self.lower
    }
}

/// A node's successor beyond the explored beliefs.
const BEYOND: u32 = u32::MAX;

/// The value of the policy of `alphas` on `pomdp` from its start belief
/// (see the module documentation). `should_stop` is asked between nodes
/// and sweeps; when it says stop, the exploration ends there (the result is
/// still an interval holding the value).
pub fn alpha_policy_value(
    pomdp: &Pomdp,
    alphas: &AlphaSet,
    max_entries: usize,
    tolerance: f64,
    should_stop: &mut dyn FnMut() -> bool,
) -> Result<PolicyValue, PomdpError> {
    super::agent::check_fit(pomdp, alphas)?;
    let g = pomdp.discount();
    let (rmin, rmax) = pomdp.reward_range();
    let vmin = rmin.min(0.0) / (1.0 - g);
    let vmax = rmax.max(0.0) / (1.0 - g);
    let mut index: HashMap<Box<[u64]>, u32> = HashMap::new();
    let mut queue: Vec<Belief> = vec![pomdp.start().clone()];
    index.insert(key(pomdp.start()), 0);
    let mut held = pomdp.start().states().len();
    // Per node: reward, and its edges (CSR).
    let mut reward: Vec<f64> = Vec::new();
    let mut offsets: Vec<usize> = vec![0];
    let mut child: Vec<u32> = Vec::new();
    let mut prob: Vec<f64> = Vec::new();
    let mut succ = Successors::new(pomdp);
    let mut next = Belief::default();
    let mut closed = true;
    let mut n = 0;
    while n < queue.len() {
        if n > 0 && should_stop() {
            closed = false;
            break;
        }
        let b = std::mem::take(&mut queue[n]);
        let a = alphas.action(alphas.value(&b).1);
        reward.push(pomdp.belief_reward(&b, a));
        succ.expand(pomdp, &b, a);
        for o in 0..pomdp.num_percepts() {
            let p = succ.prob(o);
            if p <= 0.0 {
                continue;
            }
            succ.belief(o, &mut next);
            let k = key(&next);
            let id = match index.get(&k) {
                Some(&id) => id,
                None if held + next.states().len() <= max_entries && queue.len() < BEYOND as usize => {
                    held += next.states().len();
                    let id = queue.len() as u32;
                    index.insert(k, id);
                    queue.push(next.clone());
                    id
                }
                None => {
                    closed = false;
                    BEYOND
                }
            };
            child.push(id);
            prob.push(p);
        }
        offsets.push(child.len());
        n += 1;
    }
    drop(index);
    let expanded = n;
    // Nodes queued but not expanded (an interrupted exploration) are beyond too.
    for c in child.iter_mut() {
        if *c as usize >= expanded {
            *c = BEYOND;
        }
    }
    let sweeps_max = if g > 0.0 && vmax > vmin {
        ((tolerance.max(1e-15) / (vmax - vmin)).ln() / g.ln()).ceil().clamp(1.0, 1e7) as u64 + 1
    } else {
        1
    };
    let eval = |bound: f64, should_stop: &mut dyn FnMut() -> bool| -> (f64, f64, u64) {
        let mut v = vec![bound; expanded];
        let mut sweeps = 0;
        let mut residual = f64::INFINITY;
        while sweeps < sweeps_max && residual > tolerance {
            if sweeps > 0 && should_stop() {
                break;
            }
            residual = 0.0;
            for i in 0..expanded {
                let mut future = 0.0;
                for k in offsets[i]..offsets[i + 1] {
                    let c = child[k];
                    future += prob[k] * if c == BEYOND { bound } else { v[c as usize] };
                }
                let new = reward[i] + g * future;
                residual = f64::max(residual, (new - v[i]).abs());
                v[i] = new;
            }
            sweeps += 1;
        }
        // A residual not below the tolerance (stopped early): the value is still
        // within the interval every policy's value lies in.
        (v[0], residual, sweeps)
    };
    let (lo, r_lo, s_lo) = eval(vmin, should_stop);
    let (hi, r_hi, s_hi) = eval(vmax, should_stop);
    let widen = |r: f64| if g > 0.0 { g * r / (1.0 - g) } else { 0.0 };
    let lower = (lo - widen(r_lo)).max(vmin);
    let upper = (hi + widen(r_hi)).min(vmax);
    Ok(PolicyValue { lower, upper, nodes: expanded, closed: closed && expanded == queue.len(), sweeps: s_lo + s_hi })
}

/// A belief rounded to the grid: each state of positive probability, then
/// `round(p 2^40)`.
fn key(b: &Belief) -> Box<[u64]> {
    b.states().iter().zip(b.probs()).flat_map(|(&s, &p)| [s as u64, (p * GRID).round() as u64]).collect()
}
