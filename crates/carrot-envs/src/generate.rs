//! Generated models, so that benchmarks and comparisons use identical MDPs.
//!
//! * [`random`]: a seeded random sparse MDP of any size, built straight into
//!   the flat arrays (1,000,000 states x 4 actions x 6 successors builds in
//!   well under a second in a release build).
//! * [`forest`]: pymdptoolbox's forest-management example
//!   (`mdptoolbox.example.forest`), outcome for outcome.

use carrot_core::{seeded, Mdp, MdpBuilder, ModelError, OutcomeSpec};
use rand::Rng;

/// Discount given to [`random`] models.
pub const RANDOM_DISCOUNT: f64 = 0.95;

/// The defaults of a `random` spec and `carrot generate random`: states,
/// actions, next states per pair.
pub const RANDOM_STATES: usize = 100;
/// See [`RANDOM_STATES`].
pub const RANDOM_ACTIONS: usize = 4;
/// See [`RANDOM_STATES`].
pub const RANDOM_SUCCESSORS: usize = 6;

/// The defaults of a `forest` spec and `carrot generate forest`, which are
/// pymdptoolbox's: `S`, `r1`, `r2`, `p` and the discount.
pub const FOREST_STATES: usize = 3;
/// See [`FOREST_STATES`].
pub const FOREST_R1: f64 = 4.0;
/// See [`FOREST_STATES`].
pub const FOREST_R2: f64 = 2.0;
/// See [`FOREST_STATES`].
pub const FOREST_P: f64 = 0.1;
/// See [`FOREST_STATES`].
pub const FOREST_DISCOUNT: f64 = 0.9;

/// A random sparse MDP, the same for the same arguments.
///
/// The rule, drawn from `carrot_core::seeded(seed)` pair by pair in the
/// order `(s, a) = (0, 0), (0, 1), ...`:
///
/// 1. `successors` distinct next states, chosen uniformly without
///    replacement (Floyd's algorithm), stored in increasing order;
/// 2. one weight per successor, `1 - u` with `u` uniform in `[0, 1)` (so in
///    `(0, 1]`), divided by their sum to give the probabilities;
/// 3. the reward of the pair, uniform in `[0, 1)`, paid whatever the outcome.
///
/// No state is terminal, the start is state 0, the discount is
/// [`RANDOM_DISCOUNT`]; states are named "0".."N-1" and actions "0".."A-1".
pub fn random(states: usize, actions: usize, successors: usize, seed: u64) -> Result<Mdp, ModelError> {
    let pairs = carrot_core::mdp::check_size(states, actions)?;
    if successors == 0 || successors > states {
        return Err(ModelError::Shape(format!(
            "a random model needs between 1 and {states} successors per pair (the number of states), found {successors}"
        )));
    }
    let transitions = pairs.checked_mul(successors).ok_or(ModelError::TooLarge { states, actions })?;
    // the model: 16 bytes a pair, 12 a transition
    let what = format!("a random model of {pairs} pairs x {successors} successors");
    carrot_core::mdp::check_memory(pairs as u128 * 16 + transitions as u128 * 12, &what)?;
    let mut rng = seeded(seed);
    let mut offsets = Vec::with_capacity(pairs + 1);
    let mut next: Vec<u32> = Vec::with_capacity(transitions);
    let mut prob: Vec<f64> = Vec::with_capacity(transitions);
    let mut reward = Vec::with_capacity(pairs);
    let mut chosen: Vec<u32> = Vec::with_capacity(successors);
    let mut weights: Vec<f64> = Vec::with_capacity(successors);
    offsets.push(0u64);
    for _ in 0..pairs {
        chosen.clear();
        for j in (states - successors)..states {
            let t = rng.random_range(0..=j) as u32;
            if chosen.contains(&t) {
                chosen.push(j as u32);
            } else {
                chosen.push(t);
            }
        }
        chosen.sort_unstable();
        weights.clear();
        let mut sum = 0.0;
        for _ in 0..successors {
            let w = 1.0 - rng.random::<f64>();
            sum += w;
            weights.push(w);
        }
        next.extend_from_slice(&chosen);
        prob.extend(weights.iter().map(|w| w / sum));
        reward.push(rng.random::<f64>());
        offsets.push(next.len() as u64);
    }
    Mdp::from_csr(
        format!("random-{states}x{actions}x{successors}-seed{seed}"),
        states,
        actions,
        offsets,
        next,
        prob,
        reward,
        vec![false; states],
        vec![(0, 1.0)],
        RANDOM_DISCOUNT,
    )
}

/// pymdptoolbox's forest management example, `forest(S, r1, r2, p)`
/// (its defaults are `S = 3, r1 = 4, r2 = 2, p = 0.1`).
///
/// States `0..S-1` are the age of the forest (`S-1` the oldest); action 0
/// `wait`, action 1 `cut`. Each year a fire (probability `p`) sends the
/// forest back to state 0:
///
/// * `wait` in `s`: state 0 with probability `p`, else `min(s + 1, S - 1)`;
///   reward `r1` in state `S-1`, 0 elsewhere;
/// * `cut` in `s`: state 0 with probability 1; reward 0 in state 0, `r2` in
///   state `S-1`, 1 elsewhere.
///
/// Rewards are per (state, action), as pymdptoolbox's `R[s, a]`; the
/// outcomes of each pair are stored in pymdptoolbox's column order. No state
/// is terminal, the start is state 0, and the discount is 0.9 (the one its
/// documented examples use for policy iteration and finite horizons).
pub fn forest(states: usize, r1: f64, r2: f64, p: f64) -> Result<Mdp, ModelError> {
    if states < 2 {
        return Err(ModelError::Shape(format!("forest needs at least 2 states, found {states}")));
    }
    if !(r1 > 0.0 && r2 > 0.0 && r1.is_finite() && r2.is_finite()) {
        return Err(ModelError::Shape(format!("forest rewards r1 and r2 must be positive, found {r1} and {r2}")));
    }
    if !(0.0..=1.0).contains(&p) {
        return Err(ModelError::BadProbability { state: 0, action: 0, prob: p });
    }
    // the shape, against the caps and the memory, before the names are made
    carrot_core::mdp::check_size(states, 2)?;
    let last = states - 1;
    let mut b = MdpBuilder::new(states, 2);
    b.name(format!("forest-{states}"))
        .state_names((0..states).map(|s| s.to_string()).collect())
        .action_names(vec!["wait".into(), "cut".into()])
        .discount(FOREST_DISCOUNT)
        .start(vec![(0, 1.0)]);
    for s in 0..states {
        let wait_reward = if s == last { r1 } else { 0.0 };
        let grown = (s + 1).min(last);
        b.outcome(s, 0, OutcomeSpec::new(0, p, wait_reward));
        b.outcome(s, 0, OutcomeSpec::new(grown, 1.0 - p, wait_reward));
        let cut_reward = if s == 0 {
            0.0
        } else if s == last {
            r2
        } else {
            1.0
        };
        b.outcome(s, 1, OutcomeSpec::new(0, 1.0, cut_reward));
    }
    b.build()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_models_have_exactly_k_distinct_successors_and_are_reproducible() {
        let m = random(50, 3, 6, 7).unwrap();
        assert_eq!(m.num_transitions(), 50 * 3 * 6);
        for s in 0..50 {
            for a in 0..3 {
                let o: Vec<_> = m.outcomes(s, a).collect();
                assert_eq!(o.len(), 6);
                assert!(o.windows(2).all(|w| w[0].next < w[1].next), "distinct and sorted");
                let sum: f64 = o.iter().map(|o| o.prob).sum();
                assert!((sum - 1.0).abs() < 1e-12);
                assert!(o.iter().all(|o| o.prob > 0.0 && !o.terminated));
                let r = m.expected_reward(s, a);
                assert!((0.0..1.0).contains(&r));
            }
        }
        assert_eq!(m, random(50, 3, 6, 7).unwrap());
        assert_ne!(m, random(50, 3, 6, 8).unwrap());
        // every state can be a successor when K = S
        let full = random(4, 1, 4, 1).unwrap();
        assert_eq!(full.outcomes(0, 0).map(|o| o.next).collect::<Vec<_>>(), vec![0, 1, 2, 3]);
    }

    #[test]
    fn random_rejects_bad_sizes() {
        assert!(matches!(random(3, 2, 4, 0), Err(ModelError::Shape(_))));
        assert!(matches!(random(3, 2, 0, 0), Err(ModelError::Shape(_))));
        assert!(matches!(random(3, 0, 1, 0), Err(ModelError::Empty { .. })));
        assert!(matches!(random(usize::MAX, 4, 1, 0), Err(ModelError::TooLarge { .. })));
    }

    #[test]
    fn forest_matches_pymdptoolbox_matrices() {
        // P[0] = [[.1 .9 0] [.1 0 .9] [.1 0 .9]], P[1] = all to state 0, R = [[0 0] [0 1] [4 2]]
        let m = forest(3, 4.0, 2.0, 0.1).unwrap();
        let dense = |s: usize, a: usize| {
            let mut row = [0.0; 3];
            for o in m.outcomes(s, a) {
                row[o.next] += o.prob;
            }
            row
        };
        assert_eq!(dense(0, 0), [0.1, 0.9, 0.0]);
        assert_eq!(dense(1, 0), [0.1, 0.0, 0.9]);
        assert_eq!(dense(2, 0), [0.1, 0.0, 0.9]);
        for s in 0..3 {
            assert_eq!(dense(s, 1), [1.0, 0.0, 0.0]);
        }
        let r: Vec<f64> = (0..3).flat_map(|s| [m.expected_reward(s, 0), m.expected_reward(s, 1)]).collect();
        assert_eq!(r, vec![0.0, 0.0, 0.0, 1.0, 4.0, 2.0]);
        assert_eq!(m.action_names(), ["wait", "cut"]);
        assert!(forest(1, 4.0, 2.0, 0.1).is_err());
        assert!(forest(3, 0.0, 2.0, 0.1).is_err());
        assert!(forest(3, 4.0, 2.0, 1.5).is_err());
    }
}
