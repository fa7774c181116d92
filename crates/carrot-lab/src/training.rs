//! A learning run, shared by `carrot learn`, `carrot compare` and the
//! Python package: the plan resolved from the options, the recipe and the
//! environment; one seed's run with its table, metrics, coverage,
//! evaluation and grade; the aggregation of runs over seeds.

use std::path::{Path, PathBuf};
use std::time::Instant;

use carrot_algos::driver::{Budget, Run, Stop};
use carrot_algos::evaluation::grade::{default_horizon, Optimum};
use carrot_algos::evaluation::EvalReport;
use carrot_algos::learners::{
    with_learner, LearnError, LearnOutcome, Learner, Session, Settings, Simulation, WithLearner,
};
use carrot_core::returns::Bin;
use carrot_core::{
    Also, Env, EnvSpec, Event, Experience, Mdp, MdpEnv, Observe, Observer, QTable, ReturnCurve, Start, TimeAware,
    TimeLimit,
};
use carrot_formats::metrics::{CurvePoint, EpisodeMetrics, MetricsWriter};
use serde_json::{json, Map, Value};

use crate::error::{written, LabError};
use crate::grading::{self, has_goal, ExactGrade, GradeRule};
pub use crate::options::rngs;
use crate::options::{settings_json, LearnOptions, RngKind, StartKind};
use crate::recipes::{recipe_for, time_limit, BudgetRule, LimitSource, Recipe};

/// A pair tried fewer times than this after a run from the model's start
/// (the default on a model with terminal states) is poorly visited: the
/// covering pass goes on from exploring starts until every reachable pair
/// has been tried this often ([`LearnOptions::cover_visits`] changes it).
pub const DEFAULT_COVER_VISITS: u64 = 30;

/// The most seeds one seed list may name.
pub const MAX_SEEDS: usize = 100_000;

/// Parse actions given by name or index.
pub fn parse_actions(list: &[String], names: &[String], actions: usize) -> Result<Vec<usize>, LabError> {
    list.iter()
        .map(|a| {
            let a = a.trim();
            if let Some(i) = names.iter().position(|n| n == a) {
                return Ok(i);
            }
            match a.parse::<usize>() {
                Ok(i) if i < actions => Ok(i),
                _ => Err(LabError::UnknownAction { action: a.to_string(), actions, names: names.to_vec() }),
            }
        })
        .collect()
}

/// Everything a run needs, resolved once from the options, the recipe and the environment.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The environment's name as given (it chose the recipe).
    pub name: String,
    /// The recipe the defaults came from.
    pub recipe: Recipe,
    /// Whether the budget was given (`--episodes` or `--steps`) rather than the recipe's.
    pub budget_given: bool,
    /// The learner.
    pub algorithm: &'static str,
    /// Its settings.
    pub settings: Settings,
    /// The discount it learns with.
    pub gamma: f64,
    /// The episode loop's run: budget, observation, script, discount, starts.
    pub run: Run,
    /// The episodes' time limit (`None`: none).
    pub limit: Option<u32>,
    /// Where the limit came from.
    pub limit_source: LimitSource,
    /// Learn over (steps taken, state): the table is time-aware, with the
    /// limit as its horizon ([`carrot_core::TimeAware`]).
    pub time_aware: bool,
    /// The clock's layers, with `time_aware` (`None`: one per step).
    pub time_layers: Option<u32>,
    /// Where episodes start.
    pub start: StartKind,
    /// Whether `start` is the default rather than asked for.
    pub start_is_default: bool,
    /// The covering pass's visits per pair (`None`: no pass): with the
    /// default start on an explicit model with terminal states, learned over
    /// states for a number of episodes with no first actions forced, unless
    /// the options set [`LearnOptions::cover_visits`] to 0.
    pub cover_visits: Option<u64>,
    /// The environment's random stream.
    pub rng: RngKind,
    /// The greedy policy's exact value every K episodes in the metrics (0: never).
    pub metrics_every: u64,
    /// Episodes of greedy evaluation after learning.
    pub eval_episodes: u64,
    /// Skip the exact grade.
    pub no_grade: bool,
}

impl Plan {
    /// The plan for `opts` on the environment `name` (`model` when it is an explicit one, `spec` its shape).
    pub fn new(opts: &LearnOptions, name: &str, model: Option<&Mdp>, spec: &EnvSpec) -> Result<Plan, LabError> {
        let budget_given = opts.steps.is_some() || opts.episodes.is_some();
        let learner = opts.learner();
        let algorithm = learner.algorithm()?;
        let recipe = recipe_for(name, model).for_learner(algorithm);
        let recipe = if budget_given { recipe.with_budget_given() } else { recipe };
        let settings = learner.settings(&recipe)?;
        let budget = match (opts.steps, opts.episodes) {
            (Some(0), _) => return Err(LabError::EmptyBudget),
            (Some(_), Some(_)) => return Err(LabError::TwoBudgets),
            (Some(s), None) => Budget::Steps(s),
            (None, Some(e)) => Budget::Episodes(e),
            (None, None) => Budget::Episodes(recipe.episodes),
        };
        let (limit, limit_source) = time_limit(opts.time_limit, spec, &recipe);
        if opts.time_aware && limit.is_none() {
            return Err(LabError::TimeAware(carrot_core::TimeAwareError::NoTimeLimit));
        }
        let continuing = model.is_some() && !has_goal(model);
        if continuing && limit.is_none() && matches!(budget, Budget::Episodes(_)) {
            return Err(LabError::NoTimeLimit);
        }
        let (start, start_is_default) = match (opts.start, model) {
            (Some(s), _) => (s, false),
            (None, _) if continuing && recipe.exploring_starts => (StartKind::Exploring, true),
            (None, _) if continuing => (StartKind::Uniform, true),
            (None, _) => (StartKind::Model, true),
        };
        if start != StartKind::Model && model.is_none() {
            return Err(LabError::StartNeedsModel);
        }
        let script = parse_actions(&opts.first_actions, &spec.action_names, spec.actions)?;
        let observe = opts.observe.observe();
        let cover_visits = opts.cover_visits.unwrap_or(DEFAULT_COVER_VISITS);
        // Runs of an exact length (a budget given, of episodes or steps) and
        // replays (first actions) run what they ask for; a covering pass
        // would add to them. It follows the recipe's own budget only. A
        // time-aware run has none: its starts are at the first step.
        let cover_visits = (start_is_default
            && !opts.time_aware
            && opts.episodes.is_none()
            && start == StartKind::Model
            && model.is_some()
            && observe == Observe::State
            && matches!(budget, Budget::Episodes(_))
            && script.is_empty()
            && cover_visits > 0)
            .then_some(cover_visits);
        let gamma = settings.gamma.unwrap_or(spec.discount);
        let run =
            Run { budget, observe, script, discount: Some(gamma), exploring_starts: start == StartKind::Exploring };
        Ok(Plan {
            name: name.to_string(),
            recipe,
            budget_given,
            algorithm,
            settings,
            gamma,
            run,
            limit,
            limit_source,
            time_aware: opts.time_aware,
            time_layers: opts.time_layers,
            start,
            start_is_default,
            cover_visits,
            rng: opts.rng,
            metrics_every: opts.metrics_every,
            eval_episodes: opts.eval_episodes,
            no_grade: opts.no_grade,
        })
    }

    /// The name of where episodes start.
    pub fn start_name(&self) -> &'static str {
        self.start.name()
    }

    /// What a Q-table file records about the run that wrote it.
    pub fn metadata(&self, seed: u64, o: Option<&LearnOutcome>) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("carrot_version".into(), json!(env!("CARGO_PKG_VERSION")));
        m.insert("env".into(), json!(self.name));
        m.insert("algorithm".into(), json!(self.algorithm));
        let mut h = settings_json(self.algorithm, &self.settings, self.gamma);
        h["budget"] = match self.run.budget {
            Budget::Episodes(n) => json!({"episodes": n}),
            Budget::Steps(n) => json!({"steps": n}),
        };
        if let (false, BudgetRule::PerPair { pairs }) = (self.budget_given, self.recipe.budget) {
            h["budget_rule"] = json!({"rule": "per-pair", "pairs_that_matter": pairs});
        }
        h["time_limit"] = json!(self.limit);
        if self.time_aware {
            h["time_aware"] = json!(true);
            if let Some(l) = self.time_layers {
                h["time_layers"] = json!(l);
            }
        }
        h["start"] = json!(self.start_name());
        if let Some(k) = self.cover_visits {
            h["cover_visits"] = json!(k);
        }
        h["observe"] = json!(if self.run.observe == Observe::Percept { "percept" } else { "state" });
        h["rng"] = json!(self.rng.name());
        m.insert("hyperparameters".into(), h);
        m.insert("seed".into(), json!(seed));
        if let Some(o) = o {
            m.insert(
                "stats".into(),
                json!({
                    "episodes": o.episodes, "steps": o.steps, "terminated_episodes": o.terminated,
                    "final_epsilon": o.final_epsilon, "mean_return_last_100": o.returns.mean_last(),
                }),
            );
        }
        m
    }

    /// Whether the run grades its table exactly on `model`, and why ([`GradeRule`]).
    pub fn grade_rule(&self, model: Option<&Mdp>) -> GradeRule {
        GradeRule::of(model, self.run.observe, self.no_grade)
    }

    /// The environment a run of this plan learns in: `m`, starting where the plan says.
    pub fn model_env<'m>(&self, m: &'m Mdp) -> MdpEnv<'m> {
        let start = if self.start == StartKind::Model { Start::Model } else { Start::Uniform };
        MdpEnv::new(m).starting(start)
    }
}

/// The report's line on the budget when it follows the model rather than a
/// number ([`BudgetRule::PerPair`]); `None` for a budget given or the recipe's own.
pub fn budget_line(plan: &Plan) -> Option<String> {
    match (plan.budget_given, plan.recipe.budget) {
        (false, BudgetRule::PerPair { pairs }) => Some(format!(
            "budget: {} episodes, one per pair that matters ({pairs} pairs, rounded up to a multiple of {}, at most {})",
            plan.recipe.episodes,
            crate::recipes::PER_PAIR_ROUND,
            crate::recipes::PER_PAIR_CAP
        )),
        _ => None,
    }
}

/// What `carrot learn --explain` prints: the recipe a run of `plan` uses and
/// why, its budget rule, its time limit, where its episodes start and its
/// grade rule, all read from the plan the run would use.
pub fn explain(plan: &Plan, model: Option<&Mdp>) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let (_, chosen) = crate::recipes::choose(&plan.name, model);
    let r = &plan.recipe;
    let why = match chosen {
        crate::recipes::Chosen::Name(n) => format!("the environment's name, {n}, has it"),
        crate::recipes::Chosen::Twin(t) => {
            format!("the model has the dynamics of the built-in {t}, outcome for outcome")
        }
        crate::recipes::Chosen::Model => match (model, r.budget) {
            (None, _) => "no explicit model and no recipe by name".to_string(),
            (Some(_), BudgetRule::PerPair { pairs }) => format!(
                "no recipe by name or twin; the model's episodes end and it has {pairs} pairs that matter, more than {}",
                crate::recipes::PER_PAIR_MIN_PAIRS
            ),
            (Some(m), _) if crate::recipes::continuing(m) && r.exploring_starts => format!(
                "no recipe by name or twin; the model has no terminal state and {} learns the values of the policy \
                 it follows (on-policy), so its exploration fades from exploring starts rather than staying uniformly \
                 random",
                plan.algorithm
            ),
            (Some(m), _) if crate::recipes::continuing(m) => format!(
                "no recipe by name or twin; the model has no terminal state, and {} learns the greedy policy's values \
                 (off-policy) from a uniformly random behaviour",
                plan.algorithm
            ),
            (Some(m), _) => {
                let (pairs, most) = (crate::recipes::pairs_that_matter(m, &m.reachable()), crate::recipes::PER_PAIR_MIN_PAIRS);
                if pairs > most {
                    format!(
                        "no recipe by name or twin; the model has {pairs} pairs that matter, more than {most}, but the \
                         budget is given: the per-pair recipe's rates go with its own budget only"
                    )
                } else {
                    format!("no recipe by name or twin; the model has {pairs} pairs that matter, at most {most}")
                }
            }
        },
    };
    let _ = writeln!(out, "carrot learn {} --explain (nothing is learned)", plan.name);
    let _ = writeln!(out, "recipe: {} ({why})", r.name);
    let _ = writeln!(
        out,
        "  {}: {}",
        plan.algorithm,
        crate::options::settings_line(plan.algorithm, &plan.settings, plan.gamma)
    );
    let budget = match (plan.budget_given, plan.run.budget, r.budget) {
        (true, Budget::Episodes(n), _) => format!("{n} episodes, exactly (--episodes)"),
        (true, Budget::Steps(n), _) => format!("{n} steps, exactly (--steps)"),
        (false, _, BudgetRule::Recipe) => format!("{} episodes (the recipe's own)", r.episodes),
        (false, _, BudgetRule::PerPair { .. }) => {
            budget_line(plan).unwrap_or_default().trim_start_matches("budget: ").to_string()
        }
    };
    let _ = writeln!(out, "budget: {budget}");
    if let Some(k) = plan.cover_visits {
        let _ = writeln!(
            out,
            "  then a covering pass: episodes from exploring starts until every reachable pair was tried {k} times \
             (at most as many episodes again)"
        );
    }
    let limit = match plan.limit {
        Some(n) => format!("at most {n} steps an episode ({})", plan.limit_source.whose()),
        None => "none (--time-limit 0)".to_string(),
    };
    let _ = writeln!(out, "time limit: {limit}");
    let _ = writeln!(out, "start: {}", plan.start_name());
    let _ = writeln!(out, "grade: {}", plan.grade_rule(model).sentence());
    out
}

/// The path of seed `seed`'s copy of `path` in a multi-seed run: `q.csv` -> `q.seed3.csv`.
pub fn seed_path(path: &Path, seed: u64) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}.seed{seed}.{}", ext.to_string_lossy()),
        None => format!("{stem}.seed{seed}"),
    };
    path.with_file_name(name)
}

/// Parse a seed list: `A..B` (B excluded) or a comma-separated list, at most [`MAX_SEEDS`].
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, LabError> {
    let bad = || LabError::BadSeeds { text: text.to_string() };
    let seeds: Vec<u64> = if let Some((a, b)) = text.split_once("..") {
        let (a, b): (u64, u64) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
        if b.saturating_sub(a) > MAX_SEEDS as u64 {
            return Err(LabError::TooManySeeds { text: text.to_string(), count: (b - a) as usize, max: MAX_SEEDS });
        }
        (a..b).collect()
    } else {
        text.split(',').map(|s| s.trim().parse::<u64>().map_err(|_| bad())).collect::<Result<_, _>>()?
    };
    if seeds.is_empty() {
        return Err(LabError::NoSeeds { text: text.to_string() });
    }
    if seeds.len() > MAX_SEEDS {
        return Err(LabError::TooManySeeds { text: text.to_string(), count: seeds.len(), max: MAX_SEEDS });
    }
    Ok(seeds)
}

/// Where a run writes its files, and what it keeps in memory.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// The Q-table file.
    pub out: Option<PathBuf>,
    /// The per-episode metrics file.
    pub metrics: Option<PathBuf>,
    /// When the run fails or is interrupted part-way, keep the table and the
    /// metrics it has under their partial names
    /// ([`carrot_formats::atomic::partial_path`]: `q.partial.csv`); the
    /// files themselves are written only by a run that completes.
    pub keep_partial: bool,
    /// Keep every episode's metrics in memory ([`SeedRun::episodes`]).
    pub record: bool,
}

/// What one seed's run produced.
#[derive(Debug, Clone)]
pub struct SeedRun {
    /// The seed.
    pub seed: u64,
    /// The learner's outcome: table, returns, lengths, why it stopped.
    pub outcome: LearnOutcome,
    /// Seconds the learning took.
    pub secs: f64,
    /// How much of the table the run visited.
    pub coverage: Coverage,
    /// The covering pass, when one ran.
    pub covered: Option<Covered>,
    /// The returns of the run's own episodes, when a covering pass ran
    /// after them (else they are the outcome's).
    own_returns: Option<ReturnCurve>,
    /// The greedy evaluation after learning.
    pub evaluation: Option<EvalReport>,
    /// The exact grade, on an explicit model.
    pub grade: Option<ExactGrade>,
    /// The Q-table file written.
    pub out: Option<PathBuf>,
    /// The metrics file written.
    pub metrics: Option<PathBuf>,
    /// Every episode's metrics, when [`Outputs::record`] asked for them.
    pub episodes: Vec<EpisodeMetrics>,
}

impl SeedRun {
    /// The returns of the run's own episodes (without a covering pass's,
    /// which start elsewhere): what its learning curve and its last-100
    /// mean are drawn from.
    pub fn returns(&self) -> &ReturnCurve {
        self.own_returns.as_ref().unwrap_or(&self.outcome.returns)
    }

    /// The run as `carrot learn --json` reports it (without the files' names).
    pub fn json(&self, plan: &Plan, model: Option<&Mdp>) -> Value {
        let goal = has_goal(model);
        let mut meta = plan.metadata(self.seed, Some(&self.outcome));
        add_cover(&mut meta, &self.outcome, self.covered.as_ref().zip(self.own_returns.as_ref()));
        let mut v = Value::Object(meta);
        v["evaluation"] = self.evaluation.as_ref().map_or(Value::Null, |e| grading::eval_json(e, goal));
        v["grade"] = self.grade.as_ref().map_or(Value::Null, |g| {
            let mut obj = json!({});
            grading::add_grade_json(&mut obj, g);
            obj
        });
        v["coverage"] = self.coverage.json(model, self.outcome.q.rows());
        v["seconds"] = json!(self.secs);
        v
    }
}

/// How much of the table the run visited.
#[derive(Debug, Clone, Default)]
pub struct Coverage {
    /// Visits per (observation, action), row-major.
    pub counts: Vec<u64>,
    /// Actions per row.
    pub actions: usize,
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
    pub fn summary(&self, model: Option<&Mdp>, rows: usize) -> (usize, usize, usize, Option<(usize, usize, u64)>) {
        let na = self.actions.max(1);
        let count = |i: usize| self.counts.get(i).copied().unwrap_or(0);
        let states = (0..rows).filter(|&s| (0..na).any(|a| count(s * na + a) > 0)).count();
        let pairs = (0..rows * na).filter(|&i| count(i) > 0).count();
        let reachable = model.map(|m| m.reachable());
        // A time-aware table's rows are the model's states at each step (row t * S + s).
        let matters = |s: usize, a: usize| match (model, &reachable) {
            (Some(m), Some(r)) => {
                let s = s % m.num_states().max(1);
                r[s] && !m.is_terminal(s) && m.has_outcomes(s, a)
            }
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

    /// The states of `m` with a pair that matters tried fewer than
    /// `min_visits` times, and the number of such pairs (`reachable` is
    /// [`Mdp::reachable`]).
    pub fn short_of(&self, m: &Mdp, reachable: &[bool], min_visits: u64) -> (Vec<u32>, usize) {
        let candidates: Vec<u32> =
            (0..m.num_states()).filter(|&s| reachable[s] && !m.is_terminal(s)).map(|s| s as u32).collect();
        self.short_among(m, &candidates, min_visits)
    }

    /// [`Coverage::short_of`] among `candidates` only.
    pub fn short_among(&self, m: &Mdp, candidates: &[u32], min_visits: u64) -> (Vec<u32>, usize) {
        let na = self.actions.max(1);
        let (mut states, mut pairs) = (Vec::new(), 0);
        for &s in candidates {
            let s = s as usize;
            let short = (0..na)
                .filter(|&a| m.has_outcomes(s, a) && self.counts.get(s * na + a).copied().unwrap_or(0) < min_visits)
                .count();
            if short > 0 {
                states.push(s as u32);
                pairs += short;
            }
        }
        (states, pairs)
    }

    /// The summary as JSON, under its documented keys.
    pub fn json(&self, model: Option<&Mdp>, rows: usize) -> Value {
        let (states, pairs, total, least) = self.summary(model, rows);
        json!({
            "states_visited": states, "pairs_visited": pairs, "pairs_that_matter": total,
            "least_visited": least.map(|(s, a, n)| json!({"state": s, "action": a, "visits": n})),
        })
    }
}

/// Writes (or keeps) each episode's metrics, with the greedy policy's exact value every K episodes.
struct Metrics<'m> {
    writer: Option<MetricsWriter>,
    kept: Option<Vec<EpisodeMetrics>>,
    every: u64,
    optimum: Option<(&'m Mdp, Optimum)>,
    pending: Option<EpisodeMetrics>,
    failed: Option<LabError>,
    /// The first action of the episode in progress.
    first: Option<usize>,
}

impl Metrics<'_> {
    fn flush(&mut self) {
        if let Some(m) = self.pending.take() {
            if let Some(w) = &mut self.writer {
                if let Err(e) = w.write(&m) {
                    self.failed.get_or_insert(LabError::Write(e));
                }
            }
            if let Some(k) = &mut self.kept {
                k.push(m);
            }
        }
    }
}

impl Observer for Metrics<'_> {
    fn observe(&mut self, event: &Event) {
        if let Event::Episode(st) = event {
            self.flush();
            self.pending = Some(EpisodeMetrics { first_action: self.first.take(), ..EpisodeMetrics::from(st) });
        }
    }
    #[inline]
    fn step(&mut self, e: &Experience<'_>) {
        if e.t == 0 {
            self.first = Some(e.action);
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
struct Go<'a, 'm, E, P> {
    /// The run object: the environment under the plan's time limit, the
    /// plan's run and the seed's two streams.
    sim: &'a mut Simulation<E>,
    progress: &'a mut P,
    coverage: &'a mut Coverage,
    metrics: &'a mut Option<Metrics<'m>>,
    /// The covering pass, when the plan has one.
    cover: Option<(&'m Mdp, u64)>,
    covered: &'a mut Option<Covered>,
    /// The returns of the run's own episodes, set when a covering pass follows them.
    own_returns: &'a mut Option<ReturnCurve>,
}

impl<E: Env, P: Observer> WithLearner for Go<'_, '_, E, P> {
    type Output = std::result::Result<LearnOutcome, LearnError>;
    fn run<L: Learner>(self, learner: L) -> Self::Output {
        let mut session = Session::new(learner);
        let mut observers = (Also(&mut *self.progress), (Also(&mut *self.coverage), Also(&mut *self.metrics)));
        self.sim.stretch(&mut session, &mut observers)?;
        let Some((m, min_visits)) = self.cover else {
            return Ok(session.finish());
        };
        // The covering pass: rounds of exploring starts among the states
        // with a pair tried fewer than `min_visits` times, until there is
        // none or the pass has run as many episodes as the run before it.
        let cap = session.done().episodes.max(1);
        let reachable = m.reachable();
        // Visits only grow, so a state once covered stays covered: each
        // round looks again only at the states still short.
        let (mut states, mut pairs) = self.coverage.short_of(m, &reachable, min_visits);
        let mut pass = Covered { min_visits, pairs, ..Covered::default() };
        // The run's own returns, before the pass adds its episodes (only a pass that runs needs them).
        let own = (pairs > 0).then(|| session.returns().clone());
        let mut env = TimeLimit::with_limit(MdpEnv::new(m), self.sim.env().limit());
        while session.done().stop == Stop::Budget && pass.episodes < cap && !states.is_empty() {
            let round = (pairs as u64).min(cap - pass.episodes);
            env.inner_mut().start_among(states.clone());
            let run = Run {
                budget: Budget::Episodes(session.done().episodes + round),
                script: Vec::new(),
                exploring_starts: true,
                ..self.sim.loop_run().clone()
            };
            // The pass's episodes start elsewhere: they are counted, not
            // written to the metrics (the learning curve is the run's own).
            let mut observers = (Also(&mut *self.progress), Also(&mut *self.coverage));
            let before = session.done();
            let after = self.sim.stretch_in(&mut env, &mut session, &run, &mut observers)?;
            pass.episodes += after.episodes - before.episodes;
            pass.steps += after.steps - before.steps;
            pass.terminated += after.terminated - before.terminated;
            (states, pairs) = self.coverage.short_among(m, &states, min_visits);
        }
        if pass.pairs > 0 {
            pass.left = pairs;
            *self.covered = Some(pass);
            *self.own_returns = own;
        }
        Ok(session.finish())
    }
}

/// What a covering pass did: after the run's episodes, episodes from
/// exploring starts at the states whose pairs were tried fewer than
/// `min_visits` times.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Covered {
    /// The visits a pair needed.
    pub min_visits: u64,
    /// The pairs that matter which had fewer before the pass.
    pub pairs: usize,
    /// The episodes the pass ran.
    pub episodes: u64,
    /// Their steps.
    pub steps: u64,
    /// Those of them that ended by termination.
    pub terminated: u64,
    /// The pairs still short of `min_visits` after it (its cap: as many episodes as the run before it).
    pub left: usize,
}

impl Covered {
    /// The sentence the report prints.
    pub fn sentence(&self) -> String {
        let pairs = |n: usize| if n == 1 { "1 pair".to_string() } else { format!("{n} pairs") };
        let episodes = if self.episodes == 1 { "1 episode".to_string() } else { format!("{} episodes", self.episodes) };
        if self.left == 0 {
            return format!(
                "then {episodes} from exploring starts covered the {} tried fewer than {} times",
                pairs(self.pairs),
                self.min_visits
            );
        }
        format!(
            "then {episodes} from exploring starts (the most a covering pass runs: as many as the run's) brought {} of the {} tried fewer than {} times up to it; {} still short (--episodes or --start exploring covers more)",
            self.pairs - self.left.min(self.pairs),
            pairs(self.pairs),
            self.min_visits,
            self.left
        )
    }

    /// As JSON.
    pub fn json(&self) -> Value {
        json!({
            "min_visits": self.min_visits, "pairs": self.pairs, "episodes": self.episodes, "steps": self.steps,
            "terminated_episodes": self.terminated, "left": self.left,
        })
    }
}

/// Learn with one seed in `env` (under the plan's time limit); write its
/// table and metrics where `files` says; evaluate and grade it. `progress`
/// sees every event and can stop the run (Ctrl-C).
pub fn run_seed<E: Env, P: Observer>(
    env: E,
    model: Option<&Mdp>,
    plan: &Plan,
    files: &Outputs,
    seed: u64,
    progress: &mut P,
) -> Result<SeedRun, LabError> {
    let env = match plan.time_aware {
        true => TimeAware::layered(env, plan.limit, plan.time_layers, plan.run.observe).map_err(LabError::TimeAware)?,
        false => TimeAware::off(env),
    };
    // the seed and the time limit, resolved once: the run object holds both
    let mut sim =
        Simulation::new(env).time_limit(plan.limit).env_stream(plan.rng.stream()).seed(seed).run(plan.run.clone());
    let spec = sim.env().spec().clone();
    let out = files.out.clone();
    let metrics_path = files.metrics.clone();
    let mut metrics = if metrics_path.is_some() || files.record {
        let optimum = match model {
            Some(m) if plan.metrics_every > 0 && plan.run.observe == Observe::State => {
                Some((m, Optimum::compute(m, default_horizon(m))?))
            }
            _ => None,
        };
        let writer = match &metrics_path {
            Some(p) => Some(written(MetricsWriter::create(p))?),
            None => None,
        };
        Some(Metrics {
            writer,
            kept: files.record.then(Vec::new),
            every: plan.metrics_every,
            optimum,
            pending: None,
            failed: None,
            first: None,
        })
    } else {
        None
    };
    let mut coverage = Coverage { counts: Vec::new(), actions: spec.actions };
    let mut covered = None;
    let mut own_returns = None;
    let started = Instant::now();
    let result = {
        let go = Go {
            sim: &mut sim,
            progress: &mut *progress,
            coverage: &mut coverage,
            metrics: &mut metrics,
            cover: model.zip(plan.cover_visits),
            covered: &mut covered,
            own_returns: &mut own_returns,
        };
        with_learner(plan.algorithm, &plan.settings, &spec, plan.run.observe, None, go).map_err(LabError::Learn)?
    };
    let secs = started.elapsed().as_secs_f64();
    if let Some(m) = &mut metrics {
        m.flush();
        if let Some(e) = m.failed.take() {
            return Err(e);
        }
    }
    // The files a run was asked for, committed only when it completes;
    // a run that stops early keeps what it has under their partial names
    // when asked to (`keep_partial`), and leaves the files as they were.
    let asked: Vec<PathBuf> = out.iter().chain(&metrics_path).cloned().collect();
    let keep = |q: Option<&QTable>, meta: &Map<String, Value>, metrics: Option<Metrics<'_>>| {
        let mut kept = Vec::new();
        if !files.keep_partial {
            return Ok(kept);
        }
        if let Some(w) = metrics.and_then(|m| m.writer) {
            kept.push(written(w.finish_partial())?);
        }
        if let (Some(path), Some(q)) = (&out, q) {
            let partial = carrot_formats::atomic::partial_path(path);
            written(carrot_formats::qtable_io::write_qtable(&partial, q, meta))?;
            kept.push(partial);
        }
        Ok::<_, LabError>(kept)
    };
    let outcome = match result {
        Ok(mut o) => {
            o.q = sim.env().inner().table(o.q).map_err(LabError::TimeAware)?;
            o
        }
        Err(LearnError::Env { episode, step, source, partial }) => {
            let kept = keep(partial.as_deref(), &plan.metadata(seed, None), metrics.take())?;
            return Err(LabError::EnvFailed { episode, step, source, kept });
        }
        Err(e) => return Err(LabError::Learn(e)),
    };
    let mut meta = plan.metadata(seed, Some(&outcome));
    add_cover(&mut meta, &outcome, covered.as_ref().zip(own_returns.as_ref()));
    if outcome.stop == Stop::Observer {
        let kept = keep(Some(&outcome.q), &meta, metrics.take())?;
        return Err(LabError::Interrupted { episodes: outcome.episodes, steps: outcome.steps, asked, kept });
    }
    let mut episodes = Vec::new();
    if let Some(m) = metrics.take() {
        if let Some(w) = m.writer {
            written(w.finish())?;
        }
        episodes = m.kept.unwrap_or_default();
    }
    if let Some(path) = &out {
        written(carrot_formats::qtable_io::write_qtable(path, &outcome.q, &meta))?;
    }
    // A learner that keeps no table (a tile-coded one on a simulator whose
    // index is over the table cap) leaves nothing to act on by index.
    let evaluation = if plan.eval_episodes > 0 && outcome.q.rows() > 0 {
        let (mut a, mut e) = rngs(seed.wrapping_add(1), plan.rng);
        let report = match model {
            // Evaluation starts where the model says, whatever the training starts were.
            Some(m) => {
                let mut fresh = TimeLimit::with_limit(MdpEnv::new(m), plan.limit);
                grading::greedy_evaluation(
                    &mut fresh,
                    model,
                    &outcome.q,
                    plan.run.observe,
                    plan.eval_episodes,
                    (&mut a, &mut e),
                )?
            }
            None => {
                // The table's policy reads the clock itself.
                sim.env_mut().inner_mut().set_clock(false);
                grading::greedy_evaluation(
                    sim.env_mut(),
                    model,
                    &outcome.q,
                    plan.run.observe,
                    plan.eval_episodes,
                    (&mut a, &mut e),
                )?
            }
        };
        Some(report)
    } else {
        None
    };
    let grade = model.and_then(|m| due_grade(m, plan, &outcome.q));
    Ok(SeedRun {
        seed,
        outcome,
        secs,
        coverage,
        covered,
        own_returns,
        evaluation,
        grade,
        out,
        metrics: metrics_path,
        episodes,
    })
}

/// A covering pass in a run's statistics: `episodes`, `steps`,
/// `terminated_episodes` and the last-100 mean are the run's own, and the
/// pass has its own entry (its episodes start elsewhere).
fn add_cover(meta: &mut Map<String, Value>, outcome: &LearnOutcome, covered: Option<(&Covered, &ReturnCurve)>) {
    if let (Some((c, own)), Some(Value::Object(stats))) = (covered, meta.get_mut("stats")) {
        stats.insert("episodes".into(), json!(outcome.episodes - c.episodes));
        stats.insert("steps".into(), json!(outcome.steps - c.steps));
        stats.insert("terminated_episodes".into(), json!(outcome.terminated - c.terminated));
        stats.insert("mean_return_last_100".into(), json!(own.mean_last()));
        stats.insert("covering_pass".into(), c.json());
    }
}

/// The exact grade a run of `plan` reports for its table `q` on `m`: none
/// when learning over percepts, with `no_grade`, or when its estimated work
/// is over [`grading::GRADE_MAX_WORK`] ([`Plan::grade_rule`]). A grade that
/// cannot be computed is reported as data ([`ExactGrade::grade`]), as
/// `carrot eval` does.
pub fn due_grade(m: &Mdp, plan: &Plan, q: &QTable) -> Option<ExactGrade> {
    plan.grade_rule(Some(m)).runs().then(|| grading::exact_grade(m, q))
}

/// The mean and the half-width of the normal 95% interval of `xs`.
pub fn mean_ci(xs: &[f64]) -> (f64, f64) {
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

/// The learning curve over seeds: at each bin of episodes, the mean over
/// seeds of the bin's mean return, and its 95% interval. While every run
/// has at most [`carrot_core::returns::CURVE_BINS`] episodes a bin is one
/// episode; past that, every run's bins are merged to the longest run's
/// width, so that bin `i` covers the same episodes in every run, and a
/// point's `episode` is its bin's first.
pub fn aggregate(env: &str, config: &str, returns: &[&ReturnCurve]) -> Vec<CurvePoint> {
    let width = returns.iter().map(|r| r.width()).max().unwrap_or(1);
    let bins: Vec<Vec<Bin>> = returns.iter().map(|r| r.bins_of_width(width)).collect();
    let len = bins.iter().map(Vec::len).max().unwrap_or(0);
    let mut column = Vec::with_capacity(returns.len());
    (0..len)
        .map(|i| {
            column.clear();
            column.extend(bins.iter().filter_map(|b| b.get(i).map(Bin::mean)));
            let (mean, ci95) = mean_ci(&column);
            CurvePoint {
                env: env.to_string(),
                config: config.to_string(),
                episode: i as u64 * width,
                n: column.len() as u64,
                mean,
                ci95,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_states_still_short_are_found_among_those_short_before() {
        let m = carrot_envs::grid4x4::grid4x4();
        let reachable = m.reachable();
        let na = m.num_actions();
        let mut c = Coverage { counts: vec![0; m.num_states() * na], actions: na };
        let (before, pairs_before) = c.short_of(&m, &reachable, 3);
        assert!(!before.is_empty());
        // Visits only grow: every state short now was short before.
        for (i, n) in c.counts.iter_mut().enumerate() {
            *n = (i % 5) as u64;
        }
        let (all, pairs) = c.short_of(&m, &reachable, 3);
        assert_eq!(c.short_among(&m, &before, 3), (all.clone(), pairs));
        assert!(pairs < pairs_before && all.iter().all(|s| before.contains(s)));
    }
}
