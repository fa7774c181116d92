//! The run object: one learning run as a value that is built, then run.
//!
//! A [`Simulation`] holds the environment under its one time limit, the
//! loop's [`Run`] (budget, observation, first actions, starts), the two
//! random streams split from one seed ([`carrot_core::rng::streams`]), an
//! observer and an optional starting table. [`Simulation::learn`] builds a
//! learner of a type and runs it; [`Simulation::learn_named`] does the same
//! for a learner's registry name. The loop is compiled for each learner
//! (no dynamic dispatch in the hot loop).
//!
//! ```
//! use carrot_algos::learners::{QLearning, Settings, Simulation};
//! use carrot_core::MdpEnv;
//!
//! let m = carrot_envs::delivery::delivery_grid();
//! let out = Simulation::new(MdpEnv::new(&m)).seed(7).episodes(500).learn::<QLearning>(&Settings::default())?;
//! assert_eq!(out.episodes, 500);
//! assert!([1, 3].contains(&out.q.greedy_first(0))); // down or right from s1: both are optimal
//! # Ok::<(), carrot_algos::learners::LearnError>(())
//! ```

use carrot_core::rng::{streams, EnvStream};
use carrot_core::{CarrotRng, Env, Observe, Observer, QTable, TimeLimit};

use super::registry::{with_learner, WithLearner};
use super::{run_learner, Budget, LearnError, LearnOutcome, Learner, Run, RunSummary, Session, Settings};

/// The episodes a [`Simulation`] runs unless told otherwise
/// ([`Simulation::episodes`], [`Simulation::steps`]).
pub const DEFAULT_EPISODES: u64 = 1000;

/// One learning run, built step by step: an environment (under the time
/// limit its spec declares, or [`Simulation::time_limit`]'s), a budget, a
/// seed, an observer.
pub struct Simulation<E, O = ()> {
    env: TimeLimit<E>,
    run: Run,
    seed: u64,
    env_stream: EnvStream,
    streams: (CarrotRng, CarrotRng),
    observer: O,
    initial: Option<QTable>,
}

impl<E: Env> Simulation<E> {
    /// A run in `env` under the time limit its spec declares (`max_steps`),
    /// of [`DEFAULT_EPISODES`] episodes over states, from seed 0.
    pub fn new(env: E) -> Simulation<E> {
        Simulation {
            env: TimeLimit::new(env),
            run: Run::new(Budget::Episodes(DEFAULT_EPISODES)),
            seed: 0,
            env_stream: EnvStream::Carrot,
            streams: streams(0, EnvStream::Carrot),
            observer: (),
            initial: None,
        }
    }
}

impl<E: Env, O: Observer> Simulation<E, O> {
    /// Every random draw from `seed`: the agent's stream and the
    /// environment's are split from it ([`carrot_core::rng::streams`]).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self.streams = streams(seed, self.env_stream);
        self
    }

    /// The environment draws from `stream` (numpy's, to reproduce Gymnasium's draws).
    pub fn env_stream(mut self, stream: EnvStream) -> Self {
        self.env_stream = stream;
        self.streams = streams(self.seed, stream);
        self
    }

    /// The two streams as given, instead of split from a seed.
    pub fn streams(mut self, agent: CarrotRng, env: CarrotRng) -> Self {
        self.streams = (agent, env);
        self
    }

    /// Run `n` episodes.
    pub fn episodes(mut self, n: u64) -> Self {
        self.run.budget = Budget::Episodes(n);
        self
    }

    /// Run `n` steps instead of a number of episodes.
    pub fn steps(mut self, n: u64) -> Self {
        self.run.budget = Budget::Steps(n);
        self
    }

    /// Episodes last at most `limit` steps (`None`: no limit), instead of
    /// the limit the environment's spec declares.
    pub fn time_limit(mut self, limit: Option<u32>) -> Self {
        self.env = TimeLimit::with_limit(self.env.into_inner(), limit);
        self
    }

    /// Learn over states or percepts.
    pub fn observe(mut self, observe: Observe) -> Self {
        self.run.observe = observe;
        self
    }

    /// The loop's whole [`Run`] (budget, observation, first actions, starts, discount).
    pub fn run(mut self, run: Run) -> Self {
        self.run = run;
        self
    }

    /// Start from the table `q` rather than one of [`Settings::initial_q`].
    pub fn initial(mut self, q: QTable) -> Self {
        self.initial = Some(q);
        self
    }

    /// Show every event to `observer` (which may stop the run); `Also(&mut o)`
    /// ([`carrot_core::Also`]) lends one that the caller keeps.
    pub fn observer<P: Observer>(self, observer: P) -> Simulation<E, P> {
        Simulation {
            env: self.env,
            run: self.run,
            seed: self.seed,
            env_stream: self.env_stream,
            streams: self.streams,
            observer,
            initial: self.initial,
        }
    }

    /// The environment under its time limit.
    pub fn env(&self) -> &TimeLimit<E> {
        &self.env
    }

    /// The environment under its time limit, mutable (to act in it after learning).
    pub fn env_mut(&mut self) -> &mut TimeLimit<E> {
        &mut self.env
    }

    /// The loop's run this simulation goes through.
    pub fn loop_run(&self) -> &Run {
        &self.run
    }

    /// One stretch of `session` in this simulation's environment, through
    /// its run and from its streams, shown to `observer` (instead of the
    /// simulation's own): a run in stretches, such as a covering pass after
    /// the budget, goes on where the last one stopped ([`Session::run`]).
    pub fn stretch<L: Learner, P: Observer + ?Sized>(
        &mut self,
        session: &mut Session<L>,
        observer: &mut P,
    ) -> Result<RunSummary, LearnError> {
        let (agent_rng, env_rng) = &mut self.streams;
        session.run(&mut self.env, &self.run, agent_rng, env_rng, observer)
    }

    /// One stretch of `session` in another environment (the same model
    /// from other starts), through `run`, from this simulation's streams.
    pub fn stretch_in<L: Learner, F: Env, P: Observer + ?Sized>(
        &mut self,
        env: &mut TimeLimit<F>,
        session: &mut Session<L>,
        run: &Run,
        observer: &mut P,
    ) -> Result<RunSummary, LearnError> {
        let (agent_rng, env_rng) = &mut self.streams;
        session.run(env, run, agent_rng, env_rng, observer)
    }

    /// The observer (what it gathered).
    pub fn into_observer(self) -> O {
        self.observer
    }

    /// Build the learner `L` from `settings` and run it. On an environment
    /// failure the error carries the table as it was.
    pub fn learn<L: Learner>(&mut self, settings: &Settings) -> Result<LearnOutcome, LearnError> {
        let learner = L::build(settings, self.env.spec(), self.run.observe, self.initial.take())?;
        self.go(learner)
    }

    /// Build the learner the registry calls `name` (`"sarsa"`, an
    /// `--algorithm` name) and run it, as [`Simulation::learn`] does.
    ///
    /// ```
    /// use carrot_algos::learners::{Settings, Simulation};
    /// use carrot_core::MdpEnv;
    ///
    /// let m = carrot_envs::delivery::delivery_grid();
    /// let out = Simulation::new(MdpEnv::new(&m)).episodes(300).learn_named("sarsa", &Settings::default())?;
    /// assert_eq!(out.episodes, 300);
    /// # Ok::<(), carrot_algos::learners::LearnError>(())
    /// ```
    pub fn learn_named(&mut self, name: &str, settings: &Settings) -> Result<LearnOutcome, LearnError> {
        let initial = self.initial.take();
        let spec = self.env.spec().clone();
        with_learner(name, settings, &spec, self.run.observe, initial, Named(self))?
    }

    fn go<L: Learner>(&mut self, learner: L) -> Result<LearnOutcome, LearnError> {
        let (agent_rng, env_rng) = &mut self.streams;
        run_learner(learner, &mut self.env, &self.run, agent_rng, env_rng, &mut self.observer)
    }
}

/// The registry's visitor for [`Simulation::learn_named`].
struct Named<'s, E, O>(&'s mut Simulation<E, O>);

impl<E: Env, O: Observer> WithLearner for Named<'_, E, O> {
    type Output = Result<LearnOutcome, LearnError>;
    fn run<L: Learner>(self, learner: L) -> Self::Output {
        self.0.go(learner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learners::{QLearning, Sarsa};
    use carrot_core::{EnvError, EnvSpec, Event, MdpEnv, Reset, Step};

    /// A corridor of `n` cells: right moves on, left back, the last cell pays 1 and ends.
    struct Corridor {
        spec: EnvSpec,
        cell: usize,
    }

    impl Env for Corridor {
        fn spec(&self) -> &EnvSpec {
            &self.spec
        }
        fn reset<R: rand::Rng + ?Sized>(&mut self, _: &mut R) -> Result<Reset, EnvError> {
            self.cell = 0;
            Ok(Reset { state: 0, percept: None })
        }
        fn step<R: rand::Rng + ?Sized>(&mut self, a: usize, _: &mut R) -> Result<Step, EnvError> {
            self.cell = if a == 1 { self.cell + 1 } else { self.cell.saturating_sub(1) };
            let done = self.cell + 1 == self.spec.states.unwrap_or(0);
            Ok(Step {
                state: self.cell,
                percept: None,
                reward: f64::from(u8::from(done)),
                terminated: done,
                truncated: false,
            })
        }
    }

    fn corridor(limit: Option<u32>) -> Corridor {
        let spec = EnvSpec::new(2).states(5).discount(0.9);
        Corridor {
            spec: match limit {
                Some(l) => spec.max_steps(l),
                None => spec,
            },
            cell: 0,
        }
    }

    #[test]
    fn one_seed_is_the_two_streams_it_splits_into() {
        let m = carrot_envs::delivery::delivery_grid();
        let s = Settings::default();
        let a = Simulation::new(MdpEnv::new(&m)).seed(3).episodes(50).learn::<QLearning>(&s).unwrap();
        let (agent, env) = streams(3, EnvStream::Carrot);
        let b = Simulation::new(MdpEnv::new(&m)).streams(agent, env).episodes(50).learn::<QLearning>(&s).unwrap();
        assert_eq!(a, b);
        let c = Simulation::new(MdpEnv::new(&m)).seed(4).episodes(50).learn::<QLearning>(&s).unwrap();
        assert_ne!(a.q, c.q);
        // by name, the same learner
        let d = Simulation::new(MdpEnv::new(&m)).seed(3).episodes(50).learn_named("q-learning", &s).unwrap();
        assert_eq!(a, d);
        let e = Simulation::new(MdpEnv::new(&m)).seed(3).episodes(50).learn_named("sarsa", &s).unwrap();
        let f = Simulation::new(MdpEnv::new(&m)).seed(3).episodes(50).learn::<Sarsa>(&s).unwrap();
        assert_eq!(e, f);
        assert!(matches!(
            Simulation::new(MdpEnv::new(&m)).learn_named("sarsa-lamda", &s),
            Err(LearnError::UnknownAlgorithm { .. })
        ));
    }

    #[test]
    fn the_time_limit_is_the_specs_unless_the_run_sets_one() {
        let sim = Simulation::new(corridor(Some(7)));
        assert_eq!(sim.env().limit(), Some(7));
        let sim = sim.time_limit(Some(3));
        assert_eq!(sim.env().limit(), Some(3));
        assert_eq!(Simulation::new(corridor(None)).env().limit(), None);
        let out = Simulation::new(corridor(Some(4))).steps(40).learn::<QLearning>(&Settings::default()).unwrap();
        assert_eq!(out.steps, 40);
    }

    #[test]
    fn an_observer_added_by_the_builder_sees_every_episode() {
        #[derive(Default)]
        struct Count(u64);
        impl Observer for Count {
            fn observe(&mut self, e: &Event) {
                if let Event::Episode(_) = e {
                    self.0 += 1;
                }
            }
        }
        let mut count = Count::default();
        let out = Simulation::new(corridor(Some(20)))
            .seed(1)
            .episodes(30)
            .observer(carrot_core::Also(&mut count))
            .learn::<QLearning>(&Settings::default())
            .unwrap();
        assert_eq!((out.episodes, count.0), (30, 30));
    }
}
