//! Learning from a logged training set instead of a live environment.
//!
//! Two ways, both over states (the `state` and `next_state` columns):
//!
//! * [`batch_q_learning`] replays the log: a sweep applies the Q-learning
//!   update `Q(s,a) <- Q(s,a) + alpha [r + gamma max_a' Q(s',a') - Q(s,a)]`
//!   to every transition in order (no bootstrap when `terminated`, a
//!   bootstrap when only `truncated`), and sweeps repeat until the largest
//!   change in a sweep is below the tolerance, or the sweep budget runs out.
//!   On a log of a stochastic environment a constant learning rate keeps
//!   moving; [`BatchConfig::harmonic`] divides it by the sweep number, which
//!   converges.
//! * [`certainty_equivalence`] builds the maximum-likelihood model from the
//!   counts: `P(s'|s,a) = n(s,a,s') / n(s,a)`, the reward of an outcome is the
//!   mean reward logged for it, and an outcome terminates when the logged
//!   transition terminated (a `(s,a,s')` seen both ways gives two outcomes).
//!   Plan in the returned [`Mdp`] with value iteration.
//!
//! Both report [`Coverage`]: the (state, action) pairs the log never shows.
//! In the model, a pair never seen is a self-loop with reward 0 that does not
//! terminate (its value is then 0 for every discount below 1), and a state
//! the log enters only by terminating transitions and never leaves is
//! declared terminal. The start distribution is the frequency of the states
//! at `t = 0` (state 0 if the log has no such row).

use std::collections::BTreeMap;

use carrot_core::{EnvSpec, Mdp, MdpBuilder, ModelError, OutcomeSpec, QTable, Transition};

/// Why offline learning failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OfflineError {
    /// The log has no rows.
    #[error("the training set has no transitions")]
    Empty,
    /// A row names a state or action outside the environment.
    #[error("row {row} of the training set: {what} {value} is out of range (the environment has 0..{limit})")]
    OutOfRange {
        /// The 0-based row.
        row: usize,
        /// Which column.
        what: &'static str,
        /// The value.
        value: usize,
        /// The number of states or actions.
        limit: usize,
    },
    /// A reward that is NaN or infinite.
    #[error("row {row} of the training set: the reward is not a finite number")]
    NonFiniteReward {
        /// The 0-based row.
        row: usize,
    },
    /// The shape the log implies is past the cap on table cells
    /// ([`carrot_core::qtable::MAX_CELLS`]): a log of a few rows naming
    /// state 2000000000 would otherwise size tables of gigabytes.
    #[error("too large a table: {0}")]
    TooLarge(#[from] carrot_core::TableError),
    /// A hyperparameter outside its range.
    #[error(transparent)]
    Config(#[from] BatchSettingError),
    /// The model could not be built.
    #[error("the maximum-likelihood model is not valid: {0}")]
    Model(#[from] ModelError),
}

/// A batch learner's hyperparameter outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BatchSettingError {
    /// α outside (0, 1].
    #[error("alpha must be in (0, 1], found {0}")]
    Alpha(f64),
    /// γ outside [0, 1].
    #[error("gamma must be in [0, 1], found {0}")]
    Gamma(f64),
    /// A negative (or NaN) tolerance, or an initial value that is not finite.
    #[error("the tolerance must be >= 0 and the initial value finite")]
    ToleranceOrInitial,
}

/// Which (state, action) pairs a log covers.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Number of states.
    pub states: usize,
    /// Number of actions.
    pub actions: usize,
    /// How often each pair occurs, row-major (`s * actions + a`).
    pub counts: Vec<u64>,
    /// The pairs never seen, in order.
    pub unseen: Vec<(usize, usize)>,
    /// States the log enters only by terminating transitions and never leaves:
    /// their pairs are in `unseen`, but there is nothing to see there.
    pub end_only: Vec<usize>,
}

impl Coverage {
    /// Count the pairs of `log` (checked against `states` x `actions`).
    pub fn of(log: &[Transition], states: usize, actions: usize) -> Result<Coverage, OfflineError> {
        if log.is_empty() {
            return Err(OfflineError::Empty);
        }
        // The shape first: it sizes every table below.
        let pairs = carrot_core::qtable::check_shape(states, actions)?;
        check(log, states, actions)?;
        let mut counts = vec![0u64; pairs];
        let mut left = vec![false; states];
        let mut ended = vec![false; states];
        let mut entered_live = vec![false; states];
        for t in log {
            counts[t.state * actions + t.action] += 1;
            left[t.state] = true;
            if t.terminated {
                ended[t.next_state] = true;
            } else {
                entered_live[t.next_state] = true;
            }
        }
        let unseen = (0..states * actions).filter(|&i| counts[i] == 0).map(|i| (i / actions, i % actions)).collect();
        let end_only = (0..states).filter(|&s| ended[s] && !entered_live[s] && !left[s]).collect();
        Ok(Coverage { states, actions, counts, unseen, end_only })
    }

    /// Pairs seen at least once.
    pub fn seen(&self) -> usize {
        self.counts.len() - self.unseen.len()
    }

    /// Unseen pairs that belong to states the log leaves (the ones that matter).
    pub fn unseen_that_matter(&self) -> Vec<(usize, usize)> {
        self.unseen.iter().copied().filter(|(s, _)| self.end_only.binary_search(s).is_err()).collect()
    }
}

/// The number of states and actions a log implies (largest index + 1).
pub fn infer_shape(log: &[Transition]) -> (usize, usize) {
    let states = log.iter().map(|t| t.state.max(t.next_state).saturating_add(1)).max().unwrap_or(0);
    let actions = log.iter().map(|t| t.action.saturating_add(1)).max().unwrap_or(0);
    (states, actions)
}

/// The shape to learn over: the spec's counts, or the log's when the spec has no state count.
fn shape(log: &[Transition], spec: &EnvSpec) -> (usize, usize) {
    let (s, a) = infer_shape(log);
    (spec.states.unwrap_or(s), if spec.actions == 0 { a } else { spec.actions })
}

fn check(log: &[Transition], states: usize, actions: usize) -> Result<(), OfflineError> {
    if log.is_empty() {
        return Err(OfflineError::Empty);
    }
    for (row, t) in log.iter().enumerate() {
        let range = |what, value, limit| OfflineError::OutOfRange { row, what, value, limit };
        if t.state >= states {
            return Err(range("state", t.state, states));
        }
        if t.next_state >= states {
            return Err(range("next_state", t.next_state, states));
        }
        if t.action >= actions {
            return Err(range("action", t.action, actions));
        }
        if !t.reward.is_finite() {
            return Err(OfflineError::NonFiniteReward { row });
        }
    }
    Ok(())
}

fn names(given: &[String], n: usize) -> Vec<String> {
    if given.len() == n {
        given.to_vec()
    } else {
        (0..n).map(|i| i.to_string()).collect()
    }
}

/// Settings of [`batch_q_learning`].
#[derive(Debug, Clone, PartialEq)]
pub struct BatchConfig {
    /// Learning rate α in (0, 1].
    pub alpha: f64,
    /// Discount γ; `None` takes the environment's.
    pub gamma: Option<f64>,
    /// Stop when the largest change of a sweep is below this.
    pub tolerance: f64,
    /// Stop after this many sweeps in any case.
    pub max_sweeps: usize,
    /// The initial Q-value.
    pub initial: f64,
    /// Use α / k in sweep k (1-based) instead of a constant α.
    pub harmonic: bool,
}

impl Default for BatchConfig {
    /// α 0.5, the environment's γ, tolerance 1e-9, 100 000 sweeps, Q starting at 0, constant α.
    fn default() -> BatchConfig {
        BatchConfig { alpha: 0.5, gamma: None, tolerance: 1e-9, max_sweeps: 100_000, initial: 0.0, harmonic: false }
    }
}

/// What [`batch_q_learning`] produced.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOutcome {
    /// The learned table (rows are states).
    pub q: QTable,
    /// Sweeps done.
    pub sweeps: usize,
    /// Whether the last sweep changed every value by less than the tolerance.
    pub converged: bool,
    /// The largest change of the last sweep.
    pub last_change: f64,
    /// The pairs the log covers.
    pub coverage: Coverage,
}

/// Replay `log` with Q-learning until it settles. Names and sizes come from
/// `spec` (the states from the log when the spec cannot count them).
pub fn batch_q_learning(
    log: &[Transition],
    spec: &EnvSpec,
    config: &BatchConfig,
) -> Result<BatchOutcome, OfflineError> {
    let (states, actions) = shape(log, spec);
    let gamma = config.gamma.unwrap_or(spec.discount);
    if !(config.alpha > 0.0 && config.alpha <= 1.0) {
        return Err(BatchSettingError::Alpha(config.alpha).into());
    }
    if !(0.0..=1.0).contains(&gamma) {
        return Err(BatchSettingError::Gamma(gamma).into());
    }
    if config.tolerance.is_nan() || config.tolerance < 0.0 || !config.initial.is_finite() {
        return Err(BatchSettingError::ToleranceOrInitial.into());
    }
    let coverage = Coverage::of(log, states, actions)?;
    let mut q = QTable::new(
        states,
        actions,
        config.initial,
        names(&spec.state_names, states),
        names(&spec.action_names, actions),
    );
    // Flat (pair, next row start, reward, bootstrap) tuples: the sweep touches no hash and no bounds it has not checked.
    let steps: Vec<(usize, usize, f64, bool)> =
        log.iter().map(|t| (t.state * actions + t.action, t.next_state * actions, t.reward, !t.terminated)).collect();
    let values = q.values_mut();
    let (mut sweeps, mut last_change, mut converged) = (0, f64::INFINITY, false);
    while sweeps < config.max_sweeps {
        sweeps += 1;
        let alpha = if config.harmonic { config.alpha / sweeps as f64 } else { config.alpha };
        let mut change: f64 = 0.0;
        for &(sa, next, reward, bootstrap) in &steps {
            let target = if bootstrap {
                reward + gamma * values[next..next + actions].iter().copied().fold(f64::NEG_INFINITY, f64::max)
            } else {
                reward
            };
            let delta = alpha * (target - values[sa]);
            values[sa] += delta;
            change = change.max(delta.abs());
        }
        last_change = change;
        if change < config.tolerance {
            converged = true;
            break;
        }
    }
    Ok(BatchOutcome { q, sweeps, converged, last_change, coverage })
}

/// What [`certainty_equivalence`] produced.
#[derive(Debug, Clone, PartialEq)]
pub struct CeOutcome {
    /// The maximum-likelihood model (plan in it).
    pub mdp: Mdp,
    /// The pairs the log covers.
    pub coverage: Coverage,
}

/// The maximum-likelihood model of `log` (see the module documentation).
/// Names, sizes, discount and time limit come from `spec`; `discount`
/// overrides the spec's.
pub fn certainty_equivalence(
    log: &[Transition],
    spec: &EnvSpec,
    discount: Option<f64>,
) -> Result<CeOutcome, OfflineError> {
    let (states, actions) = shape(log, spec);
    let coverage = Coverage::of(log, states, actions)?;
    // (s, a, s', terminated) -> (count, reward sum), in index order.
    let mut outcomes: BTreeMap<(usize, usize, usize, bool), (u64, f64)> = BTreeMap::new();
    let mut starts: BTreeMap<usize, u64> = BTreeMap::new();
    for t in log {
        let e = outcomes.entry((t.state, t.action, t.next_state, t.terminated)).or_insert((0, 0.0));
        e.0 += 1;
        e.1 += t.reward;
        if t.t == 0 {
            *starts.entry(t.state).or_insert(0) += 1;
        }
    }
    let mut b = MdpBuilder::new(states, actions);
    b.name("maximum-likelihood model")
        .state_names(names(&spec.state_names, states))
        .action_names(names(&spec.action_names, actions))
        .discount(discount.unwrap_or(spec.discount))
        .max_steps(spec.max_steps);
    for (&(s, a, next, terminated), &(n, sum)) in &outcomes {
        let prob = n as f64 / coverage.counts[s * actions + a] as f64;
        b.outcome(s, a, OutcomeSpec::new(next, prob, sum / n as f64).terminates(terminated));
    }
    for &s in &coverage.end_only {
        b.terminal(s);
    }
    for &(s, a) in &coverage.unseen {
        if coverage.end_only.binary_search(&s).is_err() {
            b.outcome(s, a, OutcomeSpec::new(s, 1.0, 0.0));
        }
    }
    let total: u64 = starts.values().sum();
    let start = if total == 0 {
        vec![(log[0].state, 1.0)]
    } else {
        starts.iter().map(|(&s, &n)| (s, n as f64 / total as f64)).collect()
    };
    b.start(start);
    Ok(CeOutcome { mdp: b.build()?, coverage })
}

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::{seeded, Env, MdpEnv};
    use rand::Rng;

    /// The refresher's 3x3 delivery grid, the built-in `delivery-grid`.
    fn delivery_grid() -> Mdp {
        carrot_envs::delivery::delivery_grid()
    }

    fn random_log(mdp: &Mdp, episodes: u64, seed: u64) -> Vec<Transition> {
        let mut env = MdpEnv::new(mdp);
        let mut rng = seeded(seed);
        let mut log = Vec::new();
        for episode in 0..episodes {
            let mut s = env.reset(&mut rng).unwrap().state;
            for t in 0..200 {
                let a = rng.random_range(0..mdp.num_actions());
                let st = env.step(a, &mut rng).unwrap();
                log.push(Transition {
                    episode,
                    t,
                    state: s,
                    action: a,
                    reward: st.reward,
                    next_state: st.state,
                    percept: st.percept,
                    terminated: st.terminated,
                    truncated: st.truncated,
                    text: env.text().to_string(),
                });
                s = st.state;
                if st.terminated || st.truncated {
                    break;
                }
            }
        }
        log
    }

    /// A few lines of value iteration, kept here so the test does not lean on the planners.
    fn q_star(m: &Mdp) -> Vec<f64> {
        let (ns, na, g) = (m.num_states(), m.num_actions(), m.discount());
        let mut v = vec![0.0; ns];
        let mut q = vec![0.0; ns * na];
        for _ in 0..2000 {
            for s in 0..ns {
                for a in 0..na {
                    q[s * na + a] = m
                        .outcomes(s, a)
                        .map(|o| o.prob * (o.reward + if o.terminated { 0.0 } else { g * v[o.next] }))
                        .sum();
                }
            }
            for s in 0..ns {
                v[s] = if m.is_terminal(s) {
                    0.0
                } else {
                    q[s * na..s * na + na].iter().copied().fold(f64::MIN, f64::max)
                };
            }
        }
        q
    }

    fn greedy(q: &[f64], na: usize, s: usize) -> usize {
        carrot_core::argmax_first(&q[s * na..s * na + na])
    }

    #[test]
    fn certainty_equivalence_recovers_the_optimal_policy_from_a_random_log() {
        let truth = delivery_grid();
        let log = random_log(&truth, 300, 11);
        let spec = EnvSpec::of(&truth);
        let ce = certainty_equivalence(&log, &spec, None).unwrap();
        assert_eq!(ce.coverage.end_only, vec![8]);
        // s5 (index 4) is never the state an action is taken in: entering it sends the robot to s1.
        assert_eq!(ce.coverage.unseen_that_matter(), vec![(4, 0), (4, 1), (4, 2), (4, 3)]);
        assert!(ce.mdp.is_terminal(8));
        let (q_true, q_ce) = (q_star(&truth), q_star(&ce.mdp));
        assert!((q_true[3] - 4.58).abs() < 1e-3, "Q*(s1, right) = {}", q_true[3]);
        assert!((q_ce[3] - q_true[3]).abs() < 1e-9, "deterministic, so the model is exact: {}", q_ce[3]);
        for s in [0, 1, 2, 3, 5, 6, 7] {
            assert_eq!(q_ce[s * 4 + greedy(&q_ce, 4, s)], q_true[s * 4 + greedy(&q_true, 4, s)], "state {s}");
        }
    }

    #[test]
    fn batch_q_learning_converges_to_q_star_on_the_pairs_it_saw() {
        let truth = delivery_grid();
        let log = random_log(&truth, 300, 5);
        let out = batch_q_learning(&log, &EnvSpec::of(&truth), &BatchConfig::default()).unwrap();
        assert!(out.converged, "change {} after {} sweeps", out.last_change, out.sweeps);
        let q_true = q_star(&truth);
        for s in [0, 1, 2, 3, 5, 6, 7] {
            for a in 0..4 {
                assert!((out.q.get(s, a) - q_true[s * 4 + a]).abs() < 1e-6, "Q({s},{a}) = {}", out.q.get(s, a));
            }
        }
        // From s1, right and down both go around the hazard in four steps: a tie, and both beat up and left.
        let best = out.q.max(0);
        assert!((out.q.get(0, 3) - best).abs() < 1e-9 && (out.q.get(0, 1) - best).abs() < 1e-9);
        assert!(out.q.get(0, 0) < best - 1.0 && out.q.get(0, 2) < best - 1.0);
    }

    #[test]
    fn truncation_bootstraps_and_termination_does_not() {
        let row = |terminated, truncated| Transition {
            episode: 0,
            t: 0,
            state: 0,
            action: 0,
            reward: 1.0,
            next_state: 1,
            percept: None,
            terminated,
            truncated,
            text: String::new(),
        };
        let stay = Transition { state: 1, next_state: 1, reward: 2.0, t: 1, ..row(false, false) };
        let spec = EnvSpec {
            states: Some(2),
            actions: 1,
            percepts: None,
            state_names: vec![].into(),
            action_names: vec![].into(),
            percept_names: vec![].into(),
            discount: 0.5,
            max_steps: None,
        };
        let cfg = BatchConfig { alpha: 1.0, ..BatchConfig::default() };
        let q = batch_q_learning(&[row(true, false), stay.clone()], &spec, &cfg).unwrap().q;
        assert_eq!(q.get(0, 0), 1.0);
        let q = batch_q_learning(&[row(false, true), stay], &spec, &cfg).unwrap().q;
        assert!((q.get(0, 0) - (1.0 + 0.5 * 4.0)).abs() < 1e-6, "{}", q.get(0, 0));
    }

    #[test]
    fn absurd_indices_in_a_log_are_errors_not_overflows() {
        let row = Transition {
            episode: 0,
            t: 0,
            state: usize::MAX,
            action: 0,
            reward: 0.0,
            next_state: 0,
            percept: None,
            terminated: true,
            truncated: false,
            text: String::new(),
        };
        assert_eq!(infer_shape(std::slice::from_ref(&row)), (usize::MAX, 1));
        let spec = EnvSpec {
            states: None,
            actions: 0,
            percepts: None,
            state_names: vec![].into(),
            action_names: vec![].into(),
            percept_names: vec![].into(),
            discount: 0.9,
            max_steps: None,
        };
        let err = batch_q_learning(std::slice::from_ref(&row), &spec, &BatchConfig::default()).unwrap_err();
        assert!(err.to_string().contains("too large a table"), "{err}");
        let err = certainty_equivalence(std::slice::from_ref(&row), &spec, None).unwrap_err();
        assert!(err.to_string().contains("too large a table"), "{err}");
        // a state index a table could hold, but past the cap on cells: refused before allocating
        let big = Transition { state: 2_000_000_000, ..row };
        for err in [
            batch_q_learning(std::slice::from_ref(&big), &spec, &BatchConfig::default()).unwrap_err(),
            certainty_equivalence(std::slice::from_ref(&big), &spec, None).unwrap_err(),
        ] {
            assert!(matches!(err, OfflineError::TooLarge(carrot_core::TableError::TooLarge { .. })), "{err}");
            assert!(err.to_string().contains("CARROT_MAX_TABLE_CELLS"), "{err}");
        }
    }

    #[test]
    fn stochastic_counts_become_probabilities_and_mean_rewards() {
        let t = |next, reward, terminated| Transition {
            episode: 0,
            t: 0,
            state: 0,
            action: 0,
            reward,
            next_state: next,
            percept: None,
            terminated,
            truncated: false,
            text: String::new(),
        };
        let log = vec![t(0, 1.0, false), t(0, 3.0, false), t(1, 5.0, true), t(1, 5.0, false)];
        let spec = EnvSpec {
            states: Some(2),
            actions: 2,
            percepts: None,
            state_names: vec![].into(),
            action_names: vec![].into(),
            percept_names: vec![].into(),
            discount: 0.9,
            max_steps: None,
        };
        let ce = certainty_equivalence(&log, &spec, None).unwrap();
        let o: Vec<_> = ce.mdp.outcomes(0, 0).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
        assert_eq!(o, vec![(0, 0.5, 2.0, false), (1, 0.25, 5.0, false), (1, 0.25, 5.0, true)]);
        assert_eq!(ce.coverage.unseen, vec![(0, 1), (1, 0), (1, 1)]);
        let loop_: Vec<_> = ce.mdp.outcomes(1, 1).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
        assert_eq!(loop_, vec![(1, 1.0, 0.0, false)]);
        let err = certainty_equivalence(&[t(2, 0.0, false)], &spec, None).unwrap_err();
        assert_eq!(
            err.to_string(),
            "row 0 of the training set: next_state 2 is out of range (the environment has 0..2)"
        );
    }
}
