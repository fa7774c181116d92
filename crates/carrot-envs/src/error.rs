//! The errors of this crate: [`EnvsError`] (a spec whose options do not
//! fit, or a model that cannot be built from them), [`GymError`] (a
//! Gymnasium environment that cannot be built), [`DroneError`] (a drone
//! environment that cannot be built) and [`NoModel`] (why a spec is a
//! simulator with no explicit model).

use carrot_core::ModelError;
use thiserror::Error;

/// An error of this crate: a spec whose options do not fit, or a model that
/// cannot be built from them.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EnvsError {
    /// A name that is no built-in environment.
    #[error("unknown environment `{name}`{}", hint_text(.hint))]
    UnknownEnv {
        /// The name given (without its options).
        name: String,
        /// The built-in name closest to it, if close enough to be a typo.
        hint: Option<&'static str>,
    },
    /// An option the environment does not know.
    #[error("{env}: unknown option `{key}`{}; {}", hint_text(.hint), accepted_list(.accepted))]
    UnknownOption {
        /// The environment.
        env: String,
        /// The key given.
        key: String,
        /// The accepted key closest to it, if close enough to be a typo.
        hint: Option<&'static str>,
        /// The keys the environment accepts.
        accepted: Vec<&'static str>,
    },
    /// An option whose value does not parse or is out of range.
    #[error("{env}: option `{key}={value}`: expected {expected}")]
    BadOptionValue {
        /// The environment.
        env: String,
        /// The key.
        key: String,
        /// The value given.
        value: String,
        /// What the value should be.
        expected: String,
    },
    /// An item of the option list that is not `key=value`.
    #[error("{env}: malformed option `{item}`: expected key=value (a spec is name:key=value,key=value)")]
    MalformedOption {
        /// The environment.
        env: String,
        /// The item as given.
        item: String,
    },
    /// A key given twice.
    #[error("{env}: option `{key}` is given twice")]
    DuplicateOption {
        /// The environment.
        env: String,
        /// The key.
        key: String,
    },
    /// A Gymnasium environment ([`crate::gym`]) whose options do not fit.
    #[error("{env}: {error}")]
    Gym {
        /// The environment as named.
        env: String,
        /// What went wrong.
        error: GymError,
    },
    /// A drone environment ([`crate::drone`]) that cannot be built.
    #[error("{env}: {error}")]
    Drone {
        /// The environment as named.
        env: String,
        /// What went wrong.
        #[source]
        error: DroneError,
    },
    /// The spec names a simulator only: there is no explicit model to
    /// plan in or to grade against ([`crate::registry::make_env`] returns
    /// the simulator).
    #[error("{env} has no explicit model: {why}")]
    NoModel {
        /// The environment as named.
        env: String,
        /// Why, and how to get a model where one can be built.
        why: NoModel,
    },
    /// The options were fine but the model they describe is not.
    #[error("{env}: {error}")]
    Model {
        /// The environment.
        env: String,
        /// What the model breaks.
        error: ModelError,
    },
}

fn hint_text(hint: &Option<&'static str>) -> String {
    hint.map(|h| format!(" (did you mean `{h}`?)")).unwrap_or_default()
}

fn accepted_list(accepted: &[&'static str]) -> String {
    if accepted.is_empty() {
        "it takes no options".to_string()
    } else {
        format!("accepted options: {}", accepted.join(", "))
    }
}

impl EnvsError {
    /// Wrap a model error, naming the environment.
    pub fn model(env: &str, error: ModelError) -> EnvsError {
        EnvsError::Model { env: env.to_string(), error }
    }
}

/// What can go wrong when building a Gymnasium environment.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GymError {
    /// An option value that does not fit the environment (its options parse,
    /// but the model they describe cannot be built).
    #[error("{key}={value}: expected {expected}")]
    BadValue {
        /// The key.
        key: String,
        /// The value given.
        value: String,
        /// What would be accepted.
        expected: String,
    },
    /// A FrozenLake map that cannot be used.
    #[error("bad FrozenLake map: {0}")]
    BadMap(String),
    /// An option that only exists when sampling, not in the explicit model.
    #[error("option {key} is sample-only and not part of the explicit model: {why}")]
    SampleOnly {
        /// The key.
        key: String,
        /// Why.
        why: String,
    },
    /// The model broke an invariant (a bug if it happens).
    #[error(transparent)]
    Model(#[from] ModelError),
}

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
         (raise it with max_transitions=N; `carrot_envs::registry::make_env` returns the simulator)"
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

/// Why a spec has no explicit model.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NoModel {
    /// The model would have more transitions than its cap.
    #[error(
        "the explicit model would have {}{transitions} transitions, more than the cap of {cap} \
         (max_transitions=N raises it: about 64 bytes a transition while it is built)",
        if *.exact { "" } else { "at least " }
    )]
    OverCap {
        /// The transitions (exact, or a lower bound when `exact` is false).
        transitions: u64,
        /// Whether `transitions` is the exact count.
        exact: bool,
        /// The cap in force.
        cap: u64,
    },
    /// The environment has real-valued state: there is no model to build.
    #[error(
        "its state is real-valued, so it has no explicit model (the discrete `drone` with the same options has one)"
    )]
    Continuous,
}
