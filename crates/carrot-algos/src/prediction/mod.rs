//! Prediction: estimating the value `V^π` of a given policy from the
//! experience of following it (Sutton & Barto, chapters 5-7 and 12).
//!
//! A predictor is an update rule for a table of state values; the policy
//! acts. [`Predicting`] pairs the two as one [`Agent`] of the one episode
//! loop ([`crate::driver::run_episodes`]), so a prediction run is an
//! ordinary run: the same loop, time limit, random streams and observers as
//! a learning run. The estimate is shown to observers that ask
//! ([`carrot_core::Observer::wants_table`]) as a table of one column, `V`,
//! which is how the RMS error against the exact `V^π` is read every K
//! episodes.
//!
//! * [`td0`]: TD(0), `V(S) <- V(S) + α [R + γ V(S') - V(S)]`.
//! * [`nstep_td`]: n-step TD, `n` rewards and then `γ^n V(S_{t+n})`.
//! * [`mc`]: constant-α Monte Carlo, every-visit or first-visit.
//! * [`td_lambda`]: TD(λ) with accumulating (or replacing) traces, kept as
//!   a list of the active ones.
//!
//! Each is one file plus one line in [`registry`], as learners are. Every
//! rule bootstraps at a truncated step (a time limit) and never through a
//! terminated one; α is a [`Schedule`] (a constant, a decay, or
//! `visits:1`, the sample average, counted per state).
//!
//! ```
//! use carrot_algos::driver::{Budget, Run};
//! use carrot_algos::prediction::{predict, PredictSettings, TdZero};
//! use carrot_core::{seeded, MdpEnv, RandomPolicy};
//!
//! let m = carrot_envs::make("random-walk").unwrap();
//! let out = predict::<TdZero, _, _, _, _, _>(
//!     &PredictSettings { alpha: carrot_core::Schedule::constant(0.05), ..PredictSettings::default() },
//!     &RandomPolicy(2),
//!     &mut MdpEnv::timed(&m),
//!     &Run::new(Budget::Episodes(2000)),
//!     &mut seeded(0),
//!     &mut seeded(1),
//!     &mut (),
//! )
//! .unwrap();
//! // V(C) = 1/2 under the uniform random policy
//! assert!((out.values[3] - 0.5).abs() < 0.1, "{:?}", out.values);
//! ```

pub mod mc;
pub mod nstep_td;
pub mod registry;
pub mod td0;
pub mod td_lambda;

use carrot_core::{
    Env, EnvError, EnvSpec, EpisodeStats, Experience, Names, Observer, Policy, QTable, Schedule, ScheduleError,
    TimeLimit,
};
use rand::Rng;

use crate::driver::{Agent, Clock, Run, RunError, RunSummary};
use crate::learners::{SettingError, Traces, Visits, MAX_N};
use crate::step_size::{StepSize, TdErrors};

pub use mc::ConstantAlphaMc;
pub use nstep_td::NStepTd;
pub use registry::{with_predictor, PredictorInfo, WithPredictor, PREDICTORS};
pub use td0::TdZero;
pub use td_lambda::TdLambda;

/// The hyperparameters of every predictor; each reads the fields it needs
/// (the registry says which).
#[derive(Debug, Clone, PartialEq)]
pub struct PredictSettings {
    /// α, the step size (a schedule; `visits:1` is the sample average, counted per state).
    pub alpha: Schedule,
    /// γ; `None` uses the environment's discount.
    pub gamma: Option<f64>,
    /// The initial value of every V(s) (Example 6.2 starts from 0.5).
    pub initial_v: f64,
    /// n, the number of rewards of an n-step return.
    pub n: usize,
    /// λ of TD(λ).
    pub lambda: f64,
    /// How TD(λ)'s traces grow.
    pub traces: Traces,
    /// Which visits Monte Carlo averages.
    pub visits: Visits,
}

impl Default for PredictSettings {
    /// α 0.1, the environment's γ, V0 = 0, n 4, λ 0.9 with accumulating
    /// traces, every-visit Monte Carlo.
    fn default() -> PredictSettings {
        PredictSettings {
            alpha: Schedule::constant(0.1),
            gamma: None,
            initial_v: 0.0,
            n: 4,
            lambda: 0.9,
            traces: Traces::Accumulating,
            visits: Visits::Every,
        }
    }
}

/// Why a prediction run failed.
#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    /// A hyperparameter outside its range.
    #[error(transparent)]
    Config(#[from] SettingError),
    /// A schedule outside its range.
    #[error(transparent)]
    Schedule(#[from] ScheduleError),
    /// The initial value is not finite.
    #[error("the initial value V0 (--initial-v) must be finite, found {0}")]
    InitialV(f64),
    /// The environment cannot count its states (a table of values needs them).
    #[error("prediction needs an environment that counts its states")]
    Uncounted,
    /// No predictor has this name.
    #[error("unknown prediction algorithm '{name}': expected one of {known}")]
    UnknownAlgorithm {
        /// The name given.
        name: String,
        /// The names known.
        known: String,
    },
    /// The loop could not run, or the environment failed.
    #[error(transparent)]
    Run(#[from] RunError),
}

/// A prediction rule: an update of state values from the transitions of
/// an episode, built from [`PredictSettings`].
pub trait Predictor: Sized {
    /// Build for the environment `spec` (whose states it counts).
    fn build(settings: &PredictSettings, spec: &EnvSpec) -> Result<Self, PredictError>;
    /// An episode starts in `obs`.
    #[inline]
    fn start(&mut self, _clock: &Clock, _obs: usize) {}
    /// Learn from one transition (`clock` is the step's).
    fn update(&mut self, clock: &Clock, e: &Experience<'_>);
    /// The episode ended: fill in `alpha` and `mean_abs_td` of its statistics.
    fn finish(&mut self, stats: &mut EpisodeStats);
    /// The estimate as it stands, one value per state.
    fn values(&self) -> &[f64];
    /// The finished estimate.
    fn into_values(self) -> Vec<f64>;
}

/// The table of values and the settings every prediction rule shares: V,
/// γ, the step-size schedule with its visit counts per state, and the
/// episode's TD-error statistics.
#[derive(Debug, Clone)]
pub struct Values {
    /// V(s), one per state.
    pub v: Vec<f64>,
    /// γ in force.
    pub gamma: f64,
    alpha: StepSize,
    td: TdErrors,
}

impl Values {
    /// Check `s` and build the table for `spec`.
    pub fn new(s: &PredictSettings, spec: &EnvSpec) -> Result<Values, PredictError> {
        let (lo, hi) = s.alpha.range();
        if !(s.alpha.positive() && lo >= 0.0 && hi <= 1.0) {
            return Err(SettingError::Alpha { schedule: s.alpha, lo, hi }.into());
        }
        s.alpha.check("the step size alpha", 0.0, 1.0)?;
        let gamma = s.gamma.unwrap_or(spec.discount);
        if !(0.0..=1.0).contains(&gamma) {
            return Err(SettingError::Gamma(gamma).into());
        }
        if !s.initial_v.is_finite() {
            return Err(PredictError::InitialV(s.initial_v));
        }
        if s.n == 0 || s.n > MAX_N {
            return Err(SettingError::NTooLarge { n: s.n, max: MAX_N }.into());
        }
        if !(0.0..=1.0).contains(&s.lambda) {
            return Err(SettingError::Lambda(s.lambda).into());
        }
        // The states of a built model: its arrays are already this large.
        let states = spec.states.ok_or(PredictError::Uncounted)?;
        Ok(Values {
            v: vec![s.initial_v; states],
            gamma,
            alpha: StepSize::new(s.alpha, states),
            td: TdErrors::default(),
        })
    }

    /// α for an update of state `s`, counting the visit when α is counted per visit.
    #[inline(always)]
    pub fn alpha(&mut self, clock: &Clock, s: usize) -> f64 {
        self.alpha.next(clock, s)
    }

    /// α for state `p` at its visits so far (no visit counted).
    #[inline(always)]
    fn alpha_of(&self, clock: &Clock, p: usize) -> f64 {
        self.alpha.at(clock, p)
    }

    /// `V(s) += α(s) * delta`, recording |delta| for the episode's statistics.
    #[inline(always)]
    pub fn apply(&mut self, clock: &Clock, s: usize, delta: f64) {
        let alpha = self.alpha(clock, s);
        self.v[s] += alpha * delta;
        self.td(delta);
    }

    /// Record one TD error.
    #[inline(always)]
    pub fn td(&mut self, delta: f64) {
        self.td.record(delta);
    }

    /// The bootstrap value after `e`: `V(S')`, or 0 when the step terminated.
    #[inline(always)]
    pub fn next_value(&self, e: &Experience<'_>) -> f64 {
        if e.terminated {
            0.0
        } else {
            self.v[e.next_obs]
        }
    }

    /// Fill in the episode's α and mean |TD error|, and start counting afresh.
    pub fn finish(&mut self, stats: &mut EpisodeStats) {
        stats.epsilon = 0.0;
        stats.alpha = self.alpha.last();
        stats.mean_abs_td = self.td.take_mean();
    }
}

/// A policy acting and a predictor learning its values: the agent of a
/// prediction run. Its snapshot is the estimate as a table of one column, `V`.
pub struct Predicting<'p, P, L> {
    policy: &'p P,
    /// The rule learning V.
    pub learner: L,
    rows: Names,
    column: Names,
}

impl<'p, P: Policy, L: Predictor> Predicting<'p, P, L> {
    /// `learner` learning the values of `policy` in the environment `spec`.
    pub fn new(policy: &'p P, learner: L, spec: &EnvSpec) -> Predicting<'p, P, L> {
        Predicting { policy, learner, rows: spec.state_names.clone(), column: Names::new(vec!["V".into()]) }
    }
}

impl<P: Policy, L: Predictor> Agent for Predicting<'_, P, L> {
    #[inline]
    fn start<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, _rng: &mut R) {
        self.learner.start(clock, obs);
    }
    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, clock: &Clock, obs: usize, rng: &mut R) -> usize {
        self.policy.action(obs, clock.t as usize, rng)
    }
    #[inline]
    fn update<R: Rng + ?Sized>(&mut self, clock: &Clock, exp: &Experience<'_>, _rng: &mut R) {
        self.learner.update(clock, exp);
    }
    fn finish<R: Rng + ?Sized>(&mut self, _clock: &Clock, stats: &mut EpisodeStats, _rng: &mut R) {
        self.learner.finish(stats);
    }
    fn snapshot(&self) -> Option<QTable> {
        let v = self.learner.values();
        QTable::from_values(v.len(), 1, v.to_vec(), self.rows.clone(), self.column.clone()).ok()
    }
}

/// What a prediction run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Predicted {
    /// The estimate, one value per state.
    pub values: Vec<f64>,
    /// What the loop did.
    pub summary: RunSummary,
}

/// Drive `learner` with `policy` acting through `run` in `env`.
pub fn run_predictor<L, P, E, RA, RE, O>(
    learner: L,
    policy: &P,
    env: &mut TimeLimit<E>,
    run: &Run,
    agent_rng: &mut RA,
    env_rng: &mut RE,
    observer: &mut O,
) -> Result<Predicted, PredictError>
where
    L: Predictor,
    P: Policy,
    E: Env,
    RA: Rng + ?Sized,
    RE: Rng + ?Sized,
    O: Observer + ?Sized,
{
    let spec = env.spec().clone();
    if spec.states.is_none() {
        return Err(PredictError::Uncounted);
    }
    let mut agent = Predicting::new(policy, learner, &spec);
    let summary = crate::driver::run_episodes(env, &mut agent, run, agent_rng, env_rng, observer)?;
    Ok(Predicted { values: agent.learner.into_values(), summary })
}

/// Build the predictor `L` from `settings` and run it with `policy` acting.
pub fn predict<L, P, E, RA, RE, O>(
    settings: &PredictSettings,
    policy: &P,
    env: &mut TimeLimit<E>,
    run: &Run,
    agent_rng: &mut RA,
    env_rng: &mut RE,
    observer: &mut O,
) -> Result<Predicted, PredictError>
where
    L: Predictor,
    P: Policy,
    E: Env,
    RA: Rng + ?Sized,
    RE: Rng + ?Sized,
    O: Observer + ?Sized,
{
    let learner = L::build(settings, env.spec())?;
    run_predictor(learner, policy, env, run, agent_rng, env_rng, observer)
}

/// The environment failed: its episode and step (for callers that report it).
pub fn env_failure(e: &PredictError) -> Option<(u64, u64, &EnvError)> {
    match e {
        PredictError::Run(RunError::Env { episode, step, source }) => Some((*episode, *step, source)),
        _ => None,
    }
}

#[cfg(test)]
mod tests;
