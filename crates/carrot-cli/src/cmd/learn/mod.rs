//! `carrot learn`: any registered learner, then the table, the policy, its
//! coverage and its grade; `--seeds` runs many seeds in parallel.
//!
//! Training, evaluation and grading share one time limit: the
//! environment's own (which `--time-limit` sets), else the recipe's.

pub mod offline;

use crate::flags::{choice, EnvOpts, ObserveKind, ProgressKind, Seeding, StartKind};
use clap::Args;
use std::path::PathBuf;

use std::fmt::Write;

use carrot_core::{Env, EnvSpec, Mdp, Observe};
use serde_json::{json, Value};

use std::path::Path;

use carrot_lab::grading::{eval_text, grade_text, has_goal};
use carrot_lab::options::settings_line;
use carrot_lab::training::{aggregate, explain, mean_ci, parse_seeds, run_seed, seed_path, Outputs, Plan, SeedRun};

use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::output::{self, Progress};

const DEFAULT_ENV: &str = "delivery-grid";

/// Above this many rows the report leaves out the Q-table and the policy
/// (`carrot show` prints them); `--quiet` leaves them out anywhere.
const PRINT_MAX_ROWS: usize = 64;

pub fn run(args: LearnArgs) -> Result<()> {
    // --episodes 0 is a run of no episodes (the initial table, a baseline); a step budget needs a step
    if args.steps == Some(0) {
        return Err(CliError::usage("--steps must be at least 1"));
    }
    if args.metrics_every > 0 && args.metrics.is_none() {
        return Err(CliError::usage("--metrics-every needs --metrics FILE"));
    }
    if let Some(p) = &args.out {
        crate::error::written(carrot_formats::qtable_io::table_format(p))?;
    }
    if let Some(p) = &args.plot {
        CliError::image_format("--plot", p)?;
    }
    crate::flags::threads(args.threads)?;
    let remote = args.env_opts.env_cmd.is_some() || args.env_opts.env_tcp.is_some();
    if remote && args.env.is_some() {
        return Err(CliError::usage("give either ENV or --env-cmd/--env-tcp, not both"));
    }
    let seeds = args.seeds.as_deref().map(parse_seeds).transpose()?;
    check_outputs(&args, seeds.as_deref())?;
    let name = envarg::display_name(args.env.as_deref(), DEFAULT_ENV, &args.env_opts);
    crate::interrupt::install();
    let opts = args.options();
    match envarg::load(args.env.as_deref(), Some(DEFAULT_ENV), &args.env_opts)? {
        Loaded::Model(m) => {
            let plan = Plan::new(&opts, &name, Some(&m), &EnvSpec::of(&m))?;
            if args.explain {
                return output::print(&explain(&plan, Some(&m)));
            }
            match seeds {
                Some(seeds) => run_seeds(&args, &plan, &m, &seeds),
                None => {
                    let env = plan.model_env(&m);
                    let mut progress = progress_for(&args, plan.run.budget.episodes());
                    let r = run_seed(env, Some(&m), &plan, &outputs(&args, None), args.seeding.seed, &mut progress);
                    progress.finish();
                    report_one(&args, &plan, Some(&m), r?)
                }
            }
        }
        Loaded::Remote(mut r) => {
            if seeds.is_some() {
                return Err(CliError::usage("--seeds needs an explicit model (a built-in or a file)"));
            }
            run_sampled(&args, &opts, &name, r.as_mut())
        }
        Loaded::Simulator(mut s) => {
            if seeds.is_some() {
                return Err(CliError::usage(format!(
                    "--seeds needs an explicit model (a built-in or a file); {} is a simulator",
                    s.name()
                )));
            }
            let opts = carrot_lab::simulator::options_for(&opts, s.shows_features());
            carrot_envs::with_sim!(s, env => run_sampled(&args, &opts, &name, env))
        }
    }
}

/// One seed on an environment with no explicit model: a program or a simulator.
fn run_sampled<E: Env>(args: &LearnArgs, opts: &carrot_lab::LearnOptions, name: &str, env: E) -> Result<()> {
    let plan = Plan::new(opts, name, None, &env.spec().clone())?;
    if args.explain {
        return output::print(&explain(&plan, None));
    }
    let mut progress = progress_for(args, plan.run.budget.episodes());
    let result = run_seed(env, None, &plan, &outputs(args, None), args.seeding.seed, &mut progress);
    progress.finish();
    report_one(args, &plan, None, result?)
}

/// Where a run writes: the flags' files, or seed `seed`'s copies of them in a multi-seed run.
fn outputs(args: &LearnArgs, seed: Option<u64>) -> Outputs {
    let path = |p: &std::path::PathBuf| match seed {
        Some(s) => seed_path(p, s),
        None => p.clone(),
    };
    Outputs {
        out: args.out.as_ref().map(path),
        metrics: args.metrics.as_ref().map(path),
        keep_partial: args.keep_partial,
        record: args.plot.is_some(),
    }
}

fn progress_for(args: &LearnArgs, total: Option<u64>) -> Progress {
    let kind = if args.json && args.progress == ProgressKind::Auto { ProgressKind::None } else { args.progress };
    Progress::new(kind, total, "episodes")
}

/// Check every file the run will write, before the work: each can be
/// written where it is asked for, and no two name one file.
fn check_outputs(args: &LearnArgs, seeds: Option<&[u64]>) -> Result<()> {
    let mut outputs: Vec<(String, PathBuf)> = Vec::new();
    let mut per_seed = |flag: &str, p: &Option<PathBuf>| {
        if let Some(p) = p {
            match seeds {
                None => outputs.push((flag.to_string(), p.clone())),
                Some(seeds) => outputs.extend(seeds.iter().map(|&s| (format!("{flag} (seed {s})"), seed_path(p, s)))),
            }
        }
    };
    per_seed("--out", &args.out);
    per_seed("--metrics", &args.metrics);
    if let (Some(p), Some(_)) = (&args.metrics, seeds) {
        outputs.push(("--metrics (the curve over seeds)".into(), curve_path(p)));
    }
    if let Some(p) = &args.plot {
        outputs.push(("--plot".into(), p.clone()));
    }
    let named: Vec<(&str, &Path)> = outputs.iter().map(|(f, p)| (f.as_str(), p.as_path())).collect();
    Ok(carrot_formats::atomic::check_outputs(&named)?)
}

/// Where `--metrics FILE` with `--seeds` writes the curve over seeds: `FILE`'s stem + `.curve.csv`.
fn curve_path(metrics: &Path) -> PathBuf {
    metrics.with_file_name(format!(
        "{}.curve.csv",
        metrics.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
    ))
}

/// Draw the learning curve of `runs` into `path`.
fn write_plot(path: &Path, plan: &Plan, runs: &[&SeedRun]) -> Result<()> {
    let label = plan.algorithm.to_string();
    let data: Vec<carrot_plot::compose::Run> =
        runs.iter().map(|r| carrot_plot::compose::Run { label: label.clone(), metrics: r.episodes.clone() }).collect();
    let title = format!("{} on {}", plan.algorithm, plan.name);
    let plot = carrot_plot::compose::curves_plot(&title, &data, carrot_plot::Field::Return, None);
    let format = CliError::image_format("--plot", path)?;
    let bytes = carrot_plot::render(&plot, format, None, &carrot_plot::PlotLimits::default())
        .map_err(|e| CliError::draw(format!("cannot draw {}", path.display()), e))?;
    crate::error::written(carrot_formats::qtable_io::write_atomic(path, &bytes))
}

fn limit_text(plan: &Plan, covered: Option<&carrot_lab::training::Covered>) -> String {
    let whose = plan.limit_source.whose();
    let start = match (plan.start, plan.start_is_default) {
        (StartKind::Uniform, true) => "uniform (the default for a model with no terminal state)".to_string(),
        (StartKind::Exploring, true) => {
            "exploring (a random state and first action: an on-policy learner's default for a model with no \
             terminal state)"
                .to_string()
        }
        (StartKind::Model, true) if plan.cover_visits.is_some() => match covered {
            Some(c) => format!("the model's start distribution, {}", c.sentence()),
            None => format!(
                "the model's start distribution (every reachable pair was tried at least {} times)",
                plan.cover_visits.unwrap_or_default()
            ),
        },
        (s, _) => match s {
            StartKind::Model => "the model's start distribution".to_string(),
            StartKind::Uniform => "uniform over the non-terminal states".to_string(),
            StartKind::Exploring => "exploring (a random state and first action)".to_string(),
        },
    };
    match plan.limit {
        Some(n) => format!("episodes: at most {n} steps ({whose}); start: {start}"),
        None => format!("episodes: no time limit (--time-limit 0); start: {start}"),
    }
}

fn coverage_text(r: &SeedRun, model: Option<&Mdp>) -> String {
    let rows = r.outcome.q.rows();
    let (states, pairs, total, least) = r.coverage.summary(model, rows);
    let name = |names: &[String], i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
    let least = least.map_or(String::new(), |(s, a, n)| {
        format!(
            "; least visited: ({}, {}) {n} times",
            name(r.outcome.q.row_names(), s),
            name(r.outcome.q.action_names(), a)
        )
    });
    format!("coverage: {states} of {rows} states and {pairs} pairs visited ({total} pairs that matter){least}")
}

fn report_one(args: &LearnArgs, plan: &Plan, model: Option<&Mdp>, r: SeedRun) -> Result<()> {
    if let Some(p) = &args.plot {
        write_plot(p, plan, &[&r])?;
    }
    let outcome = &r.outcome;
    let goal = has_goal(model);
    if args.json {
        let mut v = r.json(plan, model);
        if let Some(p) = &r.out {
            v["out"] = json!(p.display().to_string());
        }
        if let Some(p) = &r.metrics {
            v["metrics"] = json!(p.display().to_string());
        }
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let mut out = String::new();
    let secs = r.secs;
    let steps_per_sec = if secs > 0.0 { outcome.steps as f64 / secs } else { f64::INFINITY };
    let pass = r.covered.map_or(String::new(), |c| format!(" (and {} covering)", c.episodes));
    let episodes = outcome.episodes - r.covered.map_or(0, |c| c.episodes);
    let _ = writeln!(
        out,
        "carrot learn {}: {}, {episodes} episodes{pass}, {} steps in {secs:.2} s ({steps_per_sec:.0} steps/s)",
        plan.name, plan.algorithm, outcome.steps
    );
    let _ = writeln!(
        out,
        "recipe: {}, seed {}",
        settings_line(plan.algorithm, &plan.settings, plan.gamma),
        args.seeding.seed
    );
    if let Some(rule) = carrot_lab::training::budget_line(plan) {
        let _ = writeln!(out, "{rule}");
    }
    let _ = writeln!(out, "{}", limit_text(plan, r.covered.as_ref()));
    let _ = writeln!(out, "{}", coverage_text(&r, model));
    let rows = outcome.q.rows();
    if !args.quiet && rows <= PRINT_MAX_ROWS {
        let _ = writeln!(out, "\nQ-table");
        out.push_str(&carrot_report::qtable(&outcome.q, 3));
        let _ = writeln!(out, "\nGreedy policy");
        out.push_str(&carrot_report::greedy_policy(&outcome.q, model, plan.run.observe));
    } else if !args.quiet {
        let _ = writeln!(
            out,
            "\n(the Q-table has {rows} rows: not printed here; {})",
            if r.out.is_none() {
                "--out FILE saves it and `carrot show FILE` prints it"
            } else {
                "`carrot show` prints the file"
            }
        );
    }
    let _ = writeln!(
        out,
        "\nReturn per episode: {}  (last 100: mean {:.3})",
        carrot_report::sparkline(r.returns(), 60),
        r.returns().mean_last()
    );
    if let Some(ev) = &r.evaluation {
        let _ = writeln!(out, "\nGreedy evaluation, {} episodes", ev.episodes);
        out.push_str(&eval_text(ev, goal));
    } else if args.eval_episodes > 0 && rows == 0 {
        let _ = writeln!(
            out,
            "\nGreedy evaluation: skipped (the learner kept no table: one over the environment's states would be over \
             the table cap; {}=N raises it)",
            carrot_core::qtable::MAX_CELLS_VAR
        );
    }
    match (&r.grade, model) {
        (Some(g), _) => out.push_str(&grade_text(g)),
        (None, Some(_)) if plan.run.observe == Observe::State => {
            let why = plan.grade_rule(model).sentence();
            let _ = writeln!(out, "\nExact grade: {why}; `carrot eval` grades a saved table");
        }
        _ => {}
    }
    if let Some(p) = &r.out {
        let _ = writeln!(out, "\nwrote {}", p.display());
    }
    if let Some(p) = &r.metrics {
        let _ = writeln!(out, "wrote {}", p.display());
    }
    if let Some(p) = &args.plot {
        let _ = writeln!(out, "wrote {}", p.display());
    }
    output::print(&out)
}

/// `--seeds`: every seed in parallel, each exactly as it would run alone.
fn run_seeds(args: &LearnArgs, plan: &Plan, m: &Mdp, seeds: &[u64]) -> Result<()> {
    use rayon::prelude::*;
    let total = plan.run.budget.episodes().map(|e| e * seeds.len() as u64);
    let mut progress = progress_for(args, total);
    progress.show();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(crate::flags::threads(args.threads)?).build()?;
    let started = std::time::Instant::now();
    let results: Vec<Result<SeedRun>> = pool.install(|| {
        seeds
            .par_iter()
            .map(|&seed| {
                let mut ticker = progress.ticker();
                run_seed(plan.model_env(m), Some(m), plan, &outputs(args, Some(seed)), seed, &mut ticker)
                    .map_err(CliError::from)
            })
            .collect()
    });
    progress.finish();
    let wall = Wall { secs: started.elapsed().as_secs_f64(), threads: pool.current_num_threads() };
    let mut runs = Vec::new();
    let mut errors = Vec::new();
    for r in results {
        match r {
            Ok(r) => runs.push(r),
            Err(e) => errors.push(e),
        }
    }
    // What is drawn from every seed (the curve over seeds, the plot) is
    // written only when every seed completed: a stopped or failed seed
    // leaves the earlier files as they were.
    let curve = args.metrics.as_deref().map(curve_path);
    if errors.is_empty() {
        if let Some(path) = &curve {
            let returns: Vec<&carrot_core::ReturnCurve> = runs.iter().map(|r| r.returns()).collect();
            let points = aggregate(&plan.name, plan.algorithm, &returns);
            crate::error::written(carrot_formats::metrics::write_curves(path, &points))?;
        }
        if let Some(p) = &args.plot {
            write_plot(p, plan, &runs.iter().collect::<Vec<_>>())?;
        }
    }
    let report = multi_report(args, plan, &runs, wall);
    output::print(&report)?;
    match errors.into_iter().next() {
        Some(e) => {
            let unwritten: Vec<String> = curve.iter().chain(&args.plot).map(|p| p.display().to_string()).collect();
            let finished: Vec<u64> = runs.iter().map(|r| r.seed).collect();
            let seeds_kept = if finished.is_empty() || (args.out.is_none() && args.metrics.is_none()) {
                String::new()
            } else {
                format!("; the files of the {} seeds that completed ({finished:?}) were written", finished.len())
            };
            let tail = if unwritten.is_empty() {
                String::new()
            } else {
                format!("; {} not written (not every seed completed)", unwritten.join(" and "))
            };
            output::eprint_line(&format!(
                "carrot learn: {} of {} seeds completed{seeds_kept}{tail}",
                runs.len(),
                seeds.len()
            ));
            Err(e)
        }
        None => Ok(()),
    }
}

/// How long the seeds of a run took together, on how many threads.
#[derive(Debug, Clone, Copy)]
struct Wall {
    secs: f64,
    threads: usize,
}

fn multi_report(args: &LearnArgs, plan: &Plan, runs: &[SeedRun], wall: Wall) -> String {
    let steps: u64 = runs.iter().map(|r| r.outcome.steps).sum();
    let ratio = |r: &SeedRun| r.grade.as_ref().and_then(|g| g.ratio());
    let ratio_all = |r: &SeedRun| r.grade.as_ref().and_then(|g| g.grade.as_ref().ok()).and_then(|g| g.all_states.ratio);
    if args.json {
        let rows: Vec<Value> = runs
            .iter()
            .map(|r| {
                json!({
                    "seed": r.seed, "episodes": r.returns().episodes(), "steps": r.outcome.steps,
                    "mean_return_last_100": r.returns().mean_last(),
                    "evaluation": r.evaluation.as_ref().map(|e| e.mean_return),
                    "ratio": ratio(r), "ratio_all": ratio_all(r),
                    "optimal_action_share": r.grade.as_ref().and_then(|g| g.grade.as_ref().ok()).map(|g| g.optimal_action_share),
                    "out": r.out.as_ref().map(|p| p.display().to_string()),
                    "seconds": r.secs,
                })
            })
            .collect();
        let v = json!({"env": plan.name, "algorithm": plan.algorithm, "seeds": rows,
            "steps": steps, "seconds": wall.secs, "threads": wall.threads});
        return format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    let mut out = String::new();
    let _ = writeln!(
        out,
        "carrot learn {}: {}, {} seeds; recipe: {}",
        plan.name,
        plan.algorithm,
        runs.len(),
        settings_line(plan.algorithm, &plan.settings, plan.gamma)
    );
    if let Some(rule) = carrot_lab::training::budget_line(plan) {
        let _ = writeln!(out, "{rule}");
    }
    let passes: Vec<_> = runs.iter().filter_map(|r| r.covered).collect();
    let limits = limit_text(plan, None);
    let _ = match limits.split_once(" (every reachable pair") {
        Some((head, _)) if !passes.is_empty() => writeln!(out, "{head}"),
        _ => writeln!(out, "{}", limits.replace(" (every reachable pair", " (for every seed, every reachable pair")),
    };
    if !passes.is_empty() {
        let episodes: u64 = passes.iter().map(|c| c.episodes).sum();
        let _ = writeln!(
            out,
            "covering pass: {} of {} seeds went on from exploring starts ({episodes} episodes in all) until every reachable pair was tried {} times",
            passes.len(),
            runs.len(),
            passes[0].min_visits
        );
    }
    out.push('\n');
    let _ = writeln!(
        out,
        "{:>6}  {:>9}  {:>10}  {:>14}  {:>8}  {:>9}",
        "seed", "episodes", "steps", "last-100 mean", "ratio", "ratio_all"
    );
    let fmt = |r: Option<f64>| r.map_or("-".to_string(), |r| format!("{r:.4}"));
    for r in runs {
        let _ = writeln!(
            out,
            "{:>6}  {:>9}  {:>10}  {:>14.3}  {:>8}  {:>9}",
            r.seed,
            r.returns().episodes(),
            r.outcome.steps,
            r.returns().mean_last(),
            fmt(ratio(r)),
            fmt(ratio_all(r))
        );
    }
    let last: Vec<f64> = runs.iter().map(|r| r.returns().mean_last()).collect();
    let (m, ci) = mean_ci(&last);
    let _ = writeln!(out, "\nlast-100 mean return over seeds: {m:.3} ± {ci:.3} (95%)");
    let _ = writeln!(
        out,
        "{} seeds on {} threads: {steps} steps in {:.2} s ({:.0} steps/s in all, evaluation and grading included)",
        runs.len(),
        wall.threads,
        wall.secs,
        steps as f64 / wall.secs.max(1e-9)
    );
    let ratios: Vec<f64> = runs.iter().filter_map(ratio).collect();
    if !ratios.is_empty() {
        let (m, ci) = mean_ci(&ratios);
        let worst = ratios.iter().copied().fold(f64::INFINITY, f64::min);
        let good = ratios.iter().filter(|&&r| r >= 0.95).count();
        let _ = writeln!(
            out,
            "exact grade ratio over seeds: {m:.4} ± {ci:.4} (95%), worst {worst:.4}, {good} of {} at 0.95 or better",
            ratios.len()
        );
    }
    if let Some(p) = &args.out {
        let _ = writeln!(out, "\nwrote {} (one per seed)", seed_path(p, runs.first().map_or(0, |r| r.seed)).display());
    }
    out
}

const LEARN_EXAMPLES: &str = "\
Examples:
  carrot learn                                      the refresher's 3x3 delivery grid, default recipe
  carrot learn delivery-grid --episodes 2000 --alpha 0.1 --gamma 0.9 --out q.csv
  carrot learn delivery-grid --algorithm sarsa --epsilon const:0.1
  carrot learn FrozenLake-v1 --algorithm q-lambda --lambda 0.8 --traces accumulating
  carrot learn personality --alpha visits:1 --observe percept --out q.json
  carrot learn delivery-grid --first-actions right --steps 1   replay the refresher's first update
  carrot learn FrozenLake8x8-v1 --seeds 0..30 --out q.npy --metrics m.csv   30 seeds in parallel
  carrot learn robot-nav --start exploring --metrics m.csv --metrics-every 50
  carrot learn --env-cmd \"python3 my_env.py\" --episodes 500 --out q.csv
  carrot learn delivery-grid --from transitions.csv --offline model   offline, from a log
  carrot learn drone --explain                      which recipe, budget, time limit and grade apply, and why
  carrot learn drone:preset=medium --out q.npy      a simulator (the model is over its cap): tile-q by default
  carrot learn drone-continuous --algorithm tile-sarsa   a simulator with real-valued state

Epsilon-greedy: --epsilon 0.1 is a constant epsilon; the recipes decay it, eps_t = max(eps_min,
eps0 * decay^t), written --epsilon exp:1:0.99:0.01 (t counts episodes, or steps with --decay-per
step); --epsilon-decay or --epsilon-min make a number eps0 of that decay. --alpha 0 and --episodes 0
are allowed (no update; no episode). Update (q-learning): Q(S,A) <- Q(S,A) + alpha [R + gamma max_a Q(S',a) - Q(S,A)]; no
bootstrap from a terminal S', a time-limit truncation does bootstrap. Ties in argmax are broken at
random from the seed. docs/algorithms.md writes out every learner's update and how it treats
terminated and truncated episodes.

Schedules (--alpha, --epsilon, --temperature): a number, const:V, exp:START:DECAY:MIN
(max(MIN, START*DECAY^t)), linear:START:END:T, poly:START:POWER:MIN (max(MIN, START/(1+t)^POWER)),
or visits:SCALE[:POWER] (SCALE/n^POWER, n the visits of the pair: visits:1 is the sample average);
append @episode, @step or @visit to choose what t counts.

Episodes last at most the environment's time limit (--time-limit sets it), else the recipe's (1000
steps unless the recipe says otherwise); evaluation and grading use the same limit. A model with
no terminal state learns from uniform starts with a uniformly random behaviour unless --start says
otherwise; an on-policy learner (sarsa, expected-sarsa, nstep-sarsa, sarsa-lambda, mc, tile-sarsa)
there gets its own recipe instead: exploring starts, 100,000 episodes of 100 steps, alpha
visits:1:0.5 and epsilon exp:1:0.99991:0.01, since a random behaviour would teach it the random
policy's values. A model with terminal
states learns from its start for the recipe's episodes, then goes on from exploring starts until
every reachable pair was tried --cover-visits times (30), and says so; --episodes N runs exactly N. Defaults come from the environment's recipe (printed
with the results); flags override them. A model with no recipe of its own and more than 20,000 pairs that
matter learns for one episode per pair (rounded up to 10,000, at most 2,000,000) with alpha visits:1:0.6
and epsilon decaying over the budget. The exact grade runs when its estimated work is within its bound;
--explain prints every rule the run would follow, and why, without learning. On a simulator (an
environment with no explicit model, `carrot envs` says which) that shows features the default learner is
tile-q, for the simulator recipe's 200,000 episodes, and there is no exact grade (`carrot eval` grades a
drone against its baseline). The Q-table file format follows the extension: .csv
(state,<actions> rows), .json (with metadata), .npy. Ctrl-C or SIGTERM stops the run within a second, inside an
episode too; the files asked for are written only by a run that completes, so an interrupted or failed run
leaves --out, --metrics and --plot as they were; with --keep-partial the table and the metrics so
far go to their partial names (q.partial.csv, m.partial.csv) and the message names them. With
--seeds, each seed's files are written when that seed completes, and the curve over seeds
(m.curve.csv) and --plot only when every seed did.";

/// `carrot learn`.
#[derive(Debug, Args)]
#[command(after_help = LEARN_EXAMPLES)]
pub struct LearnArgs {
    /// The environment [default: delivery-grid].
    #[arg(value_name = "ENV")]
    pub env: Option<String>,
    #[command(flatten)]
    pub env_opts: EnvOpts,
    #[command(flatten)]
    pub learner: crate::learner_opts::LearnerArgs,
    /// Number of episodes to learn for, exactly [default: the recipe's; a model with no recipe of
    /// its own and more than 20,000 pairs that matter: one episode per pair, see --explain].
    #[arg(long, value_name = "N", conflicts_with = "steps")]
    pub episodes: Option<u64>,
    /// Number of steps to learn for (instead of episodes).
    #[arg(long, value_name = "N")]
    pub steps: Option<u64>,
    /// Learn Q over (steps taken, state) under the time limit, so that the greedy policy can depend on
    /// the time left (every tabular learner; needs a time limit). The table has one layer per step:
    /// npy q[t, s, a], CSV with a steps_left column (docs/formats.md). No covering pass.
    #[arg(long)]
    pub time_aware: bool,
    /// With --time-aware: the clock's layers L, one for each of the last L-1 steps and one shared by
    /// every earlier step (where the time left matters little) [default: one per step].
    #[arg(long, value_name = "L", requires = "time_aware", value_parser = clap::value_parser!(u32).range(1..))]
    pub time_layers: Option<u32>,
    /// Where episodes start [default: model, then a covering pass (see --cover-visits); uniform for a
    /// model with no terminal state, exploring there for an on-policy learner].
    #[arg(long, value_parser = choice(StartKind::ALL), value_name = "WHERE")]
    pub start: Option<StartKind>,
    /// With the default start on a model with terminal states: after the run, go on from exploring
    /// starts at the states whose pairs were tried fewer than K times, until none is (at most as many
    /// episodes again); 0 never does. `--episodes`, `--start model`, `--steps` and `--first-actions`
    /// run exactly what they ask for, with no covering pass.
    #[arg(long, value_name = "K", default_value_t = carrot_lab::training::DEFAULT_COVER_VISITS)]
    pub cover_visits: u64,
    /// Learn over states or over percepts.
    #[arg(long, value_parser = choice(ObserveKind::ALL), default_value_t)]
    pub observe: ObserveKind,
    /// Force the first actions of the run (names or indices, comma-separated), e.g. to replay a worked example.
    #[arg(long, value_name = "A,B,...", value_delimiter = ',')]
    pub first_actions: Vec<String>,
    #[command(flatten)]
    pub seeding: Seeding,
    /// Run these seeds in parallel instead of --seed: a range 0..30 (30 excluded) or a list 1,5,9.
    /// Each seed's files get `.seedN` before their extension and are byte-identical to a run of that seed alone.
    #[arg(long, value_name = "SEEDS", conflicts_with = "first_actions")]
    pub seeds: Option<String>,
    /// Threads for --seeds [default: one per core; at most 1024].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Write the Q-table here (.csv, .json or .npy).
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write per-episode metrics here (.csv or .jsonl): return, length, epsilon, alpha, mean |TD error|,
    /// the exact value of the greedy policy every --metrics-every episodes on explicit models, and the
    /// episode's first action (last column).
    #[arg(long, value_name = "FILE")]
    pub metrics: Option<PathBuf>,
    /// Draw the learning curve here (.png or .svg): return per episode with a rolling mean; with --seeds,
    /// the mean over seeds with a 95% band.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// With --metrics: compute the greedy policy's exact value every K episodes (0: never).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub metrics_every: u64,
    /// Episodes of greedy evaluation after learning (0 to skip).
    #[arg(long, value_name = "N", default_value_t = carrot_lab::options::DEFAULT_EVAL_EPISODES)]
    pub eval_episodes: u64,
    /// Skip the exact grade against the optimum. It runs by default while its estimated work
    /// (2 x transitions x sweeps: the time limit, else what value iteration needs) is at most
    /// 2 x 10^10 transition updates, about 40 s; past that the report says it was skipped and why.
    #[arg(long)]
    pub no_grade: bool,
    /// Print which recipe, budget rule, time limit and grade rule this run would use, and why, then
    /// exit without learning.
    #[arg(long, conflicts_with = "from")]
    pub explain: bool,
    /// Print one JSON object instead of the report (with --seeds: one entry per seed, with its
    /// steps and seconds, and the `steps`, `seconds` and `threads` of all of them together).
    #[arg(long)]
    pub json: bool,
    /// Print only the summary: no Q-table and no policy map.
    #[arg(long, short)]
    pub quiet: bool,
    /// Progress reporting on stderr.
    #[arg(long, value_enum, default_value_t)]
    pub progress: ProgressKind,
    /// When the run fails or is interrupted part-way, keep the table and the metrics it has under their
    /// partial names (q.partial.csv, m.partial.csv); --out and --metrics stay as they were.
    #[arg(long)]
    pub keep_partial: bool,
    /// Learn offline from a training set (`carrot sample` writes one) instead of running the environment.
    #[arg(long, value_name = "TRANSITIONS")]
    pub from: Option<PathBuf>,
    /// With --from: replay the log by batch Q-learning, or plan in the maximum-likelihood model.
    #[arg(long, value_enum, default_value_t, requires = "from")]
    pub offline: offline::OfflineMethod,
}

impl LearnArgs {
    /// The run's options, as the library takes them.
    pub fn options(&self) -> carrot_lab::LearnOptions {
        carrot_lab::LearnOptions {
            episodes: self.episodes,
            steps: self.steps,
            time_limit: self.env_opts.time_limit,
            time_aware: self.time_aware,
            time_layers: self.time_layers,
            start: self.start,
            cover_visits: Some(self.cover_visits),
            observe: self.observe,
            first_actions: self.first_actions.clone(),
            seed: self.seeding.seed,
            rng: self.seeding.rng,
            metrics_every: self.metrics_every,
            eval_episodes: self.eval_episodes,
            no_grade: self.no_grade,
            ..carrot_lab::LearnOptions::from_learner(self.learner.options())
        }
    }
}
