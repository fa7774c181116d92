//! The learner's flags of `carrot learn`: the command-line face of
//! [`carrot_lab::LearnerOptions`], whose field names they share (`--planning-steps`
//! is `planning_steps`, an experiment file's key). The doc comments here are
//! the help; what the values mean, and their defaults, are the library's.

use carrot_algos::learners::LEARNERS;
use carrot_lab::options::{DecayPerKind, ExplorationKind, TracesKind, VisitsKind};
use carrot_lab::LearnerOptions;

use crate::flags::choice;

fn algorithm_help() -> String {
    LEARNERS.iter().map(|l| format!("{}: {}", l.name, l.summary)).collect::<Vec<_>>().join("; ")
}

/// The learner and its hyperparameters. Unset values come from the
/// environment's recipe, then from the learner's defaults.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LearnerArgs {
    /// The learning algorithm [default: q-learning]; see the list below.
    #[arg(long, value_name = "NAME", long_help = format!("The learning algorithm [default: q-learning]. {}", algorithm_help()))]
    pub algorithm: Option<String>,
    /// Learning rate alpha: a number or a schedule (e.g. 0.1, visits:1 for 1/n per pair, exp:0.5:0.999:0.01).
    #[arg(
        long,
        visible_alias = "learning-rate",
        value_name = "SCHEDULE",
        allow_hyphen_values = true,
        allow_negative_numbers = true
    )]
    pub alpha: Option<String>,
    /// Discount gamma [default: the environment's, unless its recipe says otherwise].
    #[arg(long, visible_alias = "discount", value_name = "GAMMA", allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Exploration epsilon: a number is a constant epsilon (with --epsilon-decay or --epsilon-min,
    /// the exponential schedule's eps0); or a whole schedule (exp:1:0.99:0.01, the textbook decay;
    /// linear:1:0.05:500, ...) [default: the recipe's decay].
    #[arg(long, value_name = "EPS|SCHEDULE", allow_hyphen_values = true, allow_negative_numbers = true)]
    pub epsilon: Option<String>,
    /// Floor eps_min of the exponential epsilon schedule.
    #[arg(long, value_name = "EPS_MIN", allow_negative_numbers = true)]
    pub epsilon_min: Option<f64>,
    /// Decay factor of the exponential epsilon schedule, per episode (or per step).
    #[arg(long, value_name = "DECAY", allow_negative_numbers = true)]
    pub epsilon_decay: Option<f64>,
    /// What t in eps_t counts.
    #[arg(long, value_parser = choice(DecayPerKind::ALL), value_name = "UNIT")]
    pub decay_per: Option<DecayPerKind>,
    /// How actions are chosen while learning.
    #[arg(long, value_parser = choice(ExplorationKind::ALL), value_name = "STRATEGY")]
    pub exploration: Option<ExplorationKind>,
    /// Softmax temperature: a number or a schedule [default: exp:1:0.999:0.01].
    #[arg(long, value_name = "SCHEDULE", allow_negative_numbers = true)]
    pub temperature: Option<String>,
    /// UCB's bonus weight c [default: 1].
    #[arg(long, value_name = "C", allow_negative_numbers = true)]
    pub ucb_c: Option<f64>,
    /// Initial value of every Q(s,a) (set it high for optimistic initial values) [default: 0].
    #[arg(long, value_name = "Q0", allow_negative_numbers = true)]
    pub initial_q: Option<f64>,
    /// nstep-sarsa, tree-backup: the number of rewards n in each return [default: 4].
    #[arg(long, value_name = "N")]
    pub n: Option<usize>,
    /// sarsa-lambda, q-lambda: the trace decay lambda [default: 0.9].
    #[arg(long, value_name = "LAMBDA", allow_negative_numbers = true)]
    pub lambda: Option<f64>,
    /// sarsa-lambda, q-lambda: how traces grow on a visit [default: replacing].
    #[arg(long, value_parser = choice(TracesKind::ALL), value_name = "KIND")]
    pub traces: Option<TracesKind>,
    /// dyna-q: planning updates from the learned model per real step [default: 5; at most 10000].
    #[arg(long, value_name = "N")]
    pub planning_steps: Option<usize>,
    /// mc: average the first visit of a pair in each episode, or every visit [default: every].
    #[arg(long, value_parser = choice(VisitsKind::ALL), value_name = "WHICH")]
    pub visits: Option<VisitsKind>,
}

impl LearnerArgs {
    /// The flags as the library's options.
    pub fn options(&self) -> LearnerOptions {
        LearnerOptions {
            algorithm: self.algorithm.clone(),
            alpha: self.alpha.clone(),
            gamma: self.gamma,
            epsilon: self.epsilon.clone(),
            epsilon_min: self.epsilon_min,
            epsilon_decay: self.epsilon_decay,
            decay_per: self.decay_per,
            exploration: self.exploration,
            temperature: self.temperature.clone(),
            ucb_c: self.ucb_c,
            initial_q: self.initial_q,
            n: self.n,
            lambda: self.lambda,
            traces: self.traces,
            planning_steps: self.planning_steps,
            visits: self.visits,
        }
    }
}
