//! [`MdpBuilder`]: how an [`Mdp`] is made, from outcomes given one by one
//! ([`OutcomeSpec`]) or as columns ([`OutcomeColumns`]); reset states are
//! expanded and everything is checked at [`MdpBuilder::build`] (see the
//! [model's documentation](super) for what the layout and the reset states are).

use std::collections::HashMap;

use super::{check_offsets, check_size, cumulative, GridLayout, Mdp, ResetGroup, RewardTiming, DONE_BIT, MAX_STATES};
use crate::error::ModelError;

/// One outcome as given to [`MdpBuilder::outcome`].
#[derive(Debug, Clone, PartialEq)]
pub struct OutcomeSpec {
    /// Next state.
    pub next: usize,
    /// Probability.
    pub prob: f64,
    /// Reward on this transition, added to the reward of the state entered.
    pub reward: f64,
    /// Percept emitted.
    pub percept: Option<usize>,
    /// Output text.
    pub text: String,
    /// Terminates the episode even though `next` is not terminal.
    pub terminates: bool,
}

impl OutcomeSpec {
    /// An outcome with no percept, no text, no flag of its own.
    pub fn new(next: usize, prob: f64, reward: f64) -> OutcomeSpec {
        OutcomeSpec { next, prob, reward, percept: None, text: String::new(), terminates: false }
    }
    /// Set the percept.
    pub fn percept(mut self, p: usize) -> Self {
        self.percept = Some(p);
        self
    }
    /// Set the output text.
    pub fn text(mut self, t: impl Into<String>) -> Self {
        self.text = t.into();
        self
    }
    /// Mark the outcome as ending the episode.
    pub fn terminates(mut self, yes: bool) -> Self {
        self.terminates = yes;
        self
    }
}

/// Outcomes in pair order, as columns (compressed sparse rows), for
/// [`MdpBuilder::build_from_columns`]: what a reader of a large file hands
/// the builder instead of one [`OutcomeSpec`] per outcome.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OutcomeColumns {
    /// `offsets[s * A + a] .. offsets[s * A + a + 1]` are the outcomes of
    /// the pair `(s, a)`: `S * A + 1` offsets, from 0, never decreasing,
    /// ending at the number of outcomes.
    pub offsets: Vec<u64>,
    /// The next state of each outcome (as given: an outcome into a reset
    /// state names the reset state).
    pub next: Vec<u32>,
    /// The probability of each outcome.
    pub prob: Vec<f64>,
    /// The reward of each outcome, added to the reward of the state
    /// entered; `None` for 0 everywhere.
    pub reward: Option<Vec<f64>>,
    /// The percept of each outcome; `None` for a model without percepts.
    pub percept: Option<Vec<u32>>,
    /// The output text of each outcome, an index into `texts`; `None` when
    /// no outcome has one.
    pub text: Option<Vec<u32>>,
    /// The output texts, `""` first (in any order: the model numbers them
    /// in the order its outcomes first use them).
    pub texts: Vec<String>,
    /// Whether each outcome ends the episode on its own; `None` for none.
    pub terminates: Option<Vec<bool>>,
}

/// The names a model is built with, checked, and its number of percepts.
struct BuiltNames {
    state_names: Vec<String>,
    action_names: Vec<String>,
    percept_names: Vec<String>,
    uses_percepts: bool,
    num_percepts: usize,
}

/// An outcome as the builder stages it, in 40 bytes (an [`OutcomeSpec`]
/// takes 72): the text interned, the next state and the percept as `u32`
/// (values that do not fit are kept aside in [`MdpBuilder::wide`]).
#[derive(Debug, Clone)]
struct Staged {
    sa: usize,
    prob: f64,
    reward: f64,
    next: u32,
    /// The percept, or [`NO_PERCEPT`].
    percept: u32,
    /// Index into the builder's texts.
    text: u32,
    terminates: bool,
}

/// A staged outcome without a percept.
const NO_PERCEPT: u32 = u32::MAX;

/// Builds an [`Mdp`] from outcomes given in any order; within a pair the
/// given order is kept. Staging costs 40 bytes per outcome
/// ([`MdpBuilder::reserve_outcomes`] sizes it once when the count is known).
#[derive(Debug, Clone)]
pub struct MdpBuilder {
    name: String,
    num_states: usize,
    num_actions: usize,
    state_names: Option<Vec<String>>,
    action_names: Option<Vec<String>>,
    percept_names: Option<Vec<String>>,
    outcomes: Vec<Staged>,
    /// The outcomes (by index) whose next state or percept does not fit a
    /// `u32`, with the values given, in increasing index order.
    wide: Vec<(usize, usize, Option<usize>)>,
    /// Interned output texts ("" is 0).
    texts: Vec<String>,
    text_index: HashMap<String, u32>,
    /// Whether some outcome has a percept, and the largest.
    max_percept: Option<usize>,
    /// Whether the outcomes were given in pair order (no sort needed).
    in_order: bool,
    terminal: Vec<bool>,
    start: Option<Vec<(usize, f64)>>,
    discount: f64,
    max_steps: Option<u32>,
    state_reward: Option<Vec<f64>>,
    layout: Option<GridLayout>,
    reset: Vec<bool>,
    reward_timing: RewardTiming,
    /// The first outcome given for an action past the end (it would
    /// otherwise land on the next state's pair).
    bad_action: Option<(usize, usize)>,
}

impl MdpBuilder {
    /// A builder for `num_states` states and `num_actions` actions.
    /// The default start state is 0 and the default discount 1.
    pub fn new(num_states: usize, num_actions: usize) -> MdpBuilder {
        MdpBuilder {
            name: String::from("mdp"),
            num_states,
            num_actions,
            state_names: None,
            action_names: None,
            percept_names: None,
            outcomes: Vec::new(),
            wide: Vec::new(),
            texts: vec![String::new()],
            text_index: HashMap::new(),
            max_percept: None,
            in_order: true,
            terminal: vec![false; num_states.min(MAX_STATES)],
            start: None,
            discount: 1.0,
            max_steps: None,
            state_reward: None,
            layout: None,
            reset: vec![false; num_states.min(MAX_STATES)],
            reward_timing: RewardTiming::OnEntering,
            bad_action: None,
        }
    }
    /// Name the model.
    pub fn name(&mut self, name: impl Into<String>) -> &mut Self {
        self.name = name.into();
        self
    }
    /// Name the states.
    pub fn state_names(&mut self, names: Vec<String>) -> &mut Self {
        self.state_names = Some(names);
        self
    }
    /// Name the actions.
    pub fn action_names(&mut self, names: Vec<String>) -> &mut Self {
        self.action_names = Some(names);
        self
    }
    /// Name the percepts (this also fixes their number).
    pub fn percept_names(&mut self, names: Vec<String>) -> &mut Self {
        self.percept_names = Some(names);
        self
    }
    /// Make room for `n` more outcomes, so that staging them allocates once.
    pub fn reserve_outcomes(&mut self, n: usize) -> &mut Self {
        self.outcomes.reserve(n);
        self
    }
    /// Add an outcome to the pair `(s, a)`.
    pub fn outcome(&mut self, s: usize, a: usize, o: OutcomeSpec) -> &mut Self {
        if a >= self.num_actions && self.bad_action.is_none() {
            self.bad_action = Some((s, a));
        }
        let sa = s.saturating_mul(self.num_actions).saturating_add(a);
        if self.outcomes.last().is_some_and(|l| l.sa > sa) {
            self.in_order = false;
        }
        let next = u32::try_from(o.next).ok().filter(|&n| n != u32::MAX);
        let percept = match o.percept {
            None => Some(NO_PERCEPT),
            Some(p) => u32::try_from(p).ok().filter(|&p| p != NO_PERCEPT),
        };
        if next.is_none() || percept.is_none() {
            self.wide.push((self.outcomes.len(), o.next, o.percept));
        }
        if let Some(p) = o.percept {
            self.max_percept = Some(self.max_percept.map_or(p, |m| m.max(p)));
        }
        let text = match self.text_index.get(o.text.as_str()) {
            _ if o.text.is_empty() => 0,
            Some(&id) => id,
            None => {
                let id = self.texts.len() as u32;
                self.texts.push(o.text.clone());
                self.text_index.insert(o.text, id);
                id
            }
        };
        self.outcomes.push(Staged {
            sa,
            prob: o.prob,
            reward: o.reward,
            next: next.unwrap_or(u32::MAX),
            percept: percept.unwrap_or(NO_PERCEPT - 1),
            text,
            terminates: o.terminates,
        });
        self
    }
    /// The next state and percept of staged outcome `i`, as given.
    fn given(&self, i: usize) -> (usize, Option<usize>) {
        let o = &self.outcomes[i];
        match self.wide.binary_search_by_key(&i, |w| w.0) {
            Ok(k) => (self.wide[k].1, self.wide[k].2),
            Err(_) => (o.next as usize, (o.percept != NO_PERCEPT).then_some(o.percept as usize)),
        }
    }
    /// Whether `s` has been declared terminal.
    pub fn is_terminal(&self, s: usize) -> bool {
        self.terminal.get(s).copied().unwrap_or(false)
    }
    /// Declare `s` terminal.
    pub fn terminal(&mut self, s: usize) -> &mut Self {
        if s < self.terminal.len() {
            self.terminal[s] = true;
        }
        self
    }
    /// Declare `s` a reset state: every outcome that enters it is replaced,
    /// at [`MdpBuilder::build`], by one outcome per start state (see the
    /// [module documentation](super#reset-states)). A reset state cannot be
    /// terminal.
    pub fn reset_state(&mut self, s: usize) -> &mut Self {
        if s < self.reset.len() {
            self.reset[s] = true;
        }
        self
    }
    /// The start distribution.
    pub fn start(&mut self, dist: Vec<(usize, f64)>) -> &mut Self {
        self.start = Some(dist);
        self
    }
    /// The discount factor γ.
    pub fn discount(&mut self, g: f64) -> &mut Self {
        self.discount = g;
        self
    }
    /// A time limit.
    pub fn max_steps(&mut self, n: Option<u32>) -> &mut Self {
        self.max_steps = n;
        self
    }
    /// Rewards received on entering each state (added to transition rewards).
    pub fn state_rewards(&mut self, r: Vec<f64>) -> &mut Self {
        self.state_reward = Some(r);
        self
    }
    /// When a state's reward is paid (checked at [`MdpBuilder::build`], see
    /// [`Mdp::set_reward_timing`]).
    pub fn reward_timing(&mut self, timing: RewardTiming) -> &mut Self {
        self.reward_timing = timing;
        self
    }
    /// A grid layout.
    pub fn layout(&mut self, layout: GridLayout) -> &mut Self {
        self.layout = Some(layout);
        self
    }

    /// Validate and build.
    pub fn build(&self) -> Result<Mdp, ModelError> {
        let names = self.names(self.max_percept)?;
        let (ns, na) = (self.num_states, self.num_actions);
        if let Some((s, a)) = self.bad_action {
            return Err(ModelError::Shape(format!(
                "an outcome of state {s} is given for action {a}, but the model has actions 0..{na}"
            )));
        }
        let pairs = ns * na;
        for (i, o) in self.outcomes.iter().enumerate() {
            if o.sa >= pairs {
                return Err(ModelError::StateOutOfRange {
                    what: "the state or action of an outcome".into(),
                    state: o.sa / na,
                    states: ns,
                });
            }
            let (next, percept) = self.given(i);
            if next >= ns {
                return Err(ModelError::StateOutOfRange { what: "a next state".into(), state: next, states: ns });
            }
            if let Some(p) = percept {
                if p >= names.num_percepts {
                    return Err(ModelError::PerceptOutOfRange { percept: p, percepts: names.num_percepts });
                }
            }
        }
        // Every staged next state and percept now fits its `u32`.
        let order: Option<Vec<usize>> = (!self.in_order).then(|| {
            let mut order: Vec<usize> = (0..self.outcomes.len()).collect();
            order.sort_by_key(|&i| self.outcomes[i].sa); // stable: keeps the given order within a pair
            order
        });
        let count = self.outcomes.len();
        let staged = |k: usize| &self.outcomes[order.as_ref().map_or(k, |v| v[k])];
        let mut offsets = vec![0u64; pairs + 1];
        for o in &self.outcomes {
            offsets[o.sa + 1] += 1;
        }
        for i in 0..pairs {
            offsets[i + 1] += offsets[i];
        }
        let with_texts = self.texts.len() > 1;
        let any_terminates = self.outcomes.iter().any(|o| o.terminates);
        let columns = OutcomeColumns {
            offsets,
            next: (0..count).map(|k| staged(k).next).collect(),
            prob: (0..count).map(|k| staged(k).prob).collect(),
            reward: Some((0..count).map(|k| staged(k).reward).collect()),
            percept: self.max_percept.is_some().then(|| {
                (0..count)
                    .map(|k| {
                        let o = staged(k);
                        if o.percept == NO_PERCEPT {
                            o.next
                        } else {
                            o.percept
                        }
                    })
                    .collect()
            }),
            text: with_texts.then(|| (0..count).map(|k| staged(k).text).collect()),
            texts: self.texts.clone(),
            terminates: any_terminates.then(|| (0..count).map(|k| staged(k).terminates).collect()),
        };
        self.finish(names, columns)
    }

    /// Validate and build, the outcomes given as columns in pair order
    /// rather than one by one with [`MdpBuilder::outcome`] (which must not
    /// have been called): the way in for readers of large files, which
    /// stage their rows more compactly than 40 bytes per outcome. The model
    /// is the one [`MdpBuilder::build`] makes from the same outcomes given
    /// one by one in pair order, and it is validated the same way.
    pub fn build_from_columns(&self, columns: OutcomeColumns) -> Result<Mdp, ModelError> {
        if !self.outcomes.is_empty() {
            return Err(ModelError::Shape(
                "outcomes are given both one by one and as columns; give them one way".to_string(),
            ));
        }
        let max_percept = columns.percept.as_ref().map(|p| p.iter().max().map_or(0, |&m| m as usize));
        let names = self.names(max_percept)?;
        if let Some(&p) = columns.percept.iter().flatten().find(|&&p| p as usize >= names.num_percepts) {
            return Err(ModelError::PerceptOutOfRange { percept: p as usize, percepts: names.num_percepts });
        }
        self.finish(names, columns)
    }

    /// The names of states, actions and percepts, checked against the model's size.
    fn names(&self, max_percept: Option<usize>) -> Result<BuiltNames, ModelError> {
        let (ns, na) = (self.num_states, self.num_actions);
        check_size(ns, na)?;
        let names = |given: &Option<Vec<String>>, n: usize, what: &'static str| match given {
            Some(v) if v.len() != n => Err(ModelError::NameCount { what, expected: n, found: v.len() }),
            Some(v) => Ok(v.clone()),
            None => Ok((0..n).map(|i| i.to_string()).collect()),
        };
        let state_names = names(&self.state_names, ns, "state")?;
        let action_names = names(&self.action_names, na, "action")?;
        for (what, list) in [("state", &state_names), ("action", &action_names)] {
            let mut seen = std::collections::HashSet::new();
            for n in list.iter() {
                if !seen.insert(n.as_str()) {
                    return Err(ModelError::DuplicateName { what, name: n.clone() });
                }
            }
        }
        if let Some(r) = &self.state_reward {
            if r.len() != ns {
                return Err(ModelError::NameCount { what: "state reward", expected: ns, found: r.len() });
            }
        }
        let uses_percepts = max_percept.is_some() || self.percept_names.is_some();
        let num_percepts = match &self.percept_names {
            Some(v) => v.len(),
            None => max_percept.map_or(0, |m| m + 1),
        };
        let percept_names = if uses_percepts {
            self.percept_names.clone().unwrap_or_else(|| (0..num_percepts).map(|i| i.to_string()).collect())
        } else {
            Vec::new()
        };
        Ok(BuiltNames { state_names, action_names, percept_names, uses_percepts, num_percepts })
    }

    /// The model from outcomes in pair order: checked, expanded where they
    /// enter reset states (in place, from the last outcome back), validated.
    fn finish(&self, names: BuiltNames, columns: OutcomeColumns) -> Result<Mdp, ModelError> {
        let (ns, na) = (self.num_states, self.num_actions);
        let pairs = ns * na;
        let OutcomeColumns { mut offsets, mut next, mut prob, reward, percept, text, mut texts, terminates } = columns;
        let count = next.len();
        check_offsets(&offsets, pairs, count)?;
        let agrees = |len: Option<usize>| len.is_none_or(|l| l == count);
        if ![
            Some(prob.len()),
            reward.as_ref().map(Vec::len),
            percept.as_ref().map(Vec::len),
            text.as_ref().map(Vec::len),
            terminates.as_ref().map(Vec::len),
        ]
        .into_iter()
        .all(agrees)
        {
            return Err(ModelError::Shape("outcome columns do not agree in length".to_string()));
        }
        if let Some(&n) = next.iter().find(|&&n| n as usize >= ns) {
            return Err(ModelError::StateOutOfRange { what: "a next state".into(), state: n as usize, states: ns });
        }
        if texts.first().is_none_or(|t| !t.is_empty()) || text.iter().flatten().any(|&t| t as usize >= texts.len()) {
            return Err(ModelError::Shape("output texts must start with \"\" and be indexed in range".to_string()));
        }
        let start = self.start_distribution(ns);
        let reset: Vec<u32> = (0..ns).filter(|&s| self.reset[s]).map(|s| s as u32).collect();
        // The start states an outcome into a reset state is expanded into.
        let reset_to: &[(u32, f64)] = if reset.is_empty() {
            &[]
        } else {
            if let Some(&s) = reset.iter().find(|&&s| self.terminal[s as usize]) {
                return Err(ModelError::Shape(format!(
                    "state {s} is both terminal and a reset state; a reset state sends the agent back to the \
                     start, so the episode goes on"
                )));
            }
            match &start {
                Ok(v) if v.is_empty() => return Err(ModelError::StartDistribution(0.0)),
                Ok(v) => v,
                Err(e) => return Err(e.clone()),
            }
        };
        let width = |to: u32| if self.reset[to as usize] { reset_to.len() as u64 } else { 1 };
        if !reset.is_empty() {
            let (mut stored, mut lo) = (0u64, 0usize);
            for sa in 0..pairs {
                let hi = offsets[sa + 1] as usize;
                stored += next[lo..hi].iter().map(|&to| width(to)).sum::<u64>();
                offsets[sa + 1] = stored;
                lo = hi;
            }
        }
        // Texts are numbered in the order the model's outcomes first use them.
        let with_texts = text.is_some();
        let mut text_ids = text.unwrap_or_default();
        let mut renumber: Vec<Option<u32>> = vec![None; texts.len()];
        renumber[0] = Some(0);
        let mut kept = vec![String::new()];
        for id in text_ids.iter_mut() {
            *id = *renumber[*id as usize].get_or_insert_with(|| {
                kept.push(std::mem::take(&mut texts[*id as usize]));
                (kept.len() - 1) as u32
            });
        }
        drop(texts);
        let mut reward = reward.unwrap_or_else(|| vec![0.0; count]);
        let mut percept = match percept {
            Some(p) => p,
            None if names.uses_percepts => next.clone(),
            None => Vec::new(),
        };
        let n = offsets[pairs] as usize;
        next.resize(n, 0);
        prob.resize(n, 0.0);
        reward.resize(n, 0.0);
        if names.uses_percepts {
            percept.resize(n, 0);
        }
        if with_texts {
            text_ids.resize(n, 0);
        }
        let mut reset_groups = Vec::new();
        let mut end = n;
        for k in (0..count).rev() {
            let to_next = next[k];
            let (p, terminates) = (prob[k], terminates.as_ref().is_some_and(|t| t[k]));
            let r = reward[k] + self.state_reward.as_ref().map_or(0.0, |sr| sr[to_next as usize]);
            let (pc, t) = (percept.get(k).copied(), text_ids.get(k).copied());
            let mut put = |i: usize, to: u32, p: f64| {
                next[i] = if terminates || self.terminal[to as usize] { to | DONE_BIT } else { to };
                prob[i] = p;
                reward[i] = r;
                if let Some(pc) = pc {
                    percept[i] = pc;
                }
                if let Some(t) = t {
                    text_ids[i] = t;
                }
            };
            if self.reset[to_next as usize] {
                end -= reset_to.len();
                for (j, &(st, ps)) in reset_to.iter().enumerate() {
                    put(end + j, st, p * ps);
                }
                reset_groups.push(ResetGroup {
                    first: end as u64,
                    len: reset_to.len() as u32,
                    reset: to_next,
                    prob: p,
                    terminates,
                });
            } else {
                end -= 1;
                put(end, to_next, p);
            }
        }
        reset_groups.reverse();
        let mut pair_reward = vec![0.0; pairs];
        let mut constant = true;
        for sa in 0..pairs {
            let r = offsets[sa] as usize..offsets[sa + 1] as usize;
            if r.is_empty() {
                continue;
            }
            let first = reward[r.start];
            if reward[r.clone()].iter().all(|&x| x.to_bits() == first.to_bits()) {
                pair_reward[sa] = first;
            } else {
                constant = false;
                pair_reward[sa] = r.map(|k| prob[k] * reward[k]).sum();
            }
        }
        let start = start?;
        let BuiltNames { state_names, action_names, percept_names, uses_percepts, .. } = names;
        let mdp = Mdp {
            name: self.name.clone(),
            num_states: ns,
            num_actions: na,
            state_names: state_names.into(),
            action_names: action_names.into(),
            percept_names: percept_names.into(),
            offsets,
            next,
            prob,
            pair_reward,
            outcome_reward: if constant { None } else { Some(reward) },
            percept: if uses_percepts { Some(percept) } else { None },
            text: if with_texts { Some(text_ids) } else { None },
            texts: kept,
            terminal: self.terminal.clone(),
            start_cumulative: cumulative(&start),
            start,
            discount: self.discount,
            max_steps: self.max_steps,
            state_reward: self.state_reward.clone(),
            layout: self.layout.clone(),
            reset,
            reset_groups,
            reward_timing: RewardTiming::OnEntering,
        };
        mdp.validate()?;
        let mut mdp = mdp;
        mdp.set_reward_timing(self.reward_timing)?;
        Ok(mdp)
    }

    /// The start distribution as stored: states in range, probabilities
    /// finite and non-negative, zeros dropped, in increasing state order.
    fn start_distribution(&self, ns: usize) -> Result<Vec<(u32, f64)>, ModelError> {
        match &self.start {
            Some(d) => {
                let mut v = Vec::with_capacity(d.len());
                for &(s, p) in d {
                    if s >= ns {
                        return Err(ModelError::StateOutOfRange { what: "a start state".into(), state: s, states: ns });
                    }
                    if !p.is_finite() || p < 0.0 {
                        return Err(ModelError::StartDistribution(p));
                    }
                    if p > 0.0 {
                        v.push((s as u32, p));
                    }
                }
                v.sort_by_key(|&(s, _)| s);
                Ok(v)
            }
            None => Ok(vec![(0, 1.0)]),
        }
    }
}

#[cfg(test)]
impl MdpBuilder {
    /// Forget the outcomes and texts staged so far, keeping every other
    /// setting (for the model's tests that give the same outcomes as columns).
    pub(super) fn forget_outcomes(&mut self) {
        self.outcomes.clear();
        self.texts.truncate(1);
        self.text_index.clear();
    }
}
