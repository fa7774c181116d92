//! `carrot compare EXPERIMENT.toml`: a grid of learners × hyperparameters ×
//! seeds on one or more environments, run in parallel, each run exactly the
//! `carrot learn` run of the same flags (same seed, same bytes), then
//! aggregated into learning curves and a ranked summary.

use std::fmt::Write as _;
use std::path::PathBuf;

use carrot_lab::experiment::{run_planned, Experiment, RunResult, Summary};
use carrot_lab::LabError;

use crate::error::{CliError, Result};
use crate::flags::ProgressKind;
use crate::output::{self, Progress};

const COMPARE_EXAMPLES: &str = r#"Examples:
  carrot compare examples/experiments/delivery.toml
  carrot compare sweep.toml --out results --threads 2

An experiment file:

  envs = ["delivery-grid", "FrozenLake-v1"]
  seeds = "0..10"            # a range (end excluded) or a list [0, 1, 2]
  episodes = 2000            # optional: else each environment's recipe
  metrics_every = 100        # optional: the greedy policy's exact value every K episodes

  [[config]]
  algorithm = "q-learning"
  alpha = [0.1, 0.5]         # a list is an axis of the grid: two configurations

  [[config]]
  name = "sarsa, fixed epsilon"
  algorithm = "sarsa"
  epsilon = "const:0.1"

An environment is a built-in name (with options) or a model file. A relative model path is resolved
from the experiment file's directory, as Cargo resolves the paths in a Cargo.toml, so the experiment
runs the same from any directory; there is no fallback to the current directory (the error names the
path and the directory it was resolved from).

A configuration takes the keys of `carrot learn`'s learner flags with `_` for `-` (algorithm, alpha,
gamma, epsilon, epsilon_min, epsilon_decay, decay_per, exploration, temperature, ucb_c, initial_q,
n, lambda, traces, planning_steps, visits). Results go to OUT (default: the file's name + "-results"):
runs/ENV/CONFIG/seed-N.q.csv and .metrics.csv for every run, curves.csv (mean return and 95% CI per
episode over seeds), summary.csv (ranked by the exact grade from the start where there is one, else
by the last 100 episodes' mean return). Ctrl-C stops after the runs in progress; finished runs keep
their files."#;

/// `carrot compare`.
#[derive(Debug, clap::Args)]
#[command(after_help = COMPARE_EXAMPLES)]
pub struct CompareArgs {
    /// The experiment file (TOML).
    #[arg(value_name = "EXPERIMENT")]
    pub file: PathBuf,
    /// Directory for the results [default: the file's name without extension, then "-results"].
    #[arg(long, short, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Threads [default: one per core].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Progress reporting on stderr.
    #[arg(long, value_enum, default_value_t)]
    pub progress: ProgressKind,
}

pub fn run(args: CompareArgs) -> Result<()> {
    let exp = Experiment::read(&args.file)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        args.file.with_file_name(format!("{stem}-results"))
    });
    // Every run's plan, checked before any run starts.
    let runs = exp.runs();
    let plans = runs.iter().map(|r| exp.prepare(r, &out)).collect::<std::result::Result<Vec<_>, _>>()?;
    crate::interrupt::install();
    let total: Option<u64> = plans.iter().map(|p| p.run.budget.episodes()).sum();
    let mut progress = Progress::new(args.progress, total, "episodes");
    progress.show();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads.unwrap_or(0)).build()?;
    let results: Vec<std::result::Result<RunResult, LabError>> = pool.install(|| {
        use rayon::prelude::*;
        runs.par_iter()
            .zip(plans.par_iter())
            .map(|(run, plan)| {
                if crate::interrupt::requested() {
                    return Err(LabError::NotStarted);
                }
                let mut ticker = progress.ticker();
                run_planned(&exp, run, plan, &out, &mut ticker)
            })
            .collect()
    });
    progress.finish();
    let total = results.len();
    let (mut finished, mut interrupted, mut failed) = (Vec::new(), 0usize, Vec::new());
    for (run, r) in runs.iter().zip(results) {
        match r {
            Ok(r) => finished.push(r),
            Err(e) if e.kind() == carrot_lab::ErrorKind::Interrupted => interrupted += 1,
            Err(e) => failed.push(format!(
                "{} / {} / seed {}: {e}",
                exp.envs[run.env].name, exp.configs[run.config].label, run.seed
            )),
        }
    }
    let summary = Summary::of(&exp, &finished);
    summary.write(&out)?;
    let done = summary.finished;
    let mut head = format!(
        "carrot compare: {} environments x {} configurations x {} seeds, {done} of {total} runs finished",
        exp.envs.len(),
        exp.configs.len(),
        exp.seeds.len(),
    );
    let _ = write!(head, "\nwrote {} (curves.csv, summary.csv, runs/)", out.display());
    output::print(&format!("{head}\n{}", summary.text()))?;
    if let Some(f) = failed.first() {
        return Err(CliError::runtime(format!("{} runs failed; the first: {f}", failed.len())));
    }
    if interrupted > 0 {
        return Err(CliError::interrupted(format!(
            "interrupted: {done} of {total} runs finished and kept in {}; {interrupted} stopped or not started",
            out.display()
        )));
    }
    Ok(())
}
