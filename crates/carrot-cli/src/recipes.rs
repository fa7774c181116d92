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

/// The recipe for an environment spec (its name before any `:options`).
pub fn recipe_for(spec: &str) -> Recipe {
    let name = spec.split(':').next().unwrap_or(spec);
    match name {
        "delivery-grid" => {
            Recipe { episodes: 500, epsilon: Schedule { start: 1.0, min: 0.05, decay: 0.99 }, ..GENERIC }
        }
        "grid4x4" => Recipe { episodes: 1000, ..GENERIC },
        "robot-nav" => Recipe { episodes: 5000, alpha: 0.05, ..GENERIC },
        "personality" => Recipe { episodes: 1000, max_episode_steps: 50, ..GENERIC },
        "FrozenLake-v1" | "frozen-lake" => Recipe {
            episodes: 20_000,
            alpha: 0.1,
            gamma: Some(0.99),
            epsilon: Schedule { start: 1.0, min: 0.01, decay: 0.9995 },
            max_episode_steps: 100,
        },
        "FrozenLake8x8-v1" => Recipe {
            episodes: 50_000,
            alpha: 0.1,
            gamma: Some(0.99),
            epsilon: Schedule { start: 1.0, min: 0.01, decay: 0.9999 },
            max_episode_steps: 200,
        },
        "CliffWalking-v1" | "CliffWalkingSlippery-v1" | "cliff-walking" => Recipe {
            episodes: 3000,
            alpha: 0.5,
            gamma: Some(0.99),
            epsilon: Schedule { start: 1.0, min: 0.01, decay: 0.995 },
            max_episode_steps: 500,
        },
        "Taxi-v3" | "Taxi-v4" | "taxi" => Recipe {
            episodes: 10_000,
            alpha: 0.5,
            gamma: Some(0.99),
            epsilon: Schedule { start: 1.0, min: 0.01, decay: 0.999 },
            max_episode_steps: 200,
        },
        _ => GENERIC,
    }
}
