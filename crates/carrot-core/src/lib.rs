//! The vocabulary of carrot.
//!
//! * [`Mdp`]: an explicit tabular Markov decision process, stored flat
//!   (CSR arrays indexed by state and action) and built with [`MdpBuilder`].
//! * [`Env`]: the sample-only view (`reset`, `step`), which every [`Mdp`] gets
//!   through [`MdpEnv`]. `terminated` and `truncated` are kept apart.
//! * [`QTable`]: Q(S x A); [`Policy`]: how actions are chosen.
//! * [`Schedule`]: ε, α or a temperature over time, such as the texts'
//!   `eps_t = max(eps_min, eps0 * decay^t)`.
//! * [`TimeLimit`]: the one place an episode is truncated.
//! * [`Observer`] and [`Event`]: progress reported as data.
//! * [`suggest::did_you_mean`]: the closest known name to a mistyped one.
//!
//! This crate does no I/O and never prints. All randomness comes from an RNG
//! passed in by the caller ([`rng::seeded`]); [`Env`] is generic over
//! [`rand::Rng`] of the `rand` this crate re-exports (`carrot_core::rand`),
//! so a caller needs no `rand` of its own, and no other version of it.
//!
//! A model built by hand, then sampled as an environment under its time
//! limit:
//!
//! ```
//! use carrot_core::{seeded, Env, MdpBuilder, MdpEnv, OutcomeSpec};
//!
//! // a coin: from state 0, action "flip" lands heads (1, +1) or tails (2, -1), both final
//! let mut b = MdpBuilder::new(3, 1);
//! b.outcome(0, 0, OutcomeSpec::new(1, 0.5, 1.0)).outcome(0, 0, OutcomeSpec::new(2, 0.5, -1.0));
//! b.terminal(1).terminal(2).action_names(vec!["flip".into()]);
//! let coin = b.build()?;
//! assert_eq!((coin.num_states(), coin.num_actions(), coin.num_transitions()), (3, 1, 2));
//!
//! let mut env = MdpEnv::timed(&coin);
//! let mut rng = seeded(7);
//! let mut total = 0.0;
//! for _ in 0..1000 {
//!     assert_eq!(env.reset(&mut rng)?.state, 0);
//!     let step = env.step(0, &mut rng)?;
//!     assert!(step.terminated && !step.truncated);
//!     total += step.reward;
//! }
//! assert!(total.abs() < 100.0, "a fair coin: {total}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A model can also be read from a file (`carrot_formats`), or made by
//! name (`carrot_envs::make`); an environment that is no model implements
//! [`Env`] itself, with an [`EnvSpec`] made by [`EnvSpec::new`] (see
//! `carrot_algos`' front page for one, learned in).

pub use rand;

pub mod env;
pub mod error;
pub mod gridworld;
pub mod limits;
pub mod mdp;
pub mod names;
pub mod observer;
pub mod policy;
pub mod qtable;
pub mod returns;
pub mod rng;
pub mod schedule;
pub mod suggest;
pub mod time_aware;
pub mod transition;
pub use time_aware::{TimeAware, TimeAwareError};
pub use transition::Transition;

pub use env::{Env, EnvSpec, FeatureError, FeatureSpace, MdpEnv, Observe, Reset, Start, Step, TimeLimit};
pub use error::{EnvError, ModelError};
pub use gridworld::{Cell, CellKind, GridWorld, HazardMode};
pub use mdp::{
    Direction, GridLayout, Mdp, MdpBuilder, MdpParts, Outcome, OutcomeColumns, OutcomeSpec, ResetRun, RewardTiming,
    MAX_STATES, PROBABILITY_TOLERANCE,
};
pub use names::Names;
pub use observer::{Also, EpisodeStats, Event, Experience, Observer};
pub use policy::{Policy, RandomPolicy, TabularPolicy, TimedPolicy};
pub use qtable::{argmax_first, argmax_random_ties, QTable, TableError};
pub use returns::ReturnCurve;
pub use rng::{seeded, CarrotRng};
pub use schedule::{Curve, EpisodeValue, Per, Schedule, ScheduleError, SCHEDULE_FORMS};
