//! Grading by execution: run a policy in an environment and add up the
//! reward it collects ("the reward given", in the course text), and
//! replaying a fixed list of actions. Both go through the one episode loop
//! ([`crate::driver::run_episodes`]): no action is taken in a terminal
//! state; `return += r`, `discounted += d * r; d *= gamma`.

use carrot_core::{Env, EpisodeStats, Event, Experience, Observer, Policy, TimeLimit};
use rand::Rng;

use crate::driver::{run_episodes, Acting, Agent, Budget, Run, RunError};

/// Statistics of an evaluation run. Field names are the JSON keys.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalReport {
    /// Mean undiscounted return.
    pub mean_return: f64,
    /// Sample standard deviation of the return.
    pub std_return: f64,
    /// Half-width of the normal-approximation 95% confidence interval of the mean.
    pub ci95: f64,
    /// Mean discounted return, with the environment's discount.
    pub mean_discounted_return: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Share of episodes that ended in a goal.
    pub goal_rate: f64,
    /// Number of episodes.
    pub episodes: u64,
}

/// Streaming statistics of episodes: an observer that adds up returns
/// (Welford's update keeps the variance exact for long runs).
#[derive(Debug, Clone, Default)]
pub struct ReturnStats {
    episodes: u64,
    sum: f64,
    sum_disc: f64,
    sum_len: f64,
    goals: u64,
    mean: f64,
    m2: f64,
}

impl ReturnStats {
    /// Count one episode; `goal` says whether it ended in a goal.
    pub fn add(&mut self, st: &EpisodeStats, goal: bool) {
        let ret = st.return_;
        self.sum += ret;
        self.sum_disc += st.discounted_return;
        self.sum_len += st.steps as f64;
        self.goals += goal as u64;
        self.episodes += 1;
        let delta = ret - self.mean;
        self.mean += delta / self.episodes as f64;
        self.m2 += delta * (ret - self.mean);
    }

    /// The report so far.
    pub fn report(&self) -> EvalReport {
        let episodes = self.episodes;
        let n = episodes.max(1) as f64;
        let std = if episodes > 1 { (self.m2 / (n - 1.0)).sqrt() } else { 0.0 };
        EvalReport {
            mean_return: self.sum / n,
            std_return: std,
            ci95: 1.96 * std / n.sqrt(),
            mean_discounted_return: self.sum_disc / n,
            mean_length: self.sum_len / n,
            goal_rate: self.goals as f64 / n,
            episodes,
        }
    }
}

struct Graded<G> {
    stats: ReturnStats,
    is_goal: G,
}

impl<G: Fn(usize, f64) -> bool> Observer for Graded<G> {
    fn observe(&mut self, event: &Event) {
        if let Event::Episode(st) = event {
            let goal = st.terminated && (self.is_goal)(st.final_state, st.final_reward);
            self.stats.add(st, goal);
        }
    }
}

/// Run `policy` for `run`'s episodes in `env`, under its time limit.
/// `is_goal(state, reward)` says whether a terminating transition into
/// `state` paying `reward` reached a goal.
pub fn evaluate<E, P, RA, RE, G>(
    env: &mut TimeLimit<E>,
    policy: &P,
    run: &Run,
    agent_rng: &mut RA,
    env_rng: &mut RE,
    is_goal: G,
) -> Result<EvalReport, RunError>
where
    E: Env,
    P: Policy,
    RA: Rng + ?Sized,
    RE: Rng + ?Sized,
    G: Fn(usize, f64) -> bool,
{
    evaluate_observed(env, policy, run, agent_rng, env_rng, is_goal, &mut ()).map(|(report, _)| report)
}

/// [`evaluate`], with an observer that sees every event and can stop the
/// run (an interrupt): the report covers the episodes that finished, and
/// the summary says why the run stopped.
pub fn evaluate_observed<E, P, RA, RE, G, O>(
    env: &mut TimeLimit<E>,
    policy: &P,
    run: &Run,
    agent_rng: &mut RA,
    env_rng: &mut RE,
    is_goal: G,
    observer: &mut O,
) -> Result<(EvalReport, crate::driver::RunSummary), RunError>
where
    E: Env,
    P: Policy,
    RA: Rng + ?Sized,
    RE: Rng + ?Sized,
    G: Fn(usize, f64) -> bool,
    O: Observer,
{
    evaluate_agent(env, &mut Acting(policy), run, agent_rng, env_rng, is_goal, observer)
}

/// [`evaluate_observed`] for any agent that acts and learns nothing (one
/// that keeps its own state between steps, as a belief-tracking agent does).
pub fn evaluate_agent<E, A, RA, RE, G, O>(
    env: &mut TimeLimit<E>,
    agent: &mut A,
    run: &Run,
    agent_rng: &mut RA,
    env_rng: &mut RE,
    is_goal: G,
    observer: &mut O,
) -> Result<(EvalReport, crate::driver::RunSummary), RunError>
where
    E: Env,
    A: Agent,
    RA: Rng + ?Sized,
    RE: Rng + ?Sized,
    G: Fn(usize, f64) -> bool,
    O: Observer,
{
    let mut graded = Graded { stats: ReturnStats::default(), is_goal };
    let mut both = (carrot_core::Also(&mut graded), carrot_core::Also(observer));
    let summary = run_episodes(env, agent, run, agent_rng, env_rng, &mut both)?;
    Ok((graded.stats.report(), summary))
}

/// What a replay saw: the state after the first reset, after each step and
/// after each reset, with each step's reward and flags.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Replay {
    /// States visited, resets included.
    pub states: Vec<usize>,
    /// Each step's reward.
    pub rewards: Vec<f64>,
    /// Each step's terminated flag.
    pub terminated: Vec<bool>,
    /// Each step's truncated flag.
    pub truncated: Vec<bool>,
}

impl Observer for Replay {
    fn step(&mut self, e: &Experience<'_>) {
        if e.t == 0 {
            self.states.push(e.state);
        }
        self.states.push(e.next_state);
        self.rewards.push(e.reward);
        self.terminated.push(e.terminated);
        self.truncated.push(e.truncated);
    }
}

/// Play a fixed action sequence, Gymnasium style: reset, then for each
/// action step and record the state; whenever the step terminated or was
/// truncated, reset (the RNG stream continues, as `env.reset()` without a
/// seed does) and record the start state, the last action's included.
///
/// With [`carrot_core::MdpEnv`] over one of carrot's Gymnasium models and
/// `carrot_core::rng::numpy_seeded(s)`, the states are those Gymnasium
/// visits after `env.reset(seed=s)` (time limits included).
pub fn replay_actions<E: Env, R: Rng + ?Sized>(
    env: &mut TimeLimit<E>,
    actions: &[usize],
    rng: &mut R,
) -> Result<Replay, RunError> {
    let mut replay = Replay::default();
    let mut agent_rng = carrot_core::seeded(0); // the script draws nothing
                                                // Every step is scripted: the agent is never asked.
    let run = Run { script: actions.to_vec(), ..Run::new(Budget::Steps(actions.len() as u64)) };
    if actions.is_empty() {
        let start = env.reset(rng).map_err(|source| RunError::Env { episode: 0, step: 0, source })?;
        replay.states.push(start.state);
        return Ok(replay);
    }
    let summary = run_episodes(
        env,
        &mut Acting(&carrot_core::RandomPolicy(env.spec().actions)),
        &run,
        &mut agent_rng,
        rng,
        &mut replay,
    )?;
    // The step budget marks the last step truncated; only a real end (a
    // terminal state or the time limit) resets the environment.
    let terminated = replay.terminated.last() == Some(&true);
    let timed_out = env.limit().is_some_and(|m| env.elapsed() >= u64::from(m));
    if terminated || timed_out {
        let start = env.reset(rng).map_err(|source| RunError::Env { episode: summary.episodes, step: 0, source })?;
        replay.states.push(start.state);
    } else if let Some(t) = replay.truncated.last_mut() {
        *t = false;
    }
    Ok(replay)
}
