//! Environments without an explicit model: what [`crate::registry::make_env`]
//! returns when a spec's model is over its cap (`drone:preset=medium`,
//! `drone:preset=large`) or does not exist (`drone-continuous`).
//!
//! A [`Sim`] is one of a closed set of simulators ([`SimEnv`]), each an
//! [`Env`](carrot_core::Env). Callers dispatch once, outside the episode
//! loop, with [`with_sim!`](crate::with_sim): the loop itself stays generic
//! over the concrete simulator, with no dynamic dispatch per step.
//!
//! ```
//! use carrot_core::Env;
//! use carrot_envs::registry::{make_env, Made};
//!
//! let Made::Simulator(mut sim) = make_env("drone-continuous").unwrap() else { panic!() };
//! let dims = carrot_envs::with_sim!(&mut sim, env => env.feature_space().map(|f| f.dims()));
//! assert_eq!(dims, Some(7));
//! assert_eq!(sim.name(), "drone-continuous");
//! ```

use carrot_core::{EnvSpec, Mdp};

use crate::drone::{ContinuousDrone, Drone, DroneSim};
pub use crate::error::NoModel;

/// What a spec builds: an explicit model, or a simulator.
#[derive(Debug)]
pub enum Made {
    /// An explicit model (planners, exact grading, learners).
    Model(Box<Mdp>),
    /// A simulator only (learners and rollouts).
    Simulator(Sim),
}

/// Which forms a built-in can take (a column of `carrot envs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Forms {
    /// Always an explicit model.
    Model,
    /// An explicit model when it fits its cap, a simulator past it.
    ModelOrSimulator,
    /// A simulator only: there is no explicit model.
    Simulator,
}

impl Forms {
    /// `model`, `model or simulator`, `simulator`.
    pub fn name(self) -> &'static str {
        match self {
            Forms::Model => "model",
            Forms::ModelOrSimulator => "model or simulator",
            Forms::Simulator => "simulator",
        }
    }
}

/// One of the simulators the registry builds.
#[derive(Debug, Clone)]
pub enum SimEnv {
    /// The discrete drone, simulated ([`DroneSim`]).
    Drone(Box<DroneSim>),
    /// The continuous drone ([`ContinuousDrone`]).
    ContinuousDrone(Box<ContinuousDrone>),
}

/// A simulator with its name (the spec) and why it is no model.
#[derive(Debug, Clone)]
pub struct Sim {
    name: String,
    why: NoModel,
    /// The simulator itself; [`with_sim!`](crate::with_sim) runs code generic over it.
    pub env: SimEnv,
}

impl Sim {
    /// A simulator named `name` (the spec it was made from).
    pub fn new(name: impl Into<String>, why: NoModel, env: SimEnv) -> Sim {
        Sim { name: name.into(), why, env }
    }

    /// The spec it was made from (`drone:preset=large`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Why there is no explicit model.
    pub fn why(&self) -> &NoModel {
        &self.why
    }

    /// The shape of the environment.
    pub fn spec(&self) -> &EnvSpec {
        use carrot_core::Env;
        match &self.env {
            SimEnv::Drone(e) => e.spec(),
            SimEnv::ContinuousDrone(e) => e.spec(),
        }
    }

    /// Whether it shows features ([`carrot_core::Env::feature_space`]).
    pub fn shows_features(&self) -> bool {
        use carrot_core::Env;
        match &self.env {
            SimEnv::Drone(e) => e.feature_space().is_some(),
            SimEnv::ContinuousDrone(e) => e.feature_space().is_some(),
        }
    }

    /// The drone it simulates (every simulator here is a drone).
    pub fn drone(&self) -> &Drone {
        match &self.env {
            SimEnv::Drone(e) => e.drone(),
            SimEnv::ContinuousDrone(e) => e.drone(),
        }
    }
}

/// Run `$body` with `$env` bound to the concrete simulator inside a
/// [`Sim`] (as `&mut` when `$sim` is `&mut Sim`): one `match`, outside
/// any loop, so that `$body` calls generic code (`run_episodes::<E, ..>`)
/// with the simulator's own type.
#[macro_export]
macro_rules! with_sim {
    ($sim:expr, $env:ident => $body:expr) => {
        match &mut ($sim).env {
            $crate::simulator::SimEnv::Drone($env) => {
                let $env = &mut **$env;
                $body
            }
            $crate::simulator::SimEnv::ContinuousDrone($env) => {
                let $env = &mut **$env;
                $body
            }
        }
    };
}
