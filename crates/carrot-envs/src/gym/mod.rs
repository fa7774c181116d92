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
//! The keys are listed in [`env_names`]. The options are read by the
//! registry's one parser, [`crate::registry::Options`] (keys in any case, `-`
//! for `_`, aliases such as `is_slippery` for `slippery`), so an unknown key
//! (with the closest known one suggested), a bad value, a key given twice or
//! a malformed item is the same [`EnvsError`] as for any built-in.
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

use carrot_core::Mdp;

use crate::error::EnvsError;
use crate::options::{split_spec, Options};

pub use cliff_walking::{cliff_walking, CliffWalkingOptions};
pub use frozen_lake::{frozen_lake, random_map, FrozenLakeMap, FrozenLakeOptions};
pub use taxi::{taxi, TaxiOptions};

pub use crate::error::GymError;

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
pub fn make(id: &str) -> Option<Result<Mdp, EnvsError>> {
    let (name, text) = split_spec(id);
    let &(_, build) = IDS.iter().find(|(n, _)| *n == name)?;
    Some(Options::parse(name, text).and_then(build).map(|mut m| {
        m.set_name(id.trim());
        m
    }))
}

/// How one name builds its model from its options.
type Build = fn(Options) -> Result<Mdp, EnvsError>;

/// Every name [`make`] knows, Gymnasium ids and carrot-style names alike.
const IDS: &[(&str, Build)] = &[
    ("FrozenLake-v1", |o| lake(FrozenLakeOptions::default(), o)),
    ("frozen-lake", |o| lake(FrozenLakeOptions::default(), o)),
    ("FrozenLake8x8-v1", |o| lake(FrozenLakeOptions::map_8x8(), o)),
    ("CliffWalking-v1", |o| cliff(CliffWalkingOptions::default(), o)),
    ("cliff-walking", |o| cliff(CliffWalkingOptions::default(), o)),
    ("CliffWalkingSlippery-v1", |o| cliff(CliffWalkingOptions { is_slippery: true, max_steps: None }, o)),
    ("Taxi-v3", |o| taxi_of(TaxiOptions::default(), o)),
    ("Taxi-v4", |o| taxi_of(TaxiOptions::default(), o)),
    ("taxi", |o| taxi_of(TaxiOptions::default(), o)),
];

fn gym_error(o_env: &str) -> impl Fn(GymError) -> EnvsError + '_ {
    move |error| EnvsError::Gym { env: o_env.to_string(), error }
}

fn lake(base: FrozenLakeOptions, o: Options) -> Result<Mdp, EnvsError> {
    let env = o.env().to_string();
    frozen_lake(&FrozenLakeOptions::from_options(base, o)?).map_err(gym_error(&env))
}

fn cliff(base: CliffWalkingOptions, o: Options) -> Result<Mdp, EnvsError> {
    let env = o.env().to_string();
    cliff_walking(&CliffWalkingOptions::from_options(base, o)?).map_err(gym_error(&env))
}

fn taxi_of(base: TaxiOptions, o: Options) -> Result<Mdp, EnvsError> {
    let env = o.env().to_string();
    taxi(&TaxiOptions::from_options(base, o)?).map_err(gym_error(&env))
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
        assert_eq!(
            e.to_string(),
            "taxi: malformed option `rainy`: expected key=value (a spec is name:key=value,key=value)"
        );
        let e = make("taxi:rainy_probability=abc").unwrap_err_string();
        assert_eq!(e, "taxi: option `rainy_probability=abc`: expected a finite number");
        let e = make("cliff-walking:max_steps=0").unwrap_err_string();
        assert_eq!(e, "cliff-walking: option `max_steps=0`: expected a positive number of steps, or none");
        let o = FrozenLakeOptions::parse("success_rate=1/3").unwrap();
        assert_eq!(o.success_rate, 1.0 / 3.0);
    }

    trait ErrString {
        fn unwrap_err_string(self) -> String;
    }
    impl ErrString for Option<Result<Mdp, EnvsError>> {
        fn unwrap_err_string(self) -> String {
            self.unwrap().unwrap_err().to_string()
        }
    }
}
