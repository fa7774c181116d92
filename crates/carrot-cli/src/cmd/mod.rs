//! One module per subcommand; `run` is the one `match` on the mode.

pub mod check;
pub mod compare;
pub mod envs;
pub mod eval;
pub mod evaluate_policy;
pub mod export;
pub mod generate;
pub mod grade;
pub mod learn;
pub mod play;
pub mod plot;
pub mod predict;
pub mod report;
pub mod rollout;
pub mod sample;
pub mod serve;
pub mod show;
pub mod solve;

use crate::app::{Cli, Command};
use crate::error::Result;

/// Run the command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Learn(a) if a.from.is_some() => learn::offline::run(&a),
        Command::Learn(a) => learn::run(*a),
        Command::Eval(a) => eval::run(a),
        Command::Show(a) => show::run(a),
        Command::Check(a) => check::run(a),
        Command::Envs(a) => envs::run(a),
        Command::Export(a) => export::run(a),
        Command::Rollout(a) => rollout::run(a),
        Command::Solve(a) => solve::run(a),
        Command::EvaluatePolicy(a) => evaluate_policy::run(a),
        Command::Predict(a) => predict::run(*a),
        Command::Grade(a) => grade::run(a),
        Command::Generate(a) => generate::run(a),
        Command::Sample(a) => sample::run(a),
        Command::Serve(a) => serve::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Play(a) => play::run(a),
        Command::Report(a) => report::run(a),
    }
}
