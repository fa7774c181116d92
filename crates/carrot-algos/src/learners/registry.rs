//! The registry of learners: one line each. [`LEARNERS`] lists them (for
//! `--help`, `carrot compare` and the docs); [`with_learner`] builds one by
//! name and hands it, as its own type, to a [`WithLearner`], so that the
//! episode loop is compiled for each learner with no dynamic dispatch.

use carrot_core::{EnvSpec, Observe, QTable};

use super::{LearnError, Learner, Settings};

/// A learner's name, summary and the settings it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LearnerInfo {
    /// The name `--algorithm` takes.
    pub name: &'static str,
    /// One line for `--help`.
    pub summary: &'static str,
    /// The [`Settings`] fields it reads beyond α, γ, exploration and Q0.
    pub settings: &'static [&'static str],
    /// Whose values it learns: the policy it follows or the greedy one.
    pub learns: Learns,
}

/// Whose action values a learner learns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Learns {
    /// The behaviour policy's (on-policy: SARSA and kin, Monte Carlo):
    /// followed uniformly at random, it learns the random policy's values,
    /// so its exploration must fade for its greedy policy to be optimal.
    Behaviour,
    /// The greedy policy's (off-policy: Q-learning and kin), from any
    /// behaviour that tries every pair.
    Greedy,
}

/// Whether the learner `name` learns its behaviour policy's values
/// ([`Learns::Behaviour`]); `false` for an unknown name.
pub fn on_policy(name: &str) -> bool {
    LEARNERS.iter().any(|l| l.name == name && l.learns == Learns::Behaviour)
}

/// Something to do with a learner once it is built.
pub trait WithLearner {
    /// What it produces.
    type Output;
    /// Do it with `learner`.
    fn run<L: Learner>(self, learner: L) -> Self::Output;
}

macro_rules! registry {
    ($($name:literal => $ty:ty, $learns:ident, [$($setting:literal),*], $summary:literal;)*) => {
        /// Every learner, in the order `--help` lists them.
        pub const LEARNERS: &[LearnerInfo] = &[
            $(LearnerInfo { name: $name, summary: $summary, settings: &[$($setting),*], learns: Learns::$learns },)*
        ];

        /// Build the learner `name` and give it to `w`.
        pub fn with_learner<W: WithLearner>(
            name: &str,
            settings: &Settings,
            spec: &EnvSpec,
            observe: Observe,
            initial: Option<QTable>,
            w: W,
        ) -> Result<W::Output, LearnError> {
            match name {
                $($name => Ok(w.run(<$ty as Learner>::build(settings, spec, observe, initial)?)),)*
                _ => Err(LearnError::UnknownAlgorithm {
                    name: name.to_string(),
                    known: LEARNERS.iter().map(|l| l.name).collect::<Vec<_>>().join(", "),
                }),
            }
        }
    };
}

registry! {
    "q-learning" => super::q_learning::QLearning, Greedy, [],
        "Q-learning: off-policy TD control, target R + gamma max_a Q(S',a) (the refresher's algorithm)";
    "sarsa" => super::sarsa::Sarsa, Behaviour, [],
        "SARSA: on-policy TD control, target R + gamma Q(S',A') with A' the next action taken";
    "expected-sarsa" => super::expected_sarsa::ExpectedSarsa, Behaviour, [],
        "Expected SARSA: target R + gamma sum_a pi(a|S') Q(S',a) under the behaviour policy";
    "double-q" => super::double_q::DoubleQ, Greedy, [],
        "Double Q-learning: two tables, each bootstrapped from the other's value of its greedy action";
    "nstep-sarsa" => super::nstep_sarsa::NStepSarsa, Behaviour, ["n"],
        "n-step SARSA: n rewards, then gamma^n Q(S_t+n, A_t+n)";
    "tree-backup" => super::tree_backup::TreeBackup, Greedy, ["n"],
        "n-step Tree Backup: off-policy n-step return under the greedy target, no importance sampling";
    "sarsa-lambda" => super::sarsa_lambda::SarsaLambda, Behaviour, ["lambda", "traces"],
        "SARSA(lambda): SARSA's TD error spread by replacing or accumulating eligibility traces";
    "q-lambda" => super::q_lambda::QLambda, Greedy, ["lambda", "traces"],
        "Watkins's Q(lambda): Q-learning with traces, cut at every exploratory action";
    "mc" => super::mc::MonteCarlo, Behaviour, ["visits"],
        "Monte Carlo control: each pair moves towards the return that followed it (first or every visit)";
    "dyna-q" => super::dyna_q::DynaQ, Greedy, ["planning_steps"],
        "Dyna-Q: Q-learning plus planning_steps updates per step replayed from the last outcome seen of each pair";
    "tile-q" => super::tile::TileQ, Greedy, [],
        "linear Q-learning over 8 offset tilings of the environment's features (tabular without features)";
    "tile-sarsa" => super::tile::TileSarsa, Behaviour, [],
        "linear semi-gradient SARSA over 8 offset tilings of the environment's features (tabular without features)";
}
