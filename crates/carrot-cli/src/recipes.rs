//! Default learning recipes: the hyperparameters `carrot learn` uses for an
//! environment when no flag overrides them.
//!
//! The discount a learner uses is part of its recipe, not of the
//! environment: Gymnasium's environments are undiscounted (γ = 1), yet
//! Q-learning on them works best with γ < 1.

use carrot_core::Schedule;

/// One recipe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recipe {
    /// Episodes.
    pub episodes: u64,
    /// α.
    pub alpha: f64,
    /// γ (`None`: the environment's).
    pub gamma: Option<f64>,
    /// ε's schedule (per episode).
    pub epsilon: Schedule,
    /// Cap on steps per episode, when the environment has no time limit.
    pub max_episode_steps: u64,
}

const GENERIC: Recipe = Recipe {
    episodes: 2000,
    alpha: 0.1,
    gamma: None,
    epsilon: Schedule { start: 1.0, min: 0.05, decay: 0.995 },
    max_episode_steps: 1000,
};

/// The value of option `key` (or its Gymnasium spelling `is_key`) in a spec
/// `name:key=value,...`, if given.
fn option<'a>(spec: &'a str, key: &str) -> Option<&'a str> {
    let (_, options) = spec.split_once(':')?;
    let gym = format!("is_{key}");
    options
        .split(',')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| k.trim() == key || k.trim() == gym)
        .map(|(_, v)| v.trim())
}

fn is_true(v: Option<&str>) -> bool {
    matches!(v.map(str::to_ascii_lowercase).as_deref(), Some("true" | "1" | "yes" | "on"))
}

/// FrozenLake 8x8, slippery. γ = 0.999 rather than 0.99: the γ = 0.99
/// optimal policy succeeds within the 200-step limit with probability 0.863
/// only, the γ = 0.999 one with 0.886 (the optimum with a clock is 0.913).
/// A small constant α with many cheap episodes (about 25M steps, a couple of
/// seconds in a release build) gets there in every seed tried.
const FROZEN_LAKE_8X8: Recipe = Recipe {
    episodes: 300_000,
    alpha: 0.01,
    gamma: Some(0.999),
    epsilon: Schedule { start: 1.0, min: 0.05, decay: 0.99999 },
    max_episode_steps: 200,
};

/// The recipe for an environment spec (its name before any `:options`;
/// a few options, such as FrozenLake's `map=8x8`, Taxi's `rainy` and
/// CliffWalking's `slippery`, pick a different recipe).
///
/// Measured with exact grading under the time limit (seeds 0..9):
/// FrozenLake-v1 reaches 0.740 (optimum 0.744) and FrozenLake8x8-v1 at
/// least 0.867 (optimum 0.913) in every seed; Taxi-v3/v4 and
/// CliffWalking-v1 reach the optimum.
pub fn recipe_for(spec: &str) -> Recipe {
    let name = spec.split(':').next().unwrap_or(spec).trim();
    match name {
        "delivery-grid" => {
            Recipe { episodes: 500, epsilon: Schedule { start: 1.0, min: 0.05, decay: 0.99 }, ..GENERIC }
        }
        "grid4x4" => Recipe { episodes: 1000, ..GENERIC },
        "robot-nav" => Recipe { episodes: 5000, alpha: 0.05, ..GENERIC },
        "personality" => Recipe { episodes: 1000, max_episode_steps: 50, ..GENERIC },
        "FrozenLake-v1" | "frozen-lake" | "FrozenLake8x8-v1" => {
            let big = name == "FrozenLake8x8-v1" || option(spec, "map") == Some("8x8");
            let slippery = option(spec, "slippery").is_none_or(|v| is_true(Some(v)));
            if big && slippery {
                FROZEN_LAKE_8X8
            } else {
                Recipe {
                    episodes: 20_000,
                    alpha: 0.1,
                    gamma: Some(0.99),
                    epsilon: Schedule { start: 1.0, min: 0.01, decay: 0.9995 },
                    max_episode_steps: if big { 200 } else { 100 },
                }
            }
        }
        "CliffWalking-v1" | "CliffWalkingSlippery-v1" | "cliff-walking" => {
            if name == "CliffWalkingSlippery-v1" || is_true(option(spec, "slippery")) {
                // Slippery: noisy returns (the cliff costs -100), so a small α and many episodes.
                Recipe {
                    episodes: 200_000,
                    alpha: 0.02,
                    gamma: Some(0.99),
                    epsilon: Schedule { start: 1.0, min: 0.1, decay: 0.99998 },
                    max_episode_steps: 500,
                }
            } else {
                Recipe {
                    episodes: 3000,
                    alpha: 0.5,
                    gamma: Some(0.99),
                    epsilon: Schedule { start: 1.0, min: 0.01, decay: 0.995 },
                    max_episode_steps: 500,
                }
            }
        }
        "Taxi-v3" | "Taxi-v4" | "taxi" => {
            if is_true(option(spec, "rainy")) {
                Recipe {
                    episodes: 100_000,
                    alpha: 0.1,
                    gamma: Some(0.99),
                    epsilon: Schedule { start: 1.0, min: 0.1, decay: 0.9999 },
                    max_episode_steps: 200,
                }
            } else {
                // Dry Taxi is deterministic: α = 1 makes each update exact, and ε stays at 0.1
                // so that every start state's actions are tried.
                Recipe {
                    episodes: 20_000,
                    alpha: 1.0,
                    gamma: Some(0.99),
                    epsilon: Schedule { start: 1.0, min: 0.1, decay: 0.9995 },
                    max_episode_steps: 200,
                }
            }
        }
        _ => GENERIC,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_pick_the_recipe() {
        assert_eq!(recipe_for("FrozenLake8x8-v1"), FROZEN_LAKE_8X8);
        assert_eq!(recipe_for("frozen-lake:map=8x8"), FROZEN_LAKE_8X8);
        assert_eq!(recipe_for("frozen-lake:map=8x8,slippery=false").episodes, 20_000);
        assert_eq!(recipe_for("FrozenLake-v1").gamma, Some(0.99));
        assert_eq!(recipe_for("Taxi-v3").alpha, 1.0);
        assert_eq!(recipe_for("taxi:rainy=true").alpha, 0.1);
        assert_eq!(recipe_for("Taxi-v3:is_rainy=true").alpha, 0.1);
        assert_eq!(recipe_for("cliff-walking:slippery=true"), recipe_for("CliffWalkingSlippery-v1"));
        assert_eq!(recipe_for("no-such-env"), GENERIC);
    }
}
