//! The one episode loop. Everything that acts in an environment runs
//! through [`run_episodes`]: learners, greedy evaluation, logging a
//! behaviour policy, scripted rollouts and trajectory replays.
//!
//! The loop is POMDPs.jl's simulation loop with Gymnasium's flags:
//!
//! ```text
//! while the budget lasts and the observer does not ask to stop:
//!     S <- reset();  agent.start(S)
//!     repeat:
//!         A <- the next scripted action, else agent.act(S)
//!         R, S', terminated, truncated <- step(A)      (the TimeLimit truncates)
//!         agent.update(S, A, R, S', terminated, truncated);  observer.step(...)
//!         return += R;  discounted += d * R;  d *= gamma
//!         S <- S'
//!     until terminated or truncated
//!     agent.finish(stats);  observer.observe(Episode(stats))
//! ```
//!
//! No action is taken in a terminal state. A step budget that runs out in
//! the middle of an episode ends it there, marked truncated (the agent
//! bootstraps, as at a time limit). The observer is asked whether to stop
//! between episodes and every [`STOP_CHECK_EVERY`] steps inside one, so
//! that an endless episode stops too. The environment is a [`TimeLimit`], the
//! one place where time limits truncate.
//!
//! An [`Agent`] holds what it learns and its hyperparameters; the loop holds
//! the clock. The agent's random stream and the environment's are separate,
//! so that an environment which draws nothing (a remote program) leaves the
//! agent's choices unchanged.

use std::collections::HashMap;

use carrot_core::{
    Env, EnvError, EpisodeStats, Event, Experience, FeatureError, FeatureSpace, Observe, Observer, TimeLimit,
};
use rand::Rng;

/// How often, in steps, the loop asks its observer inside an episode
/// whether to stop (it also asks between episodes). A run stopped there
/// ends in the middle of the episode: the episode is not finished (no
/// [`Agent::finish`], no [`Event::Episode`]) and the summary counts its
/// steps but not it.
pub const STOP_CHECK_EVERY: u64 = 1024;

/// Where the loop is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Clock {
    /// The episode, from 0.
    pub episode: u64,
    /// Steps taken in this episode before the current one.
    pub t: u64,
    /// Steps taken in the whole run before the current one.
    pub total_steps: u64,
}

/// Something that acts in an environment and, perhaps, learns from it.
///
/// Observations are table rows: the loop maps the environment's states (or
/// percepts) to rows and checks them. Only [`Agent::act`] is required; a
/// fixed policy needs nothing else.
///
/// An agent that generalises across states (function approximation) also
/// sees each observation's feature vector: it is told the environment's
/// [`FeatureSpace`] once per run ([`Agent::bind_features`]) and hands the
/// loop a buffer ([`Agent::feature_buffer`]), which the loop fills with
/// [`Env::features`] after the reset (before [`Agent::start`]) and after
/// every step (before [`Agent::update`]). Both have defaults that do
/// nothing, so an agent of indices is run exactly as before.
pub trait Agent {
    /// An episode starts in observation `obs`.
    #[inline]
    fn start<R: Rng + ?Sized>(&mut self, _clock: &Clock, _obs: usize, _rng: &mut R) {}
    /// The action to take in observation `obs`.
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize;
    /// Learn from one transition (`clock` is the step's, before it was counted).
    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, _clock: &Clock, _exp: &Experience<'_>, _rng: &mut R) {}
    /// The episode ended: finish what needs the whole episode, and fill in
    /// `epsilon`, `alpha` and `mean_abs_td` of its statistics.
    #[inline]
    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, _stats: &mut EpisodeStats, _rng: &mut R) {}
    /// The number of rows the agent's table has, for environments that
    /// cannot count their states (`None`: the agent keeps no table).
    fn rows(&self) -> Option<usize> {
        None
    }
    /// A new observation appeared: add a row named `name` (environments
    /// that cannot count their states).
    fn add_row(&mut self, _name: String) {}
    /// The table as it stands, for an observer that asks to see it
    /// ([`Observer::wants_table`]); `None` for an agent that keeps none.
    fn snapshot(&self) -> Option<carrot_core::QTable> {
        None
    }
    /// Before the first episode of a run: the environment's feature space
    /// (`None` when it shows only indices). An agent that sees features
    /// sizes itself here (once: binding again to the same space keeps what
    /// it learned); the default ignores it.
    fn bind_features(&mut self, _space: Option<&FeatureSpace>) -> Result<(), FeatureError> {
        Ok(())
    }
    /// Where the loop writes the features of each new observation (`None`,
    /// the default: the agent sees only indices). After a reset the buffer
    /// holds the start's features when [`Agent::start`] is called; after a
    /// step, the next observation's when [`Agent::update`] is called.
    #[inline]
    fn feature_buffer(&mut self) -> Option<&mut [f64]> {
        None
    }
}

/// How long to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Budget {
    /// This many episodes.
    Episodes(u64),
    /// This many steps in all (the last episode may be cut short).
    Steps(u64),
}

impl Budget {
    /// The episode count, when the budget is one.
    pub fn episodes(self) -> Option<u64> {
        match self {
            Budget::Episodes(n) => Some(n),
            Budget::Steps(_) => None,
        }
    }
}

/// The loop's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// How long to run.
    pub budget: Budget,
    /// Whether the agent sees states or percepts.
    pub observe: Observe,
    /// Actions forced at the first steps of the run (to replay a worked
    /// example); a scripted step asks nothing of the agent.
    pub script: Vec<usize>,
    /// The discount of the statistics' discounted return (`None`: the environment's).
    pub discount: Option<f64>,
    /// Exploring starts: the first action of every episode is uniformly
    /// random (from the agent's stream), whatever the agent would choose.
    pub exploring_starts: bool,
}

impl Run {
    /// `budget`, over states, no script, the environment's discount.
    pub fn new(budget: Budget) -> Run {
        Run { budget, observe: Observe::State, script: Vec::new(), discount: None, exploring_starts: false }
    }
    /// Over `observe`.
    pub fn observing(mut self, observe: Observe) -> Run {
        self.observe = observe;
        self
    }
    /// With the discount `discount` for the statistics.
    pub fn discounted(mut self, discount: f64) -> Run {
        self.discount = Some(discount);
        self
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stop {
    /// The budget was spent.
    #[default]
    Budget,
    /// The observer asked to stop (an interrupt, a failed write).
    Observer,
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunSummary {
    /// Episodes run (the last one may have been cut short by a step budget).
    pub episodes: u64,
    /// Steps taken.
    pub steps: u64,
    /// Episodes that ended by termination.
    pub terminated: u64,
    /// Why it stopped.
    pub stop: Stop,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The environment failed.
    #[error("environment failed during episode {episode}, step {step}: {source}")]
    Env {
        /// Episode number.
        episode: u64,
        /// Step within the episode.
        step: u64,
        /// The failure.
        #[source]
        source: EnvError,
    },
    /// The environment has no actions.
    #[error("the environment has no actions")]
    NoActions,
    /// The agent cannot use the environment's features.
    #[error("the agent cannot use the environment's features: {0}")]
    Features(#[source] FeatureError),
    /// A scripted action out of range.
    #[error("scripted action {action} is out of range: the environment has actions 0..{actions}")]
    ScriptedAction {
        /// The action.
        action: usize,
        /// Number of actions.
        actions: usize,
    },
}

/// Maps observed indices to rows of the agent's table.
enum Rows {
    /// The environment declared `n` observations: rows are observations.
    Known(usize),
    /// The environment cannot count its states, and the agent keeps a
    /// table: rows are added as observations appear.
    Growing(HashMap<usize, usize>),
    /// Rows are observations, unchecked (a policy that handles any index).
    Identity,
}

impl Rows {
    #[inline(always)]
    fn row<A: Agent>(&mut self, obs: usize, agent: &mut A) -> Result<usize, EnvError> {
        match self {
            Rows::Known(n) if obs < *n => Ok(obs),
            Rows::Known(n) => {
                Err(EnvError::new(format!("observation {obs} is out of range: the environment declared 0..{n}")))
            }
            Rows::Identity => Ok(obs),
            Rows::Growing(map) => {
                let next = map.len();
                Ok(*map.entry(obs).or_insert_with(|| {
                    agent.add_row(obs.to_string());
                    next
                }))
            }
        }
    }
}

/// Run `agent` in `env` for `run.budget`, reporting every transition and
/// episode to `observer`. See the module documentation for the loop.
pub fn run_episodes<E, A, RA, RE, O>(
    env: &mut TimeLimit<E>,
    agent: &mut A,
    run: &Run,
    agent_rng: &mut RA,
    env_rng: &mut RE,
    observer: &mut O,
) -> Result<RunSummary, RunError>
where
    E: Env,
    A: Agent,
    RA: Rng + ?Sized,
    RE: Rng + ?Sized,
    O: Observer + ?Sized,
{
    run_episodes_from(RunSummary::default(), env, agent, run, agent_rng, env_rng, observer)
}

/// Go on with a run that has done `done`: the clock counts on from its
/// episodes and steps, `run.budget` counts them in (a budget of 300
/// episodes after 200 runs 100 more), and the summary returned covers the
/// whole run. The environment may be another one (a run that goes on from
/// other starts); the agent is the same.
pub fn run_episodes_from<E, A, RA, RE, O>(
    done: RunSummary,
    env: &mut TimeLimit<E>,
    agent: &mut A,
    run: &Run,
    agent_rng: &mut RA,
    env_rng: &mut RE,
    observer: &mut O,
) -> Result<RunSummary, RunError>
where
    E: Env,
    A: Agent,
    RA: Rng + ?Sized,
    RE: Rng + ?Sized,
    O: Observer + ?Sized,
{
    let spec = env.spec();
    let na = spec.actions;
    if na == 0 {
        return Err(RunError::NoActions);
    }
    if let Some(&action) = run.script.iter().find(|&&a| a >= na) {
        return Err(RunError::ScriptedAction { action, actions: na });
    }
    agent.bind_features(env.feature_space()).map_err(RunError::Features)?;
    let gamma = run.discount.unwrap_or(spec.discount);
    let mut rows = match (run.observe.count(spec), agent.rows()) {
        (Some(n), _) => Rows::Known(n),
        (None, Some(have)) => Rows::Growing((0..have).map(|i| (i, i)).collect()),
        (None, None) => Rows::Identity,
    };
    let (max_episodes, max_steps) = match run.budget {
        Budget::Episodes(n) => (n, u64::MAX),
        Budget::Steps(n) => (u64::MAX, n),
    };
    let mut script = run.script.iter().copied();
    let mut summary = RunSummary { stop: Stop::Budget, ..done };
    while summary.episodes < max_episodes && summary.steps < max_steps {
        if observer.should_stop() {
            summary.stop = Stop::Observer;
            break;
        }
        let episode = summary.episodes;
        let fail = |step, source| RunError::Env { episode, step, source };
        let start = env.reset(env_rng).map_err(|e| fail(0, e))?;
        let mut obs = rows.row(run.observe.of_reset(&start), agent).map_err(|e| fail(0, e))?;
        if let Some(buf) = agent.feature_buffer() {
            env.features(buf);
        }
        let mut state = start.state;
        let mut clock = Clock { episode, t: 0, total_steps: summary.steps };
        agent.start(&clock, obs, agent_rng);
        let (mut ret, mut disc, mut d) = (0.0, 0.0, 1.0);
        let (terminated, truncated, last_reward) = loop {
            let action = match script.next() {
                Some(a) => a,
                None if run.exploring_starts && clock.t == 0 => agent_rng.random_range(0..na),
                None => agent.act(&clock, obs, agent_rng),
            };
            let step = env.step(action, env_rng).map_err(|e| fail(clock.t, e))?;
            let next_obs = rows.row(run.observe.of_step(&step), agent).map_err(|e| fail(clock.t, e))?;
            if let Some(buf) = agent.feature_buffer() {
                env.features(buf);
            }
            let cut = summary.steps + 1 >= max_steps;
            let exp = Experience {
                episode,
                t: clock.t,
                state,
                obs,
                action,
                reward: step.reward,
                next_state: step.state,
                next_obs,
                percept: step.percept,
                terminated: step.terminated,
                truncated: !step.terminated && (step.truncated || cut),
                text: env.text(),
            };
            agent.update(&clock, &exp, agent_rng);
            observer.step(&exp);
            summary.steps += 1;
            clock.t += 1;
            clock.total_steps = summary.steps;
            ret += step.reward;
            disc += d * step.reward;
            d *= gamma;
            state = step.state;
            obs = next_obs;
            if exp.terminated || exp.truncated {
                break (exp.terminated, exp.truncated, step.reward);
            }
            // Inside an episode too, the observer may stop the run (an
            // endless episode, a slow step): asked every STOP_CHECK_EVERY steps.
            if clock.t.is_multiple_of(STOP_CHECK_EVERY) && observer.should_stop() {
                summary.stop = Stop::Observer;
                return Ok(summary);
            }
        };
        summary.episodes += 1;
        summary.terminated += terminated as u64;
        let mut stats = EpisodeStats {
            episode,
            steps: clock.t,
            total_steps: summary.steps,
            return_: ret,
            discounted_return: disc,
            epsilon: 0.0,
            alpha: 0.0,
            mean_abs_td: 0.0,
            terminated,
            truncated,
            final_state: state,
            final_reward: last_reward,
        };
        agent.finish(&clock, &mut stats, agent_rng);
        observer.observe(&Event::Episode(stats));
        if observer.wants_table(episode) {
            if let Some(q) = agent.snapshot() {
                observer.table(episode, &q);
            }
        }
    }
    Ok(summary)
}

/// A fixed [`carrot_core::Policy`] as an agent: it acts and learns nothing.
#[derive(Debug, Clone, Copy)]
pub struct Acting<'a, P>(pub &'a P);

impl<P: carrot_core::Policy> Agent for Acting<'_, P> {
    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.0.action(obs, clock.t as usize, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use carrot_core::{seeded, MdpBuilder, MdpEnv, OutcomeSpec, RandomPolicy};

    /// One state that pays 1 per step and never ends, under a time limit of 3.
    fn endless() -> carrot_core::Mdp {
        let mut b = MdpBuilder::new(1, 2);
        b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 1.0)).outcome(0, 1, OutcomeSpec::new(0, 1.0, 1.0));
        b.max_steps(Some(3)).discount(0.5);
        b.build().unwrap()
    }

    #[test]
    fn the_time_limit_ends_every_episode_as_truncated_and_the_returns_add_up() {
        let m = endless();
        let mut env = MdpEnv::timed(&m);
        let mut episodes = Vec::new();
        let mut obs = |e: &Event| {
            if let Event::Episode(s) = e {
                episodes.push(*s)
            }
        };
        let run = Run::new(Budget::Episodes(4));
        let s = run_episodes(&mut env, &mut Acting(&RandomPolicy(2)), &run, &mut seeded(0), &mut seeded(1), &mut obs)
            .unwrap();
        assert_eq!((s.episodes, s.steps, s.terminated, s.stop), (4, 12, 0, Stop::Budget));
        for st in &episodes {
            assert!(st.truncated && !st.terminated);
            assert_eq!((st.steps, st.return_, st.discounted_return), (3, 3.0, 1.75));
        }
    }

    #[test]
    fn a_step_budget_cuts_the_last_episode_as_truncated() {
        let m = endless();
        let mut env = MdpEnv::timed(&m);
        let mut last = None;
        let mut obs = |e: &Event| {
            if let Event::Episode(s) = e {
                last = Some(*s)
            }
        };
        let s = run_episodes(
            &mut env,
            &mut Acting(&RandomPolicy(2)),
            &Run::new(Budget::Steps(4)),
            &mut seeded(0),
            &mut seeded(1),
            &mut obs,
        )
        .unwrap();
        assert_eq!((s.episodes, s.steps), (2, 4));
        let last = last.unwrap();
        assert_eq!(last.steps, 1);
        assert!(last.truncated);
    }

    #[test]
    fn scripted_actions_out_of_range_and_no_actions_are_errors() {
        let m = endless();
        let mut env = MdpEnv::timed(&m);
        let run = Run { script: vec![5], ..Run::new(Budget::Steps(1)) };
        let e = run_episodes(&mut env, &mut Acting(&RandomPolicy(2)), &run, &mut seeded(0), &mut seeded(1), &mut ())
            .unwrap_err();
        assert!(matches!(e, RunError::ScriptedAction { action: 5, actions: 2 }), "{e}");
    }

    /// A walk on 0..3 whose features are the position times 10: `reset` at 0,
    /// every step +1, terminating at 3.
    struct Walk {
        spec: carrot_core::EnvSpec,
        space: FeatureSpace,
        at: usize,
    }

    impl Env for Walk {
        fn spec(&self) -> &carrot_core::EnvSpec {
            &self.spec
        }
        fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> Result<carrot_core::Reset, EnvError> {
            self.at = 0;
            Ok(carrot_core::Reset { state: 0, percept: None })
        }
        fn step<R: Rng + ?Sized>(&mut self, _a: usize, _rng: &mut R) -> Result<carrot_core::Step, EnvError> {
            self.at += 1;
            Ok(carrot_core::Step {
                state: self.at,
                percept: None,
                reward: 1.0,
                terminated: self.at == 3,
                truncated: false,
            })
        }
        fn feature_space(&self) -> Option<&FeatureSpace> {
            Some(&self.space)
        }
        fn features(&self, out: &mut [f64]) {
            out[0] = 10.0 * self.at as f64;
        }
    }

    /// Records the features it is shown at each start and update.
    #[derive(Default)]
    struct Seer {
        dims: Option<usize>,
        buf: Vec<f64>,
        seen: Vec<(&'static str, f64)>,
    }

    impl Agent for Seer {
        fn start<R: Rng + ?Sized>(&mut self, _c: &Clock, _obs: usize, _rng: &mut R) {
            self.seen.push(("start", self.buf[0]));
        }
        fn act<R: Rng + ?Sized>(&mut self, _c: &Clock, _obs: usize, _rng: &mut R) -> usize {
            0
        }
        fn update<R: Rng + ?Sized>(&mut self, _c: &Clock, _e: &Experience<'_>, _rng: &mut R) {
            self.seen.push(("update", self.buf[0]));
        }
        fn bind_features(&mut self, space: Option<&FeatureSpace>) -> Result<(), FeatureError> {
            let space = space.ok_or(FeatureError::Uncounted)?;
            self.dims = Some(space.dims());
            self.buf = vec![f64::NAN; space.dims()];
            Ok(())
        }
        fn feature_buffer(&mut self) -> Option<&mut [f64]> {
            Some(&mut self.buf)
        }
    }

    #[test]
    fn an_agent_that_asks_for_features_sees_the_start_and_each_next_observation() {
        let spec = carrot_core::EnvSpec {
            states: Some(4),
            actions: 1,
            percepts: None,
            state_names: Vec::new().into(),
            action_names: Vec::new().into(),
            percept_names: Vec::new().into(),
            discount: 1.0,
            max_steps: None,
        };
        let space = FeatureSpace { names: vec!["x".into()], low: vec![0.0], high: vec![30.0], unit: vec![10.0] };
        let mut env = TimeLimit::new(Walk { spec, space, at: 0 });
        let mut seer = Seer::default();
        run_episodes(&mut env, &mut seer, &Run::new(Budget::Episodes(1)), &mut seeded(0), &mut seeded(1), &mut ())
            .unwrap();
        assert_eq!(seer.dims, Some(1));
        assert_eq!(seer.seen, vec![("start", 0.0), ("update", 10.0), ("update", 20.0), ("update", 30.0)]);
        // An environment without features is refused by an agent that needs them, before any step.
        let m = endless();
        let e = run_episodes(
            &mut MdpEnv::timed(&m),
            &mut Seer::default(),
            &Run::new(Budget::Episodes(1)),
            &mut seeded(0),
            &mut seeded(1),
            &mut (),
        )
        .unwrap_err();
        assert!(matches!(e, RunError::Features(FeatureError::Uncounted)), "{e}");
    }

    /// Asks to stop once it has seen `after` steps.
    struct StopAfter {
        after: u64,
        seen: u64,
    }

    impl Observer for StopAfter {
        fn step(&mut self, _: &Experience<'_>) {
            self.seen += 1;
        }
        fn should_stop(&self) -> bool {
            self.seen >= self.after
        }
    }

    #[test]
    fn an_endless_episode_stops_within_stop_check_every_steps_of_the_observer_asking() {
        let mut b = MdpBuilder::new(1, 2);
        b.outcome(0, 0, OutcomeSpec::new(0, 1.0, 1.0)).outcome(0, 1, OutcomeSpec::new(0, 1.0, 1.0));
        let m = b.build().unwrap();
        let mut env = MdpEnv::timed(&m);
        let mut observer = StopAfter { after: 3000, seen: 0 };
        let run = Run::new(Budget::Episodes(1));
        let s =
            run_episodes(&mut env, &mut Acting(&RandomPolicy(2)), &run, &mut seeded(0), &mut seeded(1), &mut observer)
                .unwrap();
        assert_eq!(s.stop, Stop::Observer);
        assert_eq!(s.episodes, 0, "the episode stopped in the middle is not counted");
        assert_eq!(s.steps, 3 * STOP_CHECK_EVERY, "asked at the first multiple of STOP_CHECK_EVERY past 3000");
    }
}
