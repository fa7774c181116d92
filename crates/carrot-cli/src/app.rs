//! The command tree: the subcommands and the help around them. Each
//! subcommand's flags are a struct in its own module under `cmd/` (whose doc
//! comments are the help text); flag groups shared by several commands are
//! in `flags.rs`.

use clap::{Parser, Subcommand};

use crate::error::EXIT_CODES_HELP;

const ABOUT: &str = "Tabular reinforcement learning on Markov decision processes: \
learn a Q-table, plan the optimum, grade what was learned, show it.";

const TOP_EXAMPLES: &str = "\
Examples:
  carrot learn                              learn the 3x3 delivery grid and grade it
  carrot learn personality --out q.csv      learn Agent_with_Personality, save Q
  carrot eval personality q.csv             run q.csv's greedy policy, report return
  carrot solve delivery-grid --out q_star.csv
  carrot check examples/personality.course  validate a model file, summarise it
  carrot envs                               list the built-in environments

An ENV is a built-in name (see `carrot envs`), a name with options
(frozen-lake:map=8x8,slippery=false) or a model file: course format, TOML,
ASCII grid, Cassandra .POMDP/.MDP or gymnasium-json.";

/// carrot: carrots for good behaviour, sticks for bad.
#[derive(Debug, Parser)]
#[command(name = "carrot", version, about = ABOUT, after_help = format!("{TOP_EXAMPLES}\n\n{EXIT_CODES_HELP}"))]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Learn a Q-table (Q-learning, SARSA, Double Q, n-step, traces, Monte Carlo, Dyna-Q), then show and grade it.
    Learn(Box<crate::cmd::learn::LearnArgs>),
    /// Run a Q-table's greedy policy in an environment and report the reward it collects.
    Eval(crate::cmd::eval::EvalArgs),
    /// Print a Q-table and, for grid environments, its greedy policy as arrows.
    Show(crate::cmd::show::ShowArgs),
    /// Validate a model file and summarise it.
    Check(crate::cmd::check::CheckArgs),
    /// List the built-in environments.
    Envs(crate::cmd::envs::EnvsArgs),
    /// Write an environment's model to a file format.
    Export(crate::cmd::export::ExportArgs),
    /// Roll out a fixed action sequence and print the states visited.
    Rollout(crate::cmd::rollout::RolloutArgs),
    /// Plan: V*, Q* and the optimal policy by value or policy iteration, or under a finite horizon.
    Solve(crate::cmd::solve::SolveArgs),
    /// The exact value of a policy (or a Q-table's greedy policy) from every state, with no sampling.
    EvaluatePolicy(crate::cmd::evaluate_policy::EvaluatePolicyArgs),
    /// Estimate a policy's values from experience (TD(0), n-step TD, Monte Carlo, TD(lambda)), beside the exact V^pi.
    Predict(Box<crate::cmd::predict::PredictArgs>),
    /// Grade many Q-tables at once against the optimum, into one ranked table.
    Grade(crate::cmd::grade::GradeArgs),
    /// Generate a model: random sparse MDPs, pymdptoolbox's forest.
    Generate(crate::cmd::generate::GenerateArgs),
    /// Sample a training set: one row per transition, as CSV or JSONL.
    Sample(crate::cmd::sample::SampleArgs),
    /// Serve an environment over TCP with protocol v1 (docs/protocol.md).
    Serve(crate::cmd::serve::ServeArgs),
    /// Run a grid of learners x hyperparameters x seeds on environments, in parallel; rank the results.
    Compare(crate::cmd::compare::CompareArgs),
    /// Plot learning curves or schedules from metrics files, as PNG or SVG.
    Plot(crate::cmd::plot::PlotArgs),
    /// Play a Q-table's greedy policy step by step, with each step's reward and output text.
    Play(crate::cmd::play::PlayArgs),
    /// Write one self-contained HTML report: environment, hyperparameters, curves, policy map, grade.
    Report(crate::cmd::report::ReportArgs),
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn every_subcommand_s_flags_are_consistent() {
        // Duplicate or clashing flag names (an alias included) panic here, not in a user's hands.
        super::Cli::command().debug_assert();
    }
}
