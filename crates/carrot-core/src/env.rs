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
    pub state_names: Vec<String>,
    /// Action names (empty when unnamed).
    pub action_names: Vec<String>,
    /// Percept names (empty when unnamed).
    pub percept_names: Vec<String>,
    /// The environment's discount γ.
    pub discount: f64,
    /// The time limit, if any.
    pub max_steps: Option<u32>,
}

impl EnvSpec {
    /// The spec of an explicit model.
    pub fn of(mdp: &Mdp) -> EnvSpec {
        EnvSpec {
            states: Some(mdp.num_states()),
            actions: mdp.num_actions(),
            percepts: mdp.num_percepts(),
            state_names: mdp.state_names().to_vec(),
            action_names: mdp.action_names().to_vec(),
            percept_names: mdp.percept_names().to_vec(),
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
        match self {
            Observe::State => &spec.state_names,
            Observe::Percept if spec.percepts.is_some() => &spec.percept_names,
            Observe::Percept => &spec.state_names,
        }
    }
}

/// An environment that can be sampled. Generic over the RNG so that the
/// inner loop has no dynamic dispatch.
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
