//! Learners: algorithms that learn a Q-table from sampled experience.
//!
//! Each learner is an update rule in one file, an [`Agent`] that the one
//! episode loop ([`crate::driver::run_episodes`]) drives, plus one line in
//! [`registry`]. They share [`Settings`] (each reads the fields it needs)
//! and [`Tabular`], the table with its learning rate, discount and
//! exploration. A [`Simulation`] (the run object: an environment under its
//! time limit, a budget, one seed, observers) runs any of them, by type
//! ([`Simulation::learn`]) or by name ([`Simulation::learn_named`]).
//!
//! * [`q_learning`]: Q-learning, exactly the refresher's algorithm.
//! * [`sarsa`], [`expected_sarsa`]: on-policy TD control, sampled and expected.
//! * [`double_q`]: Double Q-learning.
//! * [`nstep_sarsa`], [`tree_backup`]: n-step SARSA and n-step Tree Backup.
//! * [`sarsa_lambda`], [`q_lambda`]: SARSA(λ) and Watkins's Q(λ).
//! * [`mc`]: first-visit and every-visit Monte Carlo control.
//! * [`dyna_q`]: Dyna-Q, planning from a learned model.
//! * [`tile`]: linear Q-learning and SARSA over tile coding (function
//!   approximation: the agent sees feature vectors; without them, tabular).
//! * [`offline`]: learning from a logged training set.
//!
//! # Adding a learner
//!
//! Write `learners/NAME.rs` with a struct holding a [`Tabular`] (and what
//! else the rule needs), implement [`Agent`] (`act`, `update`, `finish`)
//! and [`Learner`] (`build`, `table`, `into_table`), declare it here
//! (`pub mod NAME;` and its `pub use`), and add one line to the
//! `registry!` call in [`registry`]. The CLI's `--algorithm`, `carrot
//! compare`, the bench and the determinism test of every learner pick it
//! up from there (ARCHITECTURE.md, carrot-algos).

pub mod double_q;
pub mod dyna_q;
pub mod expected_sarsa;
pub mod explore;
pub mod mc;
pub mod nstep_sarsa;
pub mod offline;
pub mod q_lambda;
pub mod q_learning;
pub mod registry;
pub mod sarsa;
pub mod sarsa_lambda;
pub mod simulation;
pub mod tabular;
pub mod tile;
pub mod tree_backup;

use carrot_core::{
    Env, EnvError, EnvSpec, EpisodeStats, Event, Observe, Observer, QTable, ReturnCurve, Schedule, TimeLimit,
};
use rand::Rng;

pub use crate::driver::{Agent, Budget, Clock, Run, RunError, RunSummary, Stop};
pub use double_q::DoubleQ;
pub use dyna_q::DynaQ;
pub use expected_sarsa::ExpectedSarsa;
pub use explore::{Exploration, Explorer};
pub use mc::MonteCarlo;
pub use nstep_sarsa::NStepSarsa;
pub use q_lambda::QLambda;
pub use q_learning::QLearning;
pub use registry::{on_policy, with_learner, LearnerInfo, Learns, WithLearner, LEARNERS};
pub use sarsa::Sarsa;
pub use sarsa_lambda::SarsaLambda;
pub use simulation::{Simulation, DEFAULT_EPISODES};
pub use tabular::Tabular;
pub use tile::{TileCoded, TileQ, TileSarsa};
pub use tree_backup::TreeBackup;

/// How eligibility traces grow on a visit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Traces {
    /// `e(s, a) <- 1` (the default: stable with large α).
    #[default]
    Replacing,
    /// `e(s, a) <- e(s, a) + 1`.
    Accumulating,
}

/// Which visits of a pair Monte Carlo control averages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Visits {
    /// Only the first visit of the pair in each episode.
    First,
    /// Every visit (the default).
    #[default]
    Every,
}

/// The hyperparameters of every learner; each reads the fields it needs
/// (the registry says which).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// α, the learning rate (a schedule; `visits:1` is the sample average).
    pub alpha: Schedule,
    /// γ; `None` uses the environment's discount.
    pub gamma: Option<f64>,
    /// How actions are chosen while learning.
    pub exploration: Exploration,
    /// The initial value of every Q(s, a) (high values explore: optimistic initial values).
    pub initial_q: f64,
    /// n, the number of rewards of an n-step return.
    pub n: usize,
    /// λ of eligibility traces.
    pub lambda: f64,
    /// How traces grow.
    pub traces: Traces,
    /// Planning updates per real step (Dyna-Q).
    pub planning_steps: usize,
    /// Which visits Monte Carlo control averages.
    pub visits: Visits,
}

impl Default for Settings {
    /// α 0.1, the environment's γ, ε = max(0.05, 0.99^episode), Q0 = 0, n 4, λ 0.9
    /// with replacing traces, 5 planning steps, every-visit Monte Carlo.
    fn default() -> Settings {
        Settings {
            alpha: Schedule::constant(0.1),
            gamma: None,
            exploration: Exploration::EpsilonGreedy(Schedule::exponential(1.0, 0.99, 0.05)),
            initial_q: 0.0,
            n: 4,
            lambda: 0.9,
            traces: Traces::Replacing,
            planning_steps: 5,
            visits: Visits::Every,
        }
    }
}

/// Why learning failed.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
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
        /// The table as it was when the environment failed.
        partial: Option<Box<QTable>>,
    },
    /// The loop could not start (no actions, a bad script).
    #[error(transparent)]
    Run(RunError),
    /// The given Q-table does not fit the environment.
    #[error("the initial Q-table is {rows} x {actions}, the environment needs {need_rows} x {need_actions}")]
    Shape {
        /// Rows given.
        rows: usize,
        /// Actions given.
        actions: usize,
        /// Rows needed.
        need_rows: usize,
        /// Actions needed.
        need_actions: usize,
    },
    /// A hyperparameter outside its range.
    #[error(transparent)]
    Config(#[from] SettingError),
    /// A schedule outside its range.
    #[error(transparent)]
    Schedule(#[from] carrot_core::ScheduleError),
    /// No learner has this name.
    #[error("unknown algorithm '{name}': expected one of {known}")]
    UnknownAlgorithm {
        /// The name given.
        name: String,
        /// The names known.
        known: String,
    },
}

/// A learner: an [`Agent`] that keeps a Q-table and is built from [`Settings`].
pub trait Learner: Agent + Sized {
    /// Build for the environment `spec`, observed through `observe`,
    /// starting from `initial` (or a table of [`Settings::initial_q`]).
    fn build(
        settings: &Settings,
        spec: &EnvSpec,
        observe: Observe,
        initial: Option<QTable>,
    ) -> Result<Self, LearnError>;
    /// The table as it stands (what the learner would answer now).
    fn table(&self) -> QTable;
    /// The finished table.
    fn into_table(self) -> QTable {
        self.table()
    }
}

/// A learner's hyperparameter outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingError {
    /// γ outside [0, 1].
    #[error("the discount gamma must be in [0, 1], found {0}")]
    Gamma(f64),
    /// α's schedule reaches outside [0, 1].
    #[error("the learning rate alpha must be in [0, 1], found {}", alpha_found(.schedule, *.lo, *.hi))]
    Alpha {
        /// The schedule.
        schedule: carrot_core::Schedule,
        /// Its least value.
        lo: f64,
        /// Its greatest value.
        hi: f64,
    },
    /// UCB's c negative or not finite.
    #[error("the UCB bonus weight c must be >= 0, found {0}")]
    UcbC(f64),
    /// Q0 not finite.
    #[error("the initial Q value must be finite")]
    InitialQ,
    /// n of zero.
    #[error("n (--n) must be at least 1")]
    NZero,
    /// n past [`MAX_N`].
    #[error("n (--n) must be in 1..={max}, found {n}")]
    NTooLarge {
        /// The n given.
        n: usize,
        /// The cap.
        max: usize,
    },
    /// Dyna-Q's planning updates per step past [`MAX_PLANNING_STEPS`].
    #[error("planning_steps (--planning-steps) must be in 0..={max}, found {steps}")]
    PlanningStepsTooLarge {
        /// The count given.
        steps: usize,
        /// The cap.
        max: usize,
    },
    /// Softmax's uniform floor outside [0, 1].
    #[error("the softmax floor epsilon_floor (--epsilon-floor) must be in [0, 1], found {0}")]
    EpsilonFloor(f64),
    /// λ outside [0, 1].
    #[error("lambda must be in [0, 1], found {0}")]
    Lambda(f64),
    /// A learner that starts from its settings, given a table to start from.
    #[error("{0} starts from q0 (--initial-q), not from a Q-table")]
    NoInitialTable(&'static str),
}

fn alpha_found(schedule: &carrot_core::Schedule, lo: f64, hi: f64) -> String {
    if lo == hi {
        format!("{lo}")
    } else {
        format!("{schedule} (from {lo} to {hi})")
    }
}

/// The largest n of an n-step learner (`--n`): the window of pending
/// pairs holds at most n of them. Raise it here for longer returns; a
/// return that long is Monte Carlo control ([`mc`]) in all but name.
pub const MAX_N: usize = 1 << 16;

/// Check n against [`MAX_N`].
pub(crate) fn check_n(n: usize) -> Result<(), LearnError> {
    if n == 0 || n > MAX_N {
        return Err(SettingError::NTooLarge { n, max: MAX_N }.into());
    }
    Ok(())
}

/// The most planning updates Dyna-Q makes per real step
/// (`--planning-steps`): one step's work stays bounded, so that a run stops
/// within a second of being asked (the episode loop asks every 1,024 steps).
pub const MAX_PLANNING_STEPS: usize = 10_000;

/// Check Dyna-Q's planning steps against [`MAX_PLANNING_STEPS`].
pub(crate) fn check_planning_steps(steps: usize) -> Result<(), LearnError> {
    if steps > MAX_PLANNING_STEPS {
        return Err(SettingError::PlanningStepsTooLarge { steps, max: MAX_PLANNING_STEPS }.into());
    }
    Ok(())
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnOutcome {
    /// The learned table.
    pub q: QTable,
    /// Episodes run (the last one may have been cut short by a step budget).
    pub episodes: u64,
    /// Steps taken.
    pub steps: u64,
    /// The episodes' undiscounted returns: the last 100 and a learning
    /// curve, in memory that does not grow with the episodes.
    pub returns: ReturnCurve,
    /// Episodes that ended by termination.
    pub terminated: u64,
    /// ε (or the exploration parameter) at the end.
    pub final_epsilon: f64,
    /// Why the run stopped.
    pub stop: Stop,
}

/// Counts each episode's return, and passes everything on.
struct Record<'o, O: ?Sized> {
    inner: &'o mut O,
    returns: ReturnCurve,
    last_epsilon: Option<f64>,
}

impl<O: Observer + ?Sized> Observer for Record<'_, O> {
    fn observe(&mut self, event: &Event) {
        if let Event::Episode(EpisodeStats { return_, epsilon, .. }) = *event {
            self.returns.push(return_);
            self.last_epsilon = Some(epsilon);
        }
        self.inner.observe(event);
    }
    #[inline(always)]
    fn step(&mut self, e: &carrot_core::Experience<'_>) {
        self.inner.step(e);
    }
    fn should_stop(&self) -> bool {
        self.inner.should_stop()
    }
    fn wants_table(&self, episode: u64) -> bool {
        self.inner.wants_table(episode)
    }
    fn table(&mut self, episode: u64, q: &QTable) {
        self.inner.table(episode, q)
    }
}

/// A learner as the loop drives it: everything delegated, and its table
/// shown to observers that ask.
struct Learning<L>(L);

impl<L: Learner> Agent for Learning<L> {
    #[inline(always)]
    fn start<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) {
        self.0.start(clock, obs, rng)
    }
    #[inline(always)]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.0.act(clock, obs, rng)
    }
    #[inline(always)]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, exp: &carrot_core::Experience<'_>, rng: &mut R) {
        self.0.update(clock, exp, rng)
    }
    #[inline(always)]
    fn finish<R: Rng + ?Sized>(&mut self, clock: &Clock, stats: &mut EpisodeStats, rng: &mut R) {
        self.0.finish(clock, stats, rng)
    }
    fn rows(&self) -> Option<usize> {
        self.0.rows()
    }
    fn add_row(&mut self, name: String) {
        self.0.add_row(name)
    }
    fn snapshot(&self) -> Option<QTable> {
        Some(self.0.table())
    }
    fn bind_features(&mut self, space: Option<&carrot_core::FeatureSpace>) -> Result<(), carrot_core::FeatureError> {
        self.0.bind_features(space)
    }
    #[inline]
    fn feature_buffer(&mut self) -> Option<&mut [f64]> {
        self.0.feature_buffer()
    }
}

/// Drive `learner` through `run` in `env` (under its time limit) and
/// collect the outcome: one stretch of a [`Session`], what
/// [`Simulation::learn`] runs. On an environment failure the error carries
/// the table as it was.
pub fn run_learner<L, E, RA, RE, O>(
    learner: L,
    env: &mut TimeLimit<E>,
    run: &Run,
    agent_rng: &mut RA,
    env_rng: &mut RE,
    observer: &mut O,
) -> Result<LearnOutcome, LearnError>
where
    L: Learner,
    E: Env,
    RA: Rng + ?Sized,
    RE: Rng + ?Sized,
    O: Observer + ?Sized,
{
    let mut session = Session::new(learner);
    session.run(env, run, agent_rng, env_rng, observer)?;
    Ok(session.finish())
}

/// A learning run in stretches: each [`run`](Session::run) goes on where
/// the last one stopped (the same learner, its clock counting on), in the
/// same environment or another one, such as a pass from other starts that
/// covers what the first stretch left unvisited. [`run_learner`] is one
/// stretch.
pub struct Session<L> {
    learning: Learning<L>,
    done: RunSummary,
    returns: ReturnCurve,
    last_epsilon: Option<f64>,
}

impl<L: Learner> Session<L> {
    /// A run of `learner` that has not started.
    pub fn new(learner: L) -> Session<L> {
        Session {
            learning: Learning(learner),
            done: RunSummary::default(),
            returns: ReturnCurve::new(),
            last_epsilon: None,
        }
    }

    /// What the run has done so far.
    pub fn done(&self) -> RunSummary {
        self.done
    }

    /// The returns of the episodes so far.
    pub fn returns(&self) -> &ReturnCurve {
        &self.returns
    }

    /// Go on through `run` in `env`: `run.budget` counts the stretches
    /// before this one in (see [`crate::driver::run_episodes_from`]). On an
    /// environment failure the error carries the table as it was.
    pub fn run<E, RA, RE, O>(
        &mut self,
        env: &mut TimeLimit<E>,
        run: &Run,
        agent_rng: &mut RA,
        env_rng: &mut RE,
        observer: &mut O,
    ) -> Result<RunSummary, LearnError>
    where
        E: Env,
        RA: Rng + ?Sized,
        RE: Rng + ?Sized,
        O: Observer + ?Sized,
    {
        let mut rec =
            Record { inner: observer, returns: std::mem::take(&mut self.returns), last_epsilon: self.last_epsilon };
        let result =
            crate::driver::run_episodes_from(self.done, env, &mut self.learning, run, agent_rng, env_rng, &mut rec);
        (self.returns, self.last_epsilon) = (rec.returns, rec.last_epsilon);
        match result {
            Ok(s) => {
                self.done = s;
                Ok(s)
            }
            Err(RunError::Env { episode, step, source }) => {
                Err(LearnError::Env { episode, step, source, partial: Some(Box::new(self.learning.0.table())) })
            }
            Err(e) => Err(LearnError::Run(e)),
        }
    }

    /// The table as it stands.
    pub fn table(&self) -> QTable {
        self.learning.0.table()
    }

    /// The outcome of the whole run.
    pub fn finish(self) -> LearnOutcome {
        let s = self.done;
        LearnOutcome {
            q: self.learning.0.into_table(),
            episodes: s.episodes,
            steps: s.steps,
            returns: self.returns,
            terminated: s.terminated,
            final_epsilon: self.last_epsilon.unwrap_or(0.0),
            stop: s.stop,
        }
    }
}
