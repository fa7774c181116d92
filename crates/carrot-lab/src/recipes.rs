//! Default learning recipes: the hyperparameters `carrot learn` uses for an
//! environment when no flag overrides them, and the one rule for how long
//! an episode may last.
//!
//! The discount a learner uses is part of its recipe, not of the
//! environment: Gymnasium's environments are undiscounted (γ = 1), yet
//! Q-learning on them works best with γ < 1.
//!
//! A recipe follows the model, not its name: it is chosen by what the model
//! is (its size, whether its moves slip), never by re-reading the option
//! text: `frozen-lake:map=8x8,slippery=off` gets the deterministic lake's
//! recipe because the model it builds does not slip. A model whose name
//! names no recipe (a file, `carrot.Mdp.from_gymnasium`, a Gymnasium id
//! under the `carrot/` namespace) gets the recipe of the built-in with the
//! same dynamics ([`identify`]), and a recipe's name without a model (a
//! Gymnasium environment learned in process) is read through the built-in
//! it names, so `gym.make("FrozenLake-v1")` gets the slippery lake's recipe.

use carrot_core::{EnvSpec, Mdp, Schedule};

/// One recipe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recipe {
    /// What the recipe is for, as `carrot learn --explain` names it.
    pub name: &'static str,
    /// Episodes.
    pub episodes: u64,
    /// Where the episodes came from.
    pub budget: BudgetRule,
    /// α's schedule.
    pub alpha: Schedule,
    /// γ (`None`: the environment's).
    pub gamma: Option<f64>,
    /// ε's schedule (per episode).
    pub epsilon: Schedule,
    /// Steps per episode when the environment has no time limit of its own.
    pub time_limit: u32,
    /// Whether episodes start from exploring starts (a state and a first
    /// action drawn uniformly) unless `--start` says otherwise: the
    /// continuing recipe of on-policy learners ([`Recipe::for_learner`]).
    pub exploring_starts: bool,
}

/// The steps an episode may last when neither the environment nor its recipe says otherwise.
pub const DEFAULT_TIME_LIMIT: u32 = 1000;

impl Recipe {
    /// The recipe a run with a budget of its own (`--episodes`, `--steps`)
    /// uses: the per-pair recipe's rates are tied to its budget, so a budget
    /// given gets the generic recipe's, as before the per-pair rule; every
    /// other recipe is kept.
    pub fn with_budget_given(self) -> Recipe {
        match self.budget {
            BudgetRule::PerPair { .. } => GENERIC,
            BudgetRule::Recipe => self,
        }
    }
}

impl Recipe {
    /// The recipe the learner `algorithm` uses: on a continuing model an
    /// on-policy learner ([`carrot_algos::learners::on_policy`]) gets
    /// [`CONTINUING_ON_POLICY`], since the continuing recipe's uniformly
    /// random behaviour would teach it the random policy's values; every
    /// other recipe and learner keeps its recipe.
    pub fn for_learner(self, algorithm: &str) -> Recipe {
        if self == CONTINUING && carrot_algos::learners::on_policy(algorithm) {
            CONTINUING_ON_POLICY
        } else {
            self
        }
    }
}

/// Where a recipe's episodes came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BudgetRule {
    /// A number of the recipe's own, measured on its environment.
    Recipe,
    /// One episode per pair that matters ([`pairs_that_matter`]), rounded
    /// up to a multiple of [`PER_PAIR_ROUND`] and at most [`PER_PAIR_CAP`]:
    /// the rule of a model with no recipe of its own and more than
    /// [`PER_PAIR_MIN_PAIRS`] pairs that matter.
    PerPair {
        /// The model's pairs that matter.
        pairs: usize,
    },
}

/// A model with no recipe of its own gets a budget from its size when it
/// has more pairs that matter than this (ten times the generic recipe's
/// 2,000 episodes); below, the generic recipe's 2,000 episodes.
pub const PER_PAIR_MIN_PAIRS: usize = 20_000;

/// The per-pair budget is rounded up to a multiple of this many episodes.
pub const PER_PAIR_ROUND: u64 = 10_000;

/// The most episodes the per-pair rule gives (a model with more pairs than
/// this gets this many: at the drone's 45 steps an episode, 90 M steps).
pub const PER_PAIR_CAP: u64 = 2_000_000;

const GENERIC: Recipe = Recipe {
    name: "generic",
    episodes: 2000,
    budget: BudgetRule::Recipe,
    alpha: Schedule::constant(0.1),
    gamma: None,
    epsilon: Schedule::exponential(1.0, 0.995, 0.05),
    time_limit: DEFAULT_TIME_LIMIT,
    exploring_starts: false,
};

/// FrozenLake 8x8, slippery. γ = 0.999 rather than 0.99: the γ = 0.99
/// optimal policy succeeds within the 200-step limit with probability 0.863
/// only, the γ = 0.999 one with 0.886 (the optimum with a clock is 0.913).
/// A small constant α with many cheap episodes (about 25M steps, a couple of
/// seconds in a release build) gets there in every seed tried.
const FROZEN_LAKE_8X8: Recipe = Recipe {
    name: "FrozenLake 8x8, slippery",
    episodes: 300_000,
    budget: BudgetRule::Recipe,
    alpha: Schedule::constant(0.01),
    gamma: Some(0.999),
    epsilon: Schedule::exponential(1.0, 0.99999, 0.05),
    time_limit: 200,
    exploring_starts: false,
};

/// A built-in simulator with no explicit model (`drone:preset=medium|large`,
/// `drone-continuous`; `carrot_lab::simulator` says which learner): many
/// short episodes with a slow ε decay. Measured in docs/drone.md.
pub const SIMULATOR: Recipe = Recipe {
    name: "simulator (no explicit model)",
    episodes: 200_000,
    budget: BudgetRule::Recipe,
    alpha: Schedule::constant(0.1),
    gamma: None,
    epsilon: Schedule::exponential(1.0, 0.99997, 0.05),
    time_limit: DEFAULT_TIME_LIMIT,
    exploring_starts: false,
};

/// A model with no terminal state and no recipe of its own (a continuing
/// task such as a Russell & Norvig maze with no exits). Uniform starts (the
/// CLI's default there) with a uniformly random behaviour visit every pair
/// evenly, and Q-learning, being off-policy, learns Q* from them; the rate
/// 1/n^0.6 per pair averages the noise away. On the 6x6 course maze
/// (`examples/rn-maze.grid`, γ 0.99) the greedy policy is optimal in every
/// cell in 9 of the seeds 0..10 (10 M steps each, about 2 s). On-policy
/// learners (SARSA and kin) would learn the random policy's values from this
/// behaviour: they get [`CONTINUING_ON_POLICY`] ([`Recipe::for_learner`]).
pub const CONTINUING: Recipe = Recipe {
    name: "continuing (no terminal state)",
    episodes: 10_000,
    budget: BudgetRule::Recipe,
    alpha: Schedule { curve: carrot_core::Curve::Visits { scale: 1.0, power: 0.6 }, per: carrot_core::Per::Visit },
    gamma: None,
    epsilon: Schedule::exponential(1.0, 1.0, 1.0),
    time_limit: DEFAULT_TIME_LIMIT,
    exploring_starts: false,
};

/// The continuing recipe of an on-policy learner (SARSA, Expected SARSA,
/// n-step SARSA, SARSA(λ), Monte Carlo, tile SARSA): its greedy policy is
/// optimal only when its behaviour is nearly greedy, and a nearly greedy
/// behaviour from uniform starts keeps to the pairs it likes (on the forest
/// it cuts young trees and never learns that waiting pays). So exploring
/// starts (a random state and first action) over short episodes of 100
/// steps try every pair, while ε decays from 1 to a floor of 0.01 in about
/// half of the 100,000 episodes (10 M steps, as the off-policy recipe); the
/// rate 1/√n per pair forgets the random early policy's values faster than
/// 1/n^0.6 (with which SARSA reaches 0.92 of the optimum on the course
/// maze) yet averages Monte Carlo's noisy returns, which a constant α does
/// not (0.745 on the forest at α 0.05). Measured in release with
/// `python3 bench/defaults.py --continuing` on pymdptoolbox's forest (3
/// and 10 states) and `examples/rn-maze.grid`, seeds 0..9: every on-policy
/// learner reaches at least 0.995 of the optimum in every seed (5-27 s for
/// ten seeds), where the off-policy recipe gave them 0.745 (forest, 10
/// states) and 0.72-0.83 (maze).
pub const CONTINUING_ON_POLICY: Recipe = Recipe {
    name: "continuing (no terminal state), on-policy learner",
    episodes: 100_000,
    budget: BudgetRule::Recipe,
    alpha: Schedule { curve: carrot_core::Curve::Visits { scale: 1.0, power: 0.5 }, per: carrot_core::Per::Visit },
    gamma: None,
    epsilon: Schedule::exponential(1.0, 0.99991, 0.01),
    time_limit: 100,
    exploring_starts: true,
};

/// Whether a model's episodes can never end: no terminal state and no terminating outcome.
pub fn continuing(m: &Mdp) -> bool {
    !m.terminal_states().iter().any(|&t| t) && !(0..m.num_transitions()).any(|k| m.terminates(k))
}

/// Where an episode's time limit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitSource {
    /// `--time-limit` (0: none).
    Flag,
    /// The environment's own.
    Environment,
    /// The recipe's, because the environment has none.
    Recipe,
}

impl LimitSource {
    /// Whose limit it is, as the reports say it.
    pub fn whose(&self) -> &'static str {
        match self {
            LimitSource::Flag => "--time-limit",
            LimitSource::Environment => "the environment's",
            LimitSource::Recipe => "the recipe's; the environment has none",
        }
    }
}

/// The time limit that training, evaluation and logging share:
/// `--time-limit` (0 for none), else the environment's own, else the recipe's.
pub fn time_limit(flag: Option<u32>, spec: &EnvSpec, recipe: &Recipe) -> (Option<u32>, LimitSource) {
    match (flag, spec.max_steps) {
        (Some(0), _) => (None, LimitSource::Flag),
        (Some(n), _) => (Some(n), LimitSource::Flag),
        (None, Some(n)) => (Some(n), LimitSource::Environment),
        (None, None) => (Some(recipe.time_limit), LimitSource::Recipe),
    }
}

/// Whether some pair of `m` has more than one outcome.
fn slips(m: &Mdp) -> bool {
    (0..m.num_states()).any(|s| (0..m.num_actions()).any(|a| m.range(s, a).len() > 1))
}

/// The recipe for an environment: its name (before any `:options`) and its
/// model, when it has one (an environment program gets the generic recipe
/// unless its name says otherwise).
///
/// Measured with exact grading under the time limit (seeds 0..9):
/// FrozenLake-v1 reaches 0.740 (optimum 0.744) and FrozenLake8x8-v1 at
/// least 0.867 (optimum 0.913) in every seed; Taxi-v3/v4 and
/// CliffWalking-v1 reach the optimum.
pub fn recipe_for(spec: &str, model: Option<&Mdp>) -> Recipe {
    choose(spec, model).0
}

/// Why [`recipe_for`] chose a recipe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chosen {
    /// The environment's name has a recipe.
    Name(&'static str),
    /// The model has the dynamics of this built-in, which has a recipe ([`identify`]).
    Twin(&'static str),
    /// Neither: the recipe follows what the model is (continuing, large, or else generic).
    Model,
}

/// [`recipe_for`] and why it chose that recipe.
pub fn choose(spec: &str, model: Option<&Mdp>) -> (Recipe, Chosen) {
    let spec = spec.trim().strip_prefix(NAMESPACE).unwrap_or(spec.trim());
    let name = carrot_envs::registry::split_spec(spec).0;
    match RECIPE_NAMES.iter().find(|&&n| n == name) {
        Some(&known) => (by_name(spec, name, model), Chosen::Name(known)),
        None => match model.and_then(identify) {
            Some(twin) => (recipe_for(twin, model), Chosen::Twin(twin)),
            None => (by_name(spec, name, model), Chosen::Model),
        },
    }
}

/// The recipe of the name `name` (of `spec`) for `model`, or what the model is when the name has none.
fn by_name(spec: &str, name: &str, model: Option<&Mdp>) -> Recipe {
    // A name without a model is read through the built-in it names.
    let built = match model {
        None if has_recipe(name) => carrot_envs::registry::make(spec).ok(),
        _ => None,
    };
    let model = model.or(built.as_ref());
    let slippery = model.is_some_and(slips);
    match name {
        "delivery-grid" => {
            Recipe { name: "delivery-grid", episodes: 500, epsilon: Schedule::exponential(1.0, 0.99, 0.05), ..GENERIC }
        }
        "grid4x4" => Recipe { name: "grid4x4", episodes: 1000, ..GENERIC },
        // A slow ε decay over many short episodes: 10 of 10 seeds reach 0.98 of the optimum.
        "robot-nav" => Recipe {
            name: "robot-nav",
            episodes: 20_000,
            alpha: Schedule::constant(0.05),
            epsilon: Schedule::exponential(1.0, 0.9995, 0.05),
            ..GENERIC
        },
        // Noisy rewards: the sample average (α = 1/n per pair) settles where a constant α keeps moving.
        "personality" => {
            Recipe { name: "personality", episodes: 1000, alpha: Schedule::visits(1.0), time_limit: 50, ..GENERIC }
        }
        "FrozenLake-v1" | "frozen-lake" | "FrozenLake8x8-v1" => {
            let big = model.map_or(name == "FrozenLake8x8-v1", |m| m.num_states() > 16);
            if big && (slippery || model.is_none()) {
                FROZEN_LAKE_8X8
            } else if big || !slippery {
                Recipe {
                    name: if big { "FrozenLake 8x8, not slippery" } else { "FrozenLake 4x4, not slippery" },
                    episodes: 20_000,
                    budget: BudgetRule::Recipe,
                    alpha: Schedule::constant(0.1),
                    gamma: Some(0.99),
                    epsilon: Schedule::exponential(1.0, 0.9995, 0.01),
                    time_limit: if big { 200 } else { 100 },
                    exploring_starts: false,
                }
            } else {
                // FrozenLake-v1: a rate of 1/n^0.6 per pair averages the slips away, and a floor of
                // 0.05 keeps every learner exploring; measured over seeds 0..9, every learner but
                // Dyna-Q (whose model keeps only the last outcome of a pair) reaches 0.95 of the
                // optimum in at least 9 of 10 seeds.
                Recipe {
                    name: "FrozenLake 4x4, slippery",
                    episodes: 40_000,
                    budget: BudgetRule::Recipe,
                    alpha: Schedule {
                        curve: carrot_core::Curve::Visits { scale: 1.0, power: 0.6 },
                        per: carrot_core::Per::Visit,
                    },
                    gamma: Some(0.99),
                    epsilon: Schedule::exponential(1.0, 0.9998, 0.05),
                    time_limit: 100,
                    exploring_starts: false,
                }
            }
        }
        "CliffWalking-v1" | "CliffWalkingSlippery-v1" | "cliff-walking" => {
            if slippery {
                // Slippery: noisy returns (the cliff costs -100), so a small α and many episodes.
                Recipe {
                    name: "CliffWalking, slippery",
                    episodes: 200_000,
                    budget: BudgetRule::Recipe,
                    alpha: Schedule::constant(0.02),
                    gamma: Some(0.99),
                    epsilon: Schedule::exponential(1.0, 0.99998, 0.1),
                    time_limit: 500,
                    exploring_starts: false,
                }
            } else {
                Recipe {
                    name: "CliffWalking",
                    episodes: 3000,
                    budget: BudgetRule::Recipe,
                    alpha: Schedule::constant(0.5),
                    gamma: Some(0.99),
                    epsilon: Schedule::exponential(1.0, 0.995, 0.01),
                    time_limit: 500,
                    exploring_starts: false,
                }
            }
        }
        "Taxi-v3" | "Taxi-v4" | "taxi" => {
            if slippery {
                Recipe {
                    name: "Taxi, rainy",
                    episodes: 100_000,
                    budget: BudgetRule::Recipe,
                    alpha: Schedule::constant(0.1),
                    gamma: Some(0.99),
                    epsilon: Schedule::exponential(1.0, 0.9999, 0.1),
                    time_limit: 200,
                    exploring_starts: false,
                }
            } else {
                // Dry Taxi is deterministic: α = 1 makes each update exact, and ε stays at 0.1
                // so that every start state's actions are tried.
                Recipe {
                    name: "Taxi",
                    episodes: 20_000,
                    budget: BudgetRule::Recipe,
                    alpha: Schedule::constant(1.0),
                    gamma: Some(0.99),
                    epsilon: Schedule::exponential(1.0, 0.9995, 0.1),
                    time_limit: 200,
                    exploring_starts: false,
                }
            }
        }
        "drone" | "drone-continuous" if model.is_none() => SIMULATOR,
        _ if model.is_some_and(continuing) => CONTINUING,
        _ => match model.map(|m| pairs_that_matter(m, &m.reachable())) {
            Some(pairs) if pairs > PER_PAIR_MIN_PAIRS => large(pairs),
            _ => GENERIC,
        },
    }
}

/// The pairs that matter of `m` (`reachable` is [`Mdp::reachable`]): the
/// pairs with outcomes of the reachable non-terminal states, the pairs an
/// agent can be asked to act in.
pub fn pairs_that_matter(m: &Mdp, reachable: &[bool]) -> usize {
    (0..m.num_states())
        .filter(|&s| reachable[s] && !m.is_terminal(s))
        .map(|s| (0..m.num_actions()).filter(|&a| m.has_outcomes(s, a)).count())
        .sum()
}

/// The episodes of the per-pair rule for a model with `pairs` pairs that
/// matter ([`BudgetRule::PerPair`]).
pub fn per_pair_episodes(pairs: usize) -> u64 {
    (pairs as u64).div_ceil(PER_PAIR_ROUND).saturating_mul(PER_PAIR_ROUND).clamp(PER_PAIR_ROUND, PER_PAIR_CAP)
}

/// The recipe of a model with no recipe of its own and many pairs (the
/// drone's cities): one episode per pair that matters ([`per_pair_episodes`]);
/// α = 1/n^0.6 per pair, which averages the outcomes' noise away where a
/// constant α keeps moving; ε decays as 1 − 10/E per episode over a budget
/// of E episodes, reaching its floor of 0.05 after about 30% of them, so
/// that the first third explores the whole city. Measured on the small
/// drone city (94,752 pairs that matter, so 100,000 episodes), seeds 0..9:
/// at least 0.955 of the optimum in every seed, where the generic recipe
/// with 100,000 episodes reaches 0.913-0.95 (α = 0.1 keeps moving) and
/// with its own 2,000 episodes −0.55.
fn large(pairs: usize) -> Recipe {
    let episodes = per_pair_episodes(pairs);
    Recipe {
        name: "large model (no recipe of its own)",
        episodes,
        budget: BudgetRule::PerPair { pairs },
        alpha: Schedule { curve: carrot_core::Curve::Visits { scale: 1.0, power: 0.6 }, per: carrot_core::Per::Visit },
        gamma: None,
        epsilon: Schedule::exponential(1.0, 1.0 - 10.0 / episodes as f64, 0.05),
        time_limit: DEFAULT_TIME_LIMIT,
        exploring_starts: false,
    }
}

/// The namespace carrot's environments are registered under in Gymnasium
/// (`carrot/FrozenLake-v1`): the recipe is the built-in's.
pub const NAMESPACE: &str = "carrot/";

/// The names [`recipe_for`] has a recipe of its own for.
const RECIPE_NAMES: &[&str] = &[
    "delivery-grid",
    "grid4x4",
    "robot-nav",
    "personality",
    "FrozenLake-v1",
    "frozen-lake",
    "FrozenLake8x8-v1",
    "CliffWalking-v1",
    "CliffWalkingSlippery-v1",
    "cliff-walking",
    "Taxi-v3",
    "Taxi-v4",
    "taxi",
];

fn has_recipe(name: &str) -> bool {
    RECIPE_NAMES.contains(&name)
}

/// The built-ins with a recipe, one spec per distinct model: what [`identify`] compares with.
const TWINS: &[&str] = &[
    "delivery-grid",
    "grid4x4",
    "robot-nav",
    "personality",
    "FrozenLake-v1",
    "frozen-lake:slippery=false",
    "FrozenLake8x8-v1",
    "frozen-lake:map=8x8,slippery=false",
    "CliffWalking-v1",
    "CliffWalkingSlippery-v1",
    "Taxi-v4",
    "taxi:rainy=true",
];

/// Whether `a` and `b` have the same dynamics, outcome for outcome: the
/// same states, actions, terminal states, start distribution and outcomes
/// of every pair taken outside a terminal state (next state, probability,
/// reward, whether it terminates). Names, discount, time limit and the
/// moves out of terminal states, which are never taken, may differ (a TOML
/// file has none of the latter, a gymnasium-json file no names).
pub fn same_dynamics(a: &Mdp, b: &Mdp) -> bool {
    let (s, n) = (a.num_states(), a.num_actions());
    if s != b.num_states()
        || n != b.num_actions()
        || a.terminal_states() != b.terminal_states()
        || a.start() != b.start()
    {
        return false;
    }
    (0..s).filter(|&st| !a.is_terminal(st)).all(|st| {
        (0..n).all(|ac| {
            let (ra, rb) = (a.range(st, ac), b.range(st, ac));
            let sa = st * n + ac;
            ra.len() == rb.len()
                && ra.zip(rb).all(|(i, j)| {
                    a.next_state(i) == b.next_state(j)
                        && a.probabilities()[i] == b.probabilities()[j]
                        && a.terminates(i) == b.terminates(j)
                        && a.reward(sa, i) == b.reward(sa, j)
                })
        })
    })
}

/// The spec of the built-in with a recipe whose model has the same
/// dynamics as `m` ([`same_dynamics`]), if any: what gives a file holding
/// FrozenLake, or Gymnasium's FrozenLake read through its `P`, the lake's
/// recipe.
pub fn identify(m: &Mdp) -> Option<&'static str> {
    static BUILT: std::sync::OnceLock<Vec<(&'static str, Mdp)>> = std::sync::OnceLock::new();
    // built once, the first time a model is identified: a few hundred states each
    let built = BUILT.get_or_init(|| {
        TWINS.iter().filter_map(|&spec| carrot_envs::registry::make(spec).ok().map(|b| (spec, b))).collect()
    });
    built.iter().find(|(_, b)| same_dynamics(b, m)).map(|(spec, _)| *spec)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recipe(spec: &str) -> Recipe {
        let m = carrot_envs::registry::make(spec).unwrap();
        recipe_for(spec, Some(&m))
    }

    #[test]
    fn on_policy_learners_get_their_own_continuing_recipe_and_the_others_keep_theirs() {
        let forest = recipe("forest");
        assert_eq!(forest, CONTINUING);
        for l in carrot_algos::learners::LEARNERS {
            let on = l.learns == carrot_algos::learners::Learns::Behaviour;
            let expected = if on { CONTINUING_ON_POLICY } else { CONTINUING };
            assert_eq!(forest.for_learner(l.name), expected, "{}", l.name);
            // a recipe of a model with terminal states, or by name, is every learner's
            for spec in ["FrozenLake-v1", "drone", "personality"] {
                assert_eq!(recipe(spec).for_learner(l.name), recipe(spec), "{} on {spec}", l.name);
            }
        }
        assert_ne!(CONTINUING_ON_POLICY.exploring_starts, CONTINUING.exploring_starts);
        assert_ne!(CONTINUING_ON_POLICY.epsilon, CONTINUING.epsilon);
        // its budget is its own, given or not
        assert_eq!(CONTINUING_ON_POLICY.with_budget_given(), CONTINUING_ON_POLICY);
    }

    #[test]
    fn the_model_not_the_option_text_picks_the_recipe() {
        assert_eq!(recipe("FrozenLake8x8-v1"), FROZEN_LAKE_8X8);
        assert_eq!(recipe("frozen-lake:map=8x8"), FROZEN_LAKE_8X8);
        assert_eq!(recipe("frozen-lake:map=8x8,slippery=false").episodes, 20_000);
        assert_eq!(recipe("frozen-lake:map=8x8,Slippery=off").episodes, 20_000);
        assert_eq!(recipe("FrozenLake-v1").gamma, Some(0.99));
        assert_eq!(recipe("Taxi-v3").alpha, Schedule::constant(1.0));
        assert_eq!(recipe("taxi:rainy=true").alpha, Schedule::constant(0.1));
        assert_eq!(recipe("cliff-walking:slippery=true"), recipe("CliffWalkingSlippery-v1"));
        assert_eq!(recipe_for("no-such-env", None), GENERIC);
    }

    #[test]
    fn the_small_drone_city_gets_one_episode_per_pair_that_matters() {
        let r = recipe("drone");
        assert_eq!(r.budget, BudgetRule::PerPair { pairs: 94_752 });
        assert_eq!(r.episodes, 100_000);
        assert_eq!(r.epsilon, Schedule::exponential(1.0, 0.9999, 0.05));
        assert_eq!(r.alpha.curve, carrot_core::Curve::Visits { scale: 1.0, power: 0.6 });
        assert_eq!(choose("drone", carrot_envs::registry::make("drone").ok().as_ref()).1, Chosen::Model);
        // the rule's rounding, floor and cap
        // a budget given keeps the generic recipe's rates, and its outputs as they were
        assert_eq!(r.with_budget_given(), GENERIC);
        assert_eq!(recipe("Taxi-v3").with_budget_given(), recipe("Taxi-v3"));
        assert_eq!(per_pair_episodes(PER_PAIR_MIN_PAIRS + 1), 30_000);
        assert_eq!(per_pair_episodes(100_000), 100_000);
        assert_eq!(per_pair_episodes(usize::MAX), PER_PAIR_CAP);
        // a small model with episodes that end keeps the generic recipe, and a recipe by name keeps its own
        assert_eq!(recipe("drone:map=D..9/...9/..a.,levels=3"), GENERIC);
        assert_eq!(recipe("Taxi-v3").budget, BudgetRule::Recipe);
        assert_eq!(choose("Taxi-v3", None).1, Chosen::Name("Taxi-v3"));
    }

    #[test]
    fn a_model_gets_its_recipe_by_what_it_is_whatever_its_name() {
        for twin in TWINS {
            let m = carrot_envs::registry::make(twin).unwrap();
            // the size table of identify() knows every twin
            assert_eq!(identify(&m), Some(*twin), "{twin}");
            let mut renamed = m.clone();
            renamed.set_name("lake.toml");
            assert_eq!(recipe_for("some/file.toml", Some(&renamed)), recipe(twin), "{twin}");
            assert_eq!(recipe_for(&format!("carrot/{twin}"), Some(&m)), recipe(twin), "{twin}");
        }
        // a name without a model is read through the built-in it names: Gymnasium's slippery lake
        assert_eq!(recipe_for("FrozenLake-v1", None), recipe("FrozenLake-v1"));
        assert_eq!(recipe_for("CliffWalkingSlippery-v1", None), recipe("CliffWalkingSlippery-v1"));
        assert_eq!(recipe_for("Taxi-v4", None), recipe("Taxi-v4"));
        let random = carrot_envs::registry::make("random:states=16,actions=4").unwrap();
        assert_eq!(identify(&random), None);
    }
}
