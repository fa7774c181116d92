//! Why a drone environment cannot be built ([`DroneError`]).

use carrot_core::ModelError;
use thiserror::Error;

/// Why a drone environment cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DroneError {
    /// A map that does not parse or cannot be flown.
    #[error("bad city map: {0}")]
    BadMap(String),
    /// A setting out of range.
    #[error("{what}: expected {expected}, found {found}")]
    BadSetting {
        /// The setting.
        what: &'static str,
        /// What it should be.
        expected: &'static str,
        /// The value given.
        found: String,
    },
    /// More states than an index can hold.
    #[error("{states} states is more than the {max} a state index can hold")]
    TooManyStates {
        /// States the configuration has.
        states: u128,
        /// The cap ([`carrot_core::MAX_STATES`]).
        max: usize,
    },
    /// The explicit model would be too big; the simulator still works.
    #[error(
        "the explicit model would have {transitions} transitions, more than the cap of {cap} \
         (raise it with max_transitions=N, or use the simulator, carrot_envs::drone::Drone::simulator)"
    )]
    TooManyTransitions {
        /// Transitions the model would have.
        transitions: u64,
        /// The cap in force.
        cap: u64,
    },
    /// The model builder refused the model.
    #[error("the model is invalid: {0}")]
    Model(#[source] ModelError),
}
