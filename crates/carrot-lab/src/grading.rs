//! Evaluation and grading, shared by everything that reports them (`carrot
//! eval`, `learn`, `compare`, the Python package): greedy rollouts under the
//! one time limit, the exact grade against the optimum, and their JSON keys
//! and text.

use std::fmt::Write as _;

use carrot_algos::driver::{Budget, Run};
use carrot_algos::evaluation::grade::{default_horizon, Grade, GradeFrom, Optimum};
use carrot_algos::evaluation::{evaluate as rollouts, EvalReport};
use carrot_core::{CarrotRng, Env, EnvSpec, Mdp, Observe, QTable, TimeLimit};
use serde_json::{json, Value};

pub use crate::error::HorizonTooLong;
use crate::error::LabError;
use crate::model::Model;
use crate::options::{ObserveKind, RngKind};
use crate::recipes::{recipe_for, time_limit, LimitSource};

/// Run `q`'s greedy policy (ties at random) for `episodes` episodes in
/// `env`, which is already under the shared time limit.
pub fn greedy_evaluation<E: Env>(
    env: &mut TimeLimit<E>,
    model: Option<&Mdp>,
    q: &QTable,
    observe: Observe,
    episodes: u64,
    rngs: (&mut CarrotRng, &mut CarrotRng),
) -> Result<EvalReport, LabError> {
    let run = Run::new(Budget::Episodes(episodes)).observing(observe);
    Ok(rollouts(env, q, &run, rngs.0, rngs.1, goal_rule(model))?)
}

/// The evaluation report as JSON, under its documented keys. `goal_rate`
/// is left out (null) when the model has no terminal state: there is no goal.
pub fn eval_json(r: &EvalReport, has_goal: bool) -> Value {
    json!({
        "mean_return": r.mean_return, "std_return": r.std_return, "ci95": r.ci95,
        "mean_discounted_return": r.mean_discounted_return, "mean_length": r.mean_length,
        "mean_reward_per_step": if r.mean_length > 0.0 { r.mean_return / r.mean_length } else { 0.0 },
        "goal_rate": if has_goal { json!(r.goal_rate) } else { Value::Null }, "episodes": r.episodes,
    })
}

/// The evaluation report as text.
pub fn eval_text(r: &EvalReport, has_goal: bool) -> String {
    let per_step = if r.mean_length > 0.0 { r.mean_return / r.mean_length } else { 0.0 };
    let mut s = format!(
        "  mean_return             {:.4} ± {:.4} (95%)\n  std_return              {:.4}\n  mean_discounted_return  {:.4}\n  mean_length             {:.2}\n",
        r.mean_return, r.ci95, r.std_return, r.mean_discounted_return, r.mean_length
    );
    if has_goal {
        let _ = writeln!(s, "  goal_rate               {:.4}", r.goal_rate);
    } else {
        let _ = writeln!(s, "  mean_reward_per_step    {per_step:.4}  (a continuing task: no goal)");
    }
    s
}

/// Whether an environment's episodes can end: a model with a terminal
/// state or a terminating outcome (an environment program is assumed to
/// have one). A model without is a continuing task: it has no goal.
pub fn has_goal(model: Option<&Mdp>) -> bool {
    model.is_none_or(|m| !crate::recipes::continuing(m))
}

/// Which terminating transitions reached a goal: on a grid, entering a `G`
/// cell; otherwise, terminating with a positive reward.
pub fn goal_rule(model: Option<&Mdp>) -> impl Fn(usize, f64) -> bool + '_ {
    move |s, r| match model.and_then(|m| m.layout()) {
        Some(l) => l.cell_state.iter().position(|&c| c == Some(s as u32)).is_some_and(|i| l.cells[i] == 'G'),
        None => r > 0.0,
    }
}

/// Refuse a horizon whose backward induction cannot fit in memory: the
/// time-dependent policy keeps one action per state and time step.
pub fn check_horizon(m: &Mdp, horizon: Option<u32>) -> Result<(), HorizonTooLong> {
    let Some(h) = horizon else { return Ok(()) };
    let need = h as u128 * (24 + 8 * m.num_states() as u128);
    let have = crate::memory::available_memory().unwrap_or(u64::MAX as u128);
    if need > have {
        return Err(HorizonTooLong { horizon: h, states: m.num_states(), need, have });
    }
    Ok(())
}

/// Why there is no exact grade.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GradeError {
    /// The horizon's policy does not fit in memory.
    #[error(transparent)]
    Horizon(#[from] HorizonTooLong),
    /// The optimum or the policy's value could not be computed.
    #[error("{}", chain(.0))]
    Plan(#[source] carrot_algos::planners::PlanError),
}

/// Render an error and its chain of causes, each once.
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let m = c.to_string();
        if !s.contains(&m) {
            s.push_str(": ");
            s.push_str(&m);
        }
        cur = c.source();
    }
    s
}

/// The exact grade runs by default (`carrot learn`, `compare`, the Python
/// package) while its estimated work, [`GradeCost::work`] transition
/// updates, is at most this: about 40 s of one core at the 5·10^8 updates
/// a second backward induction does on the medium drone city (32.9 M
/// transitions, a 200-step horizon: 1.3·10^10, graded in about 28 s of CPU).
/// `carrot eval` grades whatever the size.
pub const GRADE_MAX_WORK: u128 = 20_000_000_000;

/// The sweeps the exact grade's value iteration is assumed to need on an
/// infinite horizon when γ = 1 (its own cap of iterations).
pub const GRADE_SWEEPS_UNDISCOUNTED: u64 = 100_000;

/// The estimated cost of the exact grade of a table on a model: the optimum
/// and the greedy policy's value, each `sweeps` passes over the model's
/// transitions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GradeCost {
    /// The model's stored transitions.
    pub transitions: usize,
    /// The sweeps of each of the two computations: the horizon (backward
    /// induction) under a time limit; else the sweeps for value iteration to
    /// contract to its tolerance of 10^-9, ln(10^-9 (1 − γ)) / ln γ, or
    /// [`GRADE_SWEEPS_UNDISCOUNTED`] when γ = 1.
    pub sweeps: u64,
    /// `2 × transitions × sweeps`.
    pub work: u128,
}

impl GradeCost {
    /// The estimate for `m` under its default horizon.
    pub fn of(m: &Mdp) -> GradeCost {
        let g = m.discount();
        let sweeps = match default_horizon(m) {
            Some(h) => u64::from(h),
            None if g < 1.0 && g > 0.0 => {
                ((1e-9 * (1.0 - g)).ln() / g.ln()).ceil().clamp(1.0, GRADE_SWEEPS_UNDISCOUNTED as f64) as u64
            }
            None if g <= 0.0 => 1,
            None => GRADE_SWEEPS_UNDISCOUNTED,
        };
        let transitions = m.num_transitions();
        GradeCost { transitions, sweeps, work: 2 * transitions as u128 * sweeps as u128 }
    }
}

/// Whether a run grades its table exactly, and why.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GradeRule {
    /// It does: the estimated work is within [`GRADE_MAX_WORK`].
    Runs(GradeCost),
    /// `--no-grade`.
    NotAsked,
    /// Learning over percepts: the table is not keyed on the model's states.
    Percepts,
    /// No explicit model (an environment program).
    NoModel,
    /// The estimated work is over [`GRADE_MAX_WORK`].
    TooCostly(GradeCost),
}

impl GradeRule {
    /// The rule for a run on `model` (`None`: no explicit model).
    pub fn of(model: Option<&Mdp>, observe: Observe, no_grade: bool) -> GradeRule {
        match model {
            None => GradeRule::NoModel,
            Some(_) if no_grade => GradeRule::NotAsked,
            Some(_) if observe != Observe::State => GradeRule::Percepts,
            Some(m) => {
                let cost = GradeCost::of(m);
                if cost.work <= GRADE_MAX_WORK {
                    GradeRule::Runs(cost)
                } else {
                    GradeRule::TooCostly(cost)
                }
            }
        }
    }

    /// Whether the grade runs.
    pub fn runs(&self) -> bool {
        matches!(self, GradeRule::Runs(_))
    }

    /// The rule in words: what the report says when the grade is skipped,
    /// and `carrot learn --explain` in every case.
    pub fn sentence(&self) -> String {
        let cost = |c: &GradeCost| {
            format!(
                "an estimated {} transition updates (2 x {} transitions x {} sweeps)",
                c.work, c.transitions, c.sweeps
            )
        };
        match self {
            GradeRule::Runs(c) => {
                format!("exact, against the optimum: {}, within the bound of {GRADE_MAX_WORK}", cost(c))
            }
            GradeRule::NotAsked => "skipped (--no-grade)".to_string(),
            GradeRule::Percepts => "skipped (learned over percepts: the table is not keyed on states)".to_string(),
            GradeRule::NoModel => "none (no explicit model to compute the optimum from)".to_string(),
            GradeRule::TooCostly(c) => format!("skipped ({}, over the bound of {GRADE_MAX_WORK})", cost(c)),
        }
    }
}

/// The exact grade of a table, under the horizon and discount it was computed with.
#[derive(Debug, Clone)]
pub struct ExactGrade {
    /// The horizon (`None`: infinite): the environment's time limit.
    pub horizon: Option<u32>,
    /// The discount.
    pub discount: f64,
    /// The grade, or why there is none.
    pub grade: Result<Grade, GradeError>,
}

impl ExactGrade {
    /// The ratio to the optimum from the start distribution, when there is one.
    pub fn ratio(&self) -> Option<f64> {
        self.grade.as_ref().ok().and_then(|g| g.ratio)
    }
}

/// The grade of `q` on `m` under the environment's time limit (if any) and discount.
pub fn exact_grade(m: &Mdp, q: &QTable) -> ExactGrade {
    let horizon = default_horizon(m);
    let grade = match check_horizon(m, horizon) {
        Err(e) => Err(GradeError::from(e)),
        Ok(()) => Optimum::compute(m, horizon).and_then(|o| o.grade_q_table(m, q)).map_err(GradeError::Plan),
    };
    ExactGrade { horizon, discount: m.discount(), grade }
}

/// Add the exact grade to an evaluation's JSON object, under the documented
/// keys: from the start distribution `policy_value`, `optimal_value`,
/// `ratio`, `regret`; from all reachable states (a uniform start over them)
/// `policy_value_all`, `optimal_value_all`, `ratio_all`, `regret_all`; then
/// `optimal_action_share`, `max_q_error` (over reachable pairs),
/// `max_q_error_greedy` (over the greedy actions of reachable states),
/// `grade_horizon` (null: infinite), `grade_discount`, `reachable_states`,
/// and `grade_error` (null unless the grade could not be computed, when the
/// others are null).
pub fn add_grade_json(v: &mut Value, grade: &ExactGrade) {
    let Value::Object(map) = v else { return };
    let fields = match &grade.grade {
        Ok(g) => json!({
            "policy_value": finite(g.policy_value), "optimal_value": finite(g.optimal_value),
            "ratio": g.ratio.map(finite), "regret": finite(g.regret),
            "policy_value_all": finite(g.all_states.policy_value),
            "optimal_value_all": finite(g.all_states.optimal_value),
            "ratio_all": g.all_states.ratio.map(finite), "regret_all": finite(g.all_states.regret),
            "optimal_action_share": g.optimal_action_share, "max_q_error": g.max_q_error.map(finite),
            "max_q_error_greedy": g.max_q_error_greedy.map(finite),
            "reachable_states": g.reachable_states, "grade_error": null,
        }),
        Err(e) => json!({
            "policy_value": null, "optimal_value": null, "ratio": null, "regret": null,
            "policy_value_all": null, "optimal_value_all": null, "ratio_all": null, "regret_all": null,
            "optimal_action_share": null, "max_q_error": null, "max_q_error_greedy": null,
            "reachable_states": null, "grade_error": e.to_string(),
        }),
    };
    if let Value::Object(f) = fields {
        map.extend(f);
    }
    map.insert("grade_horizon".into(), json!(grade.horizon));
    map.insert("grade_discount".into(), json!(grade.discount));
}

/// A number for JSON: finite values as numbers, others as the strings
/// `"inf"`, `"-inf"` and `"NaN"` (as Q-table JSON files write them).
pub use carrot_formats::qtable_io::json_number as finite;

/// A ratio for text: four decimals, or why there is none.
pub fn ratio_text(r: Option<f64>) -> String {
    r.map_or("undefined (the optimum is 0)".to_string(), |r| format!("{r:.4}"))
}

/// The exact grade as the text report's closing lines: a summary line with
/// the ratio from the start distribution and from all reachable states and
/// the optimal-action share beside them, then each number.
pub fn grade_text(grade: &ExactGrade) -> String {
    let discount = grade.discount;
    let under = match grade.horizon {
        Some(h) => format!("within the {h}-step time limit, discount {discount}"),
        None => format!("infinite horizon, discount {discount}"),
    };
    match &grade.grade {
        Ok(g) => {
            let (start, all) = (g.from(GradeFrom::Start), g.from(GradeFrom::All));
            let mut out = format!("\nExact grade ({under}; greedy policy, ties uniform)\n");
            let _ = writeln!(
                out,
                "  ratio {} from the start, {} from all {} reachable states; optimal_action_share {:.4}",
                ratio_text(start.ratio),
                ratio_text(all.ratio),
                g.reachable_states,
                g.optimal_action_share
            );
            if g.reward_timing == carrot_core::RewardTiming::ForBeingIn {
                out.push_str(
                    "  (values of the rewards as received, on entering each state; `carrot solve` reports this \
                     model's utilities U = R + γV)\n",
                );
            }
            let rows: [(&str, String); 12] = [
                ("policy_value", format!("{:.6} (from the start distribution)", start.policy_value)),
                ("optimal_value", format!("{:.6}", start.optimal_value)),
                ("ratio", ratio_text(start.ratio)),
                ("regret", format!("{:.6}", start.regret)),
                ("policy_value_all", format!("{:.6} (uniform over the reachable states)", all.policy_value)),
                ("optimal_value_all", format!("{:.6}", all.optimal_value)),
                ("ratio_all", ratio_text(all.ratio)),
                ("regret_all", format!("{:.6}", all.regret)),
                (
                    "optimal_action_share",
                    format!("{:.4} (of {} reachable states)", g.optimal_action_share, g.reachable_states),
                ),
                ("max_q_error", format!("{:.6} (over reachable pairs)", g.max_q_error.unwrap_or(f64::NAN))),
                (
                    "max_q_error_greedy",
                    format!("{:.6} (over the greedy actions)", g.max_q_error_greedy.unwrap_or(f64::NAN)),
                ),
                ("reachable_states", format!("{}", g.reachable_states)),
            ];
            for (k, v) in rows {
                let _ = writeln!(out, "  {k:<22}  {v}");
            }
            out
        }
        Err(e) => format!("\nExact grade ({under}): not available: {e}\n"),
    }
}

/// Check that a Q-table fits an environment: its shape, and its names where
/// both have names. Says exactly what does not match.
pub fn check_fit(q: &QTable, spec: &EnvSpec, observe: Observe, qfile: &str) -> Result<(), LabError> {
    let mut problems = Vec::new();
    if q.actions() != spec.actions {
        problems.push(format!("it has {} actions, the environment has {}", q.actions(), spec.actions));
    }
    if let Some(n) = observe.count(spec) {
        if q.states() != n {
            let what = if observe == Observe::Percept { "percepts" } else { "states" };
            let rows = if q.horizon().is_some() { "rows per step" } else { "rows" };
            problems.push(format!("it has {} {rows}, the environment has {n} {what}", q.states()));
        }
    }
    let numbered = |names: &[String]| names.iter().enumerate().all(|(i, n)| *n == i.to_string());
    let env_rows = observe.names(spec);
    if problems.is_empty() && !numbered(&q.row_names()[..q.states()]) && !env_rows.is_empty() {
        for (i, (a, b)) in q.row_names()[..q.states()].iter().zip(env_rows).enumerate() {
            if a != b {
                problems.push(format!("row {i} is named '{a}', the environment calls it '{b}'"));
            }
        }
    }
    if q.actions() == spec.actions && !numbered(q.action_names()) && !spec.action_names.is_empty() {
        for (i, (a, b)) in q.action_names().iter().zip(spec.action_names.iter()).enumerate() {
            if a != b {
                problems.push(format!("action {i} is named '{a}', the environment calls it '{b}'"));
            }
        }
    }
    if problems.is_empty() {
        return Ok(());
    }
    Err(LabError::DoesNotFit { file: qfile.to_string(), problems })
}

/// Read a Q-table whose greedy policy is going to act or be graded. A NaN
/// entry is refused ([`LabError::NanInTable`]): no action can be greedy beside
/// it, so rollouts and exact grading would disagree on what the policy is.
/// Infinities are allowed (`-inf` marks an action never to take).
pub fn read_policy_table(path: &std::path::Path) -> Result<QTable, LabError> {
    no_nan(carrot_formats::qtable_io::read_qtable(path)?, &path.display().to_string())
}

/// `q`, unless one of its values is NaN (a table that cannot say which action is greedy).
pub fn no_nan(q: QTable, file: &str) -> Result<QTable, LabError> {
    let a = q.actions().max(1);
    if let Some(k) = q.values().iter().position(|v| v.is_nan()) {
        let name = |names: &[String], i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
        return Err(LabError::NanInTable {
            file: file.to_string(),
            state: name(q.row_names(), k / a),
            action: name(q.action_names(), k % a),
        });
    }
    Ok(q)
}

/// How a table is evaluated: what [`evaluate_in`] takes beside the environment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EvalOptions {
    /// Episodes of greedy evaluation (at least 1).
    pub episodes: u64,
    /// The seed of every draw.
    pub seed: u64,
    /// The environment's random stream.
    pub rng: RngKind,
    /// Observe states or percepts (as the table was learned).
    pub observe: ObserveKind,
    /// The episodes' time limit (0: none) [default: the environment's, else the recipe's].
    pub time_limit: Option<u32>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            episodes: DEFAULT_EVAL_RUN_EPISODES,
            seed: 0,
            rng: RngKind::Carrot,
            observe: ObserveKind::State,
            time_limit: None,
        }
    }
}

/// Episodes of `carrot eval` unless told otherwise.
pub const DEFAULT_EVAL_RUN_EPISODES: u64 = 1000;

/// A table's greedy evaluation, with its exact grade on an explicit model.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// The rollouts' statistics.
    pub report: EvalReport,
    /// The episodes' time limit.
    pub limit: Option<u32>,
    /// Where the limit came from.
    pub limit_source: LimitSource,
    /// The exact grade (an explicit model, a table keyed on its states).
    pub grade: Option<ExactGrade>,
    /// Whether the environment has a goal ([`has_goal`]).
    pub has_goal: bool,
    /// On a model with percepts, what the table observed (`"state"` or
    /// `"percept"`); `None` on a model without.
    pub observed: Option<&'static str>,
}

/// What a table over states is graded as on a model with percepts.
pub const SAW_THE_STATE: &str = "the table acted on the state, which an agent of this model senses only through its \
     percepts: it is graded as a fully observed policy, against the fully observed optimum (an upper bound on what \
     an agent sensing percepts can do; `carrot solve` plans over beliefs)";

impl Evaluation {
    /// The evaluation as `carrot eval --json` prints it.
    pub fn json(&self) -> Value {
        let mut v = eval_json(&self.report, self.has_goal);
        v["time_limit"] = json!(self.limit);
        if let Some(g) = &self.grade {
            add_grade_json(&mut v, g);
        }
        if let Some(o) = self.observed {
            v["observed"] = json!(o);
            if o == "state" {
                v["note"] = json!(SAW_THE_STATE);
            }
        }
        v
    }
}

/// Evaluate `q`'s greedy policy in `env` (`model` when it is an explicit
/// one, `name` its name, for the recipe's time limit); `table` names the
/// table in errors. Checks that the table fits the environment first.
pub fn evaluate_in<E: Env>(
    env: E,
    model: Option<&Mdp>,
    name: &str,
    q: &QTable,
    table: &str,
    opts: &EvalOptions,
) -> Result<Evaluation, LabError> {
    evaluate_in_observed(env, model, name, q, table, opts, &mut ())
}

/// [`evaluate_in`], with an observer that can stop the rollouts (an
/// interrupt): a stopped evaluation is [`LabError::Interrupted`].
pub fn evaluate_in_observed<E: Env, O: carrot_core::Observer>(
    env: E,
    model: Option<&Mdp>,
    name: &str,
    q: &QTable,
    table: &str,
    opts: &EvalOptions,
    observer: &mut O,
) -> Result<Evaluation, LabError> {
    if opts.episodes == 0 {
        return Err(LabError::NoEvaluationEpisodes);
    }
    let observe = opts.observe.observe();
    check_fit(q, env.spec(), observe, table)?;
    let (limit, limit_source) = time_limit(opts.time_limit, env.spec(), &recipe_for(name, model));
    let goal = has_goal(model);
    if limit.is_none() && !goal {
        return Err(LabError::NoTimeLimit);
    }
    let mut env = TimeLimit::with_limit(env, limit);
    let (mut a, mut e) = crate::options::rngs(opts.seed, opts.rng);
    let run = Run::new(Budget::Episodes(opts.episodes)).observing(observe);
    let (report, done) =
        carrot_algos::evaluation::evaluate_observed(&mut env, q, &run, &mut a, &mut e, goal_rule(model), observer)?;
    if done.stop == carrot_algos::driver::Stop::Observer {
        return Err(LabError::Interrupted { episodes: done.episodes, steps: done.steps, asked: vec![], kept: vec![] });
    }
    // Exact grading: only for explicit models, with a table keyed on states.
    let grade = match model {
        Some(m) if observe == Observe::State && q.states() == m.num_states() => Some(exact_grade(m, q)),
        _ => None,
    };
    let observed =
        model.and_then(|m| m.num_percepts()).map(|_| if observe == Observe::State { "state" } else { "percept" });
    Ok(Evaluation { report, limit, limit_source, grade, has_goal: goal, observed })
}

/// Evaluate `q`'s greedy policy on `model` for `episodes` episodes with
/// `seed`: the object `carrot eval MODEL Q --episodes N --seed S --json`
/// prints, key for key (`mean_return`, `std_return`, `ci95`,
/// `mean_discounted_return`, `mean_length`, `mean_reward_per_step`,
/// `goal_rate`, `episodes`, `time_limit`, then the grade's keys of
/// [`add_grade_json`]).
pub fn evaluate(model: &Model, q: &QTable, episodes: u64, seed: u64) -> Result<Value, LabError> {
    evaluate_observed(model, q, episodes, seed, &mut ())
}

/// [`evaluate`], with an observer that can stop the rollouts (Python's Ctrl-C).
pub fn evaluate_observed<O: carrot_core::Observer>(
    model: &Model,
    q: &QTable,
    episodes: u64,
    seed: u64,
    observer: &mut O,
) -> Result<Value, LabError> {
    let opts = EvalOptions { episodes, seed, ..EvalOptions::default() };
    let env = carrot_core::MdpEnv::new(&model.mdp);
    Ok(evaluate_in_observed(env, Some(&model.mdp), &model.name, q, "the Q-table", &opts, observer)?.json())
}

/// [`evaluate`] with every option of `carrot eval` (`table` names the table in errors).
pub fn evaluate_with(model: &Model, q: &QTable, table: &str, opts: &EvalOptions) -> Result<Evaluation, LabError> {
    evaluate_in(carrot_core::MdpEnv::new(&model.mdp), Some(&model.mdp), &model.name, q, table, opts)
}
