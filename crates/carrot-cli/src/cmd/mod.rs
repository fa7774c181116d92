//! One module per subcommand; `run` is the one `match` on the mode.

mod check;
pub mod compare;
mod envs;
mod eval;
pub mod evaluate_policy;
pub mod export;
pub mod generate;
pub mod grade;
pub mod learn;
pub mod offline;
pub mod play;
pub mod plot;
pub mod report;
mod rollout;
pub mod sample;
pub mod serve;
pub mod show;
pub mod solve;

use std::path::Path;

use carrot_core::QTable;

use crate::app::{Cli, Command};
use crate::error::{CliError, Result};

/// Read a Q-table whose greedy policy is going to act or be graded. A NaN
/// entry is refused (exit code 3): no action can be greedy beside it, so
/// rollouts and exact grading would disagree on what the policy is.
/// Infinities are allowed (`-inf` marks an action never to take).
pub fn read_policy_table(path: &Path) -> Result<QTable> {
    let q = carrot_formats::qtable_io::read_qtable(path)?;
    let a = q.actions().max(1);
    if let Some(k) = q.values().iter().position(|v| v.is_nan()) {
        let (s, act) = (k / a, k % a);
        let name = |names: &[String], i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
        return Err(CliError::input(format!(
            "{}: Q({}, {}) is NaN: expected a number (a greedy policy needs every entry of the table)",
            path.display(),
            name(q.row_names(), s),
            name(q.action_names(), act)
        )));
    }
    Ok(q)
}

/// Run the command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Learn(a) => learn::run(*a),
        Command::Eval(a) => eval::run(a),
        Command::Show(a) => show::run(a),
        Command::Check(a) => check::run(a),
        Command::Envs(a) => envs::run(a),
        Command::Export(a) => export::run(a),
        Command::Rollout(a) => rollout::run(a),
        Command::Solve(a) => solve::run(a),
        Command::EvaluatePolicy(a) => evaluate_policy::run(a),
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
