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
//! passed in by the caller ([`rng::seeded`]).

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
pub mod transition;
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
