//! `carrot learn`: Q-learning, then the table, the policy and its grade.

use std::fmt::Write;
use std::time::Instant;

use carrot_algos::evaluation::{evaluate, EvalReport};
use carrot_algos::learners::{Budget, DecayPer, LearnError, LearnOutcome, QLearning};
use carrot_core::{Env, Mdp, MdpEnv, Observe, Schedule};
use serde_json::{json, Map, Value};

use crate::app::{DecayPerKind, LearnArgs, ObserveKind, ProgressKind};
use crate::cmd::eval;
use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::output::{self, Progress};
use crate::recipes::recipe_for;

const DEFAULT_ENV: &str = "delivery-grid";

pub fn run(args: LearnArgs) -> Result<()> {
    if args.from.is_some() {
        return crate::cmd::offline::run(&args);
    }
    let name = envarg::display_name(args.env.as_deref(), DEFAULT_ENV, &args.env_opts);
    let recipe = recipe_for(&name);
    let loaded = envarg::load(args.env.as_deref(), Some(DEFAULT_ENV), &args.env_opts)?;
    let observe = match args.observe {
        ObserveKind::State => Observe::State,
        ObserveKind::Percept => Observe::Percept,
    };
    if args.episodes == Some(0) || args.steps == Some(0) {
        return Err(CliError::usage("--episodes and --steps must be at least 1"));
    }
    if let Some(p) = &args.out {
        crate::error::written(carrot_formats::qtable_io::table_format(p))?;
    }
    let budget = match (args.steps, args.episodes) {
        (Some(s), _) => Budget::Steps(s),
        (None, Some(e)) => Budget::Episodes(e),
        (None, None) => Budget::Episodes(recipe.episodes),
    };
    let mut learner = QLearning {
        learning_rate: args.alpha.unwrap_or(recipe.alpha),
        discount: args.gamma.or(recipe.gamma),
        epsilon: Schedule {
            start: args.epsilon.unwrap_or(recipe.epsilon.start),
            min: args.epsilon_min.unwrap_or(recipe.epsilon.min),
            decay: args.epsilon_decay.unwrap_or(recipe.epsilon.decay),
        },
        decay_per: match args.decay_per {
            Some(DecayPerKind::Step) => DecayPer::Step,
            _ => DecayPer::Episode,
        },
        initial_q: args.initial_q,
        budget,
        max_episode_steps: Some(args.max_episode_steps.unwrap_or(recipe.max_episode_steps)),
        observe,
        script: Vec::new(),
    };
    match loaded {
        Loaded::Model(m) => {
            let mut env = MdpEnv::new(&m);
            run_in(&mut env, Some(&m), &mut learner, &args, &name)
        }
        Loaded::Remote(mut r) => run_in(r.as_mut(), None, &mut learner, &args, &name),
    }
}

fn run_in<E: Env>(
    env: &mut E,
    model: Option<&Mdp>,
    learner: &mut QLearning,
    args: &LearnArgs,
    name: &str,
) -> Result<()> {
    let spec = env.spec().clone();
    learner.script = envarg::parse_actions(&args.first_actions, &spec.action_names, spec.actions)?;
    let gamma = learner.discount.unwrap_or(spec.discount);
    let (mut agent_rng, mut env_rng) = args.seeding.streams(0);
    let total = match learner.budget {
        Budget::Episodes(n) => Some(n),
        Budget::Steps(_) => None,
    };
    let progress_kind =
        if args.json && args.progress == ProgressKind::Auto { ProgressKind::None } else { args.progress };
    let mut progress = Progress::new(progress_kind, total, "episodes");
    let started = Instant::now();
    let result = learner.learn(env, None, &mut agent_rng, &mut env_rng, &mut progress);
    progress.finish();
    let secs = started.elapsed().as_secs_f64();
    let outcome = match result {
        Ok(o) => o,
        Err(LearnError::Env { episode, step, source, partial }) => {
            let msg = format!("environment failed during episode {episode}, step {step}: {source}");
            if let (Some(path), true, Some(q)) = (&args.out, args.keep_partial, partial) {
                let meta = metadata(name, learner, args, gamma, None);
                crate::error::written(carrot_formats::qtable_io::write_qtable(path, &q, &meta))?;
                eprintln!("warning: the run failed; wrote the partial Q-table to {} (--keep-partial)", path.display());
            }
            return Err(CliError::env(msg));
        }
        Err(e) => return Err(CliError::usage(e.to_string())),
    };
    let meta = metadata(name, learner, args, gamma, Some(&outcome));
    if let Some(path) = &args.out {
        crate::error::written(carrot_formats::qtable_io::write_qtable(path, &outcome.q, &meta))?;
    }
    let evaluation = if args.eval_episodes > 0 {
        let (mut a, mut e) = args.seeding.streams(1);
        let is_goal = crate::cmd::eval::goal_rule(model);
        Some(
            evaluate(env, &outcome.q, learner.observe, args.eval_episodes, 10_000, &mut a, &mut e, is_goal)
                .map_err(|e| CliError::env(e.to_string()))?,
        )
    } else {
        None
    };
    // Beside the optimum, exactly, when the environment is an explicit model.
    // A grade that cannot be computed is reported as data, as `carrot eval` does.
    let grade = match model {
        Some(m) if learner.observe == Observe::State => Some(eval::exact_grade(m, &outcome.q)),
        _ => None,
    };
    if args.json {
        let mut v = Value::Object(meta);
        v["evaluation"] = evaluation.as_ref().map_or(Value::Null, eval_json);
        v["grade"] = grade.as_ref().map_or(Value::Null, |(horizon, discount, g)| {
            let mut obj = json!({});
            eval::add_grade_json(&mut obj, *horizon, *discount, g);
            obj
        });
        v["seconds"] = json!(secs);
        if let Some(p) = &args.out {
            v["out"] = json!(p.display().to_string());
        }
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let mut out = String::new();
    let steps_per_sec = if secs > 0.0 { outcome.steps as f64 / secs } else { f64::INFINITY };
    let _ = writeln!(
        out,
        "carrot learn {name}: Q-learning, {} episodes, {} steps in {secs:.2} s ({steps_per_sec:.0} steps/s)",
        outcome.episodes, outcome.steps
    );
    let e = learner.epsilon;
    let per = if learner.decay_per == DecayPer::Step { "step" } else { "episode" };
    let _ = writeln!(
        out,
        "recipe: alpha {}, gamma {gamma}, epsilon max({}, {} * {}^t) per {per}, Q0 {}, seed {}",
        learner.learning_rate, e.min, e.start, e.decay, learner.initial_q, args.seeding.seed
    );
    let _ = writeln!(out, "\nQ-table");
    out.push_str(&carrot_report::qtable(&outcome.q, 3));
    let _ = writeln!(out, "\nGreedy policy");
    out.push_str(&crate::cmd::show::policy_text(&outcome.q, model, learner.observe));
    let _ = writeln!(
        out,
        "\nReturn per episode: {}  (last 100: mean {:.3})",
        carrot_report::sparkline(&outcome.returns, 60),
        mean_last(&outcome.returns, 100)
    );
    if let Some(ev) = &evaluation {
        let _ = writeln!(out, "\nGreedy evaluation, {} episodes", ev.episodes);
        out.push_str(&eval_text(ev));
    }
    if let Some((horizon, discount, g)) = &grade {
        out.push_str(&eval::grade_text(*horizon, *discount, g));
    }
    if let Some(p) = &args.out {
        let _ = writeln!(out, "\nwrote {}", p.display());
    }
    output::print(&out)
}

fn mean_last(v: &[f64], n: usize) -> f64 {
    let tail = &v[v.len().saturating_sub(n)..];
    if tail.is_empty() {
        0.0
    } else {
        tail.iter().sum::<f64>() / tail.len() as f64
    }
}

fn metadata(name: &str, l: &QLearning, args: &LearnArgs, gamma: f64, o: Option<&LearnOutcome>) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("carrot_version".into(), json!(env!("CARGO_PKG_VERSION")));
    m.insert("env".into(), json!(name));
    m.insert("algorithm".into(), json!("q-learning"));
    m.insert(
        "hyperparameters".into(),
        json!({
            "alpha": l.learning_rate, "gamma": gamma,
            "epsilon": l.epsilon.start, "epsilon_min": l.epsilon.min, "epsilon_decay": l.epsilon.decay,
            "decay_per": if l.decay_per == DecayPer::Step { "step" } else { "episode" },
            "initial_q": l.initial_q,
            "budget": match l.budget { Budget::Episodes(n) => json!({"episodes": n}), Budget::Steps(n) => json!({"steps": n}) },
            "max_episode_steps": l.max_episode_steps,
            "observe": if l.observe == Observe::Percept { "percept" } else { "state" },
            "rng": format!("{:?}", args.seeding.rng).to_lowercase(),
        }),
    );
    m.insert("seed".into(), json!(args.seeding.seed));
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

/// The evaluation report as JSON, under its documented keys.
pub fn eval_json(r: &EvalReport) -> Value {
    json!({
        "mean_return": r.mean_return, "std_return": r.std_return, "ci95": r.ci95,
        "mean_discounted_return": r.mean_discounted_return, "mean_length": r.mean_length,
        "goal_rate": r.goal_rate, "episodes": r.episodes,
    })
}

/// The evaluation report as text.
pub fn eval_text(r: &EvalReport) -> String {
    format!(
        "  mean_return             {:.4} ± {:.4} (95%)\n  std_return              {:.4}\n  mean_discounted_return  {:.4}\n  mean_length             {:.2}\n  goal_rate               {:.4}\n",
        r.mean_return, r.ci95, r.std_return, r.mean_discounted_return, r.mean_length, r.goal_rate
    )
}
