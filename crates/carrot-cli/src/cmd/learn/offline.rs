//! `carrot learn --from LOG`: learn from a logged training set (`carrot
//! sample` writes one) instead of running the environment.
//!
//! * `--offline batch` replays the log with the Q-learning update, sweep
//!   after sweep, until the largest change of a sweep is below 1e-9 (or the
//!   sweep budget runs out). On a log whose pairs each have one logged
//!   outcome the learning rate is constant; otherwise it is α/k in sweep k,
//!   which averages the outcomes instead of chasing the last one.
//! * `--offline model` is certainty equivalence: the maximum-likelihood
//!   model from the counts, solved by value iteration.
//!
//! Both report coverage: the (state, action) pairs the log never shows.
//! When ENV is given it supplies the names, the discount and the shape, and
//! the learned greedy policy is evaluated in it (and, for an explicit model,
//! graded exactly against the optimum). Without ENV the shape is the log's
//! (largest index + 1) and γ is 0.9 unless `--gamma` says otherwise.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

use carrot_algos::learners::offline::{batch_q_learning, certainty_equivalence, infer_shape, BatchConfig, Coverage};
use carrot_algos::planners::{evaluate_exact, start_value, value_iteration, ValueIteration};
use carrot_core::{Env, EnvSpec, Mdp, MdpEnv, Observe, QTable, TabularPolicy, Transition};
use serde_json::{json, Map, Value};

use super::LearnArgs;
use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::flags::ObserveKind;
use crate::output;
use carrot_lab::grading::{eval_json, eval_text};
use carrot_lab::recipes::recipe_for;

/// How to learn from a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum OfflineMethod {
    /// Batch Q-learning: replay the log until the Q-values stop changing.
    #[default]
    Batch,
    /// Certainty equivalence: the maximum-likelihood model from the counts, then value iteration.
    Model,
}

/// The discount when neither an environment nor `--gamma` gives one.
const DEFAULT_GAMMA: f64 = 0.9;
/// Batch Q-learning stops when a sweep changes no value by this much.
const TOLERANCE: f64 = 1e-9;
/// Budget of single updates for batch Q-learning (sweeps x rows).
const UPDATE_BUDGET: usize = 50_000_000;
/// How many unseen pairs are named in the report.
const SHOWN_UNSEEN: usize = 8;

/// `carrot learn [ENV] --from LOG [--offline batch|model]`.
pub fn run(args: &LearnArgs) -> Result<()> {
    let Some(log_path) = args.from.as_deref() else {
        return Err(CliError::usage("offline learning needs a training set: --from FILE"));
    };
    if args.observe == ObserveKind::Percept {
        return Err(CliError::usage("offline learning keys its table on the logged states: drop --observe percept"));
    }
    let log = carrot_formats::transitions::read_transitions(log_path)?;
    if log.is_empty() {
        return Err(CliError::input(format!("{}: the training set has no transitions", log_path.display())));
    }
    let opts = &args.env_opts;
    let has_env = args.env.is_some() || opts.env_cmd.is_some() || opts.env_tcp.is_some();
    if !has_env {
        return learn_from(&log, None::<&mut MdpEnv<'_>>, None, args, log_path, None);
    }
    let name = envarg::display_name(args.env.as_deref(), "", opts);
    match envarg::load(args.env.as_deref(), None, opts)? {
        Loaded::Model(m) => {
            let mut env = MdpEnv::new(&m);
            learn_from(&log, Some(&mut env), Some(&m), args, log_path, Some(&name))
        }
        Loaded::Remote(mut r) => learn_from(&log, Some(r.as_mut()), None, args, log_path, Some(&name)),
        Loaded::Simulator(mut s) => {
            carrot_envs::with_sim!(s, env => learn_from(&log, Some(env), None, args, log_path, Some(&name)))
        }
    }
}

/// What the chosen method produced.
struct Learned {
    q: QTable,
    coverage: Coverage,
    algorithm: &'static str,
    hyper: Value,
    stats: Value,
    summary: String,
}

fn learn_from<E: Env>(
    log: &[Transition],
    env: Option<&mut E>,
    model: Option<&Mdp>,
    args: &LearnArgs,
    log_path: &Path,
    name: Option<&str>,
) -> Result<()> {
    let file = log_path.display().to_string();
    let spec = match &env {
        Some(e) => e.spec().clone(),
        None => {
            let (states, actions) = infer_shape(log);
            EnvSpec {
                states: Some(states),
                actions,
                percepts: None,
                state_names: Vec::new().into(),
                action_names: Vec::new().into(),
                percept_names: Vec::new().into(),
                discount: DEFAULT_GAMMA,
                max_steps: None,
            }
        }
    };
    let gamma = args.learner.gamma.or(name.and_then(|n| recipe_for(n, model).gamma)).unwrap_or(spec.discount);
    let started = Instant::now();
    let learned = match args.offline {
        OfflineMethod::Batch => batch(log, &spec, gamma, args, &file)?,
        OfflineMethod::Model => model_based(log, &spec, gamma, &file)?,
    };
    let secs = started.elapsed().as_secs_f64();
    let q = &learned.q;
    let state_name = |s: usize| q.row_names().get(s).cloned().unwrap_or_else(|| s.to_string());
    let action_name = |a: usize| q.action_names().get(a).cloned().unwrap_or_else(|| a.to_string());
    let cov = &learned.coverage;
    let missing = cov.unseen_that_matter();
    let pair_names: Vec<String> =
        missing.iter().take(SHOWN_UNSEEN).map(|&(s, a)| format!("{}/{}", state_name(s), action_name(a))).collect();
    let end_only: Vec<String> = cov.end_only.iter().map(|&s| state_name(s)).collect();
    let episodes = log.iter().map(|t| t.episode).collect::<std::collections::BTreeSet<_>>().len();
    let coverage_json = json!({
        "pairs": cov.counts.len(), "seen": cov.seen(), "unseen": missing.len(),
        "unseen_first": pair_names, "end_only_states": end_only,
    });

    let mut meta = Map::new();
    meta.insert("carrot_version".into(), json!(env!("CARGO_PKG_VERSION")));
    meta.insert("env".into(), name.map_or(Value::Null, |n| json!(n)));
    meta.insert("algorithm".into(), json!(learned.algorithm));
    meta.insert("log".into(), json!(file));
    meta.insert("hyperparameters".into(), learned.hyper.clone());
    meta.insert("stats".into(), learned.stats.clone());
    meta.insert("coverage".into(), coverage_json);
    if let Some(path) = &args.out {
        crate::error::written(carrot_formats::qtable_io::write_qtable(path, q, &meta))?;
    }

    let evaluation = match env {
        Some(e) if args.eval_episodes > 0 && spec.states.is_some() => {
            carrot_lab::grading::check_fit(q, e.spec(), Observe::State, "the learned Q-table")?;
            let (mut a, mut r) = args.seeding.streams(1);
            let recipe = recipe_for(name.unwrap_or(""), model);
            let (limit, _) = carrot_lab::recipes::time_limit(args.env_opts.time_limit, e.spec(), &recipe);
            let mut timed = carrot_core::TimeLimit::with_limit(e, limit);
            Some(carrot_lab::grading::greedy_evaluation(
                &mut timed,
                model,
                q,
                Observe::State,
                args.eval_episodes,
                (&mut a, &mut r),
            )?)
        }
        _ => None,
    };
    let grade = match model {
        Some(m) => Some(grade(m, q, gamma)?),
        None => None,
    };

    if args.json {
        let mut v = Value::Object(meta);
        v["evaluation"] =
            evaluation.as_ref().map_or(Value::Null, |e| eval_json(e, carrot_lab::grading::has_goal(model)));
        v["grade"] = grade.as_ref().map_or(Value::Null, Grade::json);
        v["seconds"] = json!(secs);
        if let Some(p) = &args.out {
            v["out"] = json!(p.display().to_string());
        }
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let mut out = String::new();
    let env_name = name.unwrap_or("(the log's shape)");
    let _ = writeln!(
        out,
        "carrot learn {env_name} --from {file}: {}, {} transitions in {episodes} episodes, {secs:.2} s",
        learned.algorithm,
        log.len()
    );
    let _ = writeln!(out, "{}", learned.summary);
    let default_note =
        if args.learner.gamma.is_none() && name.is_none() { " (default: no environment given)" } else { "" };
    let _ = writeln!(out, "gamma {gamma}{default_note}");
    let _ = write!(out, "coverage: {} of {} state-action pairs seen", cov.seen(), cov.counts.len());
    if missing.is_empty() {
        let _ = writeln!(out, "; every pair that matters was seen");
    } else {
        let more = if missing.len() > SHOWN_UNSEEN {
            format!(", ... and {} more", missing.len() - SHOWN_UNSEEN)
        } else {
            String::new()
        };
        let names: Vec<String> =
            missing.iter().take(SHOWN_UNSEEN).map(|&(s, a)| format!("{}/{}", state_name(s), action_name(a))).collect();
        let _ = writeln!(out, "; {} never seen: {}{more}", missing.len(), names.join(", "));
    }
    if !end_only.is_empty() {
        let _ = writeln!(out, "  (the log only ends episodes in {}: nothing to see there)", end_only.join(", "));
    }
    let _ = writeln!(out, "\nQ-table");
    out.push_str(&carrot_report::qtable(q, 3));
    let _ = writeln!(out, "\nGreedy policy");
    out.push_str(&carrot_report::greedy_policy(q, model, Observe::State));
    if let Some(g) = &grade {
        let _ = writeln!(out, "\nExact grade (gamma {gamma})");
        out.push_str(&g.text());
    }
    if let Some(ev) = &evaluation {
        let _ = writeln!(out, "\nGreedy evaluation, {} episodes", ev.episodes);
        out.push_str(&eval_text(ev, carrot_lab::grading::has_goal(model)));
    }
    if let Some(p) = &args.out {
        let _ = writeln!(out, "\nwrote {}", p.display());
    }
    output::print(&out)
}

/// Whether every logged (state, action) pair has a single logged outcome.
fn deterministic(log: &[Transition]) -> bool {
    let mut seen: BTreeMap<(usize, usize), (usize, u64, bool)> = BTreeMap::new();
    log.iter().all(|t| {
        let outcome = (t.next_state, t.reward.to_bits(), t.terminated);
        *seen.entry((t.state, t.action)).or_insert(outcome) == outcome
    })
}

fn batch(log: &[Transition], spec: &EnvSpec, gamma: f64, args: &LearnArgs, file: &str) -> Result<Learned> {
    let harmonic = !deterministic(log);
    let config = BatchConfig {
        alpha: match args.learner.alpha.as_deref() {
            None => BatchConfig::default().alpha,
            Some(t) => t.trim().parse::<f64>().map_err(|_| {
                CliError::usage(format!(
                    "--alpha with --from takes a number (batch Q-learning has a constant rate), found '{t}'"
                ))
            })?,
        },
        gamma: Some(gamma),
        tolerance: TOLERANCE,
        max_sweeps: (UPDATE_BUDGET / log.len().max(1)).clamp(100, 100_000),
        initial: args.learner.initial_q.unwrap_or(0.0),
        harmonic,
    };
    let o = batch_q_learning(log, spec, &config).map_err(|e| CliError::invalid_file(file, e))?;
    let rate = if harmonic {
        format!("alpha {}/k in sweep k (the log is stochastic)", config.alpha)
    } else {
        format!("alpha {}", config.alpha)
    };
    let summary = if o.converged {
        format!(
            "batch Q-learning: {rate}; converged after {} sweeps (last change {:.2e} < {TOLERANCE:e})",
            o.sweeps, o.last_change
        )
    } else {
        eprintln!(
            "warning: batch Q-learning did not converge within {} sweeps (last change {:.2e}); try --offline model",
            o.sweeps, o.last_change
        );
        format!(
            "batch Q-learning: {rate}; stopped after {} sweeps, last change {:.2e} (not converged)",
            o.sweeps, o.last_change
        )
    };
    Ok(Learned {
        q: o.q,
        coverage: o.coverage,
        algorithm: "batch-q-learning",
        hyper: json!({
            "alpha": config.alpha, "harmonic": harmonic, "gamma": gamma, "tolerance": TOLERANCE,
            "max_sweeps": config.max_sweeps, "initial_q": config.initial,
        }),
        stats: json!({"transitions": log.len(), "sweeps": o.sweeps, "converged": o.converged, "last_change": o.last_change}),
        summary,
    })
}

fn model_based(log: &[Transition], spec: &EnvSpec, gamma: f64, file: &str) -> Result<Learned> {
    let ce = certainty_equivalence(log, spec, Some(gamma)).map_err(|e| CliError::invalid_file(file, e))?;
    let settings = ValueIteration::default();
    let sol = value_iteration(&ce.mdp, &settings)
        .map_err(|e| CliError::plan("value iteration on the maximum-likelihood model", e))?;
    let summary = format!(
        "certainty equivalence: the maximum-likelihood model ({} states, {} actions), value iteration: {} sweeps, residual {:.2e}",
        ce.mdp.num_states(),
        ce.mdp.num_actions(),
        sol.iterations,
        sol.residual
    );
    Ok(Learned {
        q: sol.q,
        coverage: ce.coverage,
        algorithm: "certainty-equivalence",
        hyper: json!({"gamma": gamma, "planner": "value-iteration", "tolerance": settings.tolerance}),
        stats: json!({"transitions": log.len(), "iterations": sol.iterations, "residual": sol.residual}),
        summary,
    })
}

/// The greedy policy's exact value from the start against the optimum.
struct Grade {
    policy_value: f64,
    optimal_value: f64,
}

impl Grade {
    fn regret(&self) -> f64 {
        self.optimal_value - self.policy_value
    }
    fn optimal(&self) -> bool {
        self.regret() <= 1e-6 * self.optimal_value.abs().max(1.0)
    }
    fn json(&self) -> Value {
        json!({"policy_value": self.policy_value, "optimal_value": self.optimal_value,
               "regret": self.regret(), "optimal": self.optimal()})
    }
    fn text(&self) -> String {
        format!(
            "  policy_value   {:.4}  (the greedy policy's value from the start)\n  optimal_value  {:.4}\n  regret         {:.4}{}\n",
            self.policy_value,
            self.optimal_value,
            self.regret(),
            if self.optimal() { "  (optimal)" } else { "" }
        )
    }
}

fn grade(m: &Mdp, q: &QTable, gamma: f64) -> Result<Grade> {
    if q.rows() != m.num_states() || q.actions() != m.num_actions() {
        return Err(CliError::input(format!(
            "the learned table is {}x{}, the environment {}x{}",
            q.rows(),
            q.actions(),
            m.num_states(),
            m.num_actions()
        )));
    }
    let plan_err = |e: carrot_algos::planners::PlanError| CliError::plan("grading", e);
    let vi = ValueIteration { discount: Some(gamma), ..ValueIteration::default() };
    let best = value_iteration(m, &vi).map_err(plan_err)?;
    let policy = TabularPolicy((0..q.rows()).map(|s| q.greedy_first(s)).collect());
    let value = evaluate_exact(m, &policy, Some(gamma)).map_err(plan_err)?;
    Ok(Grade { policy_value: start_value(m, &value.values), optimal_value: best.start_value(m) })
}
