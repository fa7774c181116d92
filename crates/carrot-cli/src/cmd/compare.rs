//! `carrot compare EXPERIMENT.toml`: a grid of learners × hyperparameters ×
//! seeds on one or more environments, run in parallel, each run exactly the
//! `carrot learn` run of the same flags (same seed, same bytes), then
//! aggregated into learning curves and a ranked summary.

use std::fmt::Write as _;
use std::path::PathBuf;

use carrot_lab::experiment::{finished_on_disk, run_planned, Experiment, RunResult, RunSpec, Summary};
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
by the last 100 episodes' mean return). Every file is written whole when its run completes. Ctrl-C
or SIGTERM stops the runs in progress within a second and starts no other: their files stay as
they were (a finished run's, from this or an earlier invocation, are kept), and curves.csv and
summary.csv are rewritten from every run whose files are complete (left as they were when there is
none). --threads is at most 1024."#;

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
    /// Threads [default: one per core; at most 1024].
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
    let threads = crate::flags::threads(args.threads)?;
    check_outputs(&runs, &out)?;
    crate::interrupt::install();
    let total: Option<u64> = plans.iter().map(|p| p.run.budget.episodes()).sum();
    let mut progress = Progress::new(args.progress, total, "episodes");
    progress.show();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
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
    let done = finished.len();
    let mut head = format!(
        "carrot compare: {} environments x {} configurations x {} seeds, {done} of {total} runs finished",
        exp.envs.len(),
        exp.configs.len(),
        exp.seeds.len(),
    );
    // Every run finished: the summary of this invocation's runs. Else the
    // summary of every run whose files are complete (this invocation's and
    // an earlier one's), so that a stopped rerun never drops finished
    // results; with none, curves.csv and summary.csv stay as they were.
    let summary = if done == total { Summary::of(&exp, &finished) } else { finished_on_disk(&exp, &out)? };
    if done == total || summary.finished > 0 {
        summary.write(&out)?;
        let from = if done == total {
            String::new()
        } else {
            format!(", from the {} runs whose files are complete", summary.finished)
        };
        let _ = write!(head, "\nwrote {} (curves.csv, summary.csv{from}; runs/)", out.display());
    } else {
        let _ = write!(head, "\n{} holds no complete run: curves.csv and summary.csv not written", out.display());
    }
    output::print(&format!("{head}\n{}", summary.text()))?;
    if let Some(f) = failed.first() {
        return Err(CliError::runtime(format!("{} runs failed; the first: {f}", failed.len())));
    }
    if interrupted > 0 {
        return Err(CliError::interrupted(format!(
            "interrupted: {done} of {total} runs finished and kept in {}; {interrupted} stopped or not started (their files are as they were)",
            out.display()
        )));
    }
    Ok(())
}

/// Check every file the runs and the summary will write, before any run
/// starts: each directory takes a new file, and no two runs share a file.
fn check_outputs(runs: &[RunSpec], out: &std::path::Path) -> Result<()> {
    let mut files: Vec<(String, PathBuf)> = Vec::with_capacity(2 * runs.len() + 2);
    for r in runs {
        files.push((format!("run {}", r.id), r.q_file(out)));
        files.push((format!("run {}", r.id), r.metrics_file(out)));
    }
    files.push(("the summary".into(), out.join("curves.csv")));
    files.push(("the summary".into(), out.join("summary.csv")));
    let named: Vec<(&str, &std::path::Path)> = files.iter().map(|(f, p)| (f.as_str(), p.as_path())).collect();
    Ok(carrot_formats::atomic::check_outputs(&named)?)
}
