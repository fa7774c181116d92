//! The options of a learning run: one definition, whose field names are
//! `carrot learn`'s flags (`--planning-steps`), an experiment file's keys
//! (`planning_steps`) and the Python package's keyword arguments, turned
//! into [`Settings`] in one place ([`LearnerOptions::settings`]).
//!
//! Every unset value comes from the environment's recipe
//! ([`crate::recipes`]), then from the learner's defaults; the few options
//! that have a default of their own ([`DEFAULT_EVAL_EPISODES`]) define it
//! here, and the command line shows it from here.

use std::fmt;
use std::str::FromStr;

use carrot_algos::learners::{Exploration, Settings, Traces, Visits, LEARNERS};
use carrot_core::{CarrotRng, Curve, Observe, Per, Schedule};
use serde::Deserialize;
use serde_json::{json, Value};

use crate::error::LabError;
pub use crate::error::UnknownChoice;
use crate::recipes::Recipe;

/// Episodes of greedy evaluation after learning, unless told otherwise.
pub const DEFAULT_EVAL_EPISODES: u64 = 100;

/// The learner used when none is named.
pub const DEFAULT_ALGORITHM: &str = "q-learning";

/// One value of a closed set of choices: the value, the name it is written
/// as (a flag's value, an experiment file's string) and a one-line help.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Choice<T: 'static> {
    /// The value.
    pub value: T,
    /// Its name.
    pub name: &'static str,
    /// What it means, in one line.
    pub help: &'static str,
}

/// Defines a closed set of choices once: the enum, its table of names and
/// help lines ([`Choice`]), and its parsing and printing by those names.
macro_rules! choices {
    ($(#[$meta:meta])* pub enum $name:ident { $($(#[$vmeta:meta])* $variant:ident = $text:literal: $help:literal,)* }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum $name {
            $($(#[$vmeta])* #[doc = $help] $variant,)*
        }

        impl $name {
            /// Every value, with its name and help.
            pub const ALL: &'static [Choice<$name>] =
                &[$(Choice { value: $name::$variant, name: $text, help: $help }),*];
            const NAMES: &'static [&'static str] = &[$($text),*];

            /// The name it is written as.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $text,)*
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }

        impl FromStr for $name {
            type Err = UnknownChoice;
            fn from_str(s: &str) -> Result<Self, UnknownChoice> {
                Self::ALL
                    .iter()
                    .find(|c| c.name == s)
                    .map(|c| c.value)
                    .ok_or_else(|| UnknownChoice { given: s.to_string(), known: Self::NAMES.to_vec() })
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = String::deserialize(d)?;
                s.parse().map_err(|_| serde::de::Error::unknown_variant(&s, Self::NAMES))
            }
        }
    };
}

choices! {
    /// What ε's t counts.
    pub enum DecayPerKind {
        Episode = "episode": "Episodes",
        Step = "step": "Steps",
    }
}

choices! {
    /// How actions are chosen while learning.
    pub enum ExplorationKind {
        EpsilonGreedy = "epsilon-greedy": "With probability epsilon a random action, else a greedy one (ties at random)",
        Softmax = "softmax": "Softmax (Boltzmann): P(a) proportional to exp(Q(s,a) / temperature)",
        Ucb = "ucb": "Greedy on Q(s,a) + c sqrt(ln N(s) / N(s,a)); every untried action first",
    }
}

choices! {
    /// How eligibility traces grow.
    pub enum TracesKind {
        Replacing = "replacing": "e(s,a) <- 1",
        Accumulating = "accumulating": "e(s,a) <- e(s,a) + 1",
    }
}

choices! {
    /// Which visits Monte Carlo averages.
    pub enum VisitsKind {
        First = "first": "The first visit of a pair in each episode",
        Every = "every": "Every visit",
    }
}

choices! {
    /// What a learner keys its table on.
    #[derive(Default)]
    pub enum ObserveKind {
        #[default]
        State = "state": "The true state",
        Percept = "percept": "The percept the environment emits (Agent_with_Personality senses smile/cry/glare/snore)",
    }
}

choices! {
    /// Where learning episodes start.
    pub enum StartKind {
        Model = "model": "The model's start distribution",
        Uniform = "uniform": "A uniformly random non-terminal state",
        Exploring = "exploring": "Exploring starts (Sutton & Barto): a uniformly random non-terminal state, then a uniformly random first action",
    }
}

choices! {
    /// Which random stream the environment draws from.
    #[derive(Default)]
    pub enum RngKind {
        #[default]
        Carrot = "carrot": "carrot's own PCG64 streams",
        Numpy = "numpy": "numpy's Generator(PCG64(SeedSequence(seed))), as Gymnasium's reset(seed=...) makes it",
    }
}

choices! {
    /// Which planner `carrot solve` and `carrot.solve` run ([`crate::planning`]).
    #[derive(Default)]
    pub enum PlanMethod {
        #[default]
        Auto = "auto": "vi, or span on a model of at least 100,000 states with 0 < γ < 1 whose episodes never end (the report says which)",
        Vi = "vi": "Value iteration with Jacobi sweeps (parallel over states)",
        Gs = "gs": "Value iteration with Gauss-Seidel sweeps (in place, in state order)",
        Pi = "pi": "Policy iteration (exact evaluation, greedy improvement)",
        Mpi = "mpi": "Modified policy iteration (a greedy backup, then --sweeps partial evaluation sweeps)",
        Span = "span": "Value iteration with Jacobi sweeps, stopped by the span rule (MacQueen's bounds): the same guarantee as vi's in far fewer sweeps when 0 < γ < 1",
    }
}

choices! {
    /// What `carrot solve` and `carrot.solve` optimise ([`crate::planning`]).
    #[derive(Default)]
    pub enum Criterion {
        #[default]
        Discounted = "discounted": "The expected discounted return (the total reward at γ = 1): V*, Q* and an optimal policy",
        Average = "average": "The long-run average reward per step: the gain ρ and the bias h, by relative value iteration (continuing unichain models)",
    }
}

choices! {
    /// Which belief solver `carrot solve` runs on a model with percepts ([`crate::pomdp`]).
    #[derive(Default)]
    pub enum BeliefMethod {
        #[default]
        Auto = "auto": "hsvi (both bounds, refined until their gap at the start belief is below --gap)",
        Hsvi = "hsvi": "Heuristic search value iteration: α-vector lower bound, sawtooth upper bound over the fast informed bound",
        Pbvi = "pbvi": "Point-based value iteration over beliefs reached from the start (a lower bound; the fast informed bound above it)",
        Exact = "exact": "Incremental pruning with linear-program pruning (exact value iteration over beliefs; small problems)",
        Fib = "fib": "The fast informed bound (an upper bound) and the blind policies (a lower bound), in one pass",
        Qmdp = "qmdp": "QMDP (an upper bound: the value of seeing the state from the next step on) and the blind policies",
    }
}

impl ObserveKind {
    /// The core's [`Observe`].
    pub fn observe(self) -> Observe {
        match self {
            ObserveKind::State => Observe::State,
            ObserveKind::Percept => Observe::Percept,
        }
    }
}

/// A number or a written schedule, as text (an experiment file may write `alpha = 0.1`).
fn text<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum T {
        S(String),
        F(f64),
        I(i64),
    }
    Ok(Option::<T>::deserialize(d)?.map(|t| match t {
        T::S(s) => s,
        T::F(f) => f.to_string(),
        T::I(i) => i.to_string(),
    }))
}

/// Declares the learner's options once, as the fields of both
/// [`LearnerOptions`] (an experiment's `[[config]]`) and [`LearnOptions`]
/// (a whole run), with the conversions between them.
macro_rules! learner_options {
    ($($(#[$fmeta:meta])* $field:ident: $ty:ty,)*) => {
        /// The learner and its hyperparameters: the keys of an experiment
        /// file's `[[config]]` and `carrot learn`'s learner flags (with `_`
        /// for `-`). Unset values come from the environment's recipe, then
        /// from the learner's defaults.
        #[derive(Debug, Clone, Default, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct LearnerOptions {
            $($(#[$fmeta])* pub $field: $ty,)*
        }

        /// Everything `carrot learn` takes that shapes the run (not where
        /// its files go or how it reports): the learner's options, the
        /// budget, the episodes' limit and starts, the seed and the
        /// evaluation after learning. Field names are the flags' names with
        /// `_` for `-`; [`Default`] is `carrot learn` with no flags.
        #[derive(Debug, Clone, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct LearnOptions {
            $($(#[$fmeta])* pub $field: $ty,)*
            /// Episodes to learn for [default: the recipe's].
            pub episodes: Option<u64>,
            /// Steps to learn for, instead of episodes.
            pub steps: Option<u64>,
            /// The episodes' time limit (0: none) [default: the environment's, else the recipe's].
            pub time_limit: Option<u32>,
            /// Learn Q over (state, steps taken) under the time limit, so
            /// that the greedy policy can depend on the time left
            /// (`carrot_core::TimeAware`; needs a time limit).
            pub time_aware: bool,
            /// With `time_aware`: the clock's layers `L`, the last `L - 1`
            /// steps each their own and one for every earlier step
            /// [default: one per step of the time limit].
            pub time_layers: Option<u32>,
            /// Where episodes start [default: model; uniform for a model with no terminal state].
            pub start: Option<StartKind>,
            /// With the default start on a model with terminal states: after the
            /// run, go on from exploring starts until every reachable pair has
            /// been tried this often (0: never) [default: 30].
            pub cover_visits: Option<u64>,
            /// Learn over states or over percepts.
            pub observe: ObserveKind,
            /// The first actions of the run (names or indices), e.g. to replay a worked example.
            pub first_actions: Vec<String>,
            /// The seed (what `--seed` sets; [`crate::learn`] takes the seed as an argument).
            pub seed: u64,
            /// The environment's random stream.
            pub rng: RngKind,
            /// The greedy policy's exact value every K episodes in the metrics (0: never).
            pub metrics_every: u64,
            /// Episodes of greedy evaluation after learning (0: none).
            pub eval_episodes: u64,
            /// Skip the exact grade against the optimum.
            pub no_grade: bool,
        }

        impl Default for LearnOptions {
            fn default() -> Self {
                LearnOptions::from_learner(LearnerOptions::default())
            }
        }

        impl LearnOptions {
            /// The options of a run with these learner options and every other option at its default.
            pub fn from_learner(l: LearnerOptions) -> LearnOptions {
                LearnOptions {
                    $($field: l.$field,)*
                    episodes: None,
                    steps: None,
                    time_limit: None,
                    time_aware: false,
                    time_layers: None,
                    start: None,
                    cover_visits: None,
                    observe: ObserveKind::State,
                    first_actions: Vec::new(),
                    seed: 0,
                    rng: RngKind::Carrot,
                    metrics_every: 0,
                    eval_episodes: DEFAULT_EVAL_EPISODES,
                    no_grade: false,
                }
            }

            /// The learner's options among these.
            pub fn learner(&self) -> LearnerOptions {
                LearnerOptions { $($field: self.$field.clone(),)* }
            }
        }
    };
}

learner_options! {
    /// The learning algorithm, a name of `carrot_algos::learners::LEARNERS` [default: q-learning].
    algorithm: Option<String>,
    /// Learning rate α: a number or a schedule (0.1, visits:1, exp:0.5:0.999:0.01).
    #[serde(default, deserialize_with = "text")]
    alpha: Option<String>,
    /// Discount γ [default: the environment's, unless its recipe says otherwise].
    gamma: Option<f64>,
    /// Exploration ε: a number (a constant ε; with `epsilon_decay` or
    /// `epsilon_min`, the exponential schedule's ε₀) or a whole schedule
    /// (`exp:1:0.99:0.01`, the textbook decay).
    #[serde(default, deserialize_with = "text")]
    epsilon: Option<String>,
    /// Floor of the exponential ε schedule.
    epsilon_min: Option<f64>,
    /// Decay factor of the exponential ε schedule, per episode (or per step).
    epsilon_decay: Option<f64>,
    /// What t in ε_t counts.
    decay_per: Option<DecayPerKind>,
    /// How actions are chosen while learning.
    exploration: Option<ExplorationKind>,
    /// Softmax temperature: a number or a schedule [default: exp:1:0.999:0.01].
    #[serde(default, deserialize_with = "text")]
    temperature: Option<String>,
    /// UCB's bonus weight c [default: 1].
    ucb_c: Option<f64>,
    /// Initial value of every Q(s,a) [default: 0].
    initial_q: Option<f64>,
    /// nstep-sarsa, tree-backup: the number of rewards n in each return [default: 4].
    n: Option<usize>,
    /// sarsa-lambda, q-lambda: the trace decay λ [default: 0.9].
    lambda: Option<f64>,
    /// sarsa-lambda, q-lambda: how traces grow on a visit [default: replacing].
    traces: Option<TracesKind>,
    /// dyna-q: planning updates from the learned model per real step [default: 5].
    planning_steps: Option<usize>,
    /// mc: average the first visit of a pair in each episode, or every visit [default: every].
    visits: Option<VisitsKind>,
}

fn schedule(flag: &'static str, text: &str) -> Result<Schedule, LabError> {
    text.parse::<Schedule>().map_err(|source| LabError::Schedule { flag, source })
}

/// The learner named `name` (`None`: [`DEFAULT_ALGORITHM`]), as the registry spells it.
pub fn algorithm(name: Option<&str>) -> Result<&'static str, LabError> {
    let name = name.unwrap_or(DEFAULT_ALGORITHM);
    LEARNERS.iter().find(|l| l.name == name).map(|l| l.name).ok_or_else(|| {
        let known: Vec<&'static str> = LEARNERS.iter().map(|l| l.name).collect();
        let hint = carrot_core::suggest::did_you_mean(name, &known);
        LabError::UnknownAlgorithm { name: name.to_string(), hint, known }
    })
}

impl LearnerOptions {
    /// The learner's name.
    pub fn algorithm(&self) -> Result<&'static str, LabError> {
        algorithm(self.algorithm.as_deref())
    }

    /// The settings, with the recipe filling what is not given.
    pub fn settings(&self, recipe: &Recipe) -> Result<Settings, LabError> {
        let d = Settings::default();
        let alpha = match &self.alpha {
            Some(t) => schedule("alpha", t)?,
            None => recipe.alpha,
        };
        let decays = self.epsilon_decay.is_some() || self.epsilon_min.is_some();
        let mut epsilon = match self.epsilon.as_deref() {
            Some(t) if t.trim().parse::<f64>().is_err() => schedule("epsilon", t)?,
            // a bare number is a constant ε, as every textbook means it
            Some(t) if !decays => schedule("epsilon", t)?,
            given => {
                let Curve::Exponential { start, decay, min } = recipe.epsilon.curve else {
                    return Err(LabError::RecipeEpsilonNotExponential);
                };
                let start = match given {
                    Some(t) => t.trim().parse::<f64>().unwrap_or(start),
                    None => start,
                };
                Schedule::exponential(start, self.epsilon_decay.unwrap_or(decay), self.epsilon_min.unwrap_or(min))
            }
        };
        if let Some(per) = self.decay_per {
            epsilon.per = match per {
                DecayPerKind::Episode => Per::Episode,
                DecayPerKind::Step => Per::Step,
            };
        }
        let exploration = match self.exploration.unwrap_or(ExplorationKind::EpsilonGreedy) {
            ExplorationKind::EpsilonGreedy => Exploration::EpsilonGreedy(epsilon),
            ExplorationKind::Softmax => Exploration::Softmax(match &self.temperature {
                Some(t) => schedule("temperature", t)?,
                None => Schedule::exponential(1.0, 0.999, 0.01),
            }),
            ExplorationKind::Ucb => Exploration::Ucb(self.ucb_c.unwrap_or(1.0)),
        };
        Ok(Settings {
            alpha,
            gamma: self.gamma.or(recipe.gamma),
            exploration,
            initial_q: self.initial_q.unwrap_or(d.initial_q),
            n: self.n.unwrap_or(d.n),
            lambda: self.lambda.unwrap_or(d.lambda),
            traces: match self.traces {
                Some(TracesKind::Accumulating) => Traces::Accumulating,
                Some(TracesKind::Replacing) => Traces::Replacing,
                None => d.traces,
            },
            planning_steps: self.planning_steps.unwrap_or(d.planning_steps),
            visits: match self.visits {
                Some(VisitsKind::First) => Visits::First,
                Some(VisitsKind::Every) => Visits::Every,
                None => d.visits,
            },
        })
    }
}

/// The settings as metadata: what a run used, in words a reader can rerun.
pub fn settings_json(algorithm: &str, s: &Settings, gamma: f64) -> Value {
    let alpha = match s.alpha.curve {
        Curve::Constant(a) => json!(a),
        _ => json!(s.alpha.to_string()),
    };
    let mut h = json!({ "algorithm": algorithm, "alpha": alpha, "gamma": gamma, "initial_q": s.initial_q });
    match s.exploration {
        Exploration::EpsilonGreedy(e) => {
            h["exploration"] = json!("epsilon-greedy");
            if let Curve::Exponential { start, decay, min } = e.curve {
                h["epsilon"] = json!(start);
                h["epsilon_min"] = json!(min);
                h["epsilon_decay"] = json!(decay);
            } else {
                h["epsilon"] = json!(e.to_string());
            }
            h["decay_per"] = json!(e.per.name());
        }
        Exploration::Softmax(t) => {
            h["exploration"] = json!("softmax");
            h["temperature"] = json!(t.to_string());
        }
        Exploration::Ucb(c) => {
            h["exploration"] = json!("ucb");
            h["ucb_c"] = json!(c);
        }
    }
    if let Some(info) = LEARNERS.iter().find(|l| l.name == algorithm) {
        for key in info.settings {
            h[*key] = match *key {
                "n" => json!(s.n),
                "lambda" => json!(s.lambda),
                "traces" => json!(if s.traces == Traces::Accumulating { "accumulating" } else { "replacing" }),
                "planning_steps" => json!(s.planning_steps),
                "visits" => json!(if s.visits == Visits::First { "first" } else { "every" }),
                _ => Value::Null,
            };
        }
    }
    h
}

/// The settings in one line, for the report's `recipe:` line.
pub fn settings_line(algorithm: &str, s: &Settings, gamma: f64) -> String {
    let explore = match s.exploration {
        Exploration::EpsilonGreedy(e) => match e.curve {
            Curve::Exponential { start, decay, min } => {
                format!("epsilon max({min}, {start} * {decay}^t) per {}", e.per.name())
            }
            _ => format!("epsilon {e}"),
        },
        Exploration::Softmax(t) => format!("softmax, temperature {t}"),
        Exploration::Ucb(c) => format!("UCB, c {c}"),
    };
    let alpha = match s.alpha.curve {
        Curve::Constant(a) => format!("{a}"),
        _ => s.alpha.to_string(),
    };
    let mut line = format!("alpha {alpha}, gamma {gamma}, {explore}, Q0 {}", s.initial_q);
    if let Some(info) = LEARNERS.iter().find(|l| l.name == algorithm) {
        for key in info.settings {
            let v = settings_json(algorithm, s, gamma)[*key].to_string();
            line.push_str(&format!(", {key} {}", v.trim_matches('"')));
        }
    }
    line
}

/// The agent's and the environment's random streams for `seed`.
///
/// The agent's stream drives exploration and tie-breaking; the
/// environment's drives resets and transitions. Keeping them apart means a
/// remote program (which draws nothing here) sees the same agent choices,
/// and [`RngKind::Numpy`] can reproduce Gymnasium's environment stream exactly.
pub fn rngs(seed: u64, kind: RngKind) -> (CarrotRng, CarrotRng) {
    let agent = carrot_core::seeded(seed);
    let env = match kind {
        RngKind::Carrot => carrot_core::seeded(seed ^ 0x9e37_79b9_7f4a_7c15),
        RngKind::Numpy => carrot_core::rng::numpy_seeded(seed),
    };
    (agent, env)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_choice_reads_back_by_its_name() {
        fn check<T: Copy + PartialEq + fmt::Debug + FromStr + for<'de> Deserialize<'de>>(all: &[Choice<T>]) {
            for c in all {
                assert_eq!(c.name.parse::<T>().ok(), Some(c.value));
                assert_eq!(serde_json::from_value::<T>(json!(c.name)).ok(), Some(c.value));
            }
        }
        check(DecayPerKind::ALL);
        check(ExplorationKind::ALL);
        check(TracesKind::ALL);
        check(VisitsKind::ALL);
        check(ObserveKind::ALL);
        check(StartKind::ALL);
        check(RngKind::ALL);
    }

    #[test]
    fn learn_options_take_the_flags_names_and_refuse_unknown_keys() {
        let o: LearnOptions =
            serde_json::from_value(json!({"algorithm": "sarsa", "alpha": 0.5, "episodes": 10, "seed": 3})).unwrap();
        assert_eq!(o.alpha.as_deref(), Some("0.5"));
        assert_eq!(o.episodes, Some(10));
        assert_eq!(o.eval_episodes, DEFAULT_EVAL_EPISODES);
        assert_eq!(o.learner().algorithm.as_deref(), Some("sarsa"));
        let e = serde_json::from_value::<LearnOptions>(json!({"alpah": 0.5})).unwrap_err().to_string();
        assert!(e.contains("unknown field `alpah`"), "{e}");
        let e = serde_json::from_value::<LearnerOptions>(json!({"episodes": 5})).unwrap_err().to_string();
        assert!(e.contains("unknown field `episodes`"), "{e}");
    }
}
