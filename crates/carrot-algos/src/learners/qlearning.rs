//! Q-learning, exactly as the refresher defines it.
//!
//! ```text
//! initialise Q(s, a) = q0 for all s, a
//! for each episode:
//!     S <- reset()
//!     repeat:
//!         Z ~ U[0, 1);  A <- random action if Z < eps_t, else argmax_a Q(S, a)  (ties at random)
//!         R, S', terminated, truncated <- step(A)
//!         Q(S, A) <- Q(S, A) + alpha [R + gamma max_a Q(S', a) - Q(S, A)]
//!                    (no bootstrap term when S' is terminal; a truncation does bootstrap)
//!         S <- S'
//!     until terminated or truncated
//! ```
//! with `eps_t = max(eps_min, eps0 * decay^t)`, where `t` counts episodes by
//! default and steps with [`DecayPer::Step`].
//!
//! The learner holds only hyperparameters; the Q-table goes in and comes
//! out, so a run can be continued. Two random streams are passed in: one for
//! the agent (exploration, tie-breaking) and one for the environment, so
//! that an environment which draws no numbers (a remote program) leaves the
//! agent's choices unchanged.

use std::collections::HashMap;

use carrot_core::{Env, EnvError, EpisodeStats, Event, Observe, Observer, QTable, Schedule};
use rand::Rng;

/// What `t` in `eps_t` counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DecayPer {
    /// t = episodes finished (the default).
    #[default]
    Episode,
    /// t = steps taken.
    Step,
}

/// How long to learn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Budget {
    /// This many episodes.
    Episodes(u64),
    /// This many steps in all (the last episode may be cut short).
    Steps(u64),
}

/// Q-learning's hyperparameters.
#[derive(Debug, Clone, PartialEq)]
pub struct QLearning {
    /// α, the learning rate.
    pub learning_rate: f64,
    /// γ; `None` uses the environment's discount.
    pub discount: Option<f64>,
    /// ε's schedule.
    pub epsilon: Schedule,
    /// What ε's `t` counts.
    pub decay_per: DecayPer,
    /// The initial value of every Q(s, a).
    pub initial_q: f64,
    /// The length of the run.
    pub budget: Budget,
    /// A cap on steps per episode; reaching it truncates (bootstraps).
    pub max_episode_steps: Option<u64>,
    /// Learn over states or over percepts.
    pub observe: Observe,
    /// Actions forced at the first steps of the run (to replay a worked example).
    pub script: Vec<usize>,
}

impl Default for QLearning {
    fn default() -> Self {
        QLearning {
            learning_rate: 0.1,
            discount: None,
            epsilon: Schedule { start: 1.0, min: 0.05, decay: 0.99 },
            decay_per: DecayPer::Episode,
            initial_q: 0.0,
            budget: Budget::Episodes(1000),
            max_episode_steps: Some(1000),
            observe: Observe::State,
            script: Vec::new(),
        }
    }
}

/// Why a run failed.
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
    #[error("{0}")]
    Config(String),
    /// A scripted action out of range.
    #[error("scripted action {action} is out of range: the environment has actions 0..{actions}")]
    ScriptedAction {
        /// The action.
        action: usize,
        /// Number of actions.
        actions: usize,
    },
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
    /// Undiscounted return of each episode, in order.
    pub returns: Vec<f64>,
    /// Length of each episode.
    pub lengths: Vec<u64>,
    /// Episodes that ended by termination.
    pub terminated: u64,
    /// ε at the end.
    pub final_epsilon: f64,
}

/// Maps observed indices to rows of the table. Environments that cannot
/// count their states get rows as their observations appear.
enum Rows {
    Known,
    Growing(HashMap<usize, usize>),
}

impl Rows {
    /// The row of `obs`; an error when the environment reports an
    /// observation past the count it declared.
    #[inline]
    fn row(&mut self, obs: usize, q: &mut QTable, init: f64) -> Result<usize, EnvError> {
        match self {
            Rows::Known if obs < q.rows() => Ok(obs),
            Rows::Known => Err(EnvError::new(format!(
                "observation {obs} is out of range: the environment declared 0..{}",
                q.rows()
            ))),
            Rows::Growing(map) => Ok(*map.entry(obs).or_insert_with(|| q.push_row(obs.to_string(), init))),
        }
    }
}

impl QLearning {
    fn check(&self) -> Result<(), LearnError> {
        let bad = |m: String| Err(LearnError::Config(m));
        if !(self.learning_rate > 0.0 && self.learning_rate <= 1.0) {
            return bad(format!("the learning rate alpha must be in (0, 1], found {}", self.learning_rate));
        }
        if let Some(g) = self.discount {
            if !(0.0..=1.0).contains(&g) {
                return bad(format!("the discount gamma must be in [0, 1], found {g}"));
            }
        }
        let e = self.epsilon;
        if !(0.0..=1.0).contains(&e.start) || !(0.0..=1.0).contains(&e.min) || !(0.0..=1.0).contains(&e.decay) {
            return bad(format!(
                "epsilon, its minimum and its decay must be in [0, 1], found {}, {}, {}",
                e.start, e.min, e.decay
            ));
        }
        if !self.initial_q.is_finite() {
            return bad("the initial Q value must be finite".into());
        }
        Ok(())
    }

    /// Learn in `env`, starting from `initial` (or a table of
    /// [`QLearning::initial_q`]).
    pub fn learn<E, RA, RE, O>(
        &self,
        env: &mut E,
        initial: Option<QTable>,
        agent_rng: &mut RA,
        env_rng: &mut RE,
        observer: &mut O,
    ) -> Result<LearnOutcome, LearnError>
    where
        E: Env,
        RA: Rng + ?Sized,
        RE: Rng + ?Sized,
        O: Observer + ?Sized,
    {
        self.check()?;
        let spec = env.spec().clone();
        let na = spec.actions;
        if na == 0 {
            return Err(LearnError::Config("the environment has no actions".into()));
        }
        if let Some(&action) = self.script.iter().find(|&&a| a >= na) {
            return Err(LearnError::ScriptedAction { action, actions: na });
        }
        let gamma = self.discount.unwrap_or(spec.discount);
        let known = self.observe.count(&spec);
        let mut q = match initial {
            Some(q) => {
                let need = known.unwrap_or(q.rows());
                if q.actions() != na || q.rows() != need {
                    return Err(LearnError::Shape {
                        rows: q.rows(),
                        actions: q.actions(),
                        need_rows: need,
                        need_actions: na,
                    });
                }
                q
            }
            None => QTable::new(
                known.unwrap_or(0),
                na,
                self.initial_q,
                self.observe.names(&spec).to_vec(),
                spec.action_names.clone(),
            ),
        };
        let mut rows = match known {
            Some(_) => Rows::Known,
            None => Rows::Growing((0..q.rows()).map(|i| (i, i)).collect()),
        };
        let alpha = self.learning_rate;
        let mut out = LearnOutcome {
            q: QTable::new(0, 0, 0.0, vec![], vec![]),
            episodes: 0,
            steps: 0,
            returns: Vec::new(),
            lengths: Vec::new(),
            terminated: 0,
            final_epsilon: self.epsilon.value(0),
        };
        let (max_episodes, max_steps) = match self.budget {
            Budget::Episodes(n) => (n, u64::MAX),
            Budget::Steps(n) => (u64::MAX, n),
        };
        let mut script = self.script.iter().copied();
        while out.episodes < max_episodes && out.steps < max_steps {
            let episode = out.episodes;
            let start = match env.reset(env_rng) {
                Ok(s) => s,
                Err(source) => return Err(LearnError::Env { episode, step: 0, source, partial: Some(Box::new(q)) }),
            };
            let mut s = match rows.row(self.observe.of_reset(&start), &mut q, self.initial_q) {
                Ok(s) => s,
                Err(source) => return Err(LearnError::Env { episode, step: 0, source, partial: Some(Box::new(q)) }),
            };
            let (mut ret, mut disc_ret, mut discount_acc) = (0.0, 0.0, 1.0);
            let mut t = 0u64;
            let mut eps;
            let (terminated, truncated) = loop {
                eps = self.epsilon_at(episode, out.steps);
                let z: f64 = agent_rng.random();
                let a = match script.next() {
                    Some(a) => a,
                    None if z < eps => agent_rng.random_range(0..na),
                    None => q.greedy(s, agent_rng),
                };
                let stepped = env
                    .step(a, env_rng)
                    .and_then(|step| Ok((rows.row(self.observe.of_step(&step), &mut q, self.initial_q)?, step)));
                let (s2, step) = match stepped {
                    Ok(x) => x,
                    Err(source) => {
                        return Err(LearnError::Env { episode, step: t, source, partial: Some(Box::new(q)) })
                    }
                };
                t += 1;
                out.steps += 1;
                let bootstrap = if step.terminated { 0.0 } else { gamma * q.max(s2) };
                let cell = s * na + a;
                let values = q.values_mut();
                values[cell] += alpha * (step.reward + bootstrap - values[cell]);
                ret += step.reward;
                disc_ret += discount_acc * step.reward;
                discount_acc *= gamma;
                s = s2;
                let capped = self.max_episode_steps.is_some_and(|m| t >= m) || out.steps >= max_steps;
                if step.terminated || step.truncated || capped {
                    break (step.terminated, !step.terminated);
                }
            };
            out.episodes += 1;
            out.terminated += terminated as u64;
            out.returns.push(ret);
            out.lengths.push(t);
            out.final_epsilon = eps;
            observer.observe(&Event::Episode(EpisodeStats {
                episode,
                steps: t,
                total_steps: out.steps,
                return_: ret,
                discounted_return: disc_ret,
                epsilon: eps,
                terminated,
                truncated,
            }));
        }
        out.q = q;
        Ok(out)
    }

    /// ε for episode `episode` after `steps` steps.
    #[inline]
    pub fn epsilon_at(&self, episode: u64, steps: u64) -> f64 {
        match self.decay_per {
            DecayPer::Episode => self.epsilon.value(episode),
            DecayPer::Step => self.epsilon.value(steps),
        }
    }
}
