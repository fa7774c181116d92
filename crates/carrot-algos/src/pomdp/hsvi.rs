//! Heuristic search value iteration (Smith and Simmons 2004, 2005): both
//! bounds, refined on the beliefs reached under them, until their gap at
//! the start belief is below a target.
//!
//! The lower bound is a set of α-vectors (first the blind policies'), the
//! upper bound a set of belief-value points over the fast informed bound,
//! read by the sawtooth rule:
//!
//! ```text
//! c(s)   = max_a Q_FIB(s, a)                               (the corners)
//! U(b)   = min( max_a b · Q_FIB(·, a),  b · c,  min_j [ b · c + φ_j(b) (v_j - b_j · c) ] )
//! φ_j(b) = min_{s : b_j(s) > 0} b(s) / b_j(s)
//! ```
//!
//! A trial starts at `b0` and walks down: at depth `t` it stops when
//! `U(b) - L(b) <= ε γ^-t`; otherwise it takes the action of the largest
//! upper Q, `argmax_a b·R(·,a) + γ Σ_o P(o|b,a) U(τ(b,a,o))`, and the
//! percept of the largest weighted excess gap,
//! `argmax_o P(o|b,a) (U - L)(τ(b,a,o)) - ε γ^-(t+1)`. On the way back each
//! belief of the walk gets a point-based backup of the lower bound (a new
//! α-vector) and of the upper bound (a new point). Every α-vector is the
//! value of a plan and every point the backup of an upper bound, so the
//! two bounds hold at every step; trials stop when the gap at `b0` is at
//! most `ε`, or the budget ends, or the bounds hold [`MAX_BOUND_ENTRIES`] numbers. A walk is at most
//! `ln(ε / (U - L)_max) / ln γ` deep, so a trial always ends.
//!
//! The α-set is pruned whenever it has doubled, and at the end: a vector
//! is dropped when another is at least as large everywhere, and (when it
//! has doubled) when it is not the best at any belief of the upper bound's
//! points or at `b0`. Any
//! subset of lower-bound vectors is a lower bound, so this loses no proof.
//! The search is sequential: the same bits whatever the thread count.

use super::bounds::{blind_lower_bound_within, fast_informed_bound_within, StateActionBound};
use super::{AlphaSet, Backup, Belief, Bounds, Budget, Pomdp, PomdpStop, Successors};

/// Most numbers the two bounds may hold together (α-vector entries and
/// belief-point entries: 1 GiB of `f64`); a search that reaches it stops
/// ([`PomdpStop::SizeLimit`]) with the bounds it has.
pub const MAX_BOUND_ENTRIES: usize = 1 << 27;

/// HSVI's settings.
#[derive(Debug, Clone, Copy)]
pub struct Hsvi<'a> {
    /// Stop when `U(b0) - L(b0)` is at most this (absolute).
    pub target_gap: f64,
    /// Trials at most, the deadline and the interrupt (asked at every step of a trial).
    pub budget: Budget<'a>,
    /// Tolerance of the initial bounds' sweeps.
    pub tolerance: f64,
}

/// What HSVI found.
#[derive(Debug, Clone)]
pub struct HsviSolution {
    /// The lower bound's α-vectors (the policy: act as the best vector's action).
    pub lower: AlphaSet,
    /// The number of points of the upper bound.
    pub upper_points: usize,
    /// The bounds at `b0`.
    pub bounds: Bounds,
    /// The fast informed bound the search started from, at `b0`.
    pub initial_upper: f64,
    /// The blind policies' bound at `b0`.
    pub initial_lower: f64,
}

/// The sawtooth upper bound.
struct Upper {
    fib: StateActionBound,
    corners: Vec<f64>,
    points: Vec<(Belief, f64, f64)>,
    dense: Vec<f64>,
}

impl Upper {
    /// Add the point `(b, v)` and drop the points it implies: a point `j`
    /// whose value the new point's sawtooth already gives at `b_j`.
    fn add(&mut self, b: &Belief, v: f64, c: f64) {
        let delta = v - c;
        let mut keep = Vec::with_capacity(self.points.len() + 1);
        for (bj, vj, cj) in self.points.drain(..) {
            // φ of the new point at b_j: min over b's support of b_j(s) / b(s).
            let (mut i, mut phi) = (0, f64::INFINITY);
            for (s, p) in b.iter() {
                while i < bj.states.len() && (bj.states[i] as usize) < s {
                    i += 1;
                }
                let q = if i < bj.states.len() && bj.states[i] as usize == s { bj.probs[i] } else { 0.0 };
                phi = phi.min(q / p);
            }
            if cj + phi * delta > vj {
                keep.push((bj, vj, cj));
            }
        }
        keep.push((b.clone(), v, c));
        self.points = keep;
    }
    fn value(&mut self, b: &Belief) -> f64 {
        let base = b.dot(&self.corners);
        let mut best = base.min(self.fib.value(b));
        if self.points.is_empty() {
            return best;
        }
        for (s, p) in b.iter() {
            self.dense[s] = p;
        }
        for (bj, vj, cj) in &self.points {
            let mut phi = f64::INFINITY;
            for (s, p) in bj.iter() {
                let r = self.dense[s] / p;
                if r < phi {
                    phi = r;
                    if phi == 0.0 {
                        break;
                    }
                }
            }
            let cand = base + phi * (vj - cj);
            if cand < best {
                best = cand;
            }
        }
        for (s, _) in b.iter() {
            self.dense[s] = 0.0;
        }
        best
    }
}

/// The buffers of a search.
struct Search<'a> {
    pomdp: &'a Pomdp,
    lower: AlphaSet,
    upper: Upper,
    succ: Successors,
    backup: Backup,
    child: Belief,
}

impl Search<'_> {
    fn lower(&self, b: &Belief) -> f64 {
        self.lower.value(b).0
    }
    /// `max_a` of the upper Q at `b`, and the first action attaining it.
    fn upper_q(&mut self, b: &Belief) -> (usize, f64) {
        let (na, no, g) = (self.pomdp.num_actions(), self.pomdp.num_percepts(), self.pomdp.discount());
        let mut best = (0, f64::NEG_INFINITY);
        for a in 0..na {
            self.succ.expand(self.pomdp, b, a);
            let mut future = 0.0;
            for o in 0..no {
                let p = self.succ.prob(o);
                if p > 0.0 {
                    self.succ.belief(o, &mut self.child);
                    future += p * self.upper.value(&self.child);
                }
            }
            let q = self.pomdp.belief_reward(b, a) + g * future;
            if q > best.1 {
                best = (a, q);
            }
        }
        best
    }
    fn update(&mut self, b: &Belief) {
        let (a, v) = self.backup.backup(self.pomdp, b, &self.lower);
        if v > self.lower(b) + 1e-12 * v.abs().max(1.0) {
            self.lower.push(a, self.backup.vector());
        }
        let (_, u) = self.upper_q(b);
        if u < self.upper.value(b) - 1e-12 * u.abs().max(1.0) {
            let c = b.dot(&self.upper.corners);
            self.upper.add(b, u, c);
        }
    }
}

impl Hsvi<'_> {
    /// Run HSVI from the model's start belief.
    pub fn solve(&self, pomdp: &Pomdp) -> HsviSolution {
        let fib = fast_informed_bound_within(pomdp, self.tolerance, &self.budget);
        let corners = fib.corners();
        let mut s = Search {
            pomdp,
            lower: blind_lower_bound_within(pomdp, self.tolerance, &self.budget),
            upper: Upper { fib, corners, points: Vec::new(), dense: vec![0.0; pomdp.num_states()] },
            succ: Successors::new(pomdp),
            backup: Backup::new(pomdp),
            child: Belief::default(),
        };
        let b0 = pomdp.start().clone();
        let initial_lower = s.lower(&b0);
        let initial_upper = s.upper.value(&b0);
        let g = pomdp.discount();
        let eps = self.target_gap.max(1e-12);
        let lo_min = s.lower.values().iter().copied().fold(f64::INFINITY, f64::min);
        let hi_max = s.upper.corners.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let range = (hi_max - lo_min).max(eps);
        let max_depth =
            if g > 0.0 { ((eps / range).ln() / g.ln()).ceil().clamp(0.0, 100_000.0) as usize + 1 } else { 1 };
        let mut path: Vec<Belief> = Vec::new();
        let mut trials = 0;
        let mut pruned_at = s.lower.len().max(16);
        let stop = loop {
            let gap = s.upper.value(&b0) - s.lower(&b0);
            if gap <= self.target_gap {
                break PomdpStop::Converged;
            }
            let held = s.lower.values().len() + s.upper.points.iter().map(|p| p.0.states.len()).sum::<usize>();
            if held > MAX_BOUND_ENTRIES {
                break PomdpStop::SizeLimit;
            }
            if let Some(why) = self.budget.spent(trials) {
                break why;
            }
            trials += 1;
            // The walk down.
            let mut depth = 0;
            let mut b = b0.clone();
            let mut cut = None;
            loop {
                // A deadline or an interrupt inside a trial: drop the walk, keep the bounds.
                if let Some(why) = self.budget.now() {
                    cut = Some(why);
                    path.clear();
                    break;
                }
                let thresh = eps * g.powi(-(depth as i32));
                if depth >= max_depth || s.upper.value(&b) - s.lower(&b) <= thresh {
                    break;
                }
                let (a, _) = s.upper_q(&b);
                s.succ.expand(pomdp, &b, a);
                let next_thresh = eps * g.powi(-(depth as i32 + 1));
                let mut best: Option<(usize, f64)> = None;
                for o in 0..pomdp.num_percepts() {
                    let p = s.succ.prob(o);
                    if p <= 0.0 {
                        continue;
                    }
                    s.succ.belief(o, &mut s.child);
                    let child = std::mem::take(&mut s.child);
                    let excess = p * (s.upper.value(&child) - s.lower(&child) - next_thresh);
                    s.child = child;
                    if best.is_none_or(|(_, e)| excess > e) {
                        best = Some((o, excess));
                    }
                }
                let Some((o, _)) = best else { break };
                s.succ.belief(o, &mut s.child);
                let child = std::mem::take(&mut s.child);
                path.push(std::mem::replace(&mut b, child));
                depth += 1;
            }
            // The backups on the way back.
            while let Some(b) = path.pop() {
                if let Some(why) = self.budget.now() {
                    cut = Some(why);
                    path.clear();
                    break;
                }
                s.update(&b);
            }
            if let Some(why) = cut {
                break why;
            }
            if s.lower.len() >= 2 * pruned_at {
                prune(&mut s.lower, &b0, &s.upper.points);
                pruned_at = s.lower.len().max(16);
            }
        };
        s.lower.prune_dominated();
        let lower = s.lower(&b0);
        let upper = s.upper.value(&b0);
        HsviSolution {
            upper_points: s.upper.points.len(),
            lower: s.lower,
            bounds: Bounds { lower, upper, stop, iterations: trials },
            initial_upper,
            initial_lower,
        }
    }
}

/// Keep the vectors that are the best at `b0` or at a point of the upper
/// bound, and not pointwise dominated.
fn prune(lower: &mut AlphaSet, b0: &Belief, points: &[(Belief, f64, f64)]) {
    lower.prune_dominated();
    let mut keep = vec![false; lower.len()];
    keep[lower.value(b0).1] = true;
    for (b, _, _) in points {
        keep[lower.value(b).1] = true;
    }
    lower.retain(|i| keep[i]);
}
