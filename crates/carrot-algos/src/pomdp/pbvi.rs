//! Point-based value iteration (Pineau, Gordon and Thrun 2003): a lower
//! bound from point-based backups over a set of beliefs reached from `b0`.
//!
//! A round makes `sweeps` backup sweeps over the belief set `B`, then
//! grows `B`: for each belief, of its successors `τ(b, a, o)` the one
//! farthest (L1) from `B` is added (ties: the first action and percept),
//! up to `max_beliefs`. A sweep backs every belief up against the
//! current set, in parallel (each backup one fixed sequential computation,
//! collected in belief order: the same bits whatever the thread count), and
//! keeps at each belief the better of its backup and its old best vector,
//! so the bound at every belief of `B` never falls (Perseus's rule). The set
//! starts from the blind policies' vectors; every vector is the value of a
//! plan, so `max_α b0 · α <= V*(b0)`. The upper bound reported beside it is
//! the fast informed bound at `b0`.

use rayon::prelude::*;

use super::bounds::{blind_lower_bound_within, fast_informed_bound_within};
use super::{AlphaSet, Backup, Belief, Bounds, Budget, Pomdp, PomdpStop, Successors};

/// PBVI's settings.
#[derive(Debug, Clone, Copy)]
pub struct Pbvi<'a> {
    /// Stop when the fast informed bound minus the lower bound at `b0` is at most this.
    pub target_gap: f64,
    /// Rounds at most, and the deadline.
    pub budget: Budget<'a>,
    /// Tolerance of the initial bounds' sweeps.
    pub tolerance: f64,
    /// Backup sweeps per round.
    pub sweeps: u32,
    /// Most beliefs kept.
    pub max_beliefs: usize,
}

impl Default for Pbvi<'_> {
    fn default() -> Self {
        Pbvi { target_gap: 1e-3, budget: Budget::default(), tolerance: 1e-9, sweeps: 10, max_beliefs: 2000 }
    }
}

/// What PBVI found.
#[derive(Debug, Clone)]
pub struct PbviSolution {
    /// The α-vectors.
    pub lower: AlphaSet,
    /// Beliefs in the final set.
    pub beliefs: usize,
    /// The bounds at `b0`.
    pub bounds: Bounds,
}

impl Pbvi<'_> {
    /// Run PBVI from the model's start belief.
    pub fn solve(&self, pomdp: &Pomdp) -> PbviSolution {
        let ns = pomdp.num_states();
        let upper = fast_informed_bound_within(pomdp, self.tolerance, &self.budget).value(pomdp.start());
        let mut gamma = blind_lower_bound_within(pomdp, self.tolerance, &self.budget);
        let mut beliefs = vec![pomdp.start().clone()];
        let mut succ = Successors::new(pomdp);
        let mut rounds = 0;
        let mut last = f64::NEG_INFINITY;
        let stop = loop {
            let lower = gamma.value(pomdp.start()).0;
            if upper - lower <= self.target_gap {
                break PomdpStop::Converged;
            }
            if let Some(why) = self.budget.spent(rounds) {
                break why;
            }
            let grew = rounds == 0 || beliefs.len() < self.max_beliefs;
            if !grew && lower <= last {
                break PomdpStop::NoProgress;
            }
            last = lower;
            rounds += 1;
            let mut cut = None;
            for _ in 0..self.sweeps.max(1) {
                // Between sweeps: every sweep's set is a lower bound.
                if let Some(why) = self.budget.now() {
                    cut = Some(why);
                    break;
                }
                let backed: Vec<(usize, Option<Vec<f64>>, usize)> = beliefs
                    .par_iter()
                    .map_init(
                        || Backup::new(pomdp),
                        |w, b| {
                            let (old, i) = gamma.value(b);
                            let (a, v) = w.backup(pomdp, b, &gamma);
                            if v > old {
                                (a, Some(w.vector().to_vec()), i)
                            } else {
                                (gamma.action(i), None, i)
                            }
                        },
                    )
                    .collect();
                let mut next = AlphaSet::new(ns);
                let mut kept = vec![false; gamma.len()];
                for (a, v, i) in backed {
                    match v {
                        Some(v) => next.push(a, &v),
                        None if !kept[i] => {
                            kept[i] = true;
                            next.push(a, gamma.vector(i));
                        }
                        None => {}
                    }
                }
                gamma = next;
            }
            if let Some(why) = cut {
                break why;
            }
            // Grow the belief set.
            let n = beliefs.len();
            let mut child = Belief::default();
            for i in 0..n {
                if beliefs.len() >= self.max_beliefs {
                    break;
                }
                let mut best: Option<(f64, Belief)> = None;
                for a in 0..pomdp.num_actions() {
                    succ.expand(pomdp, &beliefs[i], a);
                    for o in 0..pomdp.num_percepts() {
                        if succ.prob(o) <= 0.0 {
                            continue;
                        }
                        succ.belief(o, &mut child);
                        let d = beliefs.iter().map(|b| b.l1(&child)).fold(f64::INFINITY, f64::min);
                        if d > 1e-9 && best.as_ref().is_none_or(|(bd, _)| d > *bd) {
                            best = Some((d, child.clone()));
                        }
                    }
                }
                if let Some((_, b)) = best {
                    beliefs.push(b);
                }
            }
        };
        let lower = gamma.value(pomdp.start()).0;
        PbviSolution { beliefs: beliefs.len(), lower: gamma, bounds: Bounds { lower, upper, stop, iterations: rounds } }
    }
}
