//! What `carrot solve` runs on a model with percepts: a belief solver
//! ([`BeliefMethod`]), its report as data, as JSON and as text.
//!
//! Every method reports the lower and upper bound on the optimal value at
//! the start belief, their gap and why it stopped; the lower bound's
//! α-vectors are the policy (at belief `b`, the action of the vector with
//! the largest `b · α`).

use std::fmt::Write as _;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use carrot_algos::pomdp::{
    blind_lower_bound_within, fast_informed_bound_within, qmdp_within, AlphaSet, Budget, Hsvi, IncrementalPruning,
    Pbvi, Pomdp, PomdpStop,
};
use carrot_core::Mdp;
use carrot_formats::alpha::AlphaVectors;
use serde_json::{json, Value};

use crate::error::LabError;
pub use crate::options::BeliefMethod;

/// The gap at the start belief a belief solver stops at, unless told otherwise.
pub const DEFAULT_GAP: f64 = 1e-3;

/// The time budget of a belief solver, in seconds, unless told otherwise.
pub const DEFAULT_SECONDS: f64 = 60.0;

/// Largest number of α-vectors the text report lists and the JSON includes.
pub const LIST_LIMIT: usize = 50;

/// What a belief solve may set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeliefSettings {
    /// The method.
    pub method: BeliefMethod,
    /// Stop when the gap at the start belief is at most this.
    pub gap: f64,
    /// The time budget in seconds.
    pub seconds: f64,
    /// Trials (hsvi), rounds (pbvi) or epochs (exact) at most.
    pub max_iterations: Option<u64>,
    /// γ, instead of the model's.
    pub discount: Option<f64>,
    /// Tolerance of the quick bounds' sweeps.
    pub tolerance: f64,
}

impl Default for BeliefSettings {
    fn default() -> BeliefSettings {
        BeliefSettings {
            method: BeliefMethod::Auto,
            gap: DEFAULT_GAP,
            seconds: DEFAULT_SECONDS,
            max_iterations: None,
            discount: None,
            tolerance: 1e-8,
        }
    }
}

impl BeliefMethod {
    /// What the report calls it.
    pub fn title(self) -> &'static str {
        match self {
            BeliefMethod::Auto | BeliefMethod::Hsvi => "heuristic search value iteration (HSVI, sawtooth upper bound)",
            BeliefMethod::Pbvi => "point-based value iteration (PBVI)",
            BeliefMethod::Exact => "incremental pruning (exact, linear-program pruning)",
            BeliefMethod::Fib => "the fast informed bound and the blind policies",
            BeliefMethod::Qmdp => "QMDP and the blind policies",
        }
    }
}

/// A belief solve's result.
#[derive(Debug, Clone)]
pub struct BeliefReport {
    /// The method run (`auto` resolved).
    pub method: BeliefMethod,
    /// γ.
    pub discount: f64,
    /// Lower bound at the start belief.
    pub lower: f64,
    /// Upper bound at the start belief.
    pub upper: f64,
    /// The target gap.
    pub target_gap: f64,
    /// Why it stopped.
    pub stop: PomdpStop,
    /// Trials, rounds or epochs run.
    pub iterations: u64,
    /// The lower bound's α-vectors (the policy).
    pub alphas: AlphaSet,
    /// Points of the upper bound (hsvi).
    pub upper_points: Option<usize>,
    /// Beliefs in the final set (pbvi).
    pub beliefs: Option<usize>,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// The start belief, dense.
    pub start: Vec<f64>,
    /// The model's state, action and percept names.
    pub states: Vec<String>,
    /// Action names.
    pub actions: Vec<String>,
    /// Percept names.
    pub percepts: Vec<String>,
}

impl BeliefReport {
    /// `upper - lower`.
    pub fn gap(&self) -> f64 {
        self.upper - self.lower
    }
    /// Whether the run ended before its target gap.
    pub fn unconverged(&self) -> bool {
        matches!(
            self.stop,
            PomdpStop::TimeBudget
                | PomdpStop::IterationBudget
                | PomdpStop::NoProgress
                | PomdpStop::SizeLimit
                | PomdpStop::Interrupted
        ) && self.gap() > self.target_gap
    }
    /// The α-vectors as a file holds them.
    pub fn alpha_vectors(&self) -> AlphaVectors {
        AlphaVectors {
            states: self.alphas.num_states(),
            actions: self.alphas.actions().to_vec(),
            values: self.alphas.values().to_vec(),
        }
    }
    /// Why it stopped, in words.
    pub fn stop_text(&self) -> String {
        let what = match self.method {
            BeliefMethod::Pbvi => "rounds",
            BeliefMethod::Exact => "epochs",
            BeliefMethod::Fib | BeliefMethod::Qmdp => "sweeps",
            BeliefMethod::Auto | BeliefMethod::Hsvi => "trials",
        };
        match self.stop {
            PomdpStop::Converged => {
                format!("converged: gap {:.3e} <= {:.1e} after {} {what}", self.gap(), self.target_gap, self.iterations)
            }
            PomdpStop::TimeBudget => format!(
                "stopped at the time budget after {} {what}, gap {:.3e} (target {:.1e})",
                self.iterations,
                self.gap(),
                self.target_gap
            ),
            PomdpStop::IterationBudget => format!(
                "stopped at the iteration limit ({} {what}), gap {:.3e} (target {:.1e})",
                self.iterations,
                self.gap(),
                self.target_gap
            ),
            PomdpStop::NoProgress => format!(
                "stopped after {} {what}: the belief set is full and the bound no longer rises; gap {:.3e}",
                self.iterations,
                self.gap()
            ),
            PomdpStop::Done => format!("one pass; gap {:.3e}", self.gap()),
            PomdpStop::Interrupted => format!(
                "interrupted after {} {what}, gap {:.3e} (target {:.1e}); the bounds so far hold",
                self.iterations,
                self.gap(),
                self.target_gap
            ),
            PomdpStop::SizeLimit => format!(
                "stopped after {} {what}: the bounds reached their size cap (MAX_BOUND_ENTRIES); gap {:.3e}",
                self.iterations,
                self.gap()
            ),
        }
    }
    /// The report as JSON.
    pub fn to_json(&self) -> Value {
        let mut v = json!({
            "model": "pomdp",
            "algorithm": self.method.name(),
            "discount": self.discount,
            "lower": self.lower,
            "upper": self.upper,
            "gap": self.gap(),
            "target_gap": self.target_gap,
            "termination": self.stop.name(),
            "iterations": self.iterations,
            "seconds": self.seconds,
            "alpha_vectors": self.alphas.len(),
            "upper_points": self.upper_points,
            "beliefs": self.beliefs,
            "states": self.states,
            "actions": self.actions,
            "percepts": self.percepts,
            "start_belief": self.start,
        });
        if self.alphas.len() <= LIST_LIMIT {
            v["alphas"] = Value::Array(
                (0..self.alphas.len())
                    .map(|i| json!({"action": self.actions[self.alphas.action(i)], "values": self.alphas.vector(i)}))
                    .collect(),
            );
        }
        v
    }
    /// The report as text.
    pub fn text(&self, env: &str, digits: usize) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "carrot solve {env}: the agent senses {} percepts ({}), not the state: planned over beliefs by {}, discount {}",
            self.percepts.len(),
            short_list(&self.percepts),
            self.method.title(),
            self.discount
        );
        let _ = writeln!(out, "{} in {:.3} s", self.stop_text(), self.seconds);
        // Enough digits to tell the bounds apart.
        let gap = self.gap();
        let digits = if gap > 0.0 && gap.is_finite() {
            digits.max((((-gap.log10()).ceil().max(0.0)) as usize + 1).min(12))
        } else {
            digits
        };
        let _ = writeln!(
            out,
            "value at the start belief: between {:.digits$} and {:.digits$} (gap {:.3e})",
            self.lower,
            self.upper,
            self.gap()
        );
        let what = if self.method == BeliefMethod::Exact { "value function V_n" } else { "lower bound" };
        let mut sizes = format!("{what}: {} α-vectors", self.alphas.len());
        if let Some(n) = self.upper_points {
            let _ = write!(sizes, "; upper bound: {n} belief points over the fast informed bound");
        }
        if let Some(n) = self.beliefs {
            let _ = write!(sizes, "; {n} beliefs");
        }
        let _ = writeln!(out, "{sizes}");
        if self.alphas.len() <= LIST_LIMIT && self.states.len() <= 10 {
            let _ = writeln!(out, "\nα-vectors (at belief b, act as the vector with the largest b · α)");
            let w = self.actions.iter().map(|n| n.chars().count()).max().unwrap_or(0).max(6);
            let _ = write!(out, "{:<w$}", "action");
            for s in &self.states {
                let _ = write!(out, "  {s:>12}");
            }
            out.push('\n');
            for i in 0..self.alphas.len() {
                let _ = write!(out, "{:<w$}", self.actions[self.alphas.action(i)]);
                for x in self.alphas.vector(i) {
                    let _ = write!(out, "  {x:>12.digits$}");
                }
                out.push('\n');
            }
        }
        out
    }
}

fn short_list(names: &[String]) -> String {
    if names.len() <= 6 {
        names.join(", ")
    } else {
        format!("{}, ...", names[..5].join(", "))
    }
}

/// Solve `mdp`, a model with percepts, over beliefs.
pub fn solve(mdp: &Mdp, settings: &BeliefSettings) -> Result<BeliefReport, LabError> {
    solve_interruptible(mdp, settings, None)
}

/// [`solve`], stopped within a step of the solver once `interrupt` is
/// raised (a Ctrl-C handler's flag): the report then has the bounds found
/// so far and [`PomdpStop::Interrupted`].
pub fn solve_interruptible(
    mdp: &Mdp,
    settings: &BeliefSettings,
    interrupt: Option<&AtomicBool>,
) -> Result<BeliefReport, LabError> {
    let started = Instant::now();
    let pomdp = Pomdp::new(mdp, settings.discount)?;
    let deadline = Duration::try_from_secs_f64(settings.seconds).ok().and_then(|d| started.checked_add(d));
    let budget = Budget { deadline, max_iterations: settings.max_iterations, interrupt };
    let tol = settings.tolerance;
    let b0 = pomdp.start();
    let method = match settings.method {
        BeliefMethod::Auto => BeliefMethod::Hsvi,
        m => m,
    };
    let (lower, upper, stop, iterations, alphas, upper_points, beliefs) = match method {
        BeliefMethod::Auto | BeliefMethod::Hsvi => {
            let s = Hsvi { target_gap: settings.gap, budget, tolerance: tol }.solve(&pomdp);
            (s.bounds.lower, s.bounds.upper, s.bounds.stop, s.bounds.iterations, s.lower, Some(s.upper_points), None)
        }
        BeliefMethod::Pbvi => {
            let s = Pbvi { target_gap: settings.gap, budget, tolerance: tol, ..Pbvi::default() }.solve(&pomdp);
            (s.bounds.lower, s.bounds.upper, s.bounds.stop, s.bounds.iterations, s.lower, None, Some(s.beliefs))
        }
        BeliefMethod::Exact => {
            // From HSVI's lower bound: exact value iteration from a set near V*.
            let start = Hsvi { target_gap: settings.gap, budget, tolerance: tol }.solve(&pomdp).lower;
            let s = IncrementalPruning { target_gap: settings.gap, budget, tolerance: tol, initial: Some(start) }
                .solve(&pomdp)?;
            (s.bounds.lower, s.bounds.upper, s.bounds.stop, s.bounds.iterations, s.alphas, None, None)
        }
        BeliefMethod::Fib | BeliefMethod::Qmdp => {
            let up = if method == BeliefMethod::Fib {
                fast_informed_bound_within(&pomdp, tol, &budget)
            } else {
                qmdp_within(&pomdp, tol, &budget)
            };
            let blind = blind_lower_bound_within(&pomdp, tol, &budget);
            let stop = budget.now().unwrap_or(PomdpStop::Done);
            (blind.value(b0).0, up.value(b0), stop, up.sweeps, blind, None, None)
        }
    };
    Ok(BeliefReport {
        method,
        discount: pomdp.discount(),
        lower,
        upper,
        target_gap: settings.gap,
        stop,
        iterations,
        alphas,
        upper_points,
        beliefs,
        seconds: started.elapsed().as_secs_f64(),
        start: b0.dense(pomdp.num_states()),
        states: pomdp.state_names().to_vec(),
        actions: pomdp.action_names().to_vec(),
        percepts: pomdp.percept_names().to_vec(),
    })
}

/// The time budget, in seconds, of the belief solve that gives the optimum's
/// bounds beside an α-vector policy's grade (`carrot eval`, `carrot grade`).
pub const GRADE_SOLVE_SECONDS: f64 = 10.0;

/// Streaming mean and variance of the discounted return (Welford), the
/// number the exact value of a policy is compared with.
#[derive(Debug, Clone, Copy, Default)]
struct Discounted {
    n: u64,
    mean: f64,
    m2: f64,
}

impl carrot_core::Observer for Discounted {
    fn observe(&mut self, event: &carrot_core::Event) {
        if let carrot_core::Event::Episode(st) = event {
            self.n += 1;
            let d = st.discounted_return - self.mean;
            self.mean += d / self.n as f64;
            self.m2 += d * (st.discounted_return - self.mean);
        }
    }
}

impl Discounted {
    fn ci95(&self) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        let n = self.n as f64;
        1.96 * (self.m2 / (n - 1.0)).sqrt() / n.sqrt()
    }
}

/// An α-vector policy run by a belief-tracking agent and valued exactly,
/// beside the bounds on the optimum.
#[derive(Debug, Clone)]
pub struct AlphaEvaluation {
    /// The rollouts' statistics.
    pub report: carrot_algos::evaluation::EvalReport,
    /// Half-width of the 95% confidence interval of the mean discounted return.
    pub discounted_ci95: f64,
    /// The rollouts' time limit.
    pub limit: Option<u32>,
    /// Where it came from.
    pub limit_source: crate::recipes::LimitSource,
    /// Whether the model has a goal.
    pub has_goal: bool,
    /// Percepts the tracked belief gave no probability (0 on the model's own percepts).
    pub surprises: u64,
    /// Vectors of the policy.
    pub vectors: usize,
    /// The policy's exact value at the start belief (infinite horizon), as an interval.
    pub value: carrot_algos::pomdp::PolicyValue,
    /// The belief solver's bounds on the optimum at the start belief.
    pub optimum: BeliefReport,
}

impl AlphaEvaluation {
    /// An upper bound on the policy's regret at the start belief.
    pub fn regret_at_most(&self) -> f64 {
        (self.optimum.upper - self.value.lower).max(0.0)
    }
    /// The evaluation as JSON: the rollouts' keys of `carrot eval` (`mean_return`, ...),
    /// `discounted_ci95`, `time_limit`, `observed` ("belief"), `alpha_vectors`, `surprises`,
    /// `policy_value_lower`/`policy_value_upper` (the exact value's interval, infinite
    /// horizon), `policy_nodes`, `policy_closed`, `optimal_lower`/`optimal_upper` (the
    /// solver's bounds), `optimal_method`, `optimal_termination`, `regret_at_most`.
    pub fn json(&self) -> Value {
        let mut v = crate::grading::eval_json(&self.report, self.has_goal);
        v["discounted_ci95"] = json!(self.discounted_ci95);
        v["time_limit"] = json!(self.limit);
        v["observed"] = json!("belief");
        v["alpha_vectors"] = json!(self.vectors);
        v["surprises"] = json!(self.surprises);
        v["policy_value_lower"] = json!(self.value.lower);
        v["policy_value_upper"] = json!(self.value.upper);
        v["policy_nodes"] = json!(self.value.nodes);
        v["policy_closed"] = json!(self.value.closed);
        v["optimal_lower"] = json!(self.optimum.lower);
        v["optimal_upper"] = json!(self.optimum.upper);
        v["optimal_method"] = json!(self.optimum.method.name());
        v["optimal_termination"] = json!(self.optimum.stop.name());
        v["regret_at_most"] = json!(self.regret_at_most());
        v
    }
    /// The exact value and the optimum's bounds, as the text report's closing lines.
    pub fn grade_text(&self) -> String {
        let mut out = String::new();
        let pv = &self.value;
        let how = if pv.closed {
            format!("the {} beliefs it reaches: its finite-state controller", pv.nodes)
        } else {
            format!("{} of the beliefs it reaches, the others bounded", pv.nodes)
        };
        let _ =
            writeln!(out, "\nExact value of the policy (infinite horizon, discount {}; {how})", self.optimum.discount);
        if pv.width() <= 1e-9 * pv.lower.abs().max(1.0) {
            let _ = writeln!(out, "  policy_value            {:.6}", pv.lower);
        } else {
            let _ = writeln!(out, "  policy_value            between {:.6} and {:.6}", pv.lower, pv.upper);
        }
        let _ = writeln!(
            out,
            "  optimal_value           between {:.6} and {:.6} ({}, {})",
            self.optimum.lower,
            self.optimum.upper,
            self.optimum.method.name(),
            self.optimum.stop.name()
        );
        let _ = writeln!(out, "  regret                  at most {:.6}", self.regret_at_most());
        if self.surprises > 0 {
            let _ = writeln!(
                out,
                "  {} percepts had no probability under the tracked belief (it was kept as it was)",
                self.surprises
            );
        }
        out
    }
}

/// The exact value at the start belief of the α-vector policy `alphas` on
/// `mdp` (a model with percepts), at discount `discount` (the model's when
/// `None`): [`carrot_algos::pomdp::alpha_policy_value`] with at most
/// [`carrot_algos::pomdp::DEFAULT_MAX_POLICY_ENTRIES`] belief entries.
pub fn alpha_value(
    mdp: &Mdp,
    alphas: &AlphaVectors,
    discount: Option<f64>,
    tolerance: f64,
) -> Result<carrot_algos::pomdp::PolicyValue, LabError> {
    let pomdp = Pomdp::new(mdp, discount)?;
    let set = AlphaSet::from_flat(alphas.states, alphas.values.clone(), alphas.actions.clone())?;
    Ok(carrot_algos::pomdp::alpha_policy_value(
        &pomdp,
        &set,
        carrot_algos::pomdp::DEFAULT_MAX_POLICY_ENTRIES,
        tolerance,
        &mut || false,
    )?)
}

/// Evaluate the α-vector policy `alphas` on `model`: rollouts of a
/// belief-tracking agent through the one episode loop (observing percepts,
/// under the time limit `carrot eval` uses), its exact value at the start
/// belief ([`carrot_algos::pomdp::alpha_policy_value`]), and a belief
/// solve's bounds on the optimum (`solve`'s settings). `observer` can stop
/// the rollouts (an interrupt: [`LabError::Interrupted`]).
pub fn evaluate_alphas<O: carrot_core::Observer>(
    model: &crate::Model,
    alphas: &AlphaVectors,
    opts: &crate::grading::EvalOptions,
    settings: &BeliefSettings,
    observer: &mut O,
) -> Result<AlphaEvaluation, LabError> {
    use carrot_algos::driver::{Budget as Episodes, Run};
    if opts.episodes == 0 {
        return Err(LabError::NoEvaluationEpisodes);
    }
    let mdp = &*model.mdp;
    let pomdp = Pomdp::new(mdp, settings.discount)?;
    let set = AlphaSet::from_flat(alphas.states, alphas.values.clone(), alphas.actions.clone())?;
    let mut agent = carrot_algos::pomdp::BeliefAgent::new(&pomdp, &set)?;
    let env = carrot_core::MdpEnv::new(mdp);
    let recipe = crate::recipes::recipe_for(&model.name, Some(mdp));
    let (limit, limit_source) = crate::recipes::time_limit(opts.time_limit, carrot_core::Env::spec(&env), &recipe);
    let goal = crate::grading::has_goal(Some(mdp));
    if limit.is_none() && !goal {
        return Err(LabError::NoTimeLimit);
    }
    let mut env = carrot_core::TimeLimit::with_limit(env, limit);
    let (mut a, mut e) = crate::options::rngs(opts.seed, opts.rng);
    let run = Run::new(Episodes::Episodes(opts.episodes))
        .observing(carrot_core::Observe::Percept)
        .discounted(pomdp.discount());
    let mut disc = Discounted::default();
    let mut both = (carrot_core::Also(&mut disc), carrot_core::Also(observer));
    let (report, done) = carrot_algos::evaluation::evaluate_agent(
        &mut env,
        &mut agent,
        &run,
        &mut a,
        &mut e,
        crate::grading::goal_rule(Some(mdp)),
        &mut both,
    )?;
    if done.stop == carrot_algos::driver::Stop::Observer {
        return Err(LabError::Interrupted { episodes: done.episodes, steps: done.steps, asked: vec![], kept: vec![] });
    }
    let surprises = agent.surprises();
    let value = carrot_algos::pomdp::alpha_policy_value(
        &pomdp,
        &set,
        carrot_algos::pomdp::DEFAULT_MAX_POLICY_ENTRIES,
        settings.tolerance,
        &mut || observer.should_stop(),
    )?;
    let optimum = solve(mdp, settings)?;
    Ok(AlphaEvaluation {
        report,
        discounted_ci95: disc.ci95(),
        limit,
        limit_source,
        has_goal: goal,
        surprises,
        vectors: set.len(),
        value,
        optimum,
    })
}
