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
    let q = carrot_lab::grading::read_policy_table(Path::new(&qfile))?;
    let name = envarg::display_name(env_spec.as_deref(), "", &args.env_opts);
    let loaded = envarg::load(env_spec.as_deref(), None, &args.env_opts)?;
    let opts = EvalOptions {
        episodes: args.episodes,
        seed: args.seeding.seed,
        rng: args.seeding.rng,
        observe: args.observe,
        time_limit: args.env_opts.time_limit,
    };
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
    output::print(&out)
}

const EVAL_EXAMPLES: &str = "\
Examples:
  carrot eval delivery-grid q.csv
  carrot eval personality q.csv --episodes 10000 --seed 7 --json
  carrot eval --env-cmd \"python3 my_env.py\" q.csv

The JSON object has the keys mean_return (undiscounted, \"the reward given\"), std_return, ci95
(half-width), mean_discounted_return, mean_length, goal_rate and episodes. On a drone simulator
(no model to grade against) it also reports, under `delivery`, the delivery, crash and battery-exhausted
rates and the battery used of the greedy policy and of the stated baseline over the same episodes: the
shortest route at the highest level that reaches the address, flown by a fixed rule (docs/drone.md).
The Q-table's state and action names must match the environment's.";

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
