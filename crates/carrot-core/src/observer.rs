//! [`Observer`]: how long-running work reports progress without printing.
//!
//! Learners and planners push [`Event`]s into an observer; the CLI turns them
//! into a progress bar, JSON lines or a metrics file. The episode loop also
//! shows every transition ([`Observer::step`]), which is how a log of
//! experience is written, and asks [`Observer::should_stop`] between
//! episodes, which is how Ctrl-C stops a run cleanly. Every method has a
//! no-op default, and `()` is the observer that ignores everything.

/// Statistics of one finished episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStats {
    /// Episode number, from 0.
    pub episode: u64,
    /// Steps taken in the episode.
    pub steps: u64,
    /// Steps taken so far in the whole run.
    pub total_steps: u64,
    /// Undiscounted return.
    pub return_: f64,
    /// Discounted return, with the environment's discount.
    pub discounted_return: f64,
    /// ε (or the exploration parameter) in force at the last step of the episode; 0 for a fixed policy.
    pub epsilon: f64,
    /// α in force at the last update of the episode; 0 for a fixed policy.
    pub alpha: f64,
    /// Mean |TD error| of the episode's updates (0 when nothing was learned).
    pub mean_abs_td: f64,
    /// Ended in a terminal transition.
    pub terminated: bool,
    /// Cut short by a time limit (or by the end of the run's step budget).
    pub truncated: bool,
    /// The state the episode ended in.
    pub final_state: usize,
    /// The reward of the episode's last step.
    pub final_reward: f64,
}

/// One transition, as the episode loop saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experience<'a> {
    /// Episode number, from 0.
    pub episode: u64,
    /// Step within the episode, from 0.
    pub t: u64,
    /// The true state the action was taken in.
    pub state: usize,
    /// The observation (table row) the agent acted on.
    pub obs: usize,
    /// The action.
    pub action: usize,
    /// The reward.
    pub reward: f64,
    /// The true next state.
    pub next_state: usize,
    /// The next observation (table row).
    pub next_obs: usize,
    /// The percept sensed, if the environment has percepts.
    pub percept: Option<usize>,
    /// The MDP ended: do not bootstrap.
    pub terminated: bool,
    /// Cut short from outside: bootstrap.
    pub truncated: bool,
    /// The output text of the transition ("" when none).
    pub text: &'a str,
}

/// Something that happened during a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A learner finished an episode.
    Episode(EpisodeStats),
    /// A planner finished a sweep.
    Sweep {
        /// Sweep number, from 1.
        iteration: u64,
        /// `max_s |V_new(s) - V_old(s)|`.
        residual: f64,
    },
}

/// Receives events. Implement only what you need.
pub trait Observer {
    /// Called for every event.
    fn observe(&mut self, _event: &Event) {}
    /// Called for every transition of an episode loop, after the agent learned from it.
    #[inline]
    fn step(&mut self, _experience: &Experience<'_>) {}
    /// Asked between episodes, and every 1,024 steps inside one: `true` ends the run there (an interrupt, a failed log write).
    #[inline]
    fn should_stop(&self) -> bool {
        false
    }
    /// Asked after each episode of a learner: whether to look at its table now.
    #[inline]
    fn wants_table(&self, _episode: u64) -> bool {
        false
    }
    /// The learner's table after `episode`, when [`Observer::wants_table`] said so.
    fn table(&mut self, _episode: u64, _q: &crate::qtable::QTable) {}
}

impl Observer for () {}

impl<F: FnMut(&Event)> Observer for F {
    fn observe(&mut self, event: &Event) {
        self(event)
    }
}

/// Two observers, both told everything; either can stop the run.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn observe(&mut self, event: &Event) {
        self.0.observe(event);
        self.1.observe(event);
    }
    #[inline]
    fn step(&mut self, experience: &Experience<'_>) {
        self.0.step(experience);
        self.1.step(experience);
    }
    fn should_stop(&self) -> bool {
        self.0.should_stop() || self.1.should_stop()
    }
    fn wants_table(&self, episode: u64) -> bool {
        self.0.wants_table(episode) || self.1.wants_table(episode)
    }
    fn table(&mut self, episode: u64, q: &crate::qtable::QTable) {
        if self.0.wants_table(episode) {
            self.0.table(episode, q);
        }
        if self.1.wants_table(episode) {
            self.1.table(episode, q);
        }
    }
}

/// An observer that may be absent.
impl<O: Observer> Observer for Option<O> {
    fn observe(&mut self, event: &Event) {
        if let Some(o) = self {
            o.observe(event)
        }
    }
    #[inline]
    fn step(&mut self, experience: &Experience<'_>) {
        if let Some(o) = self {
            o.step(experience)
        }
    }
    fn should_stop(&self) -> bool {
        self.as_ref().is_some_and(|o| o.should_stop())
    }
    fn wants_table(&self, episode: u64) -> bool {
        self.as_ref().is_some_and(|o| o.wants_table(episode))
    }
    fn table(&mut self, episode: u64, q: &crate::qtable::QTable) {
        if let Some(o) = self {
            o.table(episode, q)
        }
    }
}

/// A borrowed observer, to combine observers kept elsewhere: `(Also(&mut a), Also(&mut b))`.
pub struct Also<'a, O: ?Sized>(pub &'a mut O);

impl<O: Observer + ?Sized> Observer for Also<'_, O> {
    fn observe(&mut self, event: &Event) {
        self.0.observe(event)
    }
    #[inline]
    fn step(&mut self, experience: &Experience<'_>) {
        self.0.step(experience)
    }
    fn should_stop(&self) -> bool {
        self.0.should_stop()
    }
    fn wants_table(&self, episode: u64) -> bool {
        self.0.wants_table(episode)
    }
    fn table(&mut self, episode: u64, q: &crate::qtable::QTable) {
        self.0.table(episode, q)
    }
}
