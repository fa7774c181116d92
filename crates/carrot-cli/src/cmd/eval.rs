//! `carrot eval`: run a Q-table's greedy policy and report the reward it
//! collects; on explicit models, also grade it exactly against the optimum.
//! Episodes last as long as `carrot learn`'s do: the environment's time
//! limit, else its recipe's.

use std::path::Path;

use carrot_core::{Env, Mdp, MdpEnv, Observe, QTable, TimeLimit};

use crate::app::{EvalArgs, ObserveKind};
use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::grading::{
    add_grade_json, check_fit, eval_json, eval_text, exact_grade, grade_text, greedy_evaluation, has_goal,
};
use crate::output;
use crate::recipes::{recipe_for, time_limit, LimitSource};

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
        return Err(CliError::usage("--episodes must be at least 1"));
    }
    let q = crate::cmd::read_policy_table(Path::new(&qfile))?;
    let observe = match args.observe {
        ObserveKind::State => Observe::State,
        ObserveKind::Percept => Observe::Percept,
    };
    let name = envarg::display_name(env_spec.as_deref(), "", &args.env_opts);
    let loaded = envarg::load(env_spec.as_deref(), None, &args.env_opts)?;
    match loaded {
        Loaded::Model(m) => run_in(MdpEnv::new(&m), Some(&m), &name, &q, &qfile, observe, &args),
        Loaded::Remote(mut r) => run_in(r.as_mut(), None, &name, &q, &qfile, observe, &args),
    }
}

fn run_in<E: Env>(
    env: E,
    model: Option<&Mdp>,
    name: &str,
    q: &QTable,
    qfile: &str,
    observe: Observe,
    args: &EvalArgs,
) -> Result<()> {
    check_fit(q, env.spec(), observe, qfile)?;
    let (limit, source) = time_limit(args.env_opts.time_limit, env.spec(), &recipe_for(name, model));
    if limit.is_none() && !has_goal(model) {
        return Err(CliError::usage(
            "this model has no terminal state, so an episode without a time limit never ends: give --time-limit N",
        ));
    }
    let mut env = TimeLimit::with_limit(env, limit);
    let (mut a, mut e) = args.seeding.streams(0);
    let report = greedy_evaluation(&mut env, model, q, observe, args.episodes, (&mut a, &mut e))?;
    // Exact grading: only for explicit models, with a table keyed on states.
    let grade = match model {
        Some(m) if observe == Observe::State && q.rows() == m.num_states() => Some(exact_grade(m, q)),
        _ => None,
    };
    let goal = has_goal(model);
    if args.json {
        let mut v = eval_json(&report, goal);
        v["time_limit"] = serde_json::json!(limit);
        if let Some((horizon, discount, g)) = &grade {
            add_grade_json(&mut v, *horizon, *discount, g);
        }
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let whose = match source {
        LimitSource::Flag => "--time-limit",
        LimitSource::Environment => "the environment's time limit",
        LimitSource::Recipe => "the recipe's time limit; the environment has none",
    };
    let steps = limit.map_or("no step limit".to_string(), |n| format!("at most {n} steps ({whose})"));
    let mut out =
        format!("Greedy evaluation of {qfile}, {} episodes, {steps}\n{}", report.episodes, eval_text(&report, goal));
    if let Some((horizon, discount, g)) = &grade {
        out.push_str(&grade_text(*horizon, *discount, g));
    }
    output::print(&out)
}
