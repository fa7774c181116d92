//! `carrot eval`: run a Q-table's greedy policy and report the reward it
//! collects; on explicit models, also grade it exactly against the optimum.
//! Episodes last as long as `carrot learn`'s do: the environment's time
//! limit, else its recipe's.

use clap::Args;

use crate::flags::{choice, EnvOpts, ObserveKind, Seeding};

use std::path::Path;

use carrot_lab::delivery::{evaluate_drone, DeliveryGrade};
use carrot_lab::grading::{eval_text, evaluate_in, evaluate_with, grade_text, EvalOptions, Evaluation};
use carrot_lab::recipes::LimitSource;
use carrot_lab::Model;

use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::output;

pub fn run(args: EvalArgs) -> Result<()> {
    let remote = args.env_opts.env_cmd.is_some() || args.env_opts.env_tcp.is_some();
    let (env_spec, qfile) = match (remote, args.args.as_slice()) {
        (true, [q]) => (None, q.clone()),
        (false, [e, q]) => (Some(e.clone()), q.clone()),
        (true, _) => return Err(CliError::usage("with --env-cmd or --env-tcp, give only the Q-table file")),
        (false, _) => {
            return Err(CliError::usage("expected an environment and a Q-table file: carrot eval ENV Q-FILE"))
        }
    };
    if args.episodes == 0 {
        return Err(carrot_lab::LabError::NoEvaluationEpisodes.into());
    }
    let name = envarg::display_name(env_spec.as_deref(), "", &args.env_opts);
    let opts = EvalOptions {
        episodes: args.episodes,
        seed: args.seeding.seed,
        rng: args.seeding.rng,
        observe: args.observe,
        time_limit: args.env_opts.time_limit,
    };
    if Path::new(&qfile).extension().is_some_and(|e| e.eq_ignore_ascii_case("alpha")) {
        return eval_alphas(env_spec.as_deref(), name, &qfile, &opts, &args);
    }
    let q = carrot_lab::grading::read_policy_table(Path::new(&qfile))?;
    let loaded = envarg::load(env_spec.as_deref(), None, &args.env_opts)?;
    let (ev, delivery) = match loaded {
        Loaded::Model(m) => (evaluate_with(&Model { mdp: (*m).into(), name }, &q, &qfile, &opts)?, None),
        Loaded::Remote(mut r) => (evaluate_in(r.as_mut(), None, &name, &q, &qfile, &opts)?, None),
        Loaded::Simulator(mut s) => {
            let drone = s.drone().clone();
            let (ev, grade) = carrot_envs::with_sim!(s, env => evaluate_drone(env, &drone, &name, &q, &qfile, &opts))?;
            (ev, Some(grade))
        }
    };
    report(&ev, delivery.as_ref(), &qfile, &args)
}

/// An α-vector policy (`.alpha`) on a model with percepts: a belief-tracking agent.
fn eval_alphas(env: Option<&str>, name: String, file: &str, opts: &EvalOptions, args: &EvalArgs) -> Result<()> {
    let Some(env) = env else {
        return Err(CliError::usage("an .alpha policy tracks its belief in a model: give the model, not --env-cmd"));
    };
    let m = envarg::load_model(env, &args.env_opts)?;
    if m.num_percepts().is_none() {
        return Err(CliError::usage(format!(
            "{env}: an .alpha policy acts on beliefs, and the model has no percepts (it is fully observed)"
        )));
    }
    let vectors = carrot_formats::alpha::read_alpha(Path::new(file), m.num_states(), m.num_actions())?;
    let model = Model { mdp: m.into(), name };
    let settings = carrot_lab::pomdp::BeliefSettings {
        seconds: carrot_lab::pomdp::GRADE_SOLVE_SECONDS,
        ..carrot_lab::pomdp::BeliefSettings::default()
    };
    let ev = carrot_lab::pomdp::evaluate_alphas(&model, &vectors, opts, &settings, &mut ())?;
    if args.json {
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&ev.json()).unwrap_or_default()));
    }
    let whose = match ev.limit_source {
        LimitSource::Flag => "--time-limit",
        LimitSource::Environment => "the environment's time limit",
        LimitSource::Recipe => "the recipe's time limit; the environment has none",
    };
    let steps = ev.limit.map_or("no step limit".to_string(), |n| format!("at most {n} steps ({whose})"));
    let mut out = format!(
        "Belief-tracking evaluation of {file} ({} α-vectors: after each percept the belief is updated, the action is \
         the best vector's), {} episodes, {steps}\n{}",
        ev.vectors,
        ev.report.episodes,
        eval_text(&ev.report, ev.has_goal)
    );
    out.push_str(&format!("  discounted 95% interval ± {:.4}\n", ev.discounted_ci95));
    out.push_str(&ev.grade_text());
    output::print(&out)
}

fn report(ev: &Evaluation, delivery: Option<&DeliveryGrade>, qfile: &str, args: &EvalArgs) -> Result<()> {
    if args.json {
        let mut v = ev.json();
        if let Some(d) = delivery {
            v["delivery"] = d.json();
        }
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let whose = match ev.limit_source {
        LimitSource::Flag => "--time-limit",
        LimitSource::Environment => "the environment's time limit",
        LimitSource::Recipe => "the recipe's time limit; the environment has none",
    };
    let steps = ev.limit.map_or("no step limit".to_string(), |n| format!("at most {n} steps ({whose})"));
    let mut out = format!(
        "Greedy evaluation of {qfile}, {} episodes, {steps}\n{}",
        ev.report.episodes,
        eval_text(&ev.report, ev.has_goal)
    );
    if let Some(g) = &ev.grade {
        out.push_str(&grade_text(g));
    }
    if let Some(d) = delivery {
        out.push_str(&d.text());
    }
    if ev.observed == Some("state") {
        out.push_str(&format!("  note: {}\n", carrot_lab::grading::SAW_THE_STATE));
    }
    output::print(&out)
}

const EVAL_EXAMPLES: &str = "\
Examples:
  carrot eval delivery-grid q.csv
  carrot eval personality q.csv --episodes 10000 --seed 7 --json
  carrot eval --env-cmd \"python3 my_env.py\" q.csv
  carrot eval examples/tiger.POMDP tiger.alpha   (α-vectors of `carrot solve --alpha`)

The JSON object has the keys mean_return (undiscounted, \"the reward given\"), std_return, ci95
(half-width), mean_discounted_return, mean_length, goal_rate and episodes. On a drone simulator
(no model to grade against) it also reports, under `delivery`, the delivery, crash and battery-exhausted
rates and the battery used of the greedy policy and of the stated baseline over the same episodes: the
shortest route at the highest level that reaches the address, flown by a fixed rule (docs/drone.md).
The Q-table's state and action names must match the environment's. On a model with percepts, a
table over states is graded as the fully observed policy it is (the output says the state was
seen). A policy file ending in .alpha (pomdp-solve's α-vectors) is run by a belief-tracking agent:
the belief is updated after each percept and the action is the best vector's; beside the
rollouts (with discounted_ci95, the 95% half-width of the discounted return) come the policy's
exact value at the start belief (policy_value_lower/upper: the beliefs it reaches, evaluated
exactly when they are finitely many; see docs/pomdp.md) and a 10-second HSVI solve's bounds on
the optimum (optimal_lower/upper) with regret_at_most.";

/// `carrot eval`.
#[derive(Debug, Args)]
#[command(after_help = EVAL_EXAMPLES)]
pub struct EvalArgs {
    /// The environment, then the Q-table file (the environment is omitted with --env-cmd/--env-tcp).
    #[arg(value_name = "ENV Q-FILE", num_args = 1..=2, required = true)]
    pub args: Vec<String>,
    #[command(flatten)]
    pub env_opts: EnvOpts,
    /// Number of episodes.
    #[arg(long, value_name = "N", default_value_t = carrot_lab::grading::DEFAULT_EVAL_RUN_EPISODES)]
    pub episodes: u64,
    /// Observe states or percepts (must match how the table was learned).
    #[arg(long, value_parser = choice(ObserveKind::ALL), default_value_t)]
    pub observe: ObserveKind,
    #[command(flatten)]
    pub seeding: Seeding,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}
