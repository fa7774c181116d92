//! Exact value iteration by incremental pruning (Cassandra, Littman and
//! Zhang 1997), with linear-program pruning, for small problems.
//!
//! One epoch maps the α-set `V` to the set of the exact backup `H V`:
//!
//! ```text
//! S(a, o) = prune{ R(·,a)/|O| + γ g(a, o, α) : α ∈ V }
//! W(a)    = prune( ... prune( prune(S(a,0) ⊕ S(a,1)) ⊕ S(a,2) ) ... )
//! H V     = prune( ∪_a W(a) )
//! ```
//!
//! where `⊕` is the cross sum and `prune` keeps the vectors that are the
//! best somewhere: first pointwise dominance, then Lark's filter, which for
//! each candidate `w` solves the linear program
//! `max δ  s.t.  b · (w - d) >= δ  for every kept d,  Σ b = 1,  b >= 0`
//! (with `microlp`) and drops `w` when `δ <= 1e-9`; at the witness belief of
//! a positive `δ` it keeps the best candidate there (ties: the
//! lexicographically largest), so the kept set grows only by vectors
//! that are the best at some belief.
//!
//! The iteration starts from the blind policies' vectors, or from a
//! given set ([`IncrementalPruning::initial`]). Since `H` is a
//! γ-contraction, `||V_n - V*|| <= γ/(1-γ) ||V_n - V_{n-1}||`, and the
//! distance between two α-sets is bounded without a linear program:
//! `sup_b (V_n - V_{n-1})(b) <= max_{α ∈ V_n} min_{β ∈ V_{n-1}} max_s (α - β)(s)`
//! (and the other way round). The value at `b0` is reported with that bound
//! on both sides; the run stops when the bracket is narrower than the
//! target, or at its budget (the deadline and the interrupt are checked between linear
//! programs, and the last finished epoch is reported).

use microlp::{ComparisonOp, OptimizationDirection, Problem};

use super::bounds::{blind_lower_bound, blind_lower_bound_within, fast_informed_bound_within};
use super::{AlphaSet, Bounds, Budget, Pomdp, PomdpError, PomdpStop};

/// A candidate is dropped when no belief makes it better than the kept
/// vectors by more than this.
pub const LP_EPSILON: f64 = 1e-9;

/// Incremental pruning's settings.
#[derive(Debug, Clone)]
pub struct IncrementalPruning<'a> {
    /// Stop when `2 γ/(1-γ) ||V_n - V_{n-1}||` (the width of the bracket) is at most this.
    pub target_gap: f64,
    /// Epochs at most, the deadline and the interrupt (asked between linear programs).
    pub budget: Budget<'a>,
    /// Tolerance of the initial bounds' sweeps.
    pub tolerance: f64,
    /// The α-set to start from (the blind policies' when `None`); any set
    /// will do, since the bound is on `||V_n - V_{n-1}||`, and one near `V*`
    /// (HSVI's lower bound) saves the epochs and the vectors of the
    /// finite-horizon value functions on the way.
    pub initial: Option<AlphaSet>,
}

/// What incremental pruning found.
#[derive(Debug, Clone)]
pub struct ExactSolution {
    /// The α-set of the last finished epoch.
    pub alphas: AlphaSet,
    /// `V_n(b0)`.
    pub value: f64,
    /// The bound on `||V_n - V*||`.
    pub error_bound: f64,
    /// The bounds at `b0`.
    pub bounds: Bounds,
}

/// The deadline passed or the interrupt was raised inside an epoch: why.
struct OutOfTime(PomdpStop);

enum Failure {
    Time(OutOfTime),
    Lp(microlp::Error),
}

impl From<OutOfTime> for Failure {
    fn from(t: OutOfTime) -> Failure {
        Failure::Time(t)
    }
}

impl IncrementalPruning<'_> {
    /// Run incremental pruning from [`IncrementalPruning::initial`].
    pub fn solve(&self, pomdp: &Pomdp) -> Result<ExactSolution, PomdpError> {
        let g = pomdp.discount();
        let b0 = pomdp.start();
        let fib = fast_informed_bound_within(pomdp, self.tolerance, &self.budget).value(b0);
        let blind_set = blind_lower_bound_within(pomdp, self.tolerance, &self.budget);
        let blind = blind_set.value(b0).0;
        let mut v = self.initial.clone().unwrap_or(blind_set);
        let deadline = &self.budget;
        v = match prune(v, deadline) {
            Ok(v) => v,
            Err(Failure::Lp(e)) => return Err(PomdpError::Lp(e)),
            Err(Failure::Time(OutOfTime(stop))) => {
                return Ok(ExactSolution {
                    value: blind,
                    error_bound: f64::INFINITY,
                    alphas: self.initial.clone().unwrap_or_else(|| blind_lower_bound(pomdp, self.tolerance)),
                    bounds: Bounds { lower: blind, upper: fib, stop, iterations: 0 },
                })
            }
        };
        let mut epochs = 0;
        let mut error_bound = f64::INFINITY;
        let stop = loop {
            if 2.0 * error_bound <= self.target_gap {
                break PomdpStop::Converged;
            }
            if let Some(why) = self.budget.spent(epochs) {
                break why;
            }
            let next = match epoch(pomdp, &v, deadline) {
                Ok(n) => n,
                Err(Failure::Lp(e)) => return Err(PomdpError::Lp(e)),
                Err(Failure::Time(OutOfTime(stop))) => break stop,
            };
            let r = distance(&next, &v);
            error_bound = if g == 0.0 { 0.0 } else { g * r / (1.0 - g) };
            v = next;
            epochs += 1;
        };
        let value = v.value(b0).0;
        let (lower, upper) = if error_bound.is_finite() {
            ((value - error_bound).max(blind), (value + error_bound).min(fib))
        } else {
            (blind, fib)
        };
        Ok(ExactSolution { alphas: v, value, error_bound, bounds: Bounds { lower, upper, stop, iterations: epochs } })
    }
}

/// An upper bound on `sup_b |V(b) - W(b)|` for two α-sets.
pub fn distance(v: &AlphaSet, w: &AlphaSet) -> f64 {
    let one_way = |x: &AlphaSet, y: &AlphaSet| {
        (0..x.len())
            .map(|i| {
                let a = x.vector(i);
                (0..y.len())
                    .map(|j| a.iter().zip(y.vector(j)).map(|(p, q)| p - q).fold(f64::NEG_INFINITY, f64::max))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    };
    one_way(v, w).max(one_way(w, v))
}

/// One exact backup of `v`.
fn epoch(pomdp: &Pomdp, v: &AlphaSet, deadline: &Budget<'_>) -> Result<AlphaSet, Failure> {
    let (ns, na, no, g) = (pomdp.num_states(), pomdp.num_actions(), pomdp.num_percepts(), pomdp.discount());
    let mut all = AlphaSet::new(ns);
    let mut proj = vec![0.0; no * ns];
    for a in 0..na {
        // S(a, o) for every o.
        let mut sets: Vec<AlphaSet> = (0..no).map(|_| AlphaSet::new(ns)).collect();
        for i in 0..v.len() {
            let alpha = v.vector(i);
            proj.fill(0.0);
            for s in 0..ns {
                for (n, o, p) in pomdp.outcomes(s, a) {
                    proj[o * ns + s] += p * alpha[n];
                }
            }
            for (o, set) in sets.iter_mut().enumerate() {
                let row: Vec<f64> = (0..ns).map(|s| pomdp.reward(s, a) / no as f64 + g * proj[o * ns + s]).collect();
                set.push(a, &row);
            }
        }
        let mut acc: Option<AlphaSet> = None;
        for set in sets {
            let set = prune(set, deadline)?;
            acc = Some(match acc {
                None => set,
                Some(w) => prune(cross_sum(&w, &set, a), deadline)?,
            });
        }
        if let Some(w) = acc {
            for i in 0..w.len() {
                all.push(a, w.vector(i));
            }
        }
    }
    prune(all, deadline)
}

fn cross_sum(x: &AlphaSet, y: &AlphaSet, a: usize) -> AlphaSet {
    let ns = x.num_states();
    let mut out = AlphaSet::new(ns);
    let mut buf = vec![0.0; ns];
    for i in 0..x.len() {
        for j in 0..y.len() {
            for ((b, p), q) in buf.iter_mut().zip(x.vector(i)).zip(y.vector(j)) {
                *b = p + q;
            }
            out.push(a, &buf);
        }
    }
    out
}

/// Lexicographic comparison, for the tie-break at a witness belief.
fn lex_greater(x: &[f64], y: &[f64]) -> bool {
    for (p, q) in x.iter().zip(y) {
        if p != q {
            return p > q;
        }
    }
    false
}

/// Lark's filter: the vectors of `w` that are the best at some belief.
fn prune(mut w: AlphaSet, budget: &Budget<'_>) -> Result<AlphaSet, Failure> {
    w.prune_dominated();
    if w.len() <= 1 {
        return Ok(w);
    }
    let ns = w.num_states();
    let mut kept = AlphaSet::new(ns);
    let mut remaining: Vec<usize> = (0..w.len()).collect();
    let mut belief = vec![0.0; ns];
    while let Some(&cand) = remaining.first() {
        if let Some(why) = budget.now() {
            return Err(OutOfTime(why).into());
        }
        if kept.is_empty() {
            belief.fill(0.0);
            belief[0] = 1.0;
        } else {
            match witness(w.vector(cand), &kept, &mut belief).map_err(Failure::Lp)? {
                Some(_) => {}
                None => {
                    remaining.remove(0);
                    continue;
                }
            }
        }
        // The best remaining vector at the witness (ties: lexicographically largest).
        let value = |i: usize| w.vector(i).iter().zip(&belief).map(|(x, b)| x * b).sum::<f64>();
        let mut best = 0;
        let mut best_v = value(remaining[0]);
        for (k, &i) in remaining.iter().enumerate().skip(1) {
            let vi = value(i);
            let tie = (vi - best_v).abs() <= 1e-12 * vi.abs().max(1.0);
            if (vi > best_v && !tie) || (tie && lex_greater(w.vector(i), w.vector(remaining[best]))) {
                best = k;
                best_v = vi;
            }
        }
        let i = remaining.remove(best);
        kept.push(w.action(i), w.vector(i));
    }
    Ok(kept)
}

/// A belief where `cand` beats every kept vector by more than [`LP_EPSILON`], into `belief`.
fn witness(cand: &[f64], kept: &AlphaSet, belief: &mut [f64]) -> Result<Option<f64>, microlp::Error> {
    let ns = cand.len();
    let mut lp = Problem::new(OptimizationDirection::Maximize);
    let b: Vec<_> = (0..ns).map(|_| lp.add_var(0.0, (0.0, 1.0))).collect();
    let delta = lp.add_var(1.0, (f64::NEG_INFINITY, f64::INFINITY));
    lp.add_constraint(b.iter().map(|&v| (v, 1.0)).collect::<Vec<_>>().as_slice(), ComparisonOp::Eq, 1.0);
    for j in 0..kept.len() {
        let d = kept.vector(j);
        let mut row: Vec<_> = (0..ns).map(|s| (b[s], cand[s] - d[s])).filter(|&(_, c)| c != 0.0).collect();
        row.push((delta, -1.0));
        lp.add_constraint(row.as_slice(), ComparisonOp::Ge, 0.0);
    }
    let sol = match lp.solve()?.into_solution() {
        Ok(s) => s,
        Err(_) => return Err(microlp::Error::InternalError("interrupted".into())),
    };
    if sol.objective() <= LP_EPSILON {
        return Ok(None);
    }
    let mut total = 0.0;
    for (s, v) in b.iter().enumerate() {
        belief[s] = sol.var_value(*v).max(0.0);
        total += belief[s];
    }
    for x in belief.iter_mut() {
        *x /= total;
    }
    // The solver's answer is feasible within its tolerance (1e-7): the
    // margin is measured again at its belief, in the vectors themselves.
    let at = |v: &[f64]| v.iter().zip(belief.iter()).map(|(x, b)| x * b).sum::<f64>();
    let c = at(cand);
    let margin = (0..kept.len()).map(|j| c - at(kept.vector(j))).fold(f64::INFINITY, f64::min);
    let scale = cand.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    if margin <= LP_EPSILON * scale {
        return Ok(None);
    }
    Ok(Some(margin))
}
