//! The average-reward criterion: relative value iteration (Puterman §8.5.5,
//! with the aperiodicity transformation of §8.5.4) for unichain models.
//!
//! The optimal gain `ρ` (the long-run average reward per step, the same
//! from every state in a unichain model) and the bias `h` solve
//!
//! ```text
//! h(s) + ρ = max_a [ r(s, a) + Σ_s' P(s'|s, a) h(s') ]
//! ```
//!
//! with `h` fixed up to a constant: this planner reports it relative to the
//! reference state, the model's (first) start state, `h(ref) = 0`, so
//! `h(s)` is how much more reward in total a start from `s` earns than a
//! start from `ref`. The iteration is on the transformed operator
//! `T̃ h = (1 - τ) h + τ T h` (τ = 1/2 by default), which has the same bias
//! and gain `τ ρ` and whose chain is aperiodic whatever the model's, so a
//! periodic model converges too:
//!
//! ```text
//! h_0 = 0
//! repeat:
//!     w(s) = (1 - τ) h_k(s) + τ max_a [ r(s, a) + Σ P(s'|s, a) h_k(s') ]
//!     lo, hi = min_s, max_s (w(s) - h_k(s))        (τ ρ lies in [lo, hi])
//!     h_{k+1} = w - w(ref)
//! until (hi - lo) / τ < ε;  then ρ = (lo + hi) / (2 τ), within ε/2
//! ```
//!
//! The criterion needs a continuing model: a terminal state or an outcome
//! that ends the episode is an error ([`PlanError::NotContinuing`]). A model
//! in which two sets of states are closed under every action (no action
//! leaves either) is multichain whatever the policy, and is an error before
//! any sweep ([`PlanError::Multichain`]); a model whose optimal gain still
//! differs between states (the bounds stop closing) is one after.
//!
//! [`Solution::values`] is `h`, [`Solution::q`] is
//! `r(s, a) + Σ P h - ρ` (so `max_a Q(s, a) = h(s)`), [`Solution::policy`]
//! its greedy policy and [`Solution::gain`] is `ρ`.

use carrot_core::{Mdp, Observer};

use super::value_iteration::finish;
use super::{check_tolerance, sweep_jacobi, Converged, PlanError, Planner, Raw, Solution, Stop};

/// Relative value iteration's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RelativeValueIteration {
    /// ε: the gain is within ε/2 of ρ when the run converges (default 1e-8).
    pub tolerance: f64,
    /// Sweep budget (default 100,000).
    pub max_iterations: u64,
    /// τ in (0, 1] of the aperiodicity transformation (default 0.5; 1 is plain relative value iteration).
    pub tau: f64,
}

impl Default for RelativeValueIteration {
    fn default() -> Self {
        RelativeValueIteration { tolerance: 1e-8, max_iterations: 100_000, tau: 0.5 }
    }
}

/// Sweeps over which the bounds on the gain must close by a factor of 2, or the gain differs between states.
const STALL_WINDOW: u64 = 10_000;

/// At most this many states of a class are named in a message.
const NAMED: usize = 5;

impl RelativeValueIteration {
    /// Run it; each sweep reports the span of its change (`hi - lo`) as its residual.
    pub fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        check_tolerance(self.tolerance)?;
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return Err(PlanError::InvalidSetting(format!("tau must be in (0, 1], found {}", self.tau)));
        }
        let n = mdp.num_states();
        continuing(mdp)?;
        let raw = Raw::new(mdp);
        let all = closed_classes(mdp, |s, out| {
            for a in 0..mdp.num_actions() {
                out.extend(mdp.range(s, a).map(|k| mdp.next_state(k)));
            }
        });
        if all.len() > 1 {
            return Err(multichain(mdp, &all, "no action leaves either"));
        }
        let reference = mdp.start().first().map_or(0, |&(s, _)| s as usize);
        let tau = self.tau;
        let mut h = vec![0.0; n];
        let mut w = vec![0.0; n];
        let mut spans = std::collections::VecDeque::new();
        let mut iterations = 0;
        let mut stop = Stop::MaxIterations;
        let mut gain = f64::NAN;
        while iterations < self.max_iterations {
            iterations += 1;
            sweep_jacobi(&h, &mut w, Some(&raw), |s| (1.0 - tau) * h[s] + tau * raw.backup(s, 1.0, &h).0);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (a, b) in w.iter().zip(&h) {
                lo = lo.min(a - b);
                hi = hi.max(a - b);
            }
            let span = hi - lo;
            let at = w[reference];
            for (x, y) in h.iter_mut().zip(&w) {
                *x = y - at;
            }
            gain = (lo + hi) / (2.0 * tau);
            super::swept(observer, iterations, span)?;
            if !span.is_finite() {
                let (state, &value) = h.iter().enumerate().find(|(_, v)| !v.is_finite()).unwrap_or((0, &f64::NAN));
                return Err(PlanError::Diverged { iteration: iterations, state, value, discount: 1.0 });
            }
            if span / tau < self.tolerance {
                stop = Stop::Converged(Converged::Span);
                break;
            }
            spans.push_back(span);
            if spans.len() as u64 > STALL_WINDOW {
                let old = spans.pop_front().unwrap_or(f64::INFINITY);
                if span > 0.5 * old {
                    let policy = super::greedy_policy(mdp, 1.0, &h);
                    let classes =
                        closed_classes(mdp, |s, out| out.extend(mdp.range(s, policy.0[s]).map(|k| mdp.next_state(k))));
                    if classes.len() > 1 {
                        return Err(multichain(mdp, &classes, "the policy found never leaves either"));
                    }
                    return Err(PlanError::GainNotConstant { iterations, low: lo / tau, high: hi / tau });
                }
            }
        }
        let mut sol = finish(mdp, 1.0, h, iterations, 0.0, stop);
        for x in sol.q.values_mut() {
            *x -= gain;
        }
        sol.residual = spans.back().copied().unwrap_or(0.0);
        sol.gain = Some(gain);
        Ok(sol)
    }
}

/// Policy iteration for the average-reward criterion (Puterman §8.6.1):
/// exact evaluation of the gain and bias of `π_k` (a linear solve of
/// `h(s) + ρ = r(s, π(s)) + Σ P h` with `h(start) = 0`, dense LU up to
/// [`super::policy_evaluation::DIRECT_LIMIT`] states, relative value
/// iteration under the policy beyond), then greedy improvement
/// `π_{k+1}(s) ∈ argmax_a r(s, a) + Σ P h`, keeping the current action
/// unless another is better by more than a relative 1e-12. It stops when no
/// action changes; the gain and bias are then those of an optimal policy.
/// Every policy it meets must be unichain: one with two closed classes is
/// [`PlanError::Multichain`] (relative value iteration handles such models
/// when their optimal gain is one number).
#[derive(Debug, Clone, PartialEq)]
pub struct AveragePolicyIteration {
    /// Improvement-step budget (default 10,000).
    pub max_iterations: u64,
    /// ε of the iterative evaluation of large models (default 1e-10).
    pub tolerance: f64,
}

impl Default for AveragePolicyIteration {
    fn default() -> Self {
        AveragePolicyIteration { max_iterations: 10_000, tolerance: 1e-10 }
    }
}

impl AveragePolicyIteration {
    /// Run it; each improvement step reports `max_s |h_k(s) - h_{k-1}(s)|` as its residual.
    pub fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        check_tolerance(self.tolerance)?;
        continuing(mdp)?;
        let raw = Raw::new(mdp);
        let (n, na) = (mdp.num_states(), mdp.num_actions());
        let reference = mdp.start().first().map_or(0, |&(s, _)| s as usize);
        let zeros = vec![0.0; n];
        let mut policy: Vec<usize> = (0..n).map(|s| raw.backup(s, 1.0, &zeros).1).collect();
        let mut h = zeros;
        let mut iterations = 0;
        let mut stop = Stop::MaxIterations;
        let mut gain;
        loop {
            let classes = closed_classes(mdp, |s, out| out.extend(mdp.range(s, policy[s]).map(|k| mdp.next_state(k))));
            if classes.len() > 1 {
                return Err(multichain(mdp, &classes, "a policy met by policy iteration never leaves either"));
            }
            let (g, next) = evaluate_average(mdp, &raw, &policy, reference, &h, self.tolerance)?;
            gain = g;
            iterations += 1;
            let residual = next.iter().zip(&h).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            h = next;
            super::swept(observer, iterations, residual)?;
            let mut changed = 0;
            for (s, cur) in policy.iter_mut().enumerate() {
                let (mut best, mut best_a) = (f64::NEG_INFINITY, *cur);
                for a in 0..na {
                    if let Some(q) = raw.q(s * na + a, 1.0, &h) {
                        if q > best {
                            (best, best_a) = (q, a);
                        }
                    }
                }
                let current = raw.q(s * na + *cur, 1.0, &h).unwrap_or(f64::NEG_INFINITY);
                if best_a != *cur && current < best - 1e-12 * best.abs().max(1.0) {
                    *cur = best_a;
                    changed += 1;
                }
            }
            if changed == 0 {
                stop = Stop::Converged(Converged::PolicyStable);
                break;
            }
            if iterations >= self.max_iterations {
                break;
            }
        }
        let mut sol = finish(mdp, 1.0, h, iterations, 0.0, stop);
        for x in sol.q.values_mut() {
            *x -= gain;
        }
        sol.policy = carrot_core::TabularPolicy(policy);
        sol.gain = Some(gain);
        Ok(sol)
    }
}

impl Planner for AveragePolicyIteration {
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        AveragePolicyIteration::solve(self, mdp, observer)
    }
}

/// The gain and bias (`h(reference) = 0`) of the unichain policy `policy`:
/// a dense solve up to `DIRECT_LIMIT` states, else (or when the solve is
/// numerically singular) relative value iteration under the policy from
/// `warm` to `tolerance`.
fn evaluate_average(
    mdp: &Mdp,
    raw: &Raw<'_>,
    policy: &[usize],
    reference: usize,
    warm: &[f64],
    tolerance: f64,
) -> Result<(f64, Vec<f64>), PlanError> {
    let n = mdp.num_states();
    let na = mdp.num_actions();
    let reward = |s: usize| raw.reward[s * na + policy[s]];
    if n <= super::policy_evaluation::DIRECT_LIMIT {
        // unknowns: h(s) for s != reference, and ρ in the reference's place
        let mut a = vec![0.0; n * n];
        let mut b = vec![0.0; n];
        for s in 0..n {
            if s != reference {
                a[s * n + s] += 1.0;
            }
            a[s * n + reference] += 1.0;
            b[s] = reward(s);
            for k in mdp.range(s, policy[s]) {
                let t = mdp.next_state(k);
                if t != reference {
                    a[s * n + t] -= mdp.probabilities()[k];
                }
            }
        }
        if super::policy_evaluation::lu_solve(&mut a, &mut b, n).is_some() {
            let gain = b[reference];
            b[reference] = 0.0;
            return Ok((gain, b));
        }
        // numerically singular: evaluate by iteration instead
    }
    let tau = 0.5;
    let mut h = warm.to_vec();
    let mut w = vec![0.0; n];
    for _ in 0..RelativeValueIteration::default().max_iterations {
        sweep_jacobi(&h, &mut w, None, |s| {
            (1.0 - tau) * h[s] + tau * (reward(s) + raw.expected_next(s * na + policy[s], &h).unwrap_or(0.0))
        });
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in w.iter().zip(&h) {
            lo = lo.min(x - y);
            hi = hi.max(x - y);
        }
        let at = w[reference];
        for (x, y) in h.iter_mut().zip(&w) {
            *x = y - at;
        }
        if (hi - lo) / tau < tolerance {
            return Ok(((lo + hi) / (2.0 * tau), h));
        }
    }
    Err(PlanError::NotConverged { iterations: RelativeValueIteration::default().max_iterations, residual: f64::NAN })
}

/// The criterion's first check: no terminal state, no outcome that ends an episode.
fn continuing(mdp: &Mdp) -> Result<(), PlanError> {
    if let Some(state) = (0..mdp.num_states()).find(|&s| mdp.is_terminal(s)) {
        return Err(PlanError::NotContinuing { state: mdp.state_names()[state].clone(), terminal: true });
    }
    if let Some(k) = (0..mdp.num_transitions()).find(|&k| mdp.terminates(k)) {
        let s = mdp.offsets().partition_point(|&o| o as usize <= k).saturating_sub(1) / mdp.num_actions().max(1);
        return Err(PlanError::NotContinuing { state: mdp.state_names()[s].clone(), terminal: false });
    }
    Ok(())
}

impl Planner for RelativeValueIteration {
    fn solve<O: Observer + ?Sized>(&self, mdp: &Mdp, observer: &mut O) -> Result<Solution, PlanError> {
        RelativeValueIteration::solve(self, mdp, observer)
    }
}

/// The error for two closed classes of `classes`, named by their first states.
fn multichain(mdp: &Mdp, classes: &[Vec<usize>], why: &str) -> PlanError {
    let name = |c: &Vec<usize>| {
        let mut names: Vec<&str> = c.iter().take(NAMED).map(|&s| mdp.state_names()[s].as_str()).collect();
        if c.len() > NAMED {
            names.push("...");
        }
        format!("{{{}}}", names.join(", "))
    };
    PlanError::Multichain {
        classes: classes.len(),
        first: name(&classes[0]),
        second: name(&classes[1]),
        why: why.into(),
    }
}

/// The closed communicating classes of the graph whose edges from `s` are
/// what `succ(s, out)` pushes (strongly connected components no edge
/// leaves), each sorted, in order of their least state. Iterative Tarjan:
/// no recursion, memory linear in the states and edges of one state.
pub fn closed_classes(mdp: &Mdp, succ: impl Fn(usize, &mut Vec<usize>)) -> Vec<Vec<usize>> {
    let n = mdp.num_states();
    const NONE: usize = usize::MAX;
    let mut index = vec![NONE; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut comp = vec![NONE; n];
    let mut stack = Vec::new();
    let mut next_index = 0;
    let mut comps: Vec<Vec<usize>> = Vec::new();
    // (state, its successors, the next one to look at)
    let mut frames: Vec<(usize, Vec<usize>, usize)> = Vec::new();
    for root in 0..n {
        if index[root] != NONE {
            continue;
        }
        let mut out = Vec::new();
        succ(root, &mut out);
        index[root] = next_index;
        low[root] = next_index;
        next_index += 1;
        stack.push(root);
        on_stack[root] = true;
        frames.push((root, out, 0));
        while let Some((v, out, i)) = frames.last_mut() {
            let v = *v;
            if let Some(&u) = out.get(*i) {
                *i += 1;
                if index[u] == NONE {
                    let mut o = Vec::new();
                    succ(u, &mut o);
                    index[u] = next_index;
                    low[u] = next_index;
                    next_index += 1;
                    stack.push(u);
                    on_stack[u] = true;
                    frames.push((u, o, 0));
                } else if on_stack[u] {
                    low[v] = low[v].min(index[u]);
                }
                continue;
            }
            frames.pop();
            if let Some((parent, _, _)) = frames.last() {
                low[*parent] = low[*parent].min(low[v]);
            }
            if low[v] == index[v] {
                let id = comps.len();
                let mut c = Vec::new();
                while let Some(x) = stack.pop() {
                    on_stack[x] = false;
                    comp[x] = id;
                    c.push(x);
                    if x == v {
                        break;
                    }
                }
                comps.push(c);
            }
        }
    }
    // A component is closed when no edge leaves it.
    let mut closed = vec![true; comps.len()];
    let mut out = Vec::new();
    for s in 0..n {
        out.clear();
        succ(s, &mut out);
        if out.iter().any(|&u| comp[u] != comp[s]) {
            closed[comp[s]] = false;
        }
    }
    let mut result: Vec<Vec<usize>> = comps
        .into_iter()
        .zip(closed)
        .filter(|(_, c)| *c)
        .map(|(mut c, _)| {
            c.sort_unstable();
            c
        })
        .collect();
    result.sort_by_key(|c| c[0]);
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::{MdpBuilder, OutcomeSpec};

    /// pymdptoolbox's P_small, R_small: P[a][s][s'], R[s][a].
    fn small() -> Mdp {
        let p = [[[0.5, 0.5], [0.8, 0.2]], [[0.0, 1.0], [0.1, 0.9]]];
        let r = [[5.0, 10.0], [-1.0, 2.0]];
        let mut b = MdpBuilder::new(2, 2);
        for (s, rs) in r.iter().enumerate() {
            for (a, pa) in p.iter().enumerate() {
                for (t, &prob) in pa[s].iter().enumerate() {
                    if prob > 0.0 {
                        b.outcome(s, a, OutcomeSpec::new(t, prob, rs[a]));
                    }
                }
            }
        }
        b.discount(1.0).start(vec![(0, 1.0)]);
        b.build().unwrap()
    }

    fn rvi(tolerance: f64) -> RelativeValueIteration {
        RelativeValueIteration { tolerance, ..RelativeValueIteration::default() }
    }

    #[test]
    fn pymdptoolbox_small_example_has_gain_35_over_9_and_policy_1_0() {
        // pymdptoolbox's test_RelativeValueIteration_dense: policy (1, 0), average reward 3.885 at its
        // ε = 0.01; the exact gain of that policy is 4/9 * 10 + 5/9 * (-1) = 35/9.
        let sol = rvi(1e-12).solve(&small(), &mut ()).unwrap();
        assert_eq!(sol.policy.0, vec![1, 0]);
        let g = sol.gain.unwrap();
        assert!((g - 35.0 / 9.0).abs() < 1e-9, "{g}");
        assert!((g - 3.88523524641183).abs() < 0.01, "within pymdptoolbox's epsilon of its answer");
        // h(0) = 0 at the start; h(1) + ρ = -1 + 0.8 h(0) + 0.2 h(1) gives h(1) = -(1 + ρ) / 0.8
        assert_eq!(sol.values[0], 0.0);
        assert!((sol.values[1] + (1.0 + 35.0 / 9.0) / 0.8).abs() < 1e-9, "{:?}", sol.values);
        assert!(matches!(sol.stop, Stop::Converged(_)));
        // max_a Q(s, a) = h(s)
        for s in 0..2 {
            assert!((sol.q.max(s) - sol.values[s]).abs() < 1e-9);
        }
    }

    #[test]
    fn pymdptoolbox_forest_example_waits_everywhere_with_gain_3_24() {
        // pymdptoolbox's test_RelativeValueIteration_exampleForest: policy (0, 0, 0); the gain is
        // 0.81 * 4 = 3.24 (its doctest's 3.24; the test's 2.43 is an older stopping rule's).
        let m = carrot_envs::make("forest").unwrap();
        let sol = rvi(1e-12).solve(&m, &mut ()).unwrap();
        assert_eq!(sol.policy.0, vec![0, 0, 0]);
        assert!((sol.gain.unwrap() - 3.24).abs() < 1e-9, "{:?}", sol.gain);
    }

    #[test]
    fn a_periodic_chain_converges_through_the_aperiodicity_transformation() {
        // Two states that swap every step, rewards 1 and 3: gain 2, period 2 (plain RVI oscillates).
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 1.0)).outcome(1, 0, OutcomeSpec::new(0, 1.0, 3.0));
        b.discount(1.0).start(vec![(0, 1.0)]);
        let m = b.build().unwrap();
        let sol = rvi(1e-12).solve(&m, &mut ()).unwrap();
        assert!((sol.gain.unwrap() - 2.0).abs() < 1e-9);
        // h(0) + 2 = 1 + h(1), h(0) = 0
        assert!((sol.values[1] - 1.0).abs() < 1e-9, "{:?}", sol.values);
        let plain = RelativeValueIteration { tau: 1.0, max_iterations: 1000, ..rvi(1e-12) }.solve(&m, &mut ()).unwrap();
        assert_eq!(plain.stop, Stop::MaxIterations, "without the transformation the span never closes");
    }

    #[test]
    fn policy_iteration_gives_the_same_gain_bias_and_policy_exactly() {
        for m in [small(), carrot_envs::make("forest").unwrap(), carrot_envs::make("forest:states=10,p=0.05").unwrap()]
        {
            let pi = AveragePolicyIteration::default().solve(&m, &mut ()).unwrap();
            let vi = rvi(1e-12).solve(&m, &mut ()).unwrap();
            assert_eq!(pi.policy, vi.policy);
            assert_eq!(pi.stop, Stop::Converged(Converged::PolicyStable));
            assert!((pi.gain.unwrap() - vi.gain.unwrap()).abs() < 1e-9, "{:?} {:?}", pi.gain, vi.gain);
            for (a, b) in pi.values.iter().zip(&vi.values) {
                assert!((a - b).abs() < 1e-8, "{:?} {:?}", pi.values, vi.values);
            }
        }
        let g = AveragePolicyIteration::default().solve(&small(), &mut ()).unwrap().gain.unwrap();
        assert!((g - 35.0 / 9.0).abs() < 1e-12, "{g}");
    }

    #[test]
    fn multichain_and_episodic_models_are_clear_errors() {
        // Two absorbing states, each its own closed class under every action.
        let mut b = MdpBuilder::new(3, 2);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 0.0)).outcome(0, 1, OutcomeSpec::new(2, 1.0, 0.0));
        b.outcome(1, 0, OutcomeSpec::new(1, 1.0, 1.0)).outcome(1, 1, OutcomeSpec::new(1, 1.0, 1.0));
        b.outcome(2, 0, OutcomeSpec::new(2, 1.0, 5.0)).outcome(2, 1, OutcomeSpec::new(2, 1.0, 5.0));
        b.discount(1.0).start(vec![(0, 1.0)]);
        let e = rvi(1e-8).solve(&b.build().unwrap(), &mut ()).unwrap_err();
        assert!(matches!(e, PlanError::Multichain { classes: 2, .. }), "{e}");
        assert!(e.to_string().contains("{1}") && e.to_string().contains("{2}"), "{e}");
        let walk = carrot_envs::make("random-walk").unwrap();
        let e = rvi(1e-8).solve(&walk, &mut ()).unwrap_err();
        assert!(matches!(e, PlanError::NotContinuing { terminal: true, .. }), "{e}");
        assert!(e.to_string().contains("left-end"), "{e}");
    }
}
