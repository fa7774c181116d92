//! [`MdpParts`]: a model taken apart into its stored arrays and put back
//! together unchanged, for carriers that move a model between processes
//! (Python's pickle): `Mdp::from_parts(m.to_parts()) == m`, bit for bit.
//!
//! The parts are the model's own layout (see the [module documentation](super)):
//! next states keep their terminated bit, rewards stay per pair or per
//! outcome as they were stored, and the outcomes expanded from reset states
//! keep their record of what was given. [`Mdp::from_parts`] checks every
//! length and index before it builds anything, then the model's invariants
//! ([`Mdp::validate`]), so parts from an untrusted source give an error,
//! never a panic.

use super::{check_offsets, check_size, cumulative, GridLayout, Mdp, ResetGroup, RewardTiming, DONE_BIT};
use crate::error::ModelError;
use crate::names::Names;

/// One run of stored outcomes expanded from an outcome into a reset state
/// (see [`Mdp::given_outcomes`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetRun {
    /// Index of the run's first stored outcome.
    pub first: u64,
    /// Number of stored outcomes in the run (one per start state).
    pub len: u32,
    /// The reset state the given outcome entered.
    pub reset: u32,
    /// The probability of the given outcome.
    pub prob: f64,
    /// Whether the given outcome terminated on its own.
    pub terminates: bool,
}

/// Every stored field of an [`Mdp`].
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)]
pub struct MdpParts {
    pub name: String,
    pub num_states: usize,
    pub num_actions: usize,
    pub state_names: Names,
    pub action_names: Names,
    pub percept_names: Names,
    /// `S * A + 1` CSR offsets.
    pub offsets: Vec<u64>,
    /// Next states, the top bit the terminated flag.
    pub next: Vec<u32>,
    pub prob: Vec<f64>,
    pub pair_reward: Vec<f64>,
    pub outcome_reward: Option<Vec<f64>>,
    pub percept: Option<Vec<u32>>,
    /// Index into `texts` per outcome.
    pub text: Option<Vec<u32>>,
    pub texts: Vec<String>,
    pub terminal: Vec<bool>,
    /// `(state, probability)`, in increasing state order.
    pub start: Vec<(u32, f64)>,
    pub discount: f64,
    pub max_steps: Option<u32>,
    pub state_reward: Option<Vec<f64>>,
    pub layout: Option<GridLayout>,
    pub reset: Vec<u32>,
    pub reset_runs: Vec<ResetRun>,
    pub reward_timing: RewardTiming,
}

fn shape(msg: String) -> ModelError {
    ModelError::Shape(msg)
}

fn same_len(what: &str, found: usize, expected: usize) -> Result<(), ModelError> {
    if found == expected {
        Ok(())
    } else {
        Err(shape(format!("{what}: expected {expected} entries, found {found}")))
    }
}

impl Mdp {
    /// Every stored field, copied (see [`MdpParts`]).
    pub fn to_parts(&self) -> MdpParts {
        MdpParts {
            name: self.name.clone(),
            num_states: self.num_states,
            num_actions: self.num_actions,
            state_names: Names::clone(&self.state_names),
            action_names: Names::clone(&self.action_names),
            percept_names: Names::clone(&self.percept_names),
            offsets: self.offsets.clone(),
            next: self.next.clone(),
            prob: self.prob.clone(),
            pair_reward: self.pair_reward.clone(),
            outcome_reward: self.outcome_reward.clone(),
            percept: self.percept.clone(),
            text: self.text.clone(),
            texts: self.texts.clone(),
            terminal: self.terminal.clone(),
            start: self.start.clone(),
            discount: self.discount,
            max_steps: self.max_steps,
            state_reward: self.state_reward.clone(),
            layout: self.layout.clone(),
            reset: self.reset.clone(),
            reset_runs: self
                .reset_groups
                .iter()
                .map(|g| ResetRun {
                    first: g.first,
                    len: g.len,
                    reset: g.reset,
                    prob: g.prob,
                    terminates: g.terminates,
                })
                .collect(),
            reward_timing: self.reward_timing,
        }
    }

    /// The model whose stored fields are `parts`: the inverse of
    /// [`Mdp::to_parts`]. Every length and index is checked, then the
    /// model's invariants.
    pub fn from_parts(p: MdpParts) -> Result<Mdp, ModelError> {
        let (s, a) = (p.num_states, p.num_actions);
        let pairs = check_size(s, a)?;
        let n = p.next.len();
        same_len("state names", p.state_names.len(), s)?;
        same_len("action names", p.action_names.len(), a)?;
        same_len("probabilities", p.prob.len(), n)?;
        same_len("pair rewards", p.pair_reward.len(), pairs)?;
        same_len("terminal states", p.terminal.len(), s)?;
        check_offsets(&p.offsets, pairs, n)?;
        if let Some(r) = &p.outcome_reward {
            same_len("outcome rewards", r.len(), n)?;
        }
        if let Some(v) = &p.percept {
            same_len("percepts", v.len(), n)?;
            let k = p.percept_names.len();
            if let Some(bad) = v.iter().find(|&&x| x as usize >= k) {
                return Err(shape(format!("percept {bad} is out of range: the model has {k} percepts")));
            }
        }
        if p.texts.first().map(String::as_str) != Some("") {
            return Err(shape("the first output text must be the empty one".into()));
        }
        if let Some(v) = &p.text {
            same_len("output texts", v.len(), n)?;
            if let Some(bad) = v.iter().find(|&&x| x as usize >= p.texts.len()) {
                return Err(shape(format!("output text {bad} is out of range: {} texts", p.texts.len())));
            }
        }
        for (k, &x) in p.next.iter().enumerate() {
            let to = (x & !DONE_BIT) as usize;
            if to >= s {
                return Err(ModelError::StateOutOfRange { what: format!("transition {k}"), state: to, states: s });
            }
            if p.terminal[to] && x & DONE_BIT == 0 {
                return Err(shape(format!("transition {k} enters terminal state {to} without terminating")));
            }
        }
        if let Some(w) = p.start.windows(2).find(|w| w[0].0 >= w[1].0) {
            return Err(shape(format!("start states must increase, found {} then {}", w[0].0, w[1].0)));
        }
        for &(st, prob) in &p.start {
            if st as usize >= s {
                return Err(ModelError::StateOutOfRange {
                    what: "a start state".into(),
                    state: st as usize,
                    states: s,
                });
            }
            if !(prob.is_finite() && prob > 0.0) {
                return Err(ModelError::StartDistribution(prob));
            }
        }
        if let Some(r) = &p.state_reward {
            same_len("state rewards", r.len(), s)?;
        }
        if let Some(l) = &p.layout {
            let cells = l.rows.checked_mul(l.cols).ok_or_else(|| shape("the grid's size overflows".into()))?;
            same_len("grid cells", l.cells.len(), cells)?;
            same_len("grid cell states", l.cell_state.len(), cells)?;
            same_len("grid action directions", l.action_dirs.len(), a)?;
            if let Some(bad) = l.cell_state.iter().flatten().find(|&&x| x as usize >= s) {
                return Err(ModelError::StateOutOfRange {
                    what: "a grid cell".into(),
                    state: *bad as usize,
                    states: s,
                });
            }
        }
        if let Some(&bad) = p.reset.iter().find(|&&x| x as usize >= s) {
            return Err(ModelError::StateOutOfRange { what: "a reset state".into(), state: bad as usize, states: s });
        }
        let mut end = 0u64;
        for g in &p.reset_runs {
            let last = g.first.checked_add(u64::from(g.len)).filter(|&e| e <= n as u64);
            match last {
                Some(e) if g.first >= end && (g.reset as usize) < s => end = e,
                _ => {
                    return Err(shape(format!(
                        "reset run {}..+{} into state {} is not an increasing range of the {n} outcomes",
                        g.first, g.len, g.reset
                    )))
                }
            }
        }
        let mdp = Mdp {
            name: p.name,
            num_states: s,
            num_actions: a,
            state_names: p.state_names,
            action_names: p.action_names,
            percept_names: p.percept_names,
            offsets: p.offsets,
            next: p.next,
            prob: p.prob,
            pair_reward: p.pair_reward,
            outcome_reward: p.outcome_reward,
            percept: p.percept,
            text: p.text,
            texts: p.texts,
            terminal: p.terminal,
            start_cumulative: cumulative(&p.start),
            start: p.start,
            discount: p.discount,
            max_steps: p.max_steps,
            state_reward: p.state_reward,
            layout: p.layout,
            reset: p.reset,
            reset_groups: p
                .reset_runs
                .iter()
                .map(|g| ResetGroup {
                    first: g.first,
                    len: g.len,
                    reset: g.reset,
                    prob: g.prob,
                    terminates: g.terminates,
                })
                .collect(),
            reward_timing: p.reward_timing,
        };
        mdp.validate()?;
        Ok(mdp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MdpBuilder, OutcomeSpec};

    fn model() -> Mdp {
        let mut b = MdpBuilder::new(3, 2);
        b.name("t").discount(0.9).max_steps(Some(7)).terminal(2).reset_state(1);
        b.outcome(0, 0, OutcomeSpec::new(1, 0.5, -1.0).text("ouch"));
        b.outcome(0, 0, OutcomeSpec::new(2, 0.5, 2.0));
        b.outcome(0, 1, OutcomeSpec::new(0, 1.0, 0.25));
        b.outcome(1, 0, OutcomeSpec::new(0, 1.0, 0.0));
        b.outcome(1, 1, OutcomeSpec::new(0, 1.0, 0.0));
        b.start(vec![(0, 1.0)]);
        b.build().unwrap()
    }

    #[test]
    fn a_model_taken_apart_and_put_back_is_the_same_model() {
        let m = model();
        assert_eq!(Mdp::from_parts(m.to_parts()).unwrap(), m);
    }

    #[test]
    fn parts_that_do_not_fit_together_are_refused() {
        let mut p = model().to_parts();
        p.prob.pop();
        assert!(Mdp::from_parts(p).is_err());
        let mut p = model().to_parts();
        p.next[0] = 99;
        assert!(matches!(Mdp::from_parts(p), Err(ModelError::StateOutOfRange { .. })));
        let mut p = model().to_parts();
        p.text = Some(vec![9; p.next.len()]);
        assert!(Mdp::from_parts(p).is_err());
        let mut p = model().to_parts();
        p.reset_runs.push(ResetRun { first: 1000, len: 1, reset: 1, prob: 1.0, terminates: false });
        assert!(Mdp::from_parts(p).is_err());
    }
}
