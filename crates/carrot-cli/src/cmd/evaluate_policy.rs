//! `carrot evaluate-policy`: the exact value of a policy from every state,
//! with no sampling.
//!
//! The policy comes from a policy file (state names to action names, as
//! `carrot solve --policy` writes), a stochastic policy file (a probability
//! per state and action, such as Sutton & Barto's uniform random policy), a
//! time-dependent policy file (one column per time step), or a Q-table whose
//! greedy policy is evaluated with ties uniform (the exact counterpart of
//! breaking them at random).
//!
//! The file is read, and its kind told, by [`carrot_formats::policy_io`],
//! whose documentation gives the shapes of stochastic policy files.

use std::fmt::Write as _;
use std::path::PathBuf;

use carrot_algos::planners::{evaluate_exact, evaluate_finite_horizon, evaluate_timed, start_value, PolicyRef};
use carrot_core::Mdp;
use carrot_lab::policy::{load_policy, LoadedPolicy};
use serde_json::{json, Value};

use crate::envarg;
use crate::error::{CliError, Result};
use crate::flags::ModelOpts;
use crate::horizon::{parse_horizon, HorizonArg};
use crate::output;
use carrot_lab::grading::finite;

const EXAMPLES: &str = "\
Examples:
  carrot solve delivery-grid --policy policy.csv && carrot evaluate-policy delivery-grid policy.csv
  carrot evaluate-policy delivery-grid q.csv --json          a Q-table's greedy policy, ties uniform
  carrot evaluate-policy FrozenLake-v1 policy.json            within its 100-step time limit
  carrot evaluate-policy FrozenLake-v1 policy.json --horizon none
  carrot solve FrozenLake-v1 --horizon 100 --policy timed.csv && carrot evaluate-policy FrozenLake-v1 timed.csv

The file is read by its extension and content: a policy (CSV `state,action` or JSON {\"state\":
\"action\"}; every non-terminal state needs an action, named or numbered), a stochastic policy
(CSV with a row per state `state,P(up),P(down),...`, CSV with a row per pair
`state,action,probability`, or JSON {\"state\": {\"action\": probability}}; each state's
probabilities sum to 1; Sutton & Barto's uniform random policy on examples/sb-gridworld.grid is
the header `state,P(up),P(down),P(left),P(right)` and rows `1,0.25,0.25,0.25,0.25` to `14,...`), a
time-dependent policy (CSV `state,t0,t1,...` or JSON {\"state\": [\"action at t0\", ...]}, as
`carrot solve --horizon` writes), or a Q-table (.csv, .json with a \"q\" key, .npy). Values are
exact: a linear solve for an infinite horizon, H backups under a horizon H. The default horizon is
the environment's time limit (none if it has none), as `carrot eval` and `carrot grade` grade.
Values are reported in the model's reward convention: V when rewards are paid on entering a state,
Russell & Norvig's U(s) = R(s) + γ V(s) when the model declares `reward_paid: for_being_in`. The
JSON object has start_value, horizon, discount, reward_paid, states and values.";

/// `carrot evaluate-policy`.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct EvaluatePolicyArgs {
    /// The environment (an explicit model).
    #[arg(value_name = "ENV")]
    pub env: String,
    /// The policy file or Q-table file.
    #[arg(value_name = "POLICY-OR-Q-FILE")]
    pub file: PathBuf,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// Evaluate over the first H steps (`none`: infinite horizon) [default: the environment's time limit].
    #[arg(long, value_name = "H", value_parser = parse_horizon)]
    pub horizon: Option<HorizonArg>,
    /// Discount γ in [0, 1] [default: the environment's].
    #[arg(long, visible_alias = "gamma", value_name = "G", allow_negative_numbers = true)]
    pub discount: Option<f64>,
    /// Write the values here (.csv `state,value`, .json or .npy).
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Digits after the decimal point.
    #[arg(long, default_value_t = 4)]
    pub precision: usize,
}

pub fn run(args: EvaluatePolicyArgs) -> Result<()> {
    if let Some(path) = &args.out {
        carrot_formats::atomic::check_outputs(&[("--out", path)])?;
    }
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let policy = load_policy(&m, &args.file)?;
    let horizon = args.horizon.unwrap_or(HorizonArg::Limit).resolve(&m);
    let values = match (&policy, horizon) {
        (LoadedPolicy::Timed(t), Some(h)) => evaluate_timed(&m, t, h, args.discount),
        (LoadedPolicy::Timed(t), None) => {
            return Err(CliError::usage(format!(
                "{} is a time-dependent policy ({} steps): give --horizon H (the environment has no time limit)",
                args.file.display(),
                t.0.len()
            )))
        }
        (LoadedPolicy::Deterministic(p), h) => evaluate(&m, p.into(), h, args.discount),
        (LoadedPolicy::Greedy(p) | LoadedPolicy::Stochastic(p), h) => evaluate(&m, p.into(), h, args.discount),
    }
    .map_err(|e| CliError::plan(format!("{}: {}", args.env, args.file.display()), e))?;
    let discount = args.discount.unwrap_or(m.discount());
    // in the model's own convention: U = R + γV when rewards are paid for being in a state
    let values = m.values_in_convention(discount, &values);
    let start = start_value(&m, &values);
    let mut meta = serde_json::Map::new();
    meta.insert("env".into(), json!(args.env));
    meta.insert("file".into(), json!(args.file.display().to_string()));
    meta.insert("policy".into(), json!(policy.kind()));
    meta.insert("horizon".into(), json!(horizon));
    meta.insert("discount".into(), json!(discount));
    meta.insert("reward_paid".into(), json!(m.reward_timing().name()));
    meta.insert("start_value".into(), finite(start));
    if let Some(p) = &args.out {
        crate::error::written(carrot_formats::values::write_values(p, m.state_names(), &values, &meta))?;
    }
    if args.json {
        let mut v = Value::Object(meta);
        v["states"] = json!(m.state_names());
        v["values"] = Value::Array(values.iter().map(|&x| finite(x)).collect());
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let prec = args.precision;
    let mut out = String::new();
    let under = match horizon {
        Some(h) => format!("over the first {h} steps"),
        None => "infinite horizon".to_string(),
    };
    let _ =
        writeln!(out, "Exact value of the {} in {}, {under}, discount {discount}", policy.kind(), args.file.display());
    if m.reward_timing() == carrot_core::RewardTiming::ForBeingIn {
        let _ = writeln!(out, "values are utilities U(s) = R(s) + γ V(s): rewards are paid for being in a state");
    }
    let _ = writeln!(out, "start value {start:.prec$}\n");
    let w = m.state_names().iter().map(|n| n.chars().count()).max().unwrap_or(0).max(5);
    let _ = writeln!(out, "{:<w$}  value", "state");
    for (n, v) in m.state_names().iter().zip(&values).take(1000) {
        let _ = writeln!(out, "{n:<w$}  {v:.prec$}");
    }
    if m.num_states() > 1000 {
        let _ = writeln!(out, "... ({} states; write them all with --out)", m.num_states());
    }
    output::print(&out)
}

fn evaluate(
    m: &Mdp,
    p: PolicyRef<'_>,
    horizon: Option<u32>,
    discount: Option<f64>,
) -> std::result::Result<Vec<f64>, carrot_algos::planners::PlanError> {
    match horizon {
        Some(h) => evaluate_finite_horizon(m, p, h, discount),
        None => evaluate_exact(m, p, discount).map(|v| v.values),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_policy_file_that_cannot_be_read_or_does_not_fit_is_a_format_error_with_the_invalid_input_exit_code() {
        let dir = tempfile::tempdir().unwrap();
        let m = carrot_envs::make("grid4x4").unwrap();
        for (name, text) in [("p.json", "{\n  \"s0\": [\"up\", oops]\n}\n"), ("p.csv", "state,action\nnowhere,up\n")] {
            let path = dir.path().join(name);
            std::fs::write(&path, text).unwrap();
            let Err(e @ carrot_lab::LabError::Read(_)) = load_policy(&m, &path) else {
                panic!("{name}: not a typed format error")
            };
            assert_eq!(CliError::from(e).code(), crate::error::EXIT_INPUT);
        }
    }
}
