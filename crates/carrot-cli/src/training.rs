//! A learning run, shared by `carrot learn` and `carrot compare`: the plan
//! resolved from the flags, the recipe and the environment; one seed's run
//! with its table, metrics, coverage, evaluation and grade; the
//! aggregation of runs over seeds.

use std::path::{Path, PathBuf};
use std::time::Instant;

use carrot_algos::driver::{Budget, Run, Stop};
use carrot_algos::evaluation::grade::{default_horizon, Grade, Optimum};
use carrot_algos::evaluation::EvalReport;
use carrot_algos::learners::{run_learner, with_learner, LearnError, LearnOutcome, Learner, Settings, WithLearner};
use carrot_core::{
    Also, CarrotRng, Env, EnvSpec, Event, Experience, Mdp, MdpEnv, Observe, Observer, QTable, Start, TimeLimit,
};
use carrot_formats::metrics::{CurvePoint, EpisodeMetrics, MetricsWriter};
use serde_json::{json, Map, Value};

use crate::app::{LearnArgs, ObserveKind, ProgressKind, Seeding, StartKind};
use crate::envarg;
use crate::error::{CliError, Result};
use crate::grading::{self, has_goal};
use crate::learner_opts::settings_json;
use crate::output::{self, Progress};
use crate::recipes::{recipe_for, time_limit, LimitSource};

/// Above this many states the exact grade is skipped unless asked for (it
/// solves the model, which takes minutes there); `--no-grade` skips it anywhere.
pub(crate) const AUTO_GRADE_MAX_STATES: usize = 200_000;

/// Everything a run needs, resolved once from the flags, the recipe and the environment.
pub(crate) struct Plan {
    pub(crate) name: String,
    pub(crate) algorithm: &'static str,
    pub(crate) settings: Settings,
    pub(crate) gamma: f64,
    pub(crate) run: Run,
    pub(crate) limit: Option<u32>,
    pub(crate) limit_source: LimitSource,
    pub(crate) start: StartKind,
    pub(crate) start_is_default: bool,
}

impl Plan {
    pub(crate) fn new(args: &LearnArgs, name: &str, model: Option<&Mdp>, spec: &EnvSpec) -> Result<Plan> {
        let recipe = recipe_for(name, model);
        let algorithm = args.learner.algorithm()?;
        let settings = args.learner.settings(&recipe)?;
        let observe = match args.observe {
            ObserveKind::State => Observe::State,
            ObserveKind::Percept => Observe::Percept,
        };
        let budget = match (args.steps, args.episodes) {
            (Some(s), _) => Budget::Steps(s),
            (None, Some(e)) => Budget::Episodes(e),
            (None, None) => Budget::Episodes(recipe.episodes),
        };
        let (limit, limit_source) = time_limit(args.env_opts.time_limit, spec, &recipe);
        let continuing = model.is_some() && !has_goal(model);
        if continuing && limit.is_none() && matches!(budget, Budget::Episodes(_)) {
            return Err(CliError::usage(
                "this model has no terminal state, so an episode without a time limit never ends: give --time-limit N",
            ));
        }
        let (start, start_is_default) = match (args.start, model) {
            (Some(s), _) => (s, false),
            (None, _) if continuing => (StartKind::Uniform, true),
            (None, _) => (StartKind::Model, true),
        };
        if start != StartKind::Model && model.is_none() {
            return Err(CliError::usage("--start uniform|exploring needs an explicit model (a built-in or a file)"));
        }
        let script = envarg::parse_actions(&args.first_actions, &spec.action_names, spec.actions)?;
        let gamma = settings.gamma.unwrap_or(spec.discount);
        let run =
            Run { budget, observe, script, discount: Some(gamma), exploring_starts: start == StartKind::Exploring };
        Ok(Plan {
            name: name.to_string(),
            algorithm,
            settings,
            gamma,
            run,
            limit,
            limit_source,
            start,
            start_is_default,
        })
    }

    pub(crate) fn start_name(&self) -> &'static str {
        match self.start {
            StartKind::Model => "model",
            StartKind::Uniform => "uniform",
            StartKind::Exploring => "exploring",
        }
    }

    pub(crate) fn metadata(&self, args: &LearnArgs, seed: u64, o: Option<&LearnOutcome>) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("carrot_version".into(), json!(env!("CARGO_PKG_VERSION")));
        m.insert("env".into(), json!(self.name));
        m.insert("algorithm".into(), json!(self.algorithm));
        let mut h = settings_json(self.algorithm, &self.settings, self.gamma);
        h["budget"] = match self.run.budget {
            Budget::Episodes(n) => json!({"episodes": n}),
            Budget::Steps(n) => json!({"steps": n}),
        };
        h["time_limit"] = json!(self.limit);
        h["start"] = json!(self.start_name());
        h["observe"] = json!(if self.run.observe == Observe::Percept { "percept" } else { "state" });
        h["rng"] = json!(format!("{:?}", args.seeding.rng).to_lowercase());
        m.insert("hyperparameters".into(), h);
        m.insert("seed".into(), json!(seed));
        if let Some(o) = o {
            m.insert(
                "stats".into(),
                json!({
                    "episodes": o.episodes, "steps": o.steps, "terminated_episodes": o.terminated,
                    "final_epsilon": o.final_epsilon, "mean_return_last_100": mean_last(&o.returns, 100),
                }),
            );
        }
        m
    }
}

/// The path of seed `seed`'s copy of `path` in a multi-seed run: `q.csv` -> `q.seed3.csv`.
pub(crate) fn seed_path(path: &Path, seed: u64) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}.seed{seed}.{}", ext.to_string_lossy()),
        None => format!("{stem}.seed{seed}"),
    };
    path.with_file_name(name)
}

/// Parse `--seeds`: `A..B` (B excluded) or a comma-separated list.
pub(crate) fn parse_seeds(text: &str) -> Result<Vec<u64>> {
    let bad =
        || CliError::usage(format!("bad --seeds '{text}': expected a range such as 0..30 or a list such as 1,5,9"));
    let seeds: Vec<u64> = if let Some((a, b)) = text.split_once("..") {
        let (a, b): (u64, u64) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
        (a..b).collect()
    } else {
        text.split(',').map(|s| s.trim().parse::<u64>().map_err(|_| bad())).collect::<Result<_>>()?
    };
    if seeds.is_empty() {
        return Err(CliError::usage(format!("--seeds '{text}' names no seed")));
    }
    if seeds.len() > 100_000 {
        return Err(CliError::usage(format!("--seeds '{text}' names {} seeds; at most 100000", seeds.len())));
    }
    Ok(seeds)
}

/// Check that a file can be written where it is asked for, before the work.
pub(crate) fn check_output(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(CliError::runtime(format!(
            "cannot write {}: No such file or directory (checked before the run: there is no directory {})",
            path.display(),
            dir.display()
        )));
    }
    Ok(())
}

pub(crate) fn progress_for(args: &LearnArgs, total: Option<u64>) -> Progress {
    let kind = if args.json && args.progress == ProgressKind::Auto { ProgressKind::None } else { args.progress };
    Progress::new(kind, total, "episodes")
}

pub(crate) fn model_env<'m>(m: &'m Mdp, plan: &Plan) -> MdpEnv<'m> {
    let start = if plan.start == StartKind::Model { Start::Model } else { Start::Uniform };
    MdpEnv::new(m).starting(start)
}

/// What one seed's run produced.
pub(crate) struct SeedRun {
    pub(crate) seed: u64,
    pub(crate) outcome: LearnOutcome,
    pub(crate) secs: f64,
    pub(crate) coverage: Coverage,
    pub(crate) evaluation: Option<EvalReport>,
    pub(crate) grade: Option<(Option<u32>, f64, std::result::Result<Grade, String>)>,
    pub(crate) out: Option<PathBuf>,
    pub(crate) metrics: Option<PathBuf>,
    pub(crate) plotted: Vec<carrot_plot::EpisodeMetrics>,
}

/// How much of the table the run visited.
#[derive(Debug, Clone, Default)]
pub(crate) struct Coverage {
    pub(crate) counts: Vec<u64>,
    pub(crate) actions: usize,
}

impl Observer for Coverage {
    #[inline]
    fn step(&mut self, e: &Experience<'_>) {
        let i = e.obs * self.actions + e.action;
        if i >= self.counts.len() {
            self.counts.resize(i + 1, 0);
        }
        self.counts[i] += 1;
    }
}

impl Coverage {
    /// `(states visited, pairs visited, the least-visited pair among the
    /// pairs that matter, and its count)`: on a model, the pairs of the
    /// reachable non-terminal states that have outcomes.
    pub(crate) fn summary(
        &self,
        model: Option<&Mdp>,
        rows: usize,
    ) -> (usize, usize, usize, Option<(usize, usize, u64)>) {
        let na = self.actions.max(1);
        let count = |i: usize| self.counts.get(i).copied().unwrap_or(0);
        let states = (0..rows).filter(|&s| (0..na).any(|a| count(s * na + a) > 0)).count();
        let pairs = (0..rows * na).filter(|&i| count(i) > 0).count();
        let reachable = model.map(|m| m.reachable());
        let matters = |s: usize, a: usize| match (model, &reachable) {
            (Some(m), Some(r)) => r[s] && !m.is_terminal(s) && m.has_outcomes(s, a),
            _ => true,
        };
        let total = (0..rows).flat_map(|s| (0..na).map(move |a| (s, a))).filter(|&(s, a)| matters(s, a)).count();
        let least = (0..rows)
            .flat_map(|s| (0..na).map(move |a| (s, a)))
            .filter(|&(s, a)| matters(s, a))
            .map(|(s, a)| (s, a, count(s * na + a)))
            .min_by_key(|&(_, _, n)| n);
        (states, pairs, total, least)
    }
}

/// Writes each episode's metrics, with the greedy policy's exact value every K episodes.
pub(crate) struct Metrics<'m> {
    writer: MetricsWriter,
    every: u64,
    optimum: Option<(&'m Mdp, Optimum)>,
    pending: Option<EpisodeMetrics>,
    failed: Option<CliError>,
}

impl Metrics<'_> {
    fn flush(&mut self) {
        if let Some(m) = self.pending.take() {
            if let Err(e) = self.writer.write(&m) {
                self.failed.get_or_insert(crate::error::written::<()>(Err(e)).unwrap_err());
            }
        }
    }
}

impl Observer for Metrics<'_> {
    fn observe(&mut self, event: &Event) {
        if let Event::Episode(st) = event {
            self.flush();
            self.pending = Some(EpisodeMetrics::from(st));
        }
    }
    fn should_stop(&self) -> bool {
        self.failed.is_some()
    }
    fn wants_table(&self, episode: u64) -> bool {
        self.every > 0 && self.optimum.is_some() && (episode + 1).is_multiple_of(self.every)
    }
    fn table(&mut self, _episode: u64, q: &QTable) {
        if let (Some((m, opt)), Some(p)) = (&self.optimum, &mut self.pending) {
            if q.rows() == m.num_states() {
                p.greedy_value = opt.grade_q_table(m, q).ok().map(|g| g.policy_value);
            }
        }
    }
}

/// Runs the learner it is handed: the registry's way of giving each learner its own compiled loop.
pub(crate) struct Go<'a, E, O> {
    env: &'a mut TimeLimit<E>,
    run: &'a Run,
    agent_rng: &'a mut CarrotRng,
    env_rng: &'a mut CarrotRng,
    observer: &'a mut O,
}

impl<E: Env, O: Observer> WithLearner for Go<'_, E, O> {
    type Output = std::result::Result<LearnOutcome, LearnError>;
    fn run<L: Learner>(self, learner: L) -> Self::Output {
        run_learner(learner, self.env, self.run, self.agent_rng, self.env_rng, self.observer)
    }
}

/// Learn with one seed; write its table and metrics; evaluate and grade it.
pub(crate) fn run_seed<E: Env, P: Observer>(
    env: E,
    model: Option<&Mdp>,
    plan: &Plan,
    args: &LearnArgs,
    seeding: Seeding,
    progress: &mut P,
) -> Result<SeedRun> {
    let seed = seeding.seed;
    let mut env = TimeLimit::with_limit(env, plan.limit);
    let spec = env.spec().clone();
    let multi = args.seeds.is_some();
    let out = args.out.as_ref().map(|p| if multi { seed_path(p, seed) } else { p.clone() });
    let metrics_path = args.metrics.as_ref().map(|p| if multi { seed_path(p, seed) } else { p.clone() });
    let mut metrics = match &metrics_path {
        Some(p) => {
            let optimum = match model {
                Some(m) if args.metrics_every > 0 && plan.run.observe == Observe::State => {
                    Some((m, Optimum::compute(m, default_horizon(m)).map_err(|e| CliError::runtime(e.to_string()))?))
                }
                _ => None,
            };
            Some(Metrics {
                writer: crate::error::written(MetricsWriter::create(p))?,
                every: args.metrics_every,
                optimum,
                pending: None,
                failed: None,
            })
        }
        None => None,
    };
    let (mut agent_rng, mut env_rng) = seeding.streams(0);
    let mut coverage = Coverage { counts: Vec::new(), actions: spec.actions };
    let mut plotted = args.plot.as_ref().map(|_| carrot_plot::MetricsRecorder::default());
    let started = Instant::now();
    let result = {
        let mut observers = (Also(&mut *progress), (Also(&mut coverage), (Also(&mut metrics), Also(&mut plotted))));
        let go = Go {
            env: &mut env,
            run: &plan.run,
            agent_rng: &mut agent_rng,
            env_rng: &mut env_rng,
            observer: &mut observers,
        };
        with_learner(plan.algorithm, &plan.settings, &spec, plan.run.observe, None, go)
            .map_err(|e| CliError::usage(e.to_string()))?
    };
    let secs = started.elapsed().as_secs_f64();
    if let Some(m) = &mut metrics {
        m.flush();
        if let Some(e) = m.failed.take() {
            return Err(e);
        }
    }
    let outcome = match result {
        Ok(o) => o,
        Err(LearnError::Env { episode, step, source, partial }) => {
            let msg = format!("environment failed during episode {episode}, step {step}: {source}");
            if let (Some(path), true, Some(q)) = (&out, args.keep_partial, partial) {
                let meta = plan.metadata(args, seed, None);
                crate::error::written(carrot_formats::qtable_io::write_qtable(path, &q, &meta))?;
                output::eprint_line(&format!(
                    "warning: the run failed; wrote the partial Q-table to {} (--keep-partial)",
                    path.display()
                ));
            }
            return Err(CliError::env(msg));
        }
        Err(e) => return Err(CliError::usage(e.to_string())),
    };
    if let Some(m) = metrics.take() {
        crate::error::written(m.writer.finish())?;
    }
    let meta = plan.metadata(args, seed, Some(&outcome));
    if outcome.stop == Stop::Observer {
        let done = format!("interrupted after {} episodes ({} steps)", outcome.episodes, outcome.steps);
        return match (&out, args.keep_partial) {
            (Some(path), true) => {
                crate::error::written(carrot_formats::qtable_io::write_qtable(path, &outcome.q, &meta))?;
                Err(CliError::interrupted(format!(
                    "{done}; wrote the table learned so far to {} (--keep-partial)",
                    path.display()
                )))
            }
            (Some(_), false) => {
                Err(CliError::interrupted(format!("{done}; nothing written (--keep-partial keeps the table)")))
            }
            (None, _) => Err(CliError::interrupted(done)),
        };
    }
    if let Some(path) = &out {
        crate::error::written(carrot_formats::qtable_io::write_qtable(path, &outcome.q, &meta))?;
    }
    let evaluation = if args.eval_episodes > 0 {
        let (mut a, mut e) = seeding.streams(1);
        let report = match model {
            // Evaluation starts where the model says, whatever the training starts were.
            Some(m) => {
                let mut fresh = TimeLimit::with_limit(MdpEnv::new(m), plan.limit);
                grading::greedy_evaluation(
                    &mut fresh,
                    model,
                    &outcome.q,
                    plan.run.observe,
                    args.eval_episodes,
                    (&mut a, &mut e),
                )?
            }
            None => grading::greedy_evaluation(
                &mut env,
                model,
                &outcome.q,
                plan.run.observe,
                args.eval_episodes,
                (&mut a, &mut e),
            )?,
        };
        Some(report)
    } else {
        None
    };
    // Beside the optimum, exactly, when the environment is an explicit model.
    // A grade that cannot be computed is reported as data, as `carrot eval` does.
    let grade = match model {
        Some(m) if plan.run.observe == Observe::State && !args.no_grade && m.num_states() <= AUTO_GRADE_MAX_STATES => {
            Some(grading::exact_grade(m, &outcome.q))
        }
        _ => None,
    };
    let plotted = plotted.map(|r| r.episodes).unwrap_or_default();
    Ok(SeedRun { seed, outcome, secs, coverage, evaluation, grade, out, metrics: metrics_path, plotted })
}

/// Draw the learning curve of `runs` into `path`.
pub(crate) fn write_plot(path: &Path, plan: &Plan, runs: &[&SeedRun]) -> Result<()> {
    let label = plan.algorithm.to_string();
    let data: Vec<carrot_plot::compose::Run> =
        runs.iter().map(|r| carrot_plot::compose::Run { label: label.clone(), metrics: r.plotted.clone() }).collect();
    let title = format!("{} on {}", plan.algorithm, plan.name);
    let plot = carrot_plot::compose::curves_plot(&title, &data, carrot_plot::Field::Return, None);
    let format = carrot_plot::ImageFormat::of_path(path)
        .ok_or_else(|| CliError::usage(format!("--plot {}: expected .png or .svg", path.display())))?;
    let bytes = carrot_plot::render(&plot, format, None, &carrot_plot::PlotLimits::default())
        .map_err(|e| CliError::runtime(format!("cannot draw {}: {e}", path.display())))?;
    crate::error::written(carrot_formats::qtable_io::write_atomic(path, &bytes))
}

pub(crate) fn mean_last(v: &[f64], n: usize) -> f64 {
    let tail = &v[v.len().saturating_sub(n)..];
    if tail.is_empty() {
        0.0
    } else {
        tail.iter().sum::<f64>() / tail.len() as f64
    }
}

/// The mean and the half-width of the normal 95% interval of `xs`.
pub(crate) fn mean_ci(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return (mean, 0.0);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, 1.96 * (var / n).sqrt())
}

/// The learning curve over seeds: at each episode, the mean return and its 95% interval.
pub(crate) fn aggregate(env: &str, config: &str, returns: &[&[f64]]) -> Vec<CurvePoint> {
    let len = returns.iter().map(|r| r.len()).max().unwrap_or(0);
    let mut column = Vec::with_capacity(returns.len());
    (0..len)
        .map(|i| {
            column.clear();
            column.extend(returns.iter().filter_map(|r| r.get(i).copied()));
            let (mean, ci95) = mean_ci(&column);
            CurvePoint {
                env: env.to_string(),
                config: config.to_string(),
                episode: i as u64,
                n: column.len() as u64,
                mean,
                ci95,
            }
        })
        .collect()
}
