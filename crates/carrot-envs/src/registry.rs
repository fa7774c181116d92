//! The registry: names of built-in environments and how to build them.
//!
//! An environment is named by a *spec*: `name` or `name:key=value,key=value`,
//! for example `delivery-grid`, `robot-nav:slip=0,step_reward=-0.1`.
//!
//! * [`builtins`] lists every environment, one [`EnvInfo`] each (what
//!   `carrot envs` prints).
//! * [`make`] builds the model a spec names. It answers `Ok(None)` when the
//!   name is not one of ours, so that a caller can go on and try the spec as a
//!   path; a known name with bad options is an error that names the bad key
//!   and lists the accepted ones.
//! * [`Options`] parses the `key=value` list and hands out typed values with
//!   clear errors.
//!
//! # Adding an environment
//!
//! Add one [`Builtin`] to the table `BUILTINS` below: its [`EnvInfo`], the
//! keys it accepts, and a `fn(&Options) -> Result<Mdp, EnvsError>`. The
//! registry checks the keys before calling the function, so the function only
//! reads the values it needs.
//!
//! Gymnasium's environments ([`crate::gym`]) keep their own names and ids;
//! the registry lists them after its table and hands specs it does not know
//! to [`gym::make`] before giving up. Every family reads its options with
//! [`Options`] and splits its spec with [`split_spec`], and so do recipes
//! (`carrot_lab::recipes`): one parser, one set of errors.

use carrot_core::{Mdp, ModelError};

use std::sync::OnceLock;

use crate::gym;

use crate::drone::DroneError;
pub use crate::error::EnvsError;
pub use crate::options::{split_spec, Options};
pub use crate::simulator::{Forms, Made, NoModel, Sim, SimEnv};
use crate::{delivery, grid4x4, personality, random_walk, robot_nav};

/// One line of `carrot envs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EnvInfo {
    /// The name used in specs.
    pub name: &'static str,
    /// What the environment is, in one line.
    pub summary: &'static str,
    /// The accepted options with their defaults (empty when none).
    pub options: &'static str,
    /// Whether it builds an explicit model, a simulator, or either.
    pub forms: Forms,
}

/// A registry entry: what to list, which keys to accept, how to build.
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    /// What `carrot envs` shows.
    pub info: EnvInfo,
    /// The option keys accepted; any other key is an error.
    pub keys: &'static [&'static str],
    /// Build it from checked options.
    pub build: Build,
}

/// How a [`Builtin`] is built.
#[derive(Debug, Clone, Copy)]
pub enum Build {
    /// Always an explicit model.
    Model(fn(&Options) -> Result<Mdp, EnvsError>),
    /// A model or a simulator, as the options decide ([`Made`]).
    Made(fn(&Options) -> Result<Made, EnvsError>),
}

const GRID_KEYS: &[&str] = &["slip", "discount"];

/// Every built-in environment, in the order `carrot envs` lists them.
static BUILTINS: &[Builtin] = &[
    Builtin {
        info: EnvInfo {
            name: delivery::NAME,
            summary: "the refresher's 3x3 delivery gridworld: -1 a move, hazard s5 (-10, back to s1), goal s9 (+10)",
            options: "slip=P (0), discount=G (0.9)",
            forms: Forms::Model,
        },
        keys: GRID_KEYS,
        build: Build::Model(build_delivery),
    },
    Builtin {
        info: EnvInfo {
            name: grid4x4::NAME,
            summary:
                "4x4 gridworld of the slide's 16 x 4 Q-table: -1 a move, hazards s6 s11 (-10, back to s1), goal s16",
            options: "slip=P (0), discount=G (0.9)",
            forms: Forms::Model,
        },
        keys: GRID_KEYS,
        build: Build::Model(build_grid4x4),
    },
    Builtin {
        info: EnvInfo {
            name: robot_nav::NAME,
            summary: "robot navigation on Russell & Norvig's 4x3 world: +1 at (4,3), -1 at (4,2), wall (2,2)",
            options: "slip=P (0.2), discount=G (1), step_reward=R (-0.04)",
            forms: Forms::Model,
        },
        keys: &["slip", "discount", "step_reward"],
        build: Build::Model(build_robot_nav),
    },
    Builtin {
        info: EnvInfo {
            name: personality::NAME,
            summary: "Agent_with_Personality: moods happy/sad/mad/bored, sensed as smile/cry/glare/snore",
            options: "discount=G (0.9)",
            forms: Forms::Model,
        },
        keys: &["discount"],
        build: Build::Model(build_personality),
    },
    Builtin {
        info: EnvInfo {
            name: "random",
            summary: "a seeded random sparse MDP (carrot generate random): no terminals, start 0, discount 0.95",
            options: "states=N (100), actions=A (4), successors=K (6), seed=S (0), discount=G (0.95)",
            forms: Forms::Model,
        },
        keys: &["states", "actions", "successors", "seed", "discount"],
        build: Build::Model(build_random),
    },
    Builtin {
        info: EnvInfo {
            name: "forest",
            summary: "pymdptoolbox's forest management: actions wait/cut, fire resets the age, discount 0.9",
            options: "states=S (3), r1=R (4), r2=R (2), p=P (0.1), discount=G (0.9)",
            forms: Forms::Model,
        },
        keys: &["states", "r1", "r2", "p", "discount"],
        build: Build::Model(build_forest),
    },
    Builtin {
        info: EnvInfo {
            name: crate::drone::NAME,
            summary: "the refresher's drone delivery in a 3D city: buildings, trees, other drones, battery, weather",
            options: "preset=small|medium|large (small), seed=S, map=ROWS/ROWS, levels=Z, headings=4|8, speeds=V, \
                      battery=B, weather=markov|calm|windy|rain, gust=P (0.2), drones=N, crash=end|bounce (end), \
                      reward_delivery=R (100), reward_step=R (-1), reward_collision=R (-10), reward_battery=R (-0.1), \
                      discount=G (0.99), max_steps=N, max_transitions=N (25000000)",
            forms: Forms::ModelOrSimulator,
        },
        keys: crate::drone::OPTION_KEYS,
        build: Build::Made(build_drone),
    },
    Builtin {
        info: EnvInfo {
            name: crate::drone::continuous::NAME,
            summary: "the drone with real-valued position, speed, battery and wind (features for tile-q, tile-sarsa)",
            options: "the drone's options (preset=small|medium|large, seed=S, map=ROWS/ROWS, weather=..., ...)",
            forms: Forms::Simulator,
        },
        keys: crate::drone::OPTION_KEYS,
        build: Build::Made(build_drone_continuous),
    },
    Builtin {
        info: EnvInfo {
            name: random_walk::NAME,
            summary: "Sutton & Barto's random walk (Example 6.2; Figure 7.2: states=19,left=-1): +1 at the right end",
            options: "states=N (5), left=R (0), right=R (1)",
            forms: Forms::Model,
        },
        keys: &["states", "left", "right"],
        build: Build::Model(build_random_walk),
    },
    // ---- plug-in point: more environments go here, one `Builtin` each ----
    // The generators (crate::generate: random MDPs, forest management) add
    // their entries here, with their keys and a
    // `fn(&Options) -> Result<Mdp, EnvsError>`. Gymnasium's environments
    // (crate::gym) parse their own options and are listed after this table
    // (see `gym_infos`) and resolved after it (see `make`).
];

fn build_delivery(o: &Options) -> Result<Mdp, EnvsError> {
    let d = delivery::DeliveryGrid::default();
    let g = delivery::DeliveryGrid {
        slip: o.probability_or("slip", d.slip)?,
        discount: o.probability_or("discount", d.discount)?,
    };
    g.build().map_err(|e| EnvsError::model(o.env(), e))
}

fn build_grid4x4(o: &Options) -> Result<Mdp, EnvsError> {
    let d = grid4x4::Grid4x4::default();
    let g = grid4x4::Grid4x4 {
        slip: o.probability_or("slip", d.slip)?,
        discount: o.probability_or("discount", d.discount)?,
    };
    g.build().map_err(|e| EnvsError::model(o.env(), e))
}

fn build_robot_nav(o: &Options) -> Result<Mdp, EnvsError> {
    let d = robot_nav::RobotNav::default();
    let r = robot_nav::RobotNav {
        slip: o.probability_or("slip", d.slip)?,
        discount: o.probability_or("discount", d.discount)?,
        step_reward: o.f64_or("step_reward", d.step_reward)?,
    };
    r.build().map_err(|e| EnvsError::model(o.env(), e))
}

fn build_personality(o: &Options) -> Result<Mdp, EnvsError> {
    personality::build(o.probability_or("discount", personality::DISCOUNT)?).map_err(|e| EnvsError::model(o.env(), e))
}

fn build_random_walk(o: &Options) -> Result<Mdp, EnvsError> {
    let d = random_walk::RandomWalk::default();
    let w = random_walk::RandomWalk {
        states: o.usize_or("states", d.states)?,
        left: o.f64_or("left", d.left)?,
        right: o.f64_or("right", d.right)?,
    };
    w.build().map_err(|e| EnvsError::model(o.env(), e))
}

/// The drone: its explicit model when the transitions fit
/// `max_transitions`, else its simulator. The cheap lower bound
/// ([`crate::drone::Drone::transitions_at_least`]) decides first, so a city
/// far over the cap (`preset=large`) is never enumerated.
fn build_drone(o: &Options) -> Result<Made, EnvsError> {
    let drone = crate::drone::from_options(o)?;
    let cap = drone.config().max_transitions;
    let at_least = drone.transitions_at_least();
    let over = |transitions: u64, exact: bool| NoModel::OverCap { transitions, exact, cap };
    let why = if at_least > cap {
        over(at_least, false)
    } else {
        match drone.model() {
            Ok(m) => return Ok(Made::Model(Box::new(m))),
            Err(DroneError::TooManyTransitions { transitions, .. }) => over(transitions, true),
            Err(error) => return Err(EnvsError::Drone { env: o.env().to_string(), error }),
        }
    };
    Ok(Made::Simulator(Sim::new(o.spec(), why, SimEnv::Drone(Box::new(drone.simulator())))))
}

fn build_drone_continuous(o: &Options) -> Result<Made, EnvsError> {
    let drone = crate::drone::from_options(o)?;
    let env = SimEnv::ContinuousDrone(Box::new(crate::drone::ContinuousDrone::new(drone)));
    Ok(Made::Simulator(Sim::new(o.spec(), NoModel::Continuous, env)))
}

/// The registry table itself, for callers that want the keys or the builders.
pub fn table() -> &'static [Builtin] {
    BUILTINS
}

/// Gymnasium's carrot-style names (`frozen-lake`) and then its ids
/// (`FrozenLake-v1`), as listing lines. An id accepts the options of the
/// name it stands for.
fn gym_infos() -> &'static [EnvInfo] {
    static INFOS: OnceLock<Vec<EnvInfo>> = OnceLock::new();
    static KEYS: OnceLock<Vec<(&'static str, String)>> = OnceLock::new();
    let keys = KEYS.get_or_init(|| {
        gym::env_names()
            .iter()
            .map(|n| (n.name, n.options.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", ")))
            .collect()
    });
    let keys_of = |name: &str| keys.iter().find(|(n, _)| *n == name).map_or("", |(_, k)| k.as_str());
    INFOS.get_or_init(|| {
        let names = gym::env_names().iter().map(|n| EnvInfo {
            name: n.name,
            summary: n.summary,
            options: keys_of(n.name),
            forms: Forms::Model,
        });
        let ids = gym::gym_ids().iter().map(|g| EnvInfo {
            name: g.id,
            summary: g.summary,
            options: keys_of(split_spec(g.carrot).0),
            forms: Forms::Model,
        });
        names.chain(ids).collect()
    })
}

/// Every built-in environment, one line each: carrot's own, then
/// Gymnasium's names and ids.
pub fn builtins() -> Vec<EnvInfo> {
    BUILTINS.iter().map(|b| b.info).chain(gym_infos().iter().copied()).collect()
}

/// Build the environment a spec names, as an explicit model or, where
/// there is none, a simulator: `name` or `name:key=value,...`.
///
/// * `Ok(Made::Model(mdp))`: an explicit model; its name is the spec.
/// * `Ok(Made::Simulator(sim))`: a simulator, where the model is over its
///   cap (`drone:preset=medium`; the model wins whenever it fits, so
///   `drone:preset=medium,max_transitions=40000000` is a model) or does not
///   exist (`drone-continuous`); [`Sim::why`] says which.
/// * `Err(EnvsError::UnknownEnv { .. })`: the name is not a built-in (the
///   error names the closest one); a caller that also takes file paths
///   tries the spec as a path.
/// * `Err(_)`: a built-in with options that do not fit.
///
/// ```
/// use carrot_envs::registry::{make_env, Made};
///
/// assert!(matches!(make_env("drone").unwrap(), Made::Model(_)));
/// let Made::Simulator(sim) = make_env("drone:preset=large").unwrap() else { panic!() };
/// assert_eq!(sim.spec().states, Some(39_813_120));
/// ```
pub fn make_env(spec: &str) -> Result<Made, EnvsError> {
    let (name, options) = split_spec(spec);
    if let Some(b) = BUILTINS.iter().find(|b| b.info.name == name) {
        let options = Options::parse(name, options)?;
        options.check_keys(b.keys)?;
        let made = match b.build {
            Build::Model(build) => Made::Model(Box::new(build(&options)?)),
            Build::Made(build) => build(&options)?,
        };
        return Ok(match made {
            Made::Model(mut mdp) => {
                mdp.set_name(options.spec());
                Made::Model(mdp)
            }
            sim => sim,
        });
    }
    // ---- plug-in point: environments that parse their own options ----
    if let Some(result) = gym::make(spec) {
        return result.map(|m| Made::Model(Box::new(m)));
    }
    Err(unknown(name))
}

/// Build the explicit model a spec names: `name` or `name:key=value,...`.
///
/// * `Ok(mdp)`: a built-in, built with the options given; its name is the
///   spec (`delivery-grid`, `robot-nav:slip=0`).
/// * `Err(EnvsError::NoModel { .. })`: the spec names a simulator only
///   ([`make_env`] returns it); the error says why and how to get a model
///   where one can be built (`max_transitions=N`).
/// * `Err(EnvsError::UnknownEnv { .. })`: the name is not a built-in (the
///   error names the closest one); a caller that also takes file paths
///   tries the spec as a path.
/// * `Err(_)`: a built-in with options that do not fit.
///
/// ```
/// use carrot_envs::EnvsError;
///
/// let m = carrot_envs::make("delivery-grid").unwrap();
/// assert_eq!(m.num_states(), 9);
/// let e = carrot_envs::make("FrozenLake-v2").unwrap_err();
/// assert!(matches!(e, EnvsError::UnknownEnv { hint: Some("FrozenLake-v1"), .. }));
/// assert_eq!(e.to_string(), "unknown environment `FrozenLake-v2` (did you mean `FrozenLake-v1`?)");
/// assert!(carrot_envs::make("delivery-grid:slipp=0.1").is_err());
/// assert!(matches!(carrot_envs::make("drone:preset=large"), Err(EnvsError::NoModel { .. })));
/// ```
pub fn make(spec: &str) -> Result<Mdp, EnvsError> {
    match make_env(spec)? {
        Made::Model(mdp) => Ok(*mdp),
        Made::Simulator(sim) => Err(EnvsError::NoModel { env: sim.name().to_string(), why: sim.why().clone() }),
    }
}

/// The error for a name that is no built-in, with the closest one.
fn unknown(name: &str) -> EnvsError {
    let names: Vec<&'static str> = builtins().iter().map(|b| b.name).collect();
    EnvsError::UnknownEnv { name: name.to_string(), hint: carrot_core::suggest::did_you_mean(name, &names) }
}

/// Most transitions a `random` spec may ask for (about 2.4 GiB of model).
const RANDOM_MAX_TRANSITIONS: u128 = 200_000_000;

fn build_random(o: &Options) -> Result<Mdp, EnvsError> {
    let states = o.usize_or("states", crate::generate::RANDOM_STATES)?;
    let actions = o.usize_or("actions", crate::generate::RANDOM_ACTIONS)?;
    let successors = o.usize_or("successors", crate::generate::RANDOM_SUCCESSORS)?;
    let transitions = states as u128 * actions as u128 * successors as u128;
    if transitions > RANDOM_MAX_TRANSITIONS {
        return Err(EnvsError::model(
            o.env(),
            ModelError::Shape(format!(
                "{states} x {actions} x {successors} = {transitions} transitions is more than the {RANDOM_MAX_TRANSITIONS} \
                 a spec may build (12 bytes each)"
            )),
        ));
    }
    let mut m = crate::generate::random(states, actions, successors, o.u64_or("seed", 0)?)
        .map_err(|e| EnvsError::model(o.env(), e))?;
    m.set_discount(o.probability_or("discount", crate::generate::RANDOM_DISCOUNT)?);
    Ok(m)
}

fn build_forest(o: &Options) -> Result<Mdp, EnvsError> {
    let mut m = crate::generate::forest(
        o.usize_or("states", crate::generate::FOREST_STATES)?,
        o.f64_or("r1", crate::generate::FOREST_R1)?,
        o.f64_or("r2", crate::generate::FOREST_R2)?,
        o.probability_or("p", crate::generate::FOREST_P)?,
    )
    .map_err(|e| EnvsError::model(o.env(), e))?;
    m.set_discount(o.probability_or("discount", crate::generate::FOREST_DISCOUNT)?);
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_every_builtin_by_name() {
        let names: Vec<&str> = builtins().iter().map(|i| i.name).collect();
        assert_eq!(&names[..4], ["delivery-grid", "grid4x4", "robot-nav", "personality"]);
        for gym_name in ["frozen-lake", "cliff-walking", "taxi", "FrozenLake-v1", "FrozenLake8x8-v1", "Taxi-v3"] {
            assert!(names.contains(&gym_name), "{gym_name} is not listed");
        }
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "a name is listed twice");
        for info in builtins() {
            let name = info.name;
            match make_env(name).unwrap_or_else(|e| panic!("{name}: {e}")) {
                Made::Model(m) => assert_eq!(m.name(), name),
                Made::Simulator(s) => {
                    assert_eq!(info.forms, Forms::Simulator, "{name}");
                    assert_eq!(s.name(), name);
                }
            }
        }
        let m = make("robot-nav:slip=0, step_reward=-0.1").unwrap();
        assert_eq!(m.name(), "robot-nav:slip=0,step_reward=-0.1");
        assert_eq!(m.outcomes(7, 0).count(), 1);
    }

    #[test]
    fn gymnasium_specs_go_through_the_gym_module() {
        let m = make("FrozenLake-v1").unwrap();
        assert_eq!((m.num_states(), m.num_actions(), m.max_steps()), (16, 4, Some(100)));
        let m = make("frozen-lake:map=8x8,slippery=false").unwrap();
        assert_eq!(m.num_states(), 64);
        let e = make("taxi:rainy=maybe").unwrap_err();
        assert!(matches!(&e, EnvsError::BadOptionValue { env, .. } if env == "taxi"), "{e:?}");
        assert!(e.to_string().starts_with("taxi: "), "{e}");
        let info = builtins().into_iter().find(|i| i.name == "FrozenLake-v1").unwrap();
        assert!(info.options.contains("slippery"), "{info:?}");
    }

    #[test]
    fn unknown_names_are_left_to_the_caller() {
        let unknown = |spec: &str| match make(spec) {
            Err(EnvsError::UnknownEnv { name, hint }) => (name, hint),
            other => panic!("{spec}: {other:?}"),
        };
        assert_eq!(unknown("no-such-env"), ("no-such-env".into(), None));
        assert_eq!(unknown("examples/personality.course"), ("examples/personality.course".into(), None));
        assert_eq!(unknown("C:/maps/x.map"), ("C".into(), None));
        assert_eq!(unknown("Delivery-Grid"), ("Delivery-Grid".into(), Some("delivery-grid")));
        assert_eq!(unknown("FrozenLake-v2:map=8x8"), ("FrozenLake-v2".into(), Some("FrozenLake-v1")));
    }

    #[test]
    fn unknown_option_is_named_with_the_accepted_ones() {
        let e = make("delivery-grid:slipp=0.1").unwrap_err();
        assert_eq!(
            e,
            EnvsError::UnknownOption {
                env: "delivery-grid".into(),
                key: "slipp".into(),
                hint: Some("slip"),
                accepted: vec!["slip", "discount"]
            }
        );
        assert_eq!(
            e.to_string(),
            "delivery-grid: unknown option `slipp` (did you mean `slip`?); accepted options: slip, discount"
        );
        let e = make("robot-nav:slip=0.1,gamma=0.9").unwrap_err();
        assert_eq!(e.to_string(), "robot-nav: unknown option `gamma`; accepted options: slip, discount, step_reward");
        let e = make("personality:slip=0.1").unwrap_err();
        assert_eq!(e.to_string(), "personality: unknown option `slip`; accepted options: discount");
    }

    #[test]
    fn bad_values_say_what_was_expected() {
        let e = make("delivery-grid:slip=1.5").unwrap_err();
        assert_eq!(e.to_string(), "delivery-grid: option `slip=1.5`: expected a number in [0, 1]");
        let e = make("grid4x4:discount=high").unwrap_err();
        assert_eq!(e.to_string(), "grid4x4: option `discount=high`: expected a number in [0, 1]");
        let e = make("robot-nav:step_reward=NaN").unwrap_err();
        assert_eq!(e.to_string(), "robot-nav: option `step_reward=NaN`: expected a finite number");
        let e = make("robot-nav:slip").unwrap_err();
        assert_eq!(
            e.to_string(),
            "robot-nav: malformed option `slip`: expected key=value (a spec is name:key=value,key=value)"
        );
        let e = make("robot-nav:slip=0.1,slip=0.2").unwrap_err();
        assert_eq!(e.to_string(), "robot-nav: option `slip` is given twice");
        assert!(matches!(make("robot-nav:slip=0.1,"), Err(EnvsError::MalformedOption { .. })));
        assert!(matches!(make("robot-nav:=3"), Err(EnvsError::MalformedOption { .. })));
    }

    #[test]
    fn empty_option_list_is_no_options() {
        let m = make("delivery-grid:").unwrap();
        assert_eq!(m.name(), "delivery-grid");
        assert_eq!(m, make("delivery-grid").unwrap());
    }

    #[test]
    fn options_change_the_model() {
        let m = make("delivery-grid:slip=0.2,discount=0.5").unwrap();
        assert_eq!(m.discount(), 0.5);
        let probs: Vec<f64> = m.outcomes(0, 3).map(|o| o.prob).collect();
        assert_eq!(probs, [0.8, 0.1, 0.1]);
        let m = make("personality:discount=0.5").unwrap();
        assert_eq!(m.discount(), 0.5);
    }

    #[test]
    fn typed_getters() {
        let o = Options::parse("x", "n=3,seed=18446744073709551615,flag=no,kind=forest").unwrap();
        assert_eq!(o.usize_or("n", 0), Ok(3));
        assert_eq!(o.u64_or("seed", 0), Ok(u64::MAX));
        assert_eq!(o.bool_or("flag", true), Ok(false));
        assert_eq!(o.choice_or("kind", &["random", "forest"], "random"), Ok("forest"));
        assert_eq!(o.usize_or("missing", 7), Ok(7));
        let e = o.choice_or("flag", &["random", "forest"], "random").unwrap_err();
        assert_eq!(e.to_string(), "x: option `flag=no`: expected one of random, forest");
        let e = Options::parse("x", "n=-1").unwrap().usize_or("n", 0).unwrap_err();
        assert_eq!(e.to_string(), "x: option `n=-1`: expected a non-negative integer");
        assert_eq!(Options::empty("x").check_keys(&[]), Ok(()),);
        let e = Options::parse("x", "a=1").unwrap().check_keys(&[]).unwrap_err();
        assert_eq!(e.to_string(), "x: unknown option `a`; it takes no options");
    }

    #[test]
    fn one_parser_reads_the_options_of_builtins_gymnasium_ids_and_the_drone_alike() {
        // the same key errors, with a did-you-mean, whichever family parses the spec
        for (spec, says) in [
            ("delivery-grid:slipp=0.1", "delivery-grid: unknown option `slipp` (did you mean `slip`?)"),
            ("frozen-lake:slipery=true", "frozen-lake: unknown option `slipery` (did you mean `slippery`?)"),
            ("FrozenLake-v1:mapp=4x4", "FrozenLake-v1: unknown option `mapp` (did you mean `map`?)"),
            ("taxi:rainy", "taxi: malformed option `rainy`: expected key=value"),
            ("cliff-walking:slippery=1,slippery=0", "cliff-walking: option `slippery` is given twice"),
            ("frozen-lake:slippery=true,is_slippery=false", "frozen-lake: option `slippery` is given twice"),
            ("drone:presett=small", "drone: unknown option `presett` (did you mean `preset`?)"),
        ] {
            let e = make(spec).unwrap_err().to_string();
            assert!(e.starts_with(says), "{spec}: {e}");
        }
        // and the same values: any case, `-` for `_`, on/off, fractions
        let a = make("frozen-lake:map=4x4,Is-Slippery=Off").unwrap();
        let b = make("frozen-lake:map=4x4,slippery=false").unwrap();
        assert_eq!(a.num_transitions(), b.num_transitions());
        let m = make("robot-nav:slip=1/4").unwrap();
        let mut quarter = make("robot-nav:slip=0.25").unwrap();
        quarter.set_name(m.name());
        assert_eq!(m, quarter);
        assert_eq!(split_spec(" taxi:rainy=true "), ("taxi", "rainy=true"));
        assert_eq!(split_spec("grid4x4"), ("grid4x4", ""));
    }

    /// Every built-in is a valid model, and the probabilities of every
    /// (state, action) pair sum to 1.
    #[test]
    fn every_builtin_is_valid_and_rows_sum_to_one() {
        for info in builtins().into_iter().filter(|i| i.forms != Forms::Simulator) {
            let m = make(info.name).unwrap();
            m.validate().unwrap();
            assert!(!info.summary.is_empty());
            for s in 0..m.num_states() {
                if m.is_terminal(s) {
                    continue;
                }
                for a in 0..m.num_actions() {
                    let sum: f64 = m.outcomes(s, a).map(|o| o.prob).sum();
                    assert!((sum - 1.0).abs() <= 1e-12, "{} ({s}, {a}) sums to {sum}", info.name);
                    assert!(m.outcomes(s, a).all(|o| o.prob > 0.0 && o.reward.is_finite()));
                }
            }
            let start: f64 = m.start().iter().map(|&(_, p)| p).sum();
            assert!((start - 1.0).abs() <= 1e-9, "{}: start sums to {start}", info.name);
        }
    }
}
