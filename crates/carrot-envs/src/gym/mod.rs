//! Gymnasium's toy-text environments, as explicit models equal to
//! Gymnasium 1.4's `env.unwrapped.P[s][a]`, outcome for outcome.
//!
//! * [`frozen_lake()`]: `FrozenLake-v1`, `FrozenLake8x8-v1`, custom and random maps;
//! * [`cliff_walking()`]: `CliffWalking-v1`, `CliffWalkingSlippery-v1`;
//! * [`taxi()`]: `Taxi-v3`, `Taxi-v4`, dry or rainy.
//!
//! Each model has the same state and action numbering as Gymnasium, the
//! same outcomes per pair in the same order (duplicates are not merged),
//! the same probabilities to the bit, the same rewards and terminated flags,
//! and the same start distribution. The discount is 1, because Gymnasium's
//! returns are undiscounted; the time limit is the registered
//! `max_episode_steps` (see [`gym_ids`]). The discount a learner uses is a
//! setting of its recipe, not of the environment.
//!
//! # Names and options
//!
//! [`make`] accepts a Gymnasium id (`FrozenLake8x8-v1`) or a carrot-style
//! name (`frozen-lake`, `cliff-walking`, `taxi`), either optionally followed
//! by `:key=value,key=value` options: `frozen-lake:map=8x8,slippery=false`,
//! `frozen-lake:map=SFFF/FHFH/FFFH/HFFG`, `taxi:rainy=true,rainy_probability=0.9`.
//! The keys are listed in [`env_names`]; an unknown key or a bad value is an
//! error that says what was expected.
//!
//! # Trajectories
//!
//! Gymnasium samples with `categorical_sample`: `argmax(cumsum(p) > u)` for
//! one `u = np_random.random()` per reset (over the start distribution) and
//! one per step. [`carrot_core::MdpEnv`] does the same, and
//! [`carrot_core::rng::numpy_seeded`] reproduces the stream of
//! `reset(seed=s)`, so a replay of actions through carrot's episode loop
//! (`carrot_algos::evaluation::replay_actions`) visits exactly the states
//! that Gymnasium visits for the same seed and actions.

pub mod cliff_walking;
pub mod frozen_lake;
pub mod taxi;

use carrot_core::{Mdp, ModelError};
use thiserror::Error;

pub use cliff_walking::{cliff_walking, CliffWalkingOptions};
pub use frozen_lake::{frozen_lake, random_map, FrozenLakeMap, FrozenLakeOptions};
pub use taxi::{taxi, TaxiOptions};

/// What can go wrong when building a Gymnasium environment.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GymError {
    /// An option key the environment does not have.
    #[error("unknown option {key:?} for {env}; known options: {known}")]
    UnknownKey {
        /// The environment.
        env: String,
        /// The key given.
        key: String,
        /// The keys it accepts.
        known: String,
    },
    /// An option value that does not parse or is out of range.
    #[error("{key}={value}: expected {expected}")]
    BadValue {
        /// The key.
        key: String,
        /// The value given.
        value: String,
        /// What would be accepted.
        expected: String,
    },
    /// An option text that is not `key=value,...`.
    #[error("bad option {text:?}: expected key=value")]
    Syntax {
        /// The offending piece.
        text: String,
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

/// A Gymnasium id carrot registers, with its settings and time limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GymId {
    /// Gymnasium's id (`FrozenLake-v1`).
    pub id: &'static str,
    /// The carrot-style name with the options this id stands for.
    pub carrot: &'static str,
    /// Gymnasium's `max_episode_steps`.
    pub max_steps: Option<u32>,
    /// One line for `carrot envs`.
    pub summary: &'static str,
}

const GYM_IDS: &[GymId] = &[
    GymId {
        id: "FrozenLake-v1",
        carrot: "frozen-lake:map=4x4",
        max_steps: Some(100),
        summary: "Gymnasium FrozenLake 4x4, slippery (success rate 1/3), 100 steps",
    },
    GymId {
        id: "FrozenLake8x8-v1",
        carrot: "frozen-lake:map=8x8",
        max_steps: Some(200),
        summary: "Gymnasium FrozenLake 8x8, slippery (success rate 1/3), 200 steps",
    },
    GymId {
        id: "CliffWalking-v1",
        carrot: "cliff-walking",
        max_steps: None,
        summary: "Gymnasium CliffWalking 4x12, no time limit",
    },
    GymId {
        id: "CliffWalkingSlippery-v1",
        carrot: "cliff-walking:slippery=true",
        max_steps: None,
        summary: "Gymnasium CliffWalking 4x12, slippery (1/3 each way), no time limit",
    },
    GymId { id: "Taxi-v3", carrot: "taxi", max_steps: Some(200), summary: "Gymnasium Taxi (as Taxi-v4), 200 steps" },
    GymId { id: "Taxi-v4", carrot: "taxi", max_steps: Some(200), summary: "Gymnasium Taxi 5x5, 500 states, 200 steps" },
];

/// The Gymnasium ids carrot registers.
pub fn gym_ids() -> &'static [GymId] {
    GYM_IDS
}

/// A carrot-style environment name and its option keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GymName {
    /// The name (`frozen-lake`).
    pub name: &'static str,
    /// One line for `carrot envs`.
    pub summary: &'static str,
    /// `(key, what it means and its default)`.
    pub options: &'static [(&'static str, &'static str)],
}

const GYM_NAMES: &[GymName] = &[
    GymName {
        name: "frozen-lake",
        summary: "Gymnasium's FrozenLake with options, e.g. frozen-lake:map=8x8,slippery=false",
        options: frozen_lake::OPTION_KEYS,
    },
    GymName {
        name: "cliff-walking",
        summary: "Gymnasium's CliffWalking with options, e.g. cliff-walking:slippery=true",
        options: cliff_walking::OPTION_KEYS,
    },
    GymName {
        name: "taxi",
        summary: "Gymnasium's Taxi with options, e.g. taxi:rainy=true,rainy_probability=0.8",
        options: taxi::OPTION_KEYS,
    },
];

/// The carrot-style names [`make`] accepts, with their option keys.
pub fn env_names() -> &'static [GymName] {
    GYM_NAMES
}

/// Build the environment named by `id`: a Gymnasium id or a carrot-style
/// name, optionally followed by `:options` (see the module docs). `None`
/// when the name is not one of these environments.
///
/// Options given after a Gymnasium id apply on top of that id's settings
/// (`FrozenLake-v1:slippery=false` keeps the 100-step limit).
pub fn make(id: &str) -> Option<Result<Mdp, GymError>> {
    let (name, options) = match id.split_once(':') {
        Some((n, o)) => (n, o),
        None => (id, ""),
    };
    let mdp = match name {
        "FrozenLake-v1" => frozen_lake::FrozenLakeOptions::parse(options).and_then(|o| frozen_lake(&o)),
        "FrozenLake8x8-v1" => frozen_lake::FrozenLakeOptions::parse_onto(FrozenLakeOptions::map_8x8(), options)
            .and_then(|o| frozen_lake(&o)),
        "frozen-lake" => FrozenLakeOptions::parse(options).and_then(|o| frozen_lake(&o)),
        "CliffWalking-v1" | "cliff-walking" => CliffWalkingOptions::parse(options).and_then(|o| cliff_walking(&o)),
        "CliffWalkingSlippery-v1" => {
            CliffWalkingOptions::parse_onto(CliffWalkingOptions { is_slippery: true, max_steps: None }, options)
                .and_then(|o| cliff_walking(&o))
        }
        "Taxi-v3" | "Taxi-v4" | "taxi" => TaxiOptions::parse(options).and_then(|o| taxi(&o)),
        _ => return None,
    };
    Some(mdp.map(|mut m| {
        m.set_name(id);
        m
    }))
}

/// Split `key=value,key=value` into pairs; keys are lower-cased and `-` is
/// read as `_`. An empty text has no options.
pub(crate) fn parse_options(text: &str) -> Result<Vec<(String, String)>, GymError> {
    let mut out = Vec::new();
    for piece in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (k, v) = piece.split_once('=').ok_or_else(|| GymError::Syntax { text: piece.to_string() })?;
        let key = k.trim().to_ascii_lowercase().replace('-', "_");
        if key.is_empty() {
            return Err(GymError::Syntax { text: piece.to_string() });
        }
        out.push((key, v.trim().to_string()));
    }
    Ok(out)
}

pub(crate) fn parse_bool(key: &str, value: &str) -> Result<bool, GymError> {
    match value.to_ascii_lowercase().as_str() {
        "true" | "yes" | "1" | "on" => Ok(true),
        "false" | "no" | "0" | "off" => Ok(false),
        _ => Err(GymError::BadValue { key: key.into(), value: value.into(), expected: "true or false".into() }),
    }
}

pub(crate) fn parse_f64(key: &str, value: &str) -> Result<f64, GymError> {
    let bad = || GymError::BadValue { key: key.into(), value: value.into(), expected: "a finite number".into() };
    // A fraction such as 1/3 is computed as Python would, 1.0 / 3.0.
    let v = match value.split_once('/') {
        Some((a, b)) => {
            let a: f64 = a.trim().parse().map_err(|_| bad())?;
            let b: f64 = b.trim().parse().map_err(|_| bad())?;
            a / b
        }
        None => value.parse().map_err(|_| bad())?,
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad())
    }
}

pub(crate) fn parse_u64(key: &str, value: &str) -> Result<u64, GymError> {
    value.parse().map_err(|_| GymError::BadValue {
        key: key.into(),
        value: value.into(),
        expected: "a non-negative integer".into(),
    })
}

pub(crate) fn parse_steps(key: &str, value: &str) -> Result<Option<u32>, GymError> {
    if value.eq_ignore_ascii_case("none") {
        return Ok(None);
    }
    match value.parse::<u32>() {
        Ok(n) if n > 0 => Ok(Some(n)),
        _ => Err(GymError::BadValue {
            key: key.into(),
            value: value.into(),
            expected: "a positive number of steps, or none".into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_id_builds_with_its_time_limit_and_discount_one() {
        for g in gym_ids() {
            let m = make(g.id).unwrap().unwrap();
            assert_eq!(m.max_steps(), g.max_steps, "{}", g.id);
            assert_eq!(m.discount(), 1.0);
            assert_eq!(m.name(), g.id);
            let c = make(g.carrot).unwrap().unwrap();
            assert_eq!(c.num_transitions(), m.num_transitions(), "{}", g.carrot);
            assert_eq!(c.max_steps(), m.max_steps(), "{}", g.carrot);
        }
        assert!(make("CartPole-v1").is_none());
        assert_eq!(make("FrozenLake-v1:slippery=false").unwrap().unwrap().num_transitions(), 64);
    }

    #[test]
    fn option_errors() {
        let e = make("taxi:rainy").unwrap().unwrap_err();
        assert_eq!(e.to_string(), "bad option \"rainy\": expected key=value");
        let e = make("taxi:rainy_probability=abc").unwrap_err_string();
        assert_eq!(e, "rainy_probability=abc: expected a finite number");
        let e = make("cliff-walking:max_steps=0").unwrap_err_string();
        assert_eq!(e, "max_steps=0: expected a positive number of steps, or none");
        assert_eq!(parse_f64("p", "1/3").unwrap(), 1.0 / 3.0);
    }

    trait ErrString {
        fn unwrap_err_string(self) -> String;
    }
    impl ErrString for Option<Result<Mdp, GymError>> {
        fn unwrap_err_string(self) -> String {
            self.unwrap().unwrap_err().to_string()
        }
    }
}
