//! `carrot compare EXPERIMENT.toml`: a grid of learners × hyperparameters ×
//! seeds on one or more environments, run in parallel, each run exactly the
//! `carrot learn` run of the same flags (same seed, same bytes), then
//! aggregated into learning curves and a ranked summary.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Parser;
use serde::Deserialize;

use crate::app::{Cli, Command, LearnArgs, ProgressKind, Seeding};
use crate::error::{CliError, Result, EXIT_INTERRUPTED};
use crate::learner_opts::LearnerOpts;
use crate::output::{self, Progress};
use crate::training::{aggregate, mean_ci, mean_last, model_env, parse_seeds, run_seed, Plan, SeedRun};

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

/// Seeds as a range text or a list.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Seeds {
    Text(String),
    List(Vec<u64>),
}

/// The experiment file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Experiment {
    envs: Vec<String>,
    seeds: Option<Seeds>,
    episodes: Option<u64>,
    steps: Option<u64>,
    time_limit: Option<u32>,
    metrics_every: Option<u64>,
    #[serde(default, rename = "config")]
    configs: Vec<toml::Table>,
}

/// One configuration of the grid.
struct Config {
    label: String,
    opts: LearnerOpts,
}

/// The most runs one experiment may hold.
const MAX_RUNS: usize = 100_000;

/// Expand a `[[config]]` table: every list value is an axis.
fn expand(table: &toml::Table, file: &str, index: usize) -> Result<Vec<Config>> {
    let mut name = None;
    let mut fixed = toml::Table::new();
    let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
    for (k, v) in table {
        match (k.as_str(), v) {
            ("name", toml::Value::String(s)) => name = Some(s.clone()),
            (_, toml::Value::Array(values)) if !values.is_empty() => axes.push((k.clone(), values.clone())),
            _ => {
                fixed.insert(k.clone(), v.clone());
            }
        }
    }
    let mut combos: Vec<Vec<(String, toml::Value)>> = vec![Vec::new()];
    for (k, values) in &axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((k.clone(), v.clone()));
                    c
                })
            })
            .collect();
        if combos.len() > MAX_RUNS {
            return Err(CliError::usage(format!(
                "{file}: config {} expands to more than {MAX_RUNS} configurations",
                index + 1
            )));
        }
    }
    combos
        .into_iter()
        .map(|combo| {
            let mut t = fixed.clone();
            let mut parts = Vec::new();
            for (k, v) in &combo {
                t.insert(k.clone(), v.clone());
                let v = v.to_string();
                let v = v.trim_matches('"');
                parts.push(if k == "algorithm" { v.to_string() } else { format!("{k}={v}") });
            }
            let opts: LearnerOpts = toml::Value::Table(t)
                .try_into()
                .map_err(|e| CliError::input(format!("{file}: config {}: {e}", index + 1)))?;
            let algorithm_axis = axes.iter().any(|(k, _)| k == "algorithm");
            let base = match (&name, algorithm_axis) {
                (Some(n), _) => n.clone(),
                (None, true) => String::new(),
                (None, false) => opts.algorithm.clone().unwrap_or_else(|| "q-learning".into()),
            };
            let label = [base, parts.join(" ")].into_iter().filter(|s| !s.is_empty()).collect::<Vec<_>>().join(" ");
            opts.algorithm()?;
            Ok(Config { label, opts })
        })
        .collect()
}

/// A file-system-safe form of a label.
fn slug(s: &str) -> String {
    let mut out: String =
        s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' }).collect();
    out.truncate(80);
    out
}

/// The `carrot learn` arguments of one run.
fn learn_args(exp: &Experiment, env: &str, seed: u64, dir: &Path, cfg: &Config) -> Result<LearnArgs> {
    let q = dir.join(format!("seed-{seed}.q.csv"));
    let m = dir.join(format!("seed-{seed}.metrics.csv"));
    let mut argv: Vec<String> = ["carrot", "learn", env, "--seed"].iter().map(|s| s.to_string()).collect();
    argv.push(seed.to_string());
    argv.extend(["--eval-episodes".into(), "0".into(), "--quiet".into(), "--progress".into(), "none".into()]);
    argv.extend(["--out".into(), q.display().to_string(), "--metrics".into(), m.display().to_string()]);
    if let Some(n) = exp.episodes {
        argv.extend(["--episodes".into(), n.to_string()]);
    }
    if let Some(n) = exp.steps {
        argv.extend(["--steps".into(), n.to_string()]);
    }
    if let Some(n) = exp.time_limit {
        argv.extend(["--time-limit".into(), n.to_string()]);
    }
    if let Some(k) = exp.metrics_every {
        argv.extend(["--metrics-every".into(), k.to_string()]);
    }
    let cli = Cli::try_parse_from(&argv).map_err(|e| CliError::usage(e.to_string()))?;
    let Command::Learn(mut args) = cli.command else { unreachable!("the first word is learn") };
    args.learner = cfg.opts.clone();
    Ok(*args)
}

pub fn run(args: CompareArgs) -> Result<()> {
    let file = args.file.display().to_string();
    let text = std::fs::read_to_string(&args.file).map_err(|e| CliError::input(format!("{file}: {e}")))?;
    let exp: Experiment = toml::from_str(&text).map_err(|e| CliError::input(format!("{file}: {e}")))?;
    if exp.envs.is_empty() || exp.configs.is_empty() {
        return Err(CliError::input(format!("{file}: expected at least one env in `envs` and one [[config]]")));
    }
    let seeds = match &exp.seeds {
        None => vec![0],
        Some(Seeds::Text(t)) => parse_seeds(t)?,
        Some(Seeds::List(l)) if !l.is_empty() => l.clone(),
        Some(Seeds::List(_)) => return Err(CliError::input(format!("{file}: `seeds` is empty"))),
    };
    let mut configs = Vec::new();
    for (i, t) in exp.configs.iter().enumerate() {
        configs.extend(expand(t, &file, i)?);
    }
    let runs = exp.envs.len() * configs.len() * seeds.len();
    if runs > MAX_RUNS {
        return Err(CliError::usage(format!("{file}: {runs} runs; at most {MAX_RUNS}")));
    }
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        args.file.with_file_name(format!("{stem}-results"))
    });
    let mut models = Vec::new();
    for env in &exp.envs {
        let opts = crate::app::EnvOpts { time_limit: exp.time_limit, env_timeout: 10.0, ..Default::default() };
        models.push(crate::envarg::load_model(env, &opts)?);
    }
    // Every run's plan, checked before any run starts.
    let mut jobs = Vec::new();
    for (e, env) in exp.envs.iter().enumerate() {
        for (c, cfg) in configs.iter().enumerate() {
            let dir = out.join("runs").join(slug(env)).join(slug(&cfg.label));
            std::fs::create_dir_all(&dir)
                .map_err(|err| CliError::runtime(format!("cannot create {}: {err}", dir.display())))?;
            for &seed in &seeds {
                let a = learn_args(&exp, env, seed, &dir, cfg)?;
                let plan = Plan::new(&a, env, Some(&models[e]), &carrot_core::EnvSpec::of(&models[e]))?;
                jobs.push((e, c, seed, a, plan));
            }
        }
    }
    crate::interrupt::install();
    let total: Option<u64> = jobs.iter().map(|j| j.4.run.budget.episodes()).sum();
    let mut progress = Progress::new(args.progress, total, "episodes");
    progress.show();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::runtime(e.to_string()))?;
    let results: Vec<Result<SeedRun>> = pool.install(|| {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|(e, _, seed, a, plan)| {
                if crate::interrupt::requested() {
                    return Err(CliError::interrupted("not started"));
                }
                let m = &models[*e];
                let mut ticker = progress.ticker();
                run_seed(model_env(m, plan), Some(m), plan, a, Seeding { seed: *seed, ..a.seeding }, &mut ticker)
            })
            .collect()
    });
    progress.finish();
    report(&exp, &configs, &jobs, results, &out)
}

type Job = (usize, usize, u64, LearnArgs, Plan);

/// One configuration's results on one environment.
struct Ranked {
    config: usize,
    mean: f64,
    ci: f64,
    /// The exact grade's ratio over seeds: mean, 95% half-width, worst.
    grade: Option<(f64, f64, f64)>,
    runs: usize,
}

impl Ranked {
    /// What the ranking sorts on: the grade where there is one, else the mean return.
    fn key(&self) -> f64 {
        self.grade.map_or(self.mean, |g| g.0)
    }
}

fn report(exp: &Experiment, configs: &[Config], jobs: &[Job], results: Vec<Result<SeedRun>>, out: &Path) -> Result<()> {
    let mut finished: Vec<Vec<Vec<SeedRun>>> =
        exp.envs.iter().map(|_| configs.iter().map(|_| Vec::new()).collect()).collect();
    let (mut interrupted, mut failed) = (0usize, Vec::new());
    for (job, r) in jobs.iter().zip(results) {
        match r {
            Ok(r) => finished[job.0][job.1].push(r),
            Err(e) if e.code == EXIT_INTERRUPTED => interrupted += 1,
            Err(e) => failed.push(format!("{} / {} / seed {}: {e}", exp.envs[job.0], configs[job.1].label, job.2)),
        }
    }
    let ratio = |r: &SeedRun| r.grade.as_ref().and_then(|(_, _, g)| g.as_ref().ok()).and_then(|g| g.ratio);
    let mut curves = Vec::new();
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut text = String::new();
    for (e, env) in exp.envs.iter().enumerate() {
        let mut ranked: Vec<Ranked> = Vec::new();
        for (c, cfg) in configs.iter().enumerate() {
            let runs = &finished[e][c];
            if runs.is_empty() {
                continue;
            }
            let returns: Vec<&[f64]> = runs.iter().map(|r| r.outcome.returns.as_slice()).collect();
            curves.extend(aggregate(env, &cfg.label, &returns));
            let last: Vec<f64> = runs.iter().map(|r| mean_last(&r.outcome.returns, 100)).collect();
            let (m, ci) = mean_ci(&last);
            let ratios: Vec<f64> = runs.iter().filter_map(ratio).collect();
            let grade = (!ratios.is_empty()).then(|| {
                let (rm, rci) = mean_ci(&ratios);
                (rm, rci, ratios.iter().copied().fold(f64::INFINITY, f64::min))
            });
            ranked.push(Ranked { config: c, mean: m, ci, grade, runs: runs.len() });
        }
        ranked.sort_by(|a, b| b.key().partial_cmp(&a.key()).unwrap_or(std::cmp::Ordering::Equal));
        let _ = writeln!(text, "\n{env}");
        let _ = writeln!(
            text,
            "  {:>4}  {:<40}  {:>5}  {:>20}  {:>18}  {:>7}",
            "rank", "config", "runs", "last-100 return", "ratio", "worst"
        );
        for (rank, Ranked { config: c, mean: m, ci, grade, runs: n }) in ranked.iter().enumerate() {
            let g = grade.map_or(("-".to_string(), "-".to_string()), |(rm, rci, w)| {
                (format!("{rm:.4} ± {rci:.4}"), format!("{w:.4}"))
            });
            let _ = writeln!(
                text,
                "  {:>4}  {:<40}  {:>5}  {:>20}  {:>18}  {:>7}",
                rank + 1,
                configs[*c].label,
                n,
                format!("{m:.3} ± {ci:.3}"),
                g.0,
                g.1
            );
            rows.push(vec![
                env.clone(),
                configs[*c].label.clone(),
                (rank + 1).to_string(),
                n.to_string(),
                format!("{m}"),
                format!("{ci}"),
                grade.map_or(String::new(), |g| g.0.to_string()),
                grade.map_or(String::new(), |g| g.1.to_string()),
                grade.map_or(String::new(), |g| g.2.to_string()),
            ]);
        }
    }
    crate::error::written(carrot_formats::metrics::write_curves(&out.join("curves.csv"), &curves))?;
    let header =
        ["env", "config", "rank", "runs", "mean_return_last_100", "ci95", "ratio", "ratio_ci95", "worst_ratio"];
    crate::error::written(carrot_formats::metrics::write_table(&out.join("summary.csv"), &header, &rows))?;
    let done: usize = finished.iter().flatten().map(Vec::len).sum();
    let mut head = format!(
        "carrot compare: {} environments x {} configurations x {} seeds, {done} of {} runs finished",
        exp.envs.len(),
        configs.len(),
        jobs.len() / (exp.envs.len() * configs.len()).max(1),
        jobs.len()
    );
    let _ = write!(head, "\nwrote {} (curves.csv, summary.csv, runs/)", out.display());
    output::print(&format!("{head}\n{text}"))?;
    if let Some(f) = failed.first() {
        return Err(CliError::runtime(format!("{} runs failed; the first: {f}", failed.len())));
    }
    if interrupted > 0 {
        return Err(CliError::interrupted(format!(
            "interrupted: {done} of {} runs finished and kept in {}; {interrupted} stopped or not started",
            jobs.len(),
            out.display()
        )));
    }
    Ok(())
}
