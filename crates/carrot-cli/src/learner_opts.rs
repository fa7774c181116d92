//! The learner's flags, shared by `carrot learn` and the runs of an
//! experiment file (`carrot compare`): one definition, whose field names
//! are both the flags (`--planning-steps`) and the experiment file's keys
//! (`planning_steps`), turned into [`Settings`] in one place.

use carrot_algos::learners::{Exploration, Settings, Traces, Visits, LEARNERS};
use carrot_core::{Curve, Per, Schedule};
use serde::Deserialize;
use serde_json::{json, Value};

use crate::error::{CliError, Result};
use crate::recipes::Recipe;

/// What ε's t counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DecayPerKind {
    /// Episodes.
    Episode,
    /// Steps.
    Step,
}

/// How actions are chosen while learning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ExplorationKind {
    /// With probability epsilon a random action, else a greedy one (ties at random).
    #[default]
    EpsilonGreedy,
    /// Softmax (Boltzmann): P(a) proportional to exp(Q(s,a) / temperature).
    Softmax,
    /// Greedy on Q(s,a) + c sqrt(ln N(s) / N(s,a)); every untried action first.
    Ucb,
}

/// How eligibility traces grow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TracesKind {
    /// e(s,a) <- 1.
    Replacing,
    /// e(s,a) <- e(s,a) + 1.
    Accumulating,
}

/// Which visits Monte Carlo averages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VisitsKind {
    /// The first visit of a pair in each episode.
    First,
    /// Every visit.
    Every,
}

/// A number or a written schedule, in an experiment file.
fn text<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Option<String>, D::Error> {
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

fn algorithm_help() -> String {
    LEARNERS.iter().map(|l| format!("{}: {}", l.name, l.summary)).collect::<Vec<_>>().join("; ")
}

/// The learner and its hyperparameters. Unset values come from the
/// environment's recipe, then from the learner's defaults.
#[derive(Debug, Clone, Default, clap::Args, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerOpts {
    /// The learning algorithm [default: q-learning]; see the list below.
    #[arg(long, value_name = "NAME", long_help = format!("The learning algorithm [default: q-learning]. {}", algorithm_help()))]
    pub algorithm: Option<String>,
    /// Learning rate alpha: a number or a schedule (e.g. 0.1, visits:1 for 1/n per pair, exp:0.5:0.999:0.01).
    #[arg(long, visible_alias = "learning-rate", value_name = "SCHEDULE", allow_hyphen_values = true)]
    #[serde(default, deserialize_with = "text")]
    pub alpha: Option<String>,
    /// Discount gamma [default: the environment's, unless its recipe says otherwise].
    #[arg(long, visible_alias = "discount", value_name = "GAMMA", allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Exploration epsilon: eps0 (a number, decayed by --epsilon-decay to --epsilon-min) or a whole
    /// schedule (exp:1.0:0.99:0.01, linear:1:0.05:500, const:0.1, ...).
    #[arg(long, value_name = "EPS0|SCHEDULE", allow_hyphen_values = true)]
    #[serde(default, deserialize_with = "text")]
    pub epsilon: Option<String>,
    /// Floor eps_min of the exponential epsilon schedule.
    #[arg(long, value_name = "EPS_MIN", allow_negative_numbers = true)]
    pub epsilon_min: Option<f64>,
    /// Decay factor of the exponential epsilon schedule, per episode (or per step).
    #[arg(long, value_name = "DECAY", allow_negative_numbers = true)]
    pub epsilon_decay: Option<f64>,
    /// What t in eps_t counts.
    #[arg(long, value_enum, value_name = "UNIT")]
    pub decay_per: Option<DecayPerKind>,
    /// How actions are chosen while learning.
    #[arg(long, value_enum, value_name = "STRATEGY")]
    pub exploration: Option<ExplorationKind>,
    /// Softmax temperature: a number or a schedule [default: exp:1:0.999:0.01].
    #[arg(long, value_name = "SCHEDULE")]
    #[serde(default, deserialize_with = "text")]
    pub temperature: Option<String>,
    /// UCB's bonus weight c [default: 1].
    #[arg(long, value_name = "C")]
    pub ucb_c: Option<f64>,
    /// Initial value of every Q(s,a) (set it high for optimistic initial values) [default: 0].
    #[arg(long, value_name = "Q0", allow_negative_numbers = true)]
    pub initial_q: Option<f64>,
    /// nstep-sarsa, tree-backup: the number of rewards n in each return [default: 4].
    #[arg(long, value_name = "N")]
    pub n: Option<usize>,
    /// sarsa-lambda, q-lambda: the trace decay lambda [default: 0.9].
    #[arg(long, value_name = "LAMBDA")]
    pub lambda: Option<f64>,
    /// sarsa-lambda, q-lambda: how traces grow on a visit [default: replacing].
    #[arg(long, value_enum, value_name = "KIND")]
    pub traces: Option<TracesKind>,
    /// dyna-q: planning updates from the learned model per real step [default: 5].
    #[arg(long, value_name = "N")]
    pub planning_steps: Option<usize>,
    /// mc: average the first visit of a pair in each episode, or every visit [default: every].
    #[arg(long, value_enum, value_name = "WHICH")]
    pub visits: Option<VisitsKind>,
}

fn schedule(flag: &str, text: &str) -> Result<Schedule> {
    text.parse::<Schedule>().map_err(|e| CliError::usage(format!("--{flag}: {e}")))
}

impl LearnerOpts {
    /// The learner's name.
    pub fn algorithm(&self) -> Result<&'static str> {
        let name = self.algorithm.as_deref().unwrap_or("q-learning");
        LEARNERS.iter().find(|l| l.name == name).map(|l| l.name).ok_or_else(|| {
            let known: Vec<&str> = LEARNERS.iter().map(|l| l.name).collect();
            let hint = crate::suggest::did_you_mean(name, &known).map(|s| format!(" (did you mean '{s}'?)"));
            CliError::usage(format!(
                "unknown algorithm '{name}'{}: expected one of {}",
                hint.unwrap_or_default(),
                known.join(", ")
            ))
        })
    }

    /// The settings, with the recipe filling what is not given.
    pub fn settings(&self, recipe: &Recipe) -> Result<Settings> {
        let d = Settings::default();
        let alpha = match &self.alpha {
            Some(t) => schedule("alpha", t)?,
            None => recipe.alpha,
        };
        let mut epsilon = match self.epsilon.as_deref() {
            Some(t) if t.trim().parse::<f64>().is_err() => schedule("epsilon", t)?,
            given => {
                let Curve::Exponential { start, decay, min } = recipe.epsilon.curve else {
                    return Err(CliError::usage("the recipe's epsilon is not exponential"));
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
        let exploration = match self.exploration.unwrap_or_default() {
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
