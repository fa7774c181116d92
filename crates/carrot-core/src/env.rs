//! [`Env`]: the sample-only view of an environment, and [`MdpEnv`], which
//! gives every [`Mdp`] that view by sampling.
//!
//! The contract is Gymnasium's: `reset` starts an episode, `step` returns
//! the next state, the reward and two flags. `terminated` means the MDP
//! reached the end of an episode (a learner must not bootstrap through it);
//! `truncated` means something outside the MDP stopped it, such as a time
//! limit (a learner does bootstrap). The random number generator is passed
//! in, so that every draw flows from the caller's seed.

use rand::Rng;

use crate::error::EnvError;
use crate::mdp::Mdp;
use crate::names::Names;

/// What an environment says about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    /// Number of states, if the environment can count them.
    pub states: Option<usize>,
    /// Number of actions.
    pub actions: usize,
    /// Number of percepts, if the environment emits percepts.
    pub percepts: Option<usize>,
    /// State names (empty when unnamed).
    pub state_names: Names,
    /// Action names (empty when unnamed).
    pub action_names: Names,
    /// Percept names (empty when unnamed).
    pub percept_names: Names,
    /// The environment's discount γ.
    pub discount: f64,
    /// The time limit, if any.
    pub max_steps: Option<u32>,
}

impl EnvSpec {
    /// The spec of an environment with `actions` actions, and nothing else
    /// said yet: no state count, no percepts, no names, discount 1 (as a
    /// model's default), no time limit. The methods below say the rest.
    ///
    /// ```
    /// use carrot_core::EnvSpec;
    ///
    /// let spec = EnvSpec::new(2).states(5).discount(0.9).action_names(["left", "right"]).max_steps(50);
    /// assert_eq!((spec.states, spec.actions, spec.discount), (Some(5), 2, 0.9));
    /// assert_eq!(spec.action_names[1], "right");
    /// assert_eq!(spec.max_steps, Some(50));
    /// ```
    pub fn new(actions: usize) -> EnvSpec {
        EnvSpec {
            states: None,
            actions,
            percepts: None,
            state_names: Names::default(),
            action_names: Names::default(),
            percept_names: Names::default(),
            discount: 1.0,
            max_steps: None,
        }
    }

    /// The number of states: an environment that counts them can be
    /// learned in with a table indexed by state.
    pub fn states(mut self, states: usize) -> EnvSpec {
        self.states = Some(states);
        self
    }

    /// The number of percepts the environment emits.
    pub fn percepts(mut self, percepts: usize) -> EnvSpec {
        self.percepts = Some(percepts);
        self
    }

    /// The discount γ.
    pub fn discount(mut self, discount: f64) -> EnvSpec {
        self.discount = discount;
        self
    }

    /// The time limit: at most `steps` steps per episode (applied by
    /// [`TimeLimit`], never by the environment).
    pub fn max_steps(mut self, steps: u32) -> EnvSpec {
        self.max_steps = Some(steps);
        self
    }

    /// The state names, in index order.
    pub fn state_names<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> EnvSpec {
        self.state_names = names.into_iter().map(Into::into).collect::<Vec<String>>().into();
        self
    }

    /// The action names, in index order.
    pub fn action_names<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> EnvSpec {
        self.action_names = names.into_iter().map(Into::into).collect::<Vec<String>>().into();
        self
    }

    /// The percept names, in index order.
    pub fn percept_names<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> EnvSpec {
        self.percept_names = names.into_iter().map(Into::into).collect::<Vec<String>>().into();
        self
    }

    /// The spec of an explicit model.
    pub fn of(mdp: &Mdp) -> EnvSpec {
        EnvSpec {
            states: Some(mdp.num_states()),
            actions: mdp.num_actions(),
            percepts: mdp.num_percepts(),
            state_names: mdp.shared_state_names().clone(),
            action_names: mdp.shared_action_names().clone(),
            percept_names: mdp.shared_percept_names().clone(),
            discount: mdp.discount(),
            max_steps: mdp.max_steps(),
        }
    }
}

/// The first observation of an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reset {
    /// The start state.
    pub state: usize,
    /// The percept sensed there, if the environment has percepts.
    pub percept: Option<usize>,
}

/// The result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The next state.
    pub state: usize,
    /// The percept sensed, if the environment has percepts.
    pub percept: Option<usize>,
    /// The reward received.
    pub reward: f64,
    /// The episode reached its end inside the MDP: do not bootstrap.
    pub terminated: bool,
    /// The episode was cut short from outside (a time limit): bootstrap.
    pub truncated: bool,
}

/// Which index a learner keys its table on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Observe {
    /// The true state (the default).
    #[default]
    State,
    /// The percept the environment emits.
    Percept,
}

impl Observe {
    /// The index observed at a reset.
    #[inline]
    pub fn of_reset(self, r: &Reset) -> usize {
        match self {
            Observe::State => r.state,
            Observe::Percept => r.percept.unwrap_or(r.state),
        }
    }
    /// The index observed after a step.
    #[inline]
    pub fn of_step(self, s: &Step) -> usize {
        match self {
            Observe::State => s.state,
            Observe::Percept => s.percept.unwrap_or(s.state),
        }
    }
    /// How many distinct observations the spec allows, if known.
    pub fn count(self, spec: &EnvSpec) -> Option<usize> {
        match self {
            Observe::State => spec.states,
            Observe::Percept => spec.percepts.or(spec.states),
        }
    }
    /// Names of the observations, if known.
    pub fn names(self, spec: &EnvSpec) -> &[String] {
        self.shared_names(spec)
    }
    /// Names of the observations, shared with the spec.
    pub fn shared_names(self, spec: &EnvSpec) -> &Names {
        match self {
            Observe::State => &spec.state_names,
            Observe::Percept if spec.percepts.is_some() => &spec.percept_names,
            Observe::Percept => &spec.state_names,
        }
    }
}

/// The real-valued view an environment can give of its observations, for
/// agents that generalise across states (function approximation): `dims`
/// coordinates, coordinate `i` in `[low[i], high[i]]`, and `unit[i]` the
/// scale over which it matters (a grid cell, a speed level; a tile coder
/// uses it as its tile width). An integer-valued coordinate with unit 1
/// (a heading, an altitude level) is never mixed with its neighbours by a
/// tile coder whose offsets are fractions of a tile.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureSpace {
    /// The coordinates' names.
    pub names: Vec<String>,
    /// Lower bounds.
    pub low: Vec<f64>,
    /// Upper bounds.
    pub high: Vec<f64>,
    /// Scales, each positive.
    pub unit: Vec<f64>,
}

impl FeatureSpace {
    /// The number of coordinates.
    pub fn dims(&self) -> usize {
        self.names.len()
    }
    /// Check that the four lists have one entry per coordinate, the bounds
    /// are finite with `low <= high`, and the units finite and positive.
    pub fn check(&self) -> Result<(), FeatureError> {
        let d = self.dims();
        if self.low.len() != d || self.high.len() != d || self.unit.len() != d {
            return Err(FeatureError::Shape {
                names: d,
                low: self.low.len(),
                high: self.high.len(),
                unit: self.unit.len(),
            });
        }
        for i in 0..d {
            let (low, high, unit) = (self.low[i], self.high[i], self.unit[i]);
            if !(low.is_finite() && high.is_finite() && low <= high && unit.is_finite() && unit > 0.0) {
                return Err(FeatureError::Bounds { name: self.names[i].clone(), low, high, unit });
            }
        }
        Ok(())
    }
}

/// Why an agent cannot use an environment's features.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeatureError {
    /// The lists of a [`FeatureSpace`] disagree in length.
    #[error("a feature space has {names} names, {low} lower bounds, {high} upper bounds and {unit} units")]
    Shape {
        /// Names given.
        names: usize,
        /// Lower bounds given.
        low: usize,
        /// Upper bounds given.
        high: usize,
        /// Units given.
        unit: usize,
    },
    /// A coordinate whose bounds or unit are not usable.
    #[error("feature {name}: bounds [{low}, {high}] with unit {unit} (expected finite bounds, low <= high, unit > 0)")]
    Bounds {
        /// The coordinate.
        name: String,
        /// Its lower bound.
        low: f64,
        /// Its upper bound.
        high: f64,
        /// Its unit.
        unit: f64,
    },
    /// More coordinates than the agent handles.
    #[error("{dims} feature coordinates is more than the {max} this agent handles")]
    Dimensions {
        /// Coordinates given.
        dims: usize,
        /// The most the agent handles.
        max: usize,
    },
    /// What the agent would size from the space is past its cap.
    #[error("{what} would need {need} entries, more than the cap of {cap} ({setting})")]
    TooLarge {
        /// What would be sized.
        what: &'static str,
        /// Entries needed.
        need: u128,
        /// The cap in force.
        cap: usize,
        /// How to raise the cap.
        setting: &'static str,
    },
    /// The agent learned in another feature space than the environment's.
    #[error("the agent learned over {learned} feature coordinates, the environment shows {shown}")]
    Mismatch {
        /// Coordinates of the space the agent learned in (0: indices).
        learned: usize,
        /// Coordinates the environment shows (0: indices).
        shown: usize,
    },
    /// The agent needs an observation count the environment does not give.
    #[error("the environment has no feature space and cannot count its observations")]
    Uncounted,
}

/// An environment that can be sampled. Generic over the RNG so that the
/// inner loop has no dynamic dispatch.
///
/// Observations are indices (`Reset::state`, `Step::state`). An
/// environment may also show each observation as a feature vector
/// ([`Env::feature_space`], [`Env::features`]); both have defaults (no
/// features), so an environment that only counts states writes nothing
/// for them, and agents that do not ask for features never see them.
pub trait Env {
    /// Counts, names, discount and time limit.
    fn spec(&self) -> &EnvSpec;
    /// Start an episode.
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Reset, EnvError>;
    /// Take `action` in the current state.
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Result<Step, EnvError>;
    /// The output text of the last transition ("" when none).
    fn text(&self) -> &str {
        ""
    }
    /// The space of the feature vectors [`Env::features`] writes (`None`,
    /// the default: the environment shows only indices).
    fn feature_space(&self) -> Option<&FeatureSpace> {
        None
    }
    /// Write the features of the current observation (after a reset or a
    /// step) into `out`, one per coordinate of [`Env::feature_space`].
    /// The default writes nothing.
    #[inline]
    fn features(&self, _out: &mut [f64]) {}
}

/// An [`Mdp`] run as an [`Env`]: one uniform draw per reset and one per
/// step, each turned into an outcome by [`Mdp::sample_index`]. It never
/// truncates: wrap it in a [`TimeLimit`] for the model's time limit (as
/// [`MdpEnv::timed`] does). No action is taken in a terminal state:
/// stepping in one (a start distribution can put the agent there) is an
/// error.
#[derive(Debug, Clone)]
pub struct MdpEnv<'a> {
    mdp: &'a Mdp,
    spec: EnvSpec,
    state: usize,
    last: Option<usize>,
    running: bool,
    /// The states a uniform start draws from (empty: the model's start distribution).
    uniform: Vec<u32>,
}

/// Where an [`MdpEnv`]'s episodes start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Start {
    /// The model's start distribution.
    #[default]
    Model,
    /// Uniformly over the non-terminal states (one draw per reset, as the model's start).
    Uniform,
}

impl<'a> MdpEnv<'a> {
    /// Run `mdp`. Its time limit is in the spec, for a [`TimeLimit`] to apply.
    pub fn new(mdp: &'a Mdp) -> MdpEnv<'a> {
        MdpEnv { mdp, spec: EnvSpec::of(mdp), state: 0, last: None, running: false, uniform: Vec::new() }
    }
    /// Start episodes from `start` instead of the model's start distribution.
    pub fn starting(mut self, start: Start) -> Self {
        self.uniform = match start {
            Start::Model => Vec::new(),
            Start::Uniform => {
                (0..self.mdp.num_states()).filter(|&s| !self.mdp.is_terminal(s)).map(|s| s as u32).collect()
            }
        };
        self
    }
    /// Start episodes uniformly among `states` (non-terminal states of the
    /// model; an empty list keeps the model's start distribution). One draw
    /// per reset, as every start.
    pub fn starting_among(mut self, states: Vec<u32>) -> Self {
        self.start_among(states);
        self
    }
    /// From the next reset on, start episodes uniformly among `states`
    /// (as [`MdpEnv::starting_among`], in place).
    pub fn start_among(&mut self, states: Vec<u32>) {
        debug_assert!(states
            .iter()
            .all(|&s| (s as usize) < self.mdp.num_states() && !self.mdp.is_terminal(s as usize)));
        self.uniform = states;
    }
    /// Run `mdp` under its own time limit.
    pub fn timed(mdp: &'a Mdp) -> TimeLimit<MdpEnv<'a>> {
        TimeLimit::new(MdpEnv::new(mdp))
    }
    /// The model.
    pub fn mdp(&self) -> &'a Mdp {
        self.mdp
    }
    /// The current state.
    pub fn state(&self) -> usize {
        self.state
    }
    /// The stored outcome the last step took (an index of the model's
    /// transition arrays), or `None` before the first step of an episode:
    /// its probability is what Gymnasium's toy-text environments report as
    /// `info["prob"]`.
    pub fn last_outcome(&self) -> Option<usize> {
        self.last
    }
    /// Put the environment in state `s` (for tests and scripted examples).
    pub fn set_state(&mut self, s: usize) {
        self.state = s;
        self.running = !self.mdp.is_terminal(s);
    }
}

impl Env for MdpEnv<'_> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Reset, EnvError> {
        let u: f64 = rng.random();
        self.state = if self.uniform.is_empty() {
            self.mdp.sample_start(u)
        } else {
            self.uniform[((u * self.uniform.len() as f64) as usize).min(self.uniform.len() - 1)] as usize
        };
        self.last = None;
        self.running = true;
        Ok(Reset { state: self.state, percept: self.mdp.num_percepts().map(|_| self.state) })
    }

    #[inline(always)]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Result<Step, EnvError> {
        let s = self.state;
        // One test on the hot path; which check failed is worked out off it.
        if !self.running || action >= self.mdp.num_actions() || self.mdp.is_terminal(s) {
            return Err(self.refusal(action));
        }
        let u: f64 = rng.random();
        let k = self.mdp.sample_index(s, action, u);
        let sa = s * self.mdp.num_actions() + action;
        let next = self.mdp.next_state(k);
        let terminated = self.mdp.terminates(k);
        self.state = next;
        self.last = Some(k);
        self.running = !terminated;
        Ok(Step {
            state: next,
            percept: self.mdp.percept(k),
            reward: self.mdp.reward(sa, k),
            terminated,
            truncated: false,
        })
    }

    #[inline]
    fn text(&self) -> &str {
        self.last.map_or("", |k| self.mdp.text(k))
    }
}

impl MdpEnv<'_> {
    /// Why a step of `action` is refused (called only when it is).
    #[cold]
    #[inline(never)]
    fn refusal(&self, action: usize) -> EnvError {
        let s = self.state;
        if !self.running {
            EnvError::new("step called before reset or after the episode ended")
        } else if action >= self.mdp.num_actions() {
            EnvError::new(format!(
                "action {action} is out of range: the environment has actions 0..{}",
                self.mdp.num_actions()
            ))
        } else {
            // Only a start distribution that puts mass on a terminal state gets here.
            EnvError::new(format!(
                "state {s} is terminal (the start distribution begins the episode there): no action can be taken"
            ))
        }
    }
}

/// The one place where a time limit truncates an episode, as Gymnasium's
/// `TimeLimit` wrapper: the step that reaches the limit comes back with
/// `truncated` set (unless it terminated), and stepping again before a
/// reset is an error. The limit is in the wrapper's spec (`max_steps`).
#[derive(Debug, Clone)]
pub struct TimeLimit<E> {
    env: E,
    spec: EnvSpec,
    elapsed: u64,
    done: bool,
}

impl<E: Env> TimeLimit<E> {
    /// Wrap `env` under the time limit its spec declares (none: never truncate).
    pub fn new(env: E) -> TimeLimit<E> {
        let limit = env.spec().max_steps;
        TimeLimit::with_limit(env, limit)
    }
    /// Wrap `env` under `limit` steps per episode instead (`None`: no limit).
    pub fn with_limit(env: E, limit: Option<u32>) -> TimeLimit<E> {
        let mut spec = env.spec().clone();
        spec.max_steps = limit;
        TimeLimit { env, spec, elapsed: 0, done: true }
    }
    /// The time limit in force.
    pub fn limit(&self) -> Option<u32> {
        self.spec.max_steps
    }
    /// Steps taken in the current episode.
    pub fn elapsed(&self) -> u64 {
        self.elapsed
    }
    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.env
    }
    /// The wrapped environment, mutable.
    pub fn inner_mut(&mut self) -> &mut E {
        &mut self.env
    }
    /// Unwrap.
    pub fn into_inner(self) -> E {
        self.env
    }
}

impl<E: Env> Env for TimeLimit<E> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Reset, EnvError> {
        let r = self.env.reset(rng)?;
        self.elapsed = 0;
        self.done = false;
        Ok(r)
    }

    #[inline(always)]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Result<Step, EnvError> {
        if self.done {
            return Err(ended());
        }
        let mut step = self.env.step(action, rng)?;
        self.elapsed += 1;
        if !step.terminated && self.spec.max_steps.is_some_and(|m| self.elapsed >= u64::from(m)) {
            step.truncated = true;
        }
        self.done = step.terminated || step.truncated;
        Ok(step)
    }

    #[inline]
    fn text(&self) -> &str {
        self.env.text()
    }

    fn feature_space(&self) -> Option<&FeatureSpace> {
        self.env.feature_space()
    }

    #[inline]
    fn features(&self, out: &mut [f64]) {
        self.env.features(out)
    }
}

/// The error of a step taken before a reset or after the episode ended.
#[cold]
#[inline(never)]
fn ended() -> EnvError {
    EnvError::new("step called before reset or after the episode ended")
}

impl<E: Env + ?Sized> Env for &mut E {
    fn spec(&self) -> &EnvSpec {
        (**self).spec()
    }
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Reset, EnvError> {
        (**self).reset(rng)
    }
    #[inline(always)]
    fn step<R: Rng + ?Sized>(&mut self, action: usize, rng: &mut R) -> Result<Step, EnvError> {
        (**self).step(action, rng)
    }
    #[inline]
    fn text(&self) -> &str {
        (**self).text()
    }
    fn feature_space(&self) -> Option<&FeatureSpace> {
        (**self).feature_space()
    }
    #[inline]
    fn features(&self, out: &mut [f64]) {
        (**self).features(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{seeded, MdpBuilder, OutcomeSpec};

    #[test]
    fn a_terminal_start_state_is_refused_when_the_model_is_built() {
        // State 1 is terminal and the last pair, so it has no outcome to sample:
        // an episode starting there could take no action.
        let mut b = MdpBuilder::new(2, 1);
        b.outcome(0, 0, OutcomeSpec::new(1, 1.0, 1.0)).terminal(1).start(vec![(1, 1.0)]);
        assert_eq!(b.build().unwrap_err(), crate::ModelError::TerminalStart { state: 1 });
        // and a step from a terminal state is an error, not a read of the next pair
        b.start(vec![(0, 1.0)]);
        let m = b.build().unwrap();
        let mut env = MdpEnv::new(&m);
        env.set_state(1);
        assert!(env.step(0, &mut seeded(0)).is_err());
    }

    #[test]
    fn the_time_limit_truncates_on_the_last_allowed_step() {
        let mut b = MdpBuilder::new(1, 1);
        b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 1.0)).max_steps(Some(2));
        let m = b.build().unwrap();
        let mut env = MdpEnv::timed(&m);
        let mut rng = seeded(0);
        env.reset(&mut rng).unwrap();
        let first = env.step(0, &mut rng).unwrap();
        assert!(!first.truncated && !first.terminated);
        let second = env.step(0, &mut rng).unwrap();
        assert!(second.truncated && !second.terminated);
        assert!(env.step(0, &mut rng).is_err());
        // the model alone never truncates; a reset starts the clock again
        let mut bare = MdpEnv::new(&m);
        bare.reset(&mut rng).unwrap();
        for _ in 0..5 {
            assert!(!bare.step(0, &mut rng).unwrap().truncated);
        }
        env.reset(&mut rng).unwrap();
        assert!(!env.step(0, &mut rng).unwrap().truncated);
    }
}
