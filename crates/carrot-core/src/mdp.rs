//! [`Mdp`]: an explicit, tabular Markov decision process stored flat.
//!
//! # Layout
//!
//! States and actions are dense indices `0..S` and `0..A`. The outcomes of
//! the pair `(s, a)` live in one contiguous slice of the transition arrays,
//! `offsets[s * A + a] .. offsets[s * A + a + 1]` (compressed sparse rows).
//! Per stored transition the model keeps a `u32` next state, whose top bit is
//! the *terminated* flag, and an `f64` probability: 12 bytes. Everything else
//! is optional and only allocated when the model needs it:
//!
//! * rewards: per pair when every outcome of a pair pays the same (always true
//!   for rewards per state entered into a deterministic pair, random MDPs,
//!   Taxi), otherwise per outcome;
//! * percepts: only when some transition emits a percept;
//! * output texts: only when some transition carries one.
//!
//! Outcome order within a pair is preserved exactly as it was given, and
//! duplicate next states are never merged, so that a model copied from
//! another toolkit stays identical outcome by outcome.
//!
//! # Terminal semantics
//!
//! An outcome may *terminate* the episode (Gymnasium's `terminated`): no value
//! is bootstrapped through it. A *terminal state* is one in which no action is
//! taken; its value is 0. Every outcome that enters a terminal state
//! terminates, and outcomes may terminate on their own (Taxi's drop-off).
//!
//! # Reset states
//!
//! A *reset state* sends the agent back to the start distribution the moment
//! it is entered, and the episode goes on (the hazard of a grid world in
//! [`crate::HazardMode::Reset`]). The builder is given outcomes that enter the
//! reset state ([`MdpBuilder::reset_state`]); at [`MdpBuilder::build`] each
//! of them is expanded, in place, into one outcome per start state, in start
//! order: probability `p * p_start`, the same reward (the outcome's own plus
//! the reset state's entry reward), percept and text, terminating when the
//! outcome does or the start state is terminal. So [`Mdp::outcomes`] are what
//! an agent experiences, and planners and learners need not know about reset
//! states at all. The model remembers which outcomes came from which reset
//! state, so that [`Mdp::given_outcomes`] gives the outcomes as they were
//! given, for writers of file formats that can name reset states.
//!
//! # Reward conventions
//!
//! The outcomes always carry the reward an agent receives on the step: with
//! rewards per state, `R(s')` on *entering* `s'` (the course format's rule,
//! Sutton & Barto's `R_{t+1}`). The values planners compute from them are
//! `V(s) = max_a Σ P(s'|s,a) [R(s') + γ V(s')]`. A model may instead declare
//! that a state's reward is paid *for being in* it ([`RewardTiming::ForBeingIn`],
//! Russell & Norvig's `U(s) = R(s) + γ max_a Σ P(s'|s,a) U(s')`). The dynamics
//! and every sampled reward are the same; only the values *reported* differ,
//! by `U(s) = R(s) + γ V(s)` ([`Mdp::values_in_convention`]). The action
//! values `Q(s,a) = Σ P(s'|s,a) [R(s') + γ V(s')] = Σ P(s'|s,a) U(s')` are the
//! same number in both conventions (Russell & Norvig's expected utility of an
//! action), so Q-tables never need converting.

use crate::error::ModelError;
use crate::limits::max_pairs;
use crate::names::Names;

mod builder;

pub use builder::{MdpBuilder, OutcomeColumns, OutcomeSpec};

mod parts;
pub use parts::{MdpParts, ResetRun};

/// Tolerance on `|sum of probabilities - 1|` for each (state, action) pair.
pub const PROBABILITY_TOLERANCE: f64 = 1e-9;

/// Largest number of states a model may have (the top bit of a stored next
/// state is the terminated flag).
pub const MAX_STATES: usize = (u32::MAX >> 1) as usize;

const DONE_BIT: u32 = 1 << 31;

/// When a state's reward is paid; see the [module documentation](self#reward-conventions).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RewardTiming {
    /// On entering the state: `V(s) = max_a Σ P(s'|s,a) [R(s') + γ V(s')]`
    /// (the course format's rule; the default).
    #[default]
    OnEntering,
    /// For being in the state, Russell & Norvig's `R(s)`:
    /// `U(s) = R(s) + γ max_a Σ P(s'|s,a) U(s') = R(s) + γ V(s)`. Only a model
    /// whose rewards are per state (and whose outcomes pay nothing of their
    /// own) can declare it.
    ForBeingIn,
}

impl RewardTiming {
    /// The name used in files and reports: `on_entering` or `for_being_in`.
    pub fn name(self) -> &'static str {
        match self {
            RewardTiming::OnEntering => "on_entering",
            RewardTiming::ForBeingIn => "for_being_in",
        }
    }

    /// The timing named `name` (see [`RewardTiming::name`]).
    pub fn from_name(name: &str) -> Option<RewardTiming> {
        [RewardTiming::OnEntering, RewardTiming::ForBeingIn].into_iter().find(|t| t.name() == name)
    }

    /// How values are reported under this timing, for headers:
    /// `V(s) = max_a Σ P (R(s') + γ V(s'))` or `U(s) = R(s) + γ V(s)`.
    pub fn describe(self) -> &'static str {
        match self {
            RewardTiming::OnEntering => "rewards paid on entering a state: V(s) = max_a Σ P(s'|s,a) [R(s') + γ V(s')]",
            RewardTiming::ForBeingIn => {
                "rewards paid for being in a state (Russell & Norvig): U(s) = R(s) + γ max_a Σ P(s'|s,a) U(s')"
            }
        }
    }
}

/// A grid layout, so that policies can be drawn as arrows on the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridLayout {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// One character per cell, row-major (`#` wall, `S` start, `G` goal, ...).
    pub cells: Vec<char>,
    /// The state of each cell, row-major; `None` for walls.
    pub cell_state: Vec<Option<u32>>,
    /// The direction each action moves in, if it moves.
    pub action_dirs: Vec<Option<Direction>>,
}

/// A compass direction on a grid; `Up` decreases the row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Row - 1.
    Up,
    /// Row + 1.
    Down,
    /// Column - 1.
    Left,
    /// Column + 1.
    Right,
}

impl Direction {
    /// The arrow drawn for this direction.
    pub fn arrow(self) -> char {
        match self {
            Direction::Up => '↑',
            Direction::Down => '↓',
            Direction::Left => '←',
            Direction::Right => '→',
        }
    }

    /// `(drow, dcol)`.
    pub fn delta(self) -> (isize, isize) {
        match self {
            Direction::Up => (-1, 0),
            Direction::Down => (1, 0),
            Direction::Left => (0, -1),
            Direction::Right => (0, 1),
        }
    }

    /// The two directions at right angles to this one, in the order
    /// (counter-clockwise, clockwise).
    pub fn perpendicular(self) -> [Direction; 2] {
        match self {
            Direction::Up => [Direction::Left, Direction::Right],
            Direction::Down => [Direction::Right, Direction::Left],
            Direction::Left => [Direction::Down, Direction::Up],
            Direction::Right => [Direction::Up, Direction::Down],
        }
    }
}

/// One outcome of a (state, action) pair, as seen through [`Mdp::outcomes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome<'a> {
    /// The next state.
    pub next: usize,
    /// Its probability.
    pub prob: f64,
    /// The reward received on this transition.
    pub reward: f64,
    /// Whether the episode ends (no bootstrap).
    pub terminated: bool,
    /// The percept emitted, if the model has percepts.
    pub percept: Option<usize>,
    /// The output text ("" when none).
    pub text: &'a str,
}

/// A run of stored outcomes that expands one given outcome into a reset state.
#[derive(Debug, Clone, PartialEq)]
struct ResetGroup {
    /// Index of the first stored transition of the run.
    first: u64,
    /// Number of stored transitions (one per start state).
    len: u32,
    /// The reset state the given outcome entered.
    reset: u32,
    /// The probability of the given outcome.
    prob: f64,
    /// Whether the given outcome terminated on its own.
    terminates: bool,
}

/// An explicit tabular MDP. Build one with [`MdpBuilder`].
#[derive(Debug, Clone, PartialEq)]
pub struct Mdp {
    name: String,
    num_states: usize,
    num_actions: usize,
    state_names: Names,
    action_names: Names,
    percept_names: Names,
    offsets: Vec<u64>,
    next: Vec<u32>,
    prob: Vec<f64>,
    pair_reward: Vec<f64>,
    outcome_reward: Option<Vec<f64>>,
    percept: Option<Vec<u32>>,
    text: Option<Vec<u32>>,
    texts: Vec<String>,
    terminal: Vec<bool>,
    start: Vec<(u32, f64)>,
    /// The cumulative sums of the start probabilities, added in order:
    /// [`Mdp::sample_start`] searches them.
    start_cumulative: Vec<f64>,
    discount: f64,
    max_steps: Option<u32>,
    state_reward: Option<Vec<f64>>,
    layout: Option<GridLayout>,
    reset: Vec<u32>,
    reset_groups: Vec<ResetGroup>,
    reward_timing: RewardTiming,
}

impl Mdp {
    /// A short name ("delivery-grid", a file name...).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Replace the name.
    pub fn set_name(&mut self, name: impl Into<String>) {
        self.name = name.into();
    }
    /// Number of states S.
    #[inline]
    pub fn num_states(&self) -> usize {
        self.num_states
    }
    /// Number of actions A.
    #[inline]
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }
    /// Number of percepts, if the model emits percepts.
    pub fn num_percepts(&self) -> Option<usize> {
        self.percept.as_ref().map(|_| self.percept_names.len())
    }
    /// Number of stored transitions.
    #[inline]
    pub fn num_transitions(&self) -> usize {
        self.next.len()
    }
    /// State names, one per state.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }
    /// Action names, one per action.
    pub fn action_names(&self) -> &[String] {
        &self.action_names
    }
    /// Percept names (empty when the model has no percepts).
    pub fn percept_names(&self) -> &[String] {
        &self.percept_names
    }
    /// State names, shared (for an environment's spec or a table's rows).
    pub fn shared_state_names(&self) -> &Names {
        &self.state_names
    }
    /// Action names, shared.
    pub fn shared_action_names(&self) -> &Names {
        &self.action_names
    }
    /// Percept names, shared.
    pub fn shared_percept_names(&self) -> &Names {
        &self.percept_names
    }
    /// The discount factor γ.
    pub fn discount(&self) -> f64 {
        self.discount
    }
    /// Set the discount factor γ.
    pub fn set_discount(&mut self, discount: f64) {
        self.discount = discount;
    }
    /// The time limit (steps per episode), if any.
    pub fn max_steps(&self) -> Option<u32> {
        self.max_steps
    }
    /// Set the time limit.
    pub fn set_max_steps(&mut self, max_steps: Option<u32>) {
        self.max_steps = max_steps;
    }
    /// Whether `s` is a terminal state (no action is taken there).
    #[inline]
    pub fn is_terminal(&self, s: usize) -> bool {
        self.terminal[s]
    }
    /// The terminal flag of every state.
    pub fn terminal_states(&self) -> &[bool] {
        &self.terminal
    }
    /// The start distribution, as `(state, probability)` in increasing state order.
    pub fn start(&self) -> &[(u32, f64)] {
        &self.start
    }
    /// The start distribution as a dense vector of S probabilities.
    pub fn start_dense(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.num_states];
        for &(s, p) in &self.start {
            v[s as usize] = p;
        }
        v
    }
    /// Rewards per state entered, when the model was defined that way.
    pub fn state_rewards(&self) -> Option<&[f64]> {
        self.state_reward.as_deref()
    }
    /// When a state's reward is paid (see the [module documentation](self#reward-conventions)).
    pub fn reward_timing(&self) -> RewardTiming {
        self.reward_timing
    }
    /// Declare when a state's reward is paid. [`RewardTiming::ForBeingIn`]
    /// needs rewards per state ([`MdpBuilder::state_rewards`]) and outcomes
    /// that pay nothing of their own.
    pub fn set_reward_timing(&mut self, timing: RewardTiming) -> Result<(), ModelError> {
        if timing == RewardTiming::ForBeingIn {
            let Some(r) = &self.state_reward else {
                return Err(ModelError::Shape(
                    "rewards paid for being in a state need a reward per state, and this model has none".into(),
                ));
            };
            for s in 0..self.num_states {
                for a in 0..self.num_actions {
                    let sa = s * self.num_actions + a;
                    for k in self.range(s, a) {
                        let entered = self.reset_origin(k).unwrap_or_else(|| self.next_state(k));
                        if self.reward(sa, k) != r[entered] {
                            return Err(ModelError::Shape(format!(
                                "rewards paid for being in a state need outcomes that pay only the reward of \
                                 the state entered, but an outcome of state {s}, action {a} pays {} and the \
                                 state it enters pays {}",
                                self.reward(sa, k),
                                r[entered]
                            )));
                        }
                    }
                }
            }
        }
        self.reward_timing = timing;
        Ok(())
    }
    /// Values `V` (rewards paid on entering, what planners compute) in the
    /// model's own convention: `V` itself, or `U(s) = R(s) + γ V(s)` when
    /// rewards are paid for being in a state. `values` has one entry per state.
    pub fn values_in_convention(&self, discount: f64, values: &[f64]) -> Vec<f64> {
        match (self.reward_timing, &self.state_reward) {
            (RewardTiming::ForBeingIn, Some(r)) => values.iter().zip(r).map(|(v, r)| r + discount * v).collect(),
            _ => values.to_vec(),
        }
    }
    /// The reset states, in increasing order (empty for most models): entering
    /// one sends the agent back to the start distribution at once. See the
    /// [module documentation](self#reset-states).
    pub fn reset_states(&self) -> &[u32] {
        &self.reset
    }
    /// Whether `s` is a reset state.
    pub fn is_reset_state(&self, s: usize) -> bool {
        u32::try_from(s).is_ok_and(|s| self.reset.binary_search(&s).is_ok())
    }
    /// The reset state that stored transition `k` was expanded from, if it
    /// was (its next state is then a start state).
    pub fn reset_origin(&self, k: usize) -> Option<usize> {
        let g = self.reset_groups.partition_point(|g| g.first as usize <= k).checked_sub(1)?;
        let grp = &self.reset_groups[g];
        (k < grp.first as usize + grp.len as usize).then_some(grp.reset as usize)
    }
    /// The outcomes of `(s, a)` as they were given to the builder: each run
    /// of outcomes expanded from an outcome entering a reset state comes back
    /// as that one outcome (next state the reset state, its own probability
    /// and terminated flag; reward, percept and text as stored). Equal to
    /// [`Mdp::outcomes`] when the model has no reset states.
    pub fn given_outcomes(&self, s: usize, a: usize) -> impl Iterator<Item = Outcome<'_>> + '_ {
        let r = self.range(s, a);
        let mut k = r.start;
        let mut g = self.reset_groups.partition_point(|grp| (grp.first as usize) < r.start);
        std::iter::from_fn(move || {
            if k >= r.end {
                return None;
            }
            let mut o = self.outcome(s, a, k);
            match self.reset_groups.get(g) {
                Some(grp) if grp.first as usize == k => {
                    o.next = grp.reset as usize;
                    o.prob = grp.prob;
                    o.terminated = grp.terminates;
                    k += (grp.len as usize).max(1);
                    g += 1;
                }
                _ => k += 1,
            }
            Some(o)
        })
    }
    /// The grid layout, for grid worlds.
    pub fn layout(&self) -> Option<&GridLayout> {
        self.layout.as_ref()
    }
    /// Attach a grid layout.
    pub fn set_layout(&mut self, layout: Option<GridLayout>) {
        self.layout = layout;
    }
    /// The index range of the outcomes of `(s, a)` in the transition arrays.
    #[inline]
    pub fn range(&self, s: usize, a: usize) -> std::ops::Range<usize> {
        let i = s * self.num_actions + a;
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }
    /// Whether the pair `(s, a)` has any outcome.
    #[inline]
    pub fn has_outcomes(&self, s: usize, a: usize) -> bool {
        !self.range(s, a).is_empty()
    }
    /// The expected reward of `(s, a)`: `sum_k p_k r_k`.
    #[inline]
    pub fn expected_reward(&self, s: usize, a: usize) -> f64 {
        self.pair_reward[s * self.num_actions + a]
    }
    /// Expected rewards of all pairs, indexed `s * A + a`.
    #[inline]
    pub fn expected_rewards(&self) -> &[f64] {
        &self.pair_reward
    }
    /// CSR offsets (length `S * A + 1`).
    #[inline]
    pub fn offsets(&self) -> &[u64] {
        &self.offsets
    }
    /// Probabilities of all transitions.
    #[inline]
    pub fn probabilities(&self) -> &[f64] {
        &self.prob
    }
    /// Next state of transition `k`.
    #[inline]
    pub fn next_state(&self, k: usize) -> usize {
        (self.next[k] & !DONE_BIT) as usize
    }
    /// Whether transition `k` terminates the episode.
    #[inline]
    pub fn terminates(&self, k: usize) -> bool {
        self.next[k] & DONE_BIT != 0
    }
    /// The raw next-state words: the low 31 bits are the next state and the
    /// top bit is the terminated flag. For hot loops.
    #[inline]
    pub fn raw_next(&self) -> &[u32] {
        &self.next
    }
    /// Mask that extracts the next state from a raw next-state word.
    pub const NEXT_MASK: u32 = !DONE_BIT;
    /// Reward of transition `k`, taken by pair `sa = s * A + a`.
    #[inline]
    pub fn reward(&self, sa: usize, k: usize) -> f64 {
        match &self.outcome_reward {
            Some(r) => r[k],
            None => self.pair_reward[sa],
        }
    }
    /// Percept of transition `k`, if the model has percepts.
    #[inline]
    pub fn percept(&self, k: usize) -> Option<usize> {
        self.percept.as_ref().map(|p| p[k] as usize)
    }
    /// Output text of transition `k` ("" when none).
    #[inline]
    pub fn text(&self, k: usize) -> &str {
        match &self.text {
            Some(t) => &self.texts[t[k] as usize],
            None => "",
        }
    }
    /// Whether any transition carries an output text.
    pub fn has_texts(&self) -> bool {
        self.text.is_some()
    }
    /// Outcome `k` of pair `(s, a)` in full.
    pub fn outcome(&self, s: usize, a: usize, k: usize) -> Outcome<'_> {
        let sa = s * self.num_actions + a;
        Outcome {
            next: self.next_state(k),
            prob: self.prob[k],
            reward: self.reward(sa, k),
            terminated: self.terminates(k),
            percept: self.percept(k),
            text: self.text(k),
        }
    }
    /// The outcomes of `(s, a)`, in the order they were given.
    pub fn outcomes(&self, s: usize, a: usize) -> impl Iterator<Item = Outcome<'_>> + '_ {
        self.range(s, a).map(move |k| self.outcome(s, a, k))
    }
    /// Bytes held by the transition arrays and the per-pair arrays.
    pub fn memory_bytes(&self) -> usize {
        self.offsets.len() * 8
            + self.next.len() * 4
            + self.prob.len() * 8
            + self.pair_reward.len() * 8
            + self.outcome_reward.as_ref().map_or(0, |v| v.len() * 8)
            + self.percept.as_ref().map_or(0, |v| v.len() * 4)
            + self.text.as_ref().map_or(0, |v| v.len() * 4)
            + self.terminal.len()
            + self.reset.len() * 4
            + self.reset_groups.len() * std::mem::size_of::<ResetGroup>()
    }
    /// Sample the outcome of `(s, a)` from one uniform draw `u` in `[0, 1)`,
    /// by Gymnasium's rule: the first outcome whose cumulative probability
    /// exceeds `u` (the first outcome if none does).
    ///
    /// The cumulative sums are added in stored order, as Gymnasium's
    /// `np.cumsum`; since probabilities are not negative they never
    /// decrease, so the first sum past `u` is at the index that counts the
    /// sums not past it. Counting has no branch to mispredict on an even
    /// split such as FrozenLake's slip of 1/3 each way.
    #[inline]
    pub fn sample_index(&self, s: usize, a: usize, u: f64) -> usize {
        let r = self.range(s, a);
        let mut acc = 0.0;
        let mut below = 0;
        for &p in &self.prob[r.clone()] {
            acc += p;
            below += usize::from(acc <= u);
        }
        if below < r.len() {
            r.start + below
        } else {
            r.start
        }
    }
    /// Sample a start state from one uniform draw, by the same rule: the
    /// first start whose cumulative probability (the sums added in stored
    /// order) exceeds `u`, found by binary search since the sums never
    /// decrease (Taxi starts among 300 states).
    pub fn sample_start(&self, u: f64) -> usize {
        let i = self.start_cumulative.partition_point(|&c| c <= u);
        self.start.get(i).or(self.start.first()).map_or(0, |&(s, _)| s as usize)
    }
    /// The states an agent can act in: reachable from the start
    /// distribution under any actions, through outcomes that do not end the
    /// episode. A state entered only by outcomes that terminate (Taxi's
    /// passenger at the destination, and every terminal state) is reachable
    /// only if the start distribution puts the agent there.
    pub fn reachable(&self) -> Vec<bool> {
        let mut seen = vec![false; self.num_states];
        let mut stack: Vec<usize> = Vec::new();
        for &(s, p) in &self.start {
            if p > 0.0 && !seen[s as usize] {
                seen[s as usize] = true;
                stack.push(s as usize);
            }
        }
        while let Some(s) = stack.pop() {
            if self.terminal[s] {
                continue;
            }
            for a in 0..self.num_actions {
                for k in self.range(s, a) {
                    let n = self.next_state(k);
                    if self.prob[k] > 0.0 && !self.terminates(k) && !seen[n] {
                        seen[n] = true;
                        stack.push(n);
                    }
                }
            }
        }
        seen
    }
    /// The smallest and largest reward over all transitions (0, 0 if none).
    pub fn reward_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for s in 0..self.num_states {
            for a in 0..self.num_actions {
                let sa = s * self.num_actions + a;
                for k in self.range(s, a) {
                    let r = self.reward(sa, k);
                    lo = lo.min(r);
                    hi = hi.max(r);
                }
            }
        }
        if lo > hi {
            (0.0, 0.0)
        } else {
            (lo, hi)
        }
    }
    /// Mark the outcomes that end the episode: `terminates[k]` for outcome
    /// `k`, in [`Mdp::outcomes`] order. An outcome may terminate on its own
    /// (Taxi's drop-off); one that enters a terminal state always does, so
    /// `false` there is refused.
    pub fn set_terminates(&mut self, terminates: &[bool]) -> Result<(), ModelError> {
        if terminates.len() != self.next.len() {
            return Err(ModelError::Shape(format!(
                "expected {} termination flags (one per transition), found {}",
                self.next.len(),
                terminates.len()
            )));
        }
        if let Some(k) = (0..self.next.len()).find(|&k| !terminates[k] && self.terminal[self.next_state(k)]) {
            return Err(ModelError::Shape(format!(
                "transition {k} enters terminal state {} but does not end the episode",
                self.next_state(k)
            )));
        }
        for (n, &t) in self.next.iter_mut().zip(terminates) {
            if t {
                *n |= DONE_BIT;
            }
        }
        Ok(())
    }
    /// Build a model straight from CSR arrays (the path for generated
    /// million-state models, which would not fit a builder's staging area).
    ///
    /// `next` holds plain state indices (an outcome terminates when it enters
    /// a terminal state), `offsets` must start at 0, never decrease and end at
    /// the number of transitions, `pair_reward` is one reward per pair paid
    /// whatever the outcome, and `start` lists `(state, probability)` in any
    /// order (stored in increasing state order, zeros dropped).
    #[allow(clippy::too_many_arguments)]
    pub fn from_csr(
        name: impl Into<String>,
        num_states: usize,
        num_actions: usize,
        offsets: Vec<u64>,
        next: Vec<u32>,
        prob: Vec<f64>,
        pair_reward: Vec<f64>,
        terminal: Vec<bool>,
        start: Vec<(u32, f64)>,
        discount: f64,
    ) -> Result<Mdp, ModelError> {
        check_size(num_states, num_actions)?;
        let pairs = num_states * num_actions;
        if pair_reward.len() != pairs || terminal.len() != num_states || next.len() != prob.len() {
            return Err(ModelError::Shape("CSR arrays do not agree in length".to_string()));
        }
        check_offsets(&offsets, pairs, next.len())?;
        let mut start = start;
        for &(s, p) in &start {
            if s as usize >= num_states {
                return Err(ModelError::StateOutOfRange {
                    what: "a start state".into(),
                    state: s as usize,
                    states: num_states,
                });
            }
            if !p.is_finite() || p < 0.0 {
                return Err(ModelError::StartDistribution(p));
            }
        }
        start.retain(|&(_, p)| p > 0.0);
        start.sort_by_key(|&(s, _)| s);
        let mut next = next;
        for (i, n) in next.iter_mut().enumerate() {
            if *n as usize >= num_states {
                return Err(ModelError::StateOutOfRange {
                    what: format!("transition {i}"),
                    state: *n as usize,
                    states: num_states,
                });
            }
            if terminal[*n as usize] {
                *n |= DONE_BIT;
            }
        }
        let mdp = Mdp {
            name: name.into(),
            num_states,
            num_actions,
            state_names: Names::new((0..num_states).map(|s| s.to_string()).collect()),
            action_names: Names::new((0..num_actions).map(|a| a.to_string()).collect()),
            percept_names: Names::default(),
            offsets,
            next,
            prob,
            pair_reward,
            outcome_reward: None,
            percept: None,
            text: None,
            texts: vec![String::new()],
            terminal,
            start_cumulative: cumulative(&start),
            start,
            discount,
            max_steps: None,
            state_reward: None,
            layout: None,
            reset: Vec::new(),
            reset_groups: Vec::new(),
            reward_timing: RewardTiming::OnEntering,
        };
        mdp.validate()?;
        Ok(mdp)
    }

    /// Check every invariant: probabilities finite, in [0, 1] and summing to
    /// 1 per pair; every non-terminal pair has outcomes; rewards finite; the
    /// start distribution sums to 1; the discount is in [0, 1].
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(0.0..=1.0).contains(&self.discount) {
            return Err(ModelError::Discount(self.discount));
        }
        let mut missing = Vec::new();
        for s in 0..self.num_states {
            for a in 0..self.num_actions {
                let r = self.range(s, a);
                if r.is_empty() {
                    if !self.terminal[s] {
                        missing.push((s, a));
                    }
                    continue;
                }
                let mut sum = 0.0;
                for k in r {
                    let p = self.prob[k];
                    if !p.is_finite() || !(0.0..=1.0).contains(&p) {
                        return Err(ModelError::BadProbability { state: s, action: a, prob: p });
                    }
                    sum += p;
                }
                if (sum - 1.0).abs() > PROBABILITY_TOLERANCE {
                    return Err(ModelError::ProbabilitiesDoNotSumToOne { state: s, action: a, sum });
                }
            }
        }
        if !missing.is_empty() {
            return Err(ModelError::MissingPairs(missing));
        }
        if let Some(bad) = self.pair_reward.iter().position(|r| !r.is_finite()) {
            return Err(ModelError::NonFiniteReward {
                state: bad / self.num_actions.max(1),
                action: bad % self.num_actions.max(1),
            });
        }
        if let Some(r) = &self.outcome_reward {
            if let Some(k) = r.iter().position(|r| !r.is_finite()) {
                let sa = self.offsets.partition_point(|&o| o as usize <= k) - 1;
                return Err(ModelError::NonFiniteReward {
                    state: sa / self.num_actions,
                    action: sa % self.num_actions,
                });
            }
        }
        let start_sum: f64 = self.start.iter().map(|&(_, p)| p).sum();
        if self.start.is_empty() || (start_sum - 1.0).abs() > PROBABILITY_TOLERANCE {
            return Err(ModelError::StartDistribution(start_sum));
        }
        if let Some(&(s, _)) = self.start.iter().find(|&&(s, _)| self.terminal[s as usize]) {
            return Err(ModelError::TerminalStart { state: s as usize });
        }
        Ok(())
    }
}

/// CSR offsets for `pairs` pairs and `n` transitions: `pairs + 1` of them,
/// from 0, never decreasing, ending at `n`.
fn check_offsets(offsets: &[u64], pairs: usize, n: usize) -> Result<(), ModelError> {
    if offsets.len() != pairs + 1 || offsets.last().copied() != Some(n as u64) || offsets.first().copied() != Some(0) {
        return Err(ModelError::Shape("CSR arrays do not agree in length".to_string()));
    }
    if let Some(i) = offsets.windows(2).position(|w| w[0] > w[1]) {
        return Err(ModelError::Shape(format!(
            "CSR offsets must not decrease, but offset {} is {} and offset {} is {}",
            i,
            offsets[i],
            i + 1,
            offsets[i + 1]
        )));
    }
    Ok(())
}

/// The running sums of `start`'s probabilities, added in order.
fn cumulative(start: &[(u32, f64)]) -> Vec<f64> {
    let mut acc = 0.0;
    start
        .iter()
        .map(|&(_, p)| {
            acc += p;
            acc
        })
        .collect()
}

/// `need` bytes if they fit the budget, else [`ModelError::OutOfMemory`].
pub fn check_memory(need: u128, what: &str) -> Result<(), ModelError> {
    let have = crate::limits::memory_budget() as u128;
    if need > have {
        return Err(ModelError::OutOfMemory { what: what.to_string(), need, have });
    }
    Ok(())
}

/// Check a model's shape before anything is allocated for it: at least one
/// state and one action, at most [`MAX_STATES`] states, and at most
/// [`max_pairs`] pairs. Returns the number of pairs.
pub fn check_size(num_states: usize, num_actions: usize) -> Result<usize, ModelError> {
    if num_states == 0 || num_actions == 0 {
        return Err(ModelError::Empty { states: num_states, actions: num_actions });
    }
    if num_states > MAX_STATES || num_actions > u32::MAX as usize {
        return Err(ModelError::TooLarge { states: num_states, actions: num_actions });
    }
    let pairs =
        num_states.checked_mul(num_actions).ok_or(ModelError::TooLarge { states: num_states, actions: num_actions })?;
    let cap = max_pairs();
    if pairs > cap {
        return Err(ModelError::TooManyPairs { states: num_states, actions: num_actions, cap });
    }
    let what = format!("a model of {num_states} states x {num_actions} actions");
    check_memory(pairs as u128 * crate::limits::MIN_BYTES_PER_PAIR, &what)?;
    Ok(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_start_is_sampled_by_the_first_cumulative_sum_past_the_draw_as_a_linear_scan_finds_it() {
        let linear = |m: &Mdp, u: f64| {
            let mut acc = 0.0;
            for &(s, p) in m.start() {
                acc += p;
                if acc > u {
                    return s as usize;
                }
            }
            m.start()[0].0 as usize
        };
        let n = 300;
        let mut b = MdpBuilder::new(n, 1);
        for s in 0..n {
            b.outcome(s, 0, OutcomeSpec::new(s, 1.0, 0.0));
        }
        // Uneven weights, whose running sums round, and a last sum short of 1.
        let w: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
        let total: f64 = w.iter().sum();
        b.start(w.iter().enumerate().map(|(i, x)| (i, x / total)).collect());
        let m = b.build().unwrap();
        let mut u = 0.0;
        while u < 1.0 {
            assert_eq!(m.sample_start(u), linear(&m, u), "u = {u}");
            u += 1.0 / 7919.0;
        }
        for u in [0.0, 1.0 - f64::EPSILON, 0.999_999_999_999, 1.0] {
            assert_eq!(m.sample_start(u), linear(&m, u), "u = {u}");
        }
    }

    #[test]
    fn a_model_of_more_pairs_than_the_cap_is_refused_before_anything_is_allocated() {
        let side = 1 << 14; // 2^28 pairs, twice the default cap
        let mut b = MdpBuilder::new(side, side);
        b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 0.0));
        let e = b.build().unwrap_err();
        assert!(matches!(e, ModelError::TooManyPairs { cap: crate::limits::MAX_PAIRS, .. }), "{e:?}");
        assert!(e.to_string().contains(crate::limits::MAX_PAIRS_VAR), "{e}");
        assert_eq!(check_size(1000, 4), Ok(4000));
    }

    fn chain() -> Mdp {
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(0, 0.5, 1.0))
            .outcome(0, 0, OutcomeSpec::new(1, 0.5, 2.0).text("done"))
            .terminal(1);
        b.build().unwrap()
    }

    #[test]
    fn stores_outcomes_in_order_with_flags() {
        let m = chain();
        let o: Vec<_> = m.outcomes(0, 0).collect();
        assert_eq!(o.len(), 2);
        assert_eq!((o[0].next, o[0].terminated, o[0].reward), (0, false, 1.0));
        assert_eq!((o[1].next, o[1].terminated, o[1].reward, o[1].text), (1, true, 2.0, "done"));
        assert_eq!(m.expected_reward(0, 0), 1.5);
        assert_eq!(m.sample_index(0, 0, 0.49), 0);
        assert_eq!(m.sample_index(0, 0, 0.5), 1);
    }

    #[test]
    fn sampling_picks_the_first_outcome_whose_cumulative_sum_passes_the_draw_skipping_zero_probabilities() {
        // Gymnasium's rule, by its own scan, against the counting scan.
        let mut b = MdpBuilder::new(4, 1);
        for (next, p) in [(0, 0.0), (1, 0.3), (2, 0.0), (3, 0.7)] {
            b.outcome(0, 0, OutcomeSpec::new(next, p, 0.0));
        }
        for s in 1..4 {
            b.outcome(s, 0, OutcomeSpec::new(0, 1.0 / 3.0, 0.0))
                .outcome(s, 0, OutcomeSpec::new(1, 1.0 / 3.0, 0.0))
                .outcome(s, 0, OutcomeSpec::new(2, 1.0 / 3.0, 0.0));
        }
        let m = b.build().unwrap();
        let first_past = |s: usize, u: f64| {
            let r = m.range(s, 0);
            let mut acc = 0.0;
            r.clone()
                .find(|&k| {
                    acc += m.probabilities()[k];
                    acc > u
                })
                .unwrap_or(r.start)
        };
        for s in 0..4 {
            for i in 0..=1000 {
                let u = f64::from(i) / 1000.0 * (1.0 - f64::EPSILON);
                assert_eq!(m.sample_index(s, 0, u), first_past(s, u), "state {s}, u {u}");
            }
            for u in [0.0, 0.3, 1.0 / 3.0, 2.0 / 3.0, 0.999_999_999_999_999_9] {
                assert_eq!(m.sample_index(s, 0, u), first_past(s, u), "state {s}, u {u}");
            }
        }
        assert_eq!(m.next_state(m.sample_index(0, 0, 0.0)), 1);
        assert_eq!(m.next_state(m.sample_index(0, 0, 0.3)), 3);
    }

    #[test]
    fn rejects_bad_sums_and_missing_pairs() {
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 0.7, 0.0));
        match b.build() {
            Err(ModelError::ProbabilitiesDoNotSumToOne { state: 0, action: 0, sum }) => {
                assert!((sum - 0.7).abs() < 1e-12)
            }
            other => panic!("{other:?}"),
        }
        let mut b = MdpBuilder::new(2, 2);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 0.0));
        assert_eq!(b.build().unwrap_err(), ModelError::MissingPairs(vec![(0, 1), (1, 0), (1, 1)]));
    }

    #[test]
    fn constant_rewards_are_stored_per_pair() {
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(0, 0.1, 0.0))
            .outcome(0, 0, OutcomeSpec::new(1, 0.2, 0.0))
            .outcome(0, 0, OutcomeSpec::new(1, 0.7, 0.0))
            .state_rewards(vec![-1.0, -1.0])
            .terminal(1);
        let m = b.build().unwrap();
        // exactly the outcome reward, not 0.1*-1 + 0.2*-1 + 0.7*-1
        assert_eq!(m.reward(0, 1), -1.0);
        assert_eq!(m.memory_bytes(), 3 * 8 + 3 * 12 + 2 * 8 + 2);
    }

    /// States 0 and 1 start (0.25, 0.75); entering 2 resets; 3 is terminal.
    fn with_reset() -> MdpBuilder {
        let mut b = MdpBuilder::new(4, 1);
        b.outcome(0, 0, OutcomeSpec::new(3, 0.5, 1.0).text("home"))
            .outcome(0, 0, OutcomeSpec::new(2, 0.5, 0.5).text("ouch"))
            .outcome(1, 0, OutcomeSpec::new(1, 0.2, 0.0))
            .outcome(1, 0, OutcomeSpec::new(2, 0.8, 0.0))
            .outcome(2, 0, OutcomeSpec::new(0, 1.0, 0.0))
            .state_rewards(vec![-1.0, -1.0, -10.0, 5.0])
            .start(vec![(1, 0.75), (0, 0.25)])
            .terminal(3)
            .reset_state(2);
        b
    }

    #[test]
    fn outcomes_into_a_reset_state_go_to_every_start_state_in_place() {
        let m = with_reset().build().unwrap();
        assert_eq!(m.reset_states(), [2]);
        assert!(m.is_reset_state(2) && !m.is_reset_state(0) && !m.is_reset_state(usize::MAX));
        let o: Vec<_> = m.outcomes(0, 0).map(|o| (o.next, o.prob, o.reward, o.terminated, o.text)).collect();
        assert_eq!(
            o,
            vec![(3, 0.5, 6.0, true, "home"), (0, 0.125, -9.5, false, "ouch"), (1, 0.375, -9.5, false, "ouch")]
        );
        let o: Vec<_> = m.outcomes(1, 0).map(|o| (o.next, o.prob, o.reward)).collect();
        assert_eq!(o, vec![(1, 0.2, -1.0), (0, 0.2, -10.0), (1, 0.6000000000000001, -10.0)]);
        assert_eq!(m.num_transitions(), 7);
        let origins: Vec<_> = (0..7).map(|k| m.reset_origin(k)).collect();
        assert_eq!(origins, [None, Some(2), Some(2), None, Some(2), Some(2), None]);
        // the outcomes as given come back, exact probabilities included
        let given: Vec<_> = m.given_outcomes(1, 0).map(|o| (o.next, o.prob, o.reward, o.terminated)).collect();
        assert_eq!(given, vec![(1, 0.2, -1.0, false), (2, 0.8, -10.0, false)]);
        let given: Vec<_> = m.given_outcomes(0, 0).map(|o| (o.next, o.prob, o.text)).collect();
        assert_eq!(given, vec![(3, 0.5, "home"), (2, 0.5, "ouch")]);
        let given: Vec<_> = m.given_outcomes(2, 0).map(|o| o.next).collect();
        assert_eq!(given, vec![0]);
        assert_eq!(m.state_rewards(), Some(&[-1.0, -1.0, -10.0, 5.0][..]));
    }

    #[test]
    fn a_reset_state_cannot_be_terminal_and_needs_a_start() {
        let mut b = with_reset();
        b.terminal(2);
        assert!(matches!(b.build(), Err(ModelError::Shape(m)) if m.contains("state 2 is both terminal and a reset")));
        let mut b = with_reset();
        b.start(vec![(9, 1.0)]);
        assert!(matches!(b.build(), Err(ModelError::StateOutOfRange { state: 9, .. })));
        let mut b = with_reset();
        b.start(vec![(0, 0.0)]);
        assert_eq!(b.build().unwrap_err(), ModelError::StartDistribution(0.0));
    }

    #[test]
    fn an_action_past_the_end_is_an_error_not_the_next_states_pair() {
        // (0, 2) with 2 actions would be slot 2, the slot of (1, 0).
        let mut b = MdpBuilder::new(2, 2);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 0.0))
            .outcome(0, 1, OutcomeSpec::new(1, 1.0, 0.0))
            .outcome(0, 2, OutcomeSpec::new(1, 1.0, 0.0))
            .terminal(1);
        assert_eq!(
            b.build().unwrap_err().to_string(),
            "an outcome of state 0 is given for action 2, but the model has actions 0..2"
        );
    }

    #[test]
    fn from_csr_rejects_decreasing_offsets_and_bad_start_states() {
        let csr = |offsets: Vec<u64>, start: Vec<(u32, f64)>| {
            Mdp::from_csr("t", 2, 1, offsets, vec![1, 1], vec![1.0, 1.0], vec![0.0, 0.0], vec![false; 2], start, 0.9)
        };
        // Offset 1 past the end of the arrays used to be read as the range 0..5.
        let err = Mdp::from_csr(
            "t",
            2,
            1,
            vec![0, 5, 3],
            vec![0, 0, 0],
            vec![0.5, 0.5, 1.0],
            vec![0.0; 2],
            vec![false; 2],
            vec![(0, 1.0)],
            0.9,
        )
        .unwrap_err();
        assert_eq!(err.to_string(), "CSR offsets must not decrease, but offset 1 is 5 and offset 2 is 3");
        assert!(matches!(csr(vec![0, 1, 2], vec![(5, 1.0)]), Err(ModelError::StateOutOfRange { state: 5, .. })));
        assert_eq!(csr(vec![0, 1, 2], vec![(0, 1.5), (1, -0.5)]).unwrap_err(), ModelError::StartDistribution(-0.5));
        let m = csr(vec![0, 1, 2], vec![(1, 0.25), (0, 0.0), (0, 0.75)]).unwrap();
        assert_eq!(m.start(), [(0, 0.75), (1, 0.25)]);
        assert_eq!(m.start_dense(), [0.75, 0.25]);
    }

    #[test]
    fn without_reset_states_given_outcomes_are_the_outcomes() {
        let m = chain();
        assert!(m.reset_states().is_empty());
        assert!(m.given_outcomes(0, 0).eq(m.outcomes(0, 0)));
        assert_eq!(m.reset_origin(0), None);
    }

    #[test]
    fn rewards_for_being_in_a_state_report_u_as_r_plus_gamma_v() {
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 0.0)).terminal(1).state_rewards(vec![-0.5, 2.0]).discount(0.9);
        b.reward_timing(RewardTiming::ForBeingIn);
        let m = b.build().unwrap();
        assert_eq!(m.reward_timing(), RewardTiming::ForBeingIn);
        // V = (2, 0) on entering; U = R + γ V = (-0.5 + 1.8, 2)
        assert_eq!(m.values_in_convention(0.9, &[2.0, 0.0]), [-0.5 + 0.9 * 2.0, 2.0]);
        assert_eq!(RewardTiming::from_name("for_being_in"), Some(RewardTiming::ForBeingIn));
        assert_eq!(RewardTiming::from_name("sometimes"), None);
    }

    #[test]
    fn rewards_for_being_in_a_state_need_rewards_per_state() {
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 3.0)).terminal(1);
        let mut m = b.build().unwrap();
        assert!(m.set_reward_timing(RewardTiming::ForBeingIn).is_err());
        b.state_rewards(vec![0.0, 1.0]);
        let mut m2 = b.build().unwrap();
        // the outcome pays 3 of its own on top of the state's 1
        let e = m2.set_reward_timing(RewardTiming::ForBeingIn).unwrap_err().to_string();
        assert!(e.contains("pays 4 and the state it enters pays 1"), "{e}");
        assert_eq!(m.values_in_convention(1.0, &[5.0, 0.0]), [5.0, 0.0]);
        m.set_reward_timing(RewardTiming::OnEntering).unwrap();
    }

    #[test]
    fn next_states_and_percepts_past_u32_are_reported_as_given() {
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 0.0)).outcome(1, 0, OutcomeSpec::new(usize::MAX, 1.0, 0.0));
        let e = b.build().unwrap_err();
        assert_eq!(e, ModelError::StateOutOfRange { what: "a next state".into(), state: usize::MAX, states: 2 });
        let mut b = MdpBuilder::new(2, 1);
        b.percept_names(vec!["x".into(), "y".into()]);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 0.0).percept(1)).outcome(
            1,
            0,
            OutcomeSpec::new(0, 1.0, 0.0).percept(5_000_000_000),
        );
        assert_eq!(b.build().unwrap_err(), ModelError::PerceptOutOfRange { percept: 5_000_000_000, percepts: 2 });
    }

    #[test]
    fn outcomes_given_as_columns_build_the_model_they_build_given_one_by_one() {
        // reset states, percepts, texts, rewards per outcome, an outcome terminating on its own
        let mut one = with_reset();
        one.outcome(1, 0, OutcomeSpec::new(0, 0.0, 2.0).percept(3).text("zero").terminates(true));
        one.percept_names(vec!["w".into(), "x".into(), "y".into(), "z".into()]);
        let want = one.build().unwrap();
        let mut b = with_reset();
        b.forget_outcomes();
        b.percept_names(vec!["w".into(), "x".into(), "y".into(), "z".into()]);
        // texts in another order than first use: the model renumbers them
        let columns = OutcomeColumns {
            offsets: vec![0, 2, 5, 6, 6],
            next: vec![3, 2, 1, 2, 0, 0],
            prob: vec![0.5, 0.5, 0.2, 0.8, 0.0, 1.0],
            reward: Some(vec![1.0, 0.5, 0.0, 0.0, 2.0, 0.0]),
            percept: Some(vec![3, 2, 1, 2, 3, 0]),
            text: Some(vec![2, 1, 0, 0, 3, 0]),
            texts: vec!["".into(), "ouch".into(), "home".into(), "zero".into()],
            terminates: Some(vec![false, false, false, false, true, false]),
        };
        assert_eq!(b.build_from_columns(columns.clone()).unwrap(), want);
        // the checks of the one-by-one way, and the columns' own
        let mut bad = columns.clone();
        bad.next[1] = 4;
        assert!(matches!(b.build_from_columns(bad), Err(ModelError::StateOutOfRange { state: 4, .. })));
        let mut bad = columns.clone();
        bad.percept.as_mut().unwrap()[0] = 4;
        assert_eq!(b.build_from_columns(bad), Err(ModelError::PerceptOutOfRange { percept: 4, percepts: 4 }));
        let mut bad = columns.clone();
        bad.prob.pop();
        assert!(matches!(b.build_from_columns(bad), Err(ModelError::Shape(_))));
        let mut bad = columns.clone();
        bad.offsets = vec![0, 3, 2, 6, 6];
        assert!(matches!(b.build_from_columns(bad), Err(ModelError::Shape(_))));
        let mut bad = columns.clone();
        bad.prob[0] = 0.25;
        assert!(matches!(b.build_from_columns(bad), Err(ModelError::ProbabilitiesDoNotSumToOne { .. })));
        let mut bad = columns.clone();
        bad.text.as_mut().unwrap()[0] = 4;
        assert!(matches!(b.build_from_columns(bad), Err(ModelError::Shape(_))));
        // not both ways at once
        assert!(matches!(one.build_from_columns(columns), Err(ModelError::Shape(_))));
    }

    #[test]
    fn outcomes_given_out_of_pair_order_keep_their_order_within_a_pair_and_texts_number_by_first_use() {
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(1, 0, OutcomeSpec::new(0, 1.0, 0.0).text("b"))
            .outcome(0, 0, OutcomeSpec::new(0, 0.5, 0.0).text("a"))
            .outcome(0, 0, OutcomeSpec::new(1, 0.5, 0.0).text("b"));
        let m = b.build().unwrap();
        let o: Vec<_> = m.outcomes(0, 0).map(|o| (o.next, o.text)).collect();
        assert_eq!(o, [(0, "a"), (1, "b")]);
        assert_eq!(m.outcomes(1, 0).next().unwrap().text, "b");
        // the same model given in pair order is equal, texts and all
        let mut c = MdpBuilder::new(2, 1);
        c.outcome(0, 0, OutcomeSpec::new(0, 0.5, 0.0).text("a"))
            .outcome(0, 0, OutcomeSpec::new(1, 0.5, 0.0).text("b"))
            .outcome(1, 0, OutcomeSpec::new(0, 1.0, 0.0).text("b"));
        assert_eq!(c.build().unwrap(), m);
    }
}
