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
pub use crate::error::{UnknownChoice, Unread};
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
            /// Every name, with its help.
            pub const NAMED: &'static [Named] = &[$(Named { name: $text, help: $help }),*];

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

/// The kind of value a hyperparameter takes, which says how it is parsed
/// (a flag's value, an experiment file's value, a Python keyword).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A learner's name, one of `carrot_algos::learners::LEARNERS`.
    Algorithm,
    /// A real number.
    Number,
    /// A count (a non-negative integer).
    Count,
    /// A number or a written schedule ([`Schedule`]'s syntax).
    Schedule,
    /// One of a closed set of names.
    Choice(&'static [Named]),
}

/// A choice's name and help line, whatever its type ([`Choice`] without the value).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Named {
    /// The name.
    pub name: &'static str,
    /// What it means, in one line.
    pub help: &'static str,
}

/// Which runs read a hyperparameter; given to a run that does not, it is
/// an error that says why ([`LabError::Unread`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadBy {
    /// Every learner.
    Every,
    /// Every learner exploring by this strategy.
    Exploring(ExplorationKind),
    /// The exponential ε schedule a bare ε₀ (or the recipe) starts, while
    /// exploring ε-greedily; a whole schedule given as `epsilon` has its own.
    ExponentialEpsilon,
    /// The learners whose registry line names it
    /// (`carrot_algos::learners::LearnerInfo::settings`).
    Listed,
}

/// One hyperparameter, declared once: its name (the experiment file's key,
/// the Python keyword and, with `-` for `_`, the flag), the kind of value,
/// the value's name in help, its default and range in words, its help line
/// and which runs read it. [`HYPERPARAMETERS`] holds them all; the fields
/// of [`LearnerOptions`] are made from the same declaration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Hyperparameter {
    /// The name, with `_` (`planning_steps`).
    pub name: &'static str,
    /// The kind of value.
    pub kind: Kind,
    /// The value's name in help (`N`, `SCHEDULE`).
    pub value_name: &'static str,
    /// Other names of the flag (`--learning-rate` for `--alpha`).
    pub aliases: &'static [&'static str],
    /// What is used when it is not given, in words.
    pub default: &'static str,
    /// The values it takes, in words.
    pub range: &'static str,
    /// One line of help (no final period).
    pub help: &'static str,
    /// Which runs read it.
    pub read: ReadBy,
}

impl Hyperparameter {
    /// The flag's name, `-` for `_` (`planning-steps`).
    pub fn flag(&self) -> String {
        self.name.replace('_', "-")
    }

    /// The help line with its default (after the learners that read it,
    /// when only some do): what `--help` shows.
    pub fn help_line(&self) -> String {
        match self.read {
            ReadBy::Listed => format!("{}: {} [default: {}]", self.readers(), self.help, self.default),
            _ => format!("{} [default: {}]", self.help, self.default),
        }
    }

    /// Who reads it, in words (the docs' column).
    pub fn readers(&self) -> String {
        match self.read {
            ReadBy::Every => "every learner".into(),
            ReadBy::Exploring(k) => format!("exploration {}", k.name()),
            ReadBy::ExponentialEpsilon => "exploration epsilon-greedy, unless epsilon is a whole schedule".into(),
            ReadBy::Listed => listed_readers(self.name).join(", "),
        }
    }
}

/// The learners whose registry line names the setting `name`.
fn listed_readers(name: &str) -> Vec<&'static str> {
    LEARNERS.iter().filter(|l| l.settings.contains(&name)).map(|l| l.name).collect()
}

/// The hyperparameters as a Markdown table, the one `docs/algorithms.md`
/// holds (a test keeps the two equal).
pub fn hyperparameters_markdown() -> String {
    let mut t =
        String::from("| Key (flag) | Value | Default | Range | Read by | Meaning |\n|---|---|---|---|---|---|\n");
    for h in HYPERPARAMETERS {
        let value = match h.kind {
            Kind::Choice(c) => c.iter().map(|n| format!("`{}`", n.name)).collect::<Vec<_>>().join(", "),
            _ => format!("`{}`", h.value_name.replace('|', "\\|")),
        };
        t.push_str(&format!(
            "| `{}` (`--{}`) | {} | {} | {} | {} | {} |\n",
            h.name,
            h.flag(),
            value,
            h.default,
            h.range,
            h.readers(),
            h.help.replace('|', "\\|")
        ));
    }
    t
}

/// Declares the hyperparameters once, as the rows of [`HYPERPARAMETERS`]
/// and the fields of [`LearnerOptions`] (an experiment's `[[config]]`) and
/// [`LearnOptions`] (a whole run), with the conversions between them.
macro_rules! learner_options {
    ($($(#[$fmeta:meta])* $field:ident: $ty:ty { help: $help:literal, $($row:tt)* },)*) => {
        /// Every hyperparameter, in the order `--help` lists them.
        pub const HYPERPARAMETERS: &[Hyperparameter] = &[
            $(Hyperparameter { name: stringify!($field), help: $help, $($row)* },)*
        ];

        /// The learner and its hyperparameters ([`HYPERPARAMETERS`]): the keys of an experiment
        /// file's `[[config]]` and `carrot learn`'s learner flags (with `_`
        /// for `-`). Unset values come from the environment's recipe, then
        /// from the learner's defaults.
        #[derive(Debug, Clone, Default, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct LearnerOptions {
            $(#[doc = $help] $(#[$fmeta])* pub $field: Option<$ty>,)*
        }

        impl LearnerOptions {
            /// Set the hyperparameter `name` from its text (a flag's value).
            pub fn set(&mut self, name: &str, text: &str) -> Result<(), LabError> {
                match name {
                    $(stringify!($field) => self.$field = Some(parse_value(stringify!($field), text)?),)*
                    _ => return Err(LabError::UnknownHyperparameter { name: name.to_string() }),
                }
                Ok(())
            }

            /// The hyperparameters given (set), in the table's order.
            pub fn given(&self) -> impl Iterator<Item = &'static Hyperparameter> {
                let set = [$(self.$field.is_some()),*];
                HYPERPARAMETERS.iter().zip(set).filter_map(|(h, s)| s.then_some(h))
            }
        }

        /// Everything `carrot learn` takes that shapes the run (not where
        /// its files go or how it reports): the learner's options, the
        /// budget, the episodes' limit and starts, the seed and the
        /// evaluation after learning. Field names are the flags' names with
        /// `_` for `-`; [`Default`] is `carrot learn` with no flags.
        #[derive(Debug, Clone, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct LearnOptions {
            $(#[doc = $help] $(#[$fmeta])* pub $field: Option<$ty>,)*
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
            /// Where episodes start [default: model; uniform for a model with no terminal state,
            /// exploring there for an on-policy learner].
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

/// A hyperparameter's value from its text.
fn parse_value<T: FromStr>(name: &'static str, text: &str) -> Result<T, LabError> {
    text.trim().parse().map_err(|_| LabError::HyperparameterValue { name, given: text.to_string() })
}

learner_options! {
    algorithm: String {
        help: "The learning algorithm; see the list below",
        kind: Kind::Algorithm, value_name: "NAME", aliases: &[], default: DEFAULT_ALGORITHM,
        range: "a learner's name", read: ReadBy::Every,
    },
    #[serde(default, deserialize_with = "text")]
    alpha: String {
        help: "Learning rate alpha: a number or a schedule (e.g. 0.1, visits:1 for 1/n per pair, exp:0.5:0.999:0.01)",
        kind: Kind::Schedule, value_name: "SCHEDULE", aliases: &["learning-rate"], default: "the recipe's",
        range: "[0, 1]", read: ReadBy::Every,
    },
    gamma: f64 {
        help: "Discount gamma",
        kind: Kind::Number, value_name: "GAMMA", aliases: &["discount"],
        default: "the environment's, unless its recipe says otherwise", range: "[0, 1]", read: ReadBy::Every,
    },
    #[serde(default, deserialize_with = "text")]
    epsilon: String {
        help: "Exploration epsilon: a number is a constant epsilon (with --epsilon-decay or --epsilon-min, the \
               exponential schedule's eps0); or a whole schedule (exp:1:0.99:0.01, the textbook decay; \
               linear:1:0.05:500, ...)",
        kind: Kind::Schedule, value_name: "EPS|SCHEDULE", aliases: &[], default: "the recipe's decay",
        range: "[0, 1]", read: ReadBy::Exploring(ExplorationKind::EpsilonGreedy),
    },
    epsilon_min: f64 {
        help: "Floor eps_min of the exponential epsilon schedule",
        kind: Kind::Number, value_name: "EPS_MIN", aliases: &[], default: "the recipe's",
        range: "[0, 1]", read: ReadBy::ExponentialEpsilon,
    },
    epsilon_decay: f64 {
        help: "Decay factor of the exponential epsilon schedule, per episode (or per step)",
        kind: Kind::Number, value_name: "DECAY", aliases: &[], default: "the recipe's",
        range: "[0, 1]", read: ReadBy::ExponentialEpsilon,
    },
    decay_per: DecayPerKind {
        help: "What t in eps_t counts",
        kind: Kind::Choice(DecayPerKind::NAMED), value_name: "UNIT", aliases: &[], default: "episode",
        range: "a name", read: ReadBy::Exploring(ExplorationKind::EpsilonGreedy),
    },
    exploration: ExplorationKind {
        help: "How actions are chosen while learning",
        kind: Kind::Choice(ExplorationKind::NAMED), value_name: "STRATEGY", aliases: &[], default: "epsilon-greedy",
        range: "a name", read: ReadBy::Every,
    },
    #[serde(default, deserialize_with = "text")]
    temperature: String {
        help: "Softmax temperature: a number or a schedule",
        kind: Kind::Schedule, value_name: "SCHEDULE", aliases: &[], default: "exp:1:0.999:0.01",
        range: "[0, inf)", read: ReadBy::Exploring(ExplorationKind::Softmax),
    },
    epsilon_floor: f64 {
        help: "Softmax's floor: this probability of a uniform action, the rest by softmax",
        kind: Kind::Number, value_name: "EPS", aliases: &[], default: "0",
        range: "[0, 1]", read: ReadBy::Exploring(ExplorationKind::Softmax),
    },
    ucb_c: f64 {
        help: "UCB's bonus weight c",
        kind: Kind::Number, value_name: "C", aliases: &[], default: "1",
        range: "[0, inf)", read: ReadBy::Exploring(ExplorationKind::Ucb),
    },
    initial_q: f64 {
        help: "Initial value of every Q(s,a) (set it high for optimistic initial values)",
        kind: Kind::Number, value_name: "Q0", aliases: &[], default: "0",
        range: "finite", read: ReadBy::Every,
    },
    n: usize {
        help: "the number of rewards n in each return",
        kind: Kind::Count, value_name: "N", aliases: &[], default: "4",
        range: "1..=65536", read: ReadBy::Listed,
    },
    lambda: f64 {
        help: "the trace decay lambda",
        kind: Kind::Number, value_name: "LAMBDA", aliases: &[], default: "0.9",
        range: "[0, 1]", read: ReadBy::Listed,
    },
    traces: TracesKind {
        help: "how traces grow on a visit",
        kind: Kind::Choice(TracesKind::NAMED), value_name: "KIND", aliases: &[], default: "replacing",
        range: "a name", read: ReadBy::Listed,
    },
    planning_steps: usize {
        help: "planning updates from the learned model per real step",
        kind: Kind::Count, value_name: "N", aliases: &[], default: "5",
        range: "0..=10000", read: ReadBy::Listed,
    },
    visits: VisitsKind {
        help: "average the first visit of a pair in each episode, or every visit",
        kind: Kind::Choice(VisitsKind::NAMED), value_name: "WHICH", aliases: &[], default: "every",
        range: "a name", read: ReadBy::Listed,
    },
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

    /// The settings `carrot learn` uses on `model` with these options: its
    /// recipe (chosen by the model's dynamics, [`crate::recipes::recipe_for`])
    /// filling what is not given. A library user gets the CLI's defaults so,
    /// rather than [`Settings::default`]'s.
    ///
    /// ```
    /// use carrot_algos::learners::Simulation;
    /// use carrot_core::MdpEnv;
    /// use carrot_lab::LearnerOptions;
    ///
    /// let model = carrot_lab::model::resolve("FrozenLake-v1", &Default::default())?;
    /// let options = LearnerOptions { algorithm: Some("double-q".into()), ..Default::default() };
    /// let settings = options.settings_for(&model)?;
    /// assert_eq!(settings.alpha.to_string(), "visits:1:0.6"); // the recipe's, not Settings::default()'s 0.1
    /// let out = Simulation::new(MdpEnv::new(&model.mdp)).seed(1).episodes(50).learn_named("double-q", &settings)?;
    /// assert_eq!(out.episodes, 50);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn settings_for(&self, model: &crate::Model) -> Result<Settings, LabError> {
        self.settings(&crate::recipes::recipe_for(&model.name, Some(&model.mdp)).for_learner(self.algorithm()?))
    }

    /// Check that the run reads every hyperparameter given ([`ReadBy`]):
    /// one it would ignore is [`LabError::Unread`], which says why.
    pub fn check_read(&self) -> Result<(), LabError> {
        let algorithm = self.algorithm()?;
        let explores = self.exploration.unwrap_or(ExplorationKind::EpsilonGreedy);
        for h in self.given() {
            let needs = match h.read {
                ReadBy::Exploring(k) => Some(k),
                ReadBy::ExponentialEpsilon => Some(ExplorationKind::EpsilonGreedy),
                ReadBy::Every | ReadBy::Listed => None,
            };
            let why = match (h.read, needs) {
                (_, Some(k)) if k != explores => {
                    Some(Unread::Exploration { needs: k.name(), explores: explores.name() })
                }
                (ReadBy::ExponentialEpsilon, _) => match self.epsilon.as_deref() {
                    Some(t) if t.trim().parse::<f64>().is_err() => {
                        Some(Unread::WholeSchedule { schedule: t.to_string() })
                    }
                    _ => None,
                },
                (ReadBy::Listed, _) => {
                    let readers = listed_readers(h.name);
                    (!readers.contains(&algorithm)).then(|| Unread::Learner { algorithm, readers: readers.join(", ") })
                }
                _ => None,
            };
            if let Some(why) = why {
                return Err(LabError::Unread { name: h.name, why });
            }
        }
        Ok(())
    }

    /// The settings, with the recipe filling what is not given; a
    /// hyperparameter the run would not read is an error ([`Self::check_read`]).
    pub fn settings(&self, recipe: &Recipe) -> Result<Settings, LabError> {
        self.check_read()?;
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
            ExplorationKind::Softmax => Exploration::Softmax {
                temperature: match &self.temperature {
                    Some(t) => schedule("temperature", t)?,
                    None => Schedule::exponential(1.0, 0.999, 0.01),
                },
                floor: self.epsilon_floor.unwrap_or(0.0),
            },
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
        Exploration::Softmax { temperature, floor } => {
            h["exploration"] = json!("softmax");
            h["temperature"] = json!(temperature.to_string());
            // written when set, so that the runs of before keep their bytes
            if floor > 0.0 {
                h["epsilon_floor"] = json!(floor);
            }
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
        Exploration::Softmax { temperature, floor } if floor > 0.0 => {
            format!("softmax, temperature {temperature}, floor {floor}")
        }
        Exploration::Softmax { temperature, .. } => format!("softmax, temperature {temperature}"),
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

/// The agent's and the environment's random streams for `seed`
/// ([`carrot_core::rng::streams`], the one split of a seed).
pub fn rngs(seed: u64, kind: RngKind) -> (CarrotRng, CarrotRng) {
    carrot_core::rng::streams(seed, kind.stream())
}

impl RngKind {
    /// The core's [`EnvStream`](carrot_core::rng::EnvStream).
    pub fn stream(self) -> carrot_core::rng::EnvStream {
        match self {
            RngKind::Carrot => carrot_core::rng::EnvStream::Carrot,
            RngKind::Numpy => carrot_core::rng::EnvStream::Numpy,
        }
    }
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

    #[test]
    fn the_docs_hyperparameter_table_is_the_generated_one() {
        let docs = include_str!("../../../docs/algorithms.md");
        let begin = "<!-- the table of carrot_lab::options::HYPERPARAMETERS -->\n";
        let start = docs.find(begin).map(|i| i + begin.len()).expect("the docs hold the table");
        let end = docs[start..].find("\n\n").map(|i| start + i + 1).expect("the table ends");
        assert_eq!(
            &docs[start..end],
            hyperparameters_markdown(),
            "docs/algorithms.md's table:\n{}",
            hyperparameters_markdown()
        );
    }

    #[test]
    fn the_experiment_keys_are_the_table_rows() {
        // serde lists the struct's keys when refusing an unknown one
        let e = serde_json::from_value::<LearnerOptions>(json!({"no_such_key": 1})).unwrap_err().to_string();
        let list = e.split("expected one of ").nth(1).expect("serde lists the keys");
        let keys: Vec<&str> = list
            .split(", ")
            .map(|k| {
                k.trim_matches(|c: char| c == '`' || !c.is_ascii() || c.is_whitespace() || c == ',')
                    .split('`')
                    .next()
                    .unwrap_or("")
            })
            .collect();
        let names: Vec<&str> = HYPERPARAMETERS.iter().map(|h| h.name).collect();
        assert_eq!(keys, names, "{e}");
        for h in HYPERPARAMETERS {
            let sample = match h.kind {
                Kind::Algorithm => "sarsa",
                Kind::Number | Kind::Schedule => "0.5",
                Kind::Count => "3",
                Kind::Choice(c) => c[c.len() - 1].name,
            };
            let mut o = LearnerOptions::default();
            o.set(h.name, sample).unwrap();
            assert_eq!(o.given().map(|g| g.name).collect::<Vec<_>>(), [h.name]);
            let value = match h.kind {
                Kind::Number => json!(0.5),
                Kind::Count => json!(3),
                _ => json!(sample),
            };
            let from_file_typed: LearnerOptions = serde_json::from_value(json!({ h.name: value })).unwrap();
            assert_eq!(from_file_typed, o, "{}", h.name);
        }
        assert!(matches!(
            LearnerOptions::default().set("gamma", "x"),
            Err(LabError::HyperparameterValue { name: "gamma", .. })
        ));
        assert!(matches!(LearnerOptions::default().set("nope", "1"), Err(LabError::UnknownHyperparameter { .. })));
    }

    fn unread(o: LearnerOptions) -> Option<(&'static str, String)> {
        match o.settings(&crate::recipes::recipe_for("delivery-grid", None)) {
            Err(LabError::Unread { name, why }) => Some((name, why.to_string())),
            Err(e) => panic!("{e}"),
            Ok(_) => None,
        }
    }

    #[test]
    fn a_hyperparameter_the_run_does_not_read_is_an_error_that_says_why() {
        let o = |f: fn(&mut LearnerOptions)| {
            let mut o = LearnerOptions::default();
            f(&mut o);
            o
        };
        let (name, why) = unread(o(|o| o.lambda = Some(0.8))).unwrap();
        assert_eq!((name, why.as_str()), ("lambda", "is read only by sarsa-lambda, q-lambda, not by q-learning"));
        let (name, why) = unread(o(|o| {
            o.epsilon = Some("exp:1:0.9:0.1".into());
            o.epsilon_decay = Some(0.5)
        }))
        .unwrap();
        assert_eq!(name, "epsilon_decay");
        assert!(why.contains("epsilon exp:1:0.9:0.1 is a whole schedule"), "{why}");
        let (name, why) = unread(o(|o| o.temperature = Some("0.5".into()))).unwrap();
        assert_eq!(
            (name, why.as_str()),
            ("temperature", "is read only when exploring by softmax, and this run explores by epsilon-greedy")
        );
        let (name, _) = unread(o(|o| {
            o.exploration = Some(ExplorationKind::Ucb);
            o.epsilon = Some("0.1".into())
        }))
        .unwrap();
        assert_eq!(name, "epsilon");
        let e = LabError::Unread {
            name: "planning_steps",
            why: Unread::Learner { algorithm: "sarsa", readers: "dyna-q".into() },
        };
        assert_eq!(e.to_string(), "--planning-steps is read only by dyna-q, not by sarsa");
        // what is read stays accepted
        assert_eq!(
            unread(o(|o| {
                o.epsilon = Some("0.3".into());
                o.epsilon_decay = Some(0.9)
            })),
            None
        );
        assert_eq!(
            unread(o(|o| {
                o.algorithm = Some("q-lambda".into());
                o.lambda = Some(0.8);
                o.traces = Some(TracesKind::Accumulating)
            })),
            None
        );
        assert_eq!(
            unread(o(|o| {
                o.exploration = Some(ExplorationKind::Softmax);
                o.temperature = Some("0.5".into())
            })),
            None
        );
        assert_eq!(
            unread(o(|o| {
                o.epsilon = Some("linear:1:0.1:50".into());
                o.decay_per = Some(DecayPerKind::Step)
            })),
            None
        );
    }

    #[test]
    fn the_metadata_keys_of_the_settings_are_table_rows() {
        let recipe = crate::recipes::recipe_for("delivery-grid", None);
        for info in LEARNERS {
            for explore in ExplorationKind::ALL {
                let o = LearnerOptions {
                    algorithm: Some(info.name.into()),
                    exploration: Some(explore.value),
                    epsilon_floor: (explore.value == ExplorationKind::Softmax).then_some(0.1),
                    ..Default::default()
                };
                let h = settings_json(info.name, &o.settings(&recipe).unwrap(), 0.9);
                for key in h.as_object().unwrap().keys() {
                    assert!(HYPERPARAMETERS.iter().any(|r| r.name == key), "{key} of {} is no row", info.name);
                }
            }
        }
    }

    #[test]
    fn the_defaults_the_table_shows_are_the_ones_applied() {
        let recipe = crate::recipes::recipe_for("delivery-grid", None);
        for info in LEARNERS {
            for explore in ExplorationKind::ALL {
                let o = LearnerOptions {
                    algorithm: Some(info.name.into()),
                    exploration: Some(explore.value),
                    ..Default::default()
                };
                let s = o.settings(&recipe).unwrap();
                let h = settings_json(info.name, &s, 0.9);
                for row in HYPERPARAMETERS.iter().filter(|r| !matches!(r.name, "algorithm" | "exploration")) {
                    let shown = match &h[row.name] {
                        Value::String(t) => t.clone(),
                        Value::Null => continue,
                        v => v.to_string(),
                    };
                    let fixed = !row.default.starts_with("the ");
                    if fixed && !matches!(row.name, "epsilon" | "epsilon_min" | "epsilon_decay" | "alpha" | "gamma") {
                        let same = match (shown.parse::<f64>(), row.default.parse::<f64>()) {
                            (Ok(a), Ok(b)) => a == b,
                            _ => shown == row.default,
                        };
                        assert!(
                            same,
                            "{} of {} exploring by {}: {shown} applied, {} shown",
                            row.name, info.name, explore.name, row.default
                        );
                    }
                }
            }
        }
    }
}
