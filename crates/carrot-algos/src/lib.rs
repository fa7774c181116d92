//! carrot's algorithms: planners (explicit models), learners (sampled
//! experience) and evaluation (rollouts and exact grading), all acting
//! through one episode loop ([`driver::run_episodes`]).
//!
//! Algorithms never depend on concrete environments: they take an
//! [`carrot_core::Mdp`] or any [`carrot_core::Env`].
//!
//! # Q-learning on an environment of your own
//!
//! An environment is anything that implements [`carrot_core::Env`]: a spec
//! (made with [`carrot_core::EnvSpec::new`]), `reset` and `step`, each
//! drawing only from the RNG it is given. Here a corridor of five cells,
//! start at 0, "right" moves on, "left" moves back, reaching cell 4 pays
//! +1 and ends the episode; a [`learners::Simulation`] runs Q-learning in
//! it for 300 episodes under the 20-step time limit its spec declares, every
//! random draw from the seed 7 (split inside into the agent's and the
//! environment's streams):
//!
//! ```
//! use carrot_algos::learners::{QLearning, Settings, Simulation};
//! use carrot_core::rand::Rng;
//! use carrot_core::{Env, EnvError, EnvSpec, Reset, Step};
//!
//! struct Corridor { spec: EnvSpec, cell: usize }
//!
//! impl Env for Corridor {
//!     fn spec(&self) -> &EnvSpec { &self.spec }
//!     fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> Result<Reset, EnvError> {
//!         self.cell = 0;
//!         Ok(Reset { state: 0, percept: None })
//!     }
//!     fn step<R: Rng + ?Sized>(&mut self, action: usize, _rng: &mut R) -> Result<Step, EnvError> {
//!         self.cell = if action == 1 { self.cell + 1 } else { self.cell.saturating_sub(1) };
//!         let done = self.cell == 4;
//!         let reward = if done { 1.0 } else { 0.0 };
//!         Ok(Step { state: self.cell, percept: None, reward, terminated: done, truncated: false })
//!     }
//! }
//!
//! let spec = EnvSpec::new(2).states(5).discount(0.9).action_names(["left", "right"]).max_steps(20);
//! let corridor = Corridor { spec, cell: 0 };
//! let out = Simulation::new(corridor).seed(7).episodes(300).learn::<QLearning>(&Settings::default())?;
//! assert_eq!(out.episodes, 300);
//! assert!((0..4).all(|cell| out.q.greedy_first(cell) == 1), "right, everywhere");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Any registered learner runs the same way (`.learn::<Sarsa>(..)`, or by
//! its `--algorithm` name, `.learn_named("sarsa", ..)`); an observer is
//! added by `.observer(..)`; an explicit model is an environment too
//! ([`carrot_core::MdpEnv`]), and is also
//! solved exactly ([`planners`]) and graded against its optimum
//! ([`evaluation::grade`]).
//!
//! # Examples
//!
//! In `crates/carrot-algos/examples/` (`cargo run -p carrot-algos --example NAME`):
//!
//! * `tour.rs`: build a model, solve it, learn it with Q-learning and SARSA,
//!   grade both against the optimum (run by CI);
//! * `span_solve.rs`: value iteration to its guarantee by the span rule on
//!   the benchmarks' random model (`--release`; `bench/run.sh` runs it);
//! * `drone_tile.rs`: tile coding on the continuous drone against tabular
//!   Q-learning on the discretized one (`--release`);
//! * `drone_bench.rs`: the drone's figures: states per preset, simulator
//!   steps per second, the model's size, a value-iteration sweep, and
//!   Q-learning against the optimum (`--release`).

pub mod driver;
pub mod evaluation;
pub mod learners;
pub mod planners;
pub mod pomdp;
pub mod prediction;
pub mod step_size;
