//! `carrot eval`: run a Q-table's greedy policy and report the reward it
//! collects; on explicit models, also grade it exactly against the optimum.

use std::path::Path;

use carrot_algos::evaluation::evaluate;
use carrot_core::{Env, EnvSpec, Mdp, MdpEnv, Observe, QTable};

use crate::app::{EvalArgs, ObserveKind};
use crate::cmd::learn::{eval_json, eval_text};
use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::output;

/// Which terminating transitions reached a goal: on a grid, entering a `G`
/// cell; otherwise, terminating with a positive reward.
pub fn goal_rule(model: Option<&Mdp>) -> impl Fn(usize, f64) -> bool + '_ {
    move |s, r| match model.and_then(|m| m.layout()) {
        Some(l) => l.cell_state.iter().position(|&c| c == Some(s as u32)).is_some_and(|i| l.cells[i] == 'G'),
        None => r > 0.0,
    }
}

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
    let q = carrot_formats::qtable_io::read_qtable(Path::new(&qfile))?;
    let observe = match args.observe {
        ObserveKind::State => Observe::State,
        ObserveKind::Percept => Observe::Percept,
    };
    let loaded = envarg::load(env_spec.as_deref(), None, &args.env_opts)?;
    match loaded {
        Loaded::Model(m) => {
            let mut env = MdpEnv::new(&m);
            run_in(&mut env, Some(&m), &q, &qfile, observe, &args)
        }
        Loaded::Remote(mut r) => run_in(r.as_mut(), None, &q, &qfile, observe, &args),
    }
}

fn run_in<E: Env>(
    env: &mut E,
    model: Option<&Mdp>,
    q: &QTable,
    qfile: &str,
    observe: Observe,
    args: &EvalArgs,
) -> Result<()> {
    check_fit(q, env.spec(), observe, qfile)?;
    let (mut a, mut e) = envarg::rngs(args.seed, args.rng);
    let report = evaluate(env, q, observe, args.episodes, args.max_episode_steps, &mut a, &mut e, goal_rule(model))
        .map_err(|e| CliError::env(e.to_string()))?;
    if args.json {
        let v = eval_json(&report);
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    output::print(&format!("Greedy evaluation of {qfile}, {} episodes\n{}", report.episodes, eval_text(&report)))
}

/// Check that a Q-table fits an environment: its shape, and its names where
/// both have names. Says exactly what does not match.
pub fn check_fit(q: &QTable, spec: &EnvSpec, observe: Observe, qfile: &str) -> Result<()> {
    let mut problems = Vec::new();
    if q.actions() != spec.actions {
        problems.push(format!("it has {} actions, the environment has {}", q.actions(), spec.actions));
    }
    if let Some(n) = observe.count(spec) {
        if q.rows() != n {
            let what = if observe == Observe::Percept { "percepts" } else { "states" };
            problems.push(format!("it has {} rows, the environment has {n} {what}", q.rows()));
        }
    }
    let numbered = |names: &[String]| names.iter().enumerate().all(|(i, n)| *n == i.to_string());
    let env_rows = observe.names(spec);
    if problems.is_empty() && !numbered(q.row_names()) && !env_rows.is_empty() {
        for (i, (a, b)) in q.row_names().iter().zip(env_rows).enumerate() {
            if a != b {
                problems.push(format!("row {i} is named '{a}', the environment calls it '{b}'"));
            }
        }
    }
    if q.actions() == spec.actions && !numbered(q.action_names()) && !spec.action_names.is_empty() {
        for (i, (a, b)) in q.action_names().iter().zip(&spec.action_names).enumerate() {
            if a != b {
                problems.push(format!("action {i} is named '{a}', the environment calls it '{b}'"));
            }
        }
    }
    if problems.is_empty() {
        return Ok(());
    }
    let shown: Vec<_> = problems.iter().take(10).cloned().collect();
    let more = if problems.len() > 10 { format!("\n  ... and {} more", problems.len() - 10) } else { String::new() };
    Err(CliError::input(format!("{qfile} does not fit the environment:\n  {}{more}", shown.join("\n  "))))
}
