//! `carrot evaluate-policy`: the exact value of a policy from every state,
//! with no sampling.
//!
//! The policy comes from a policy file (state names to action names, as
//! `carrot solve --policy` writes), a time-dependent policy file (one column
//! per time step), or a Q-table whose greedy policy is evaluated with ties
//! uniform (the exact counterpart of breaking them at random).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use carrot_algos::planners::{
    evaluate_exact, evaluate_finite_horizon, evaluate_timed, start_value, PolicyRef, StochasticPolicy,
};
use carrot_core::{EnvSpec, Mdp, Observe, TabularPolicy, TimedPolicy};
use serde_json::{json, Value};

use crate::app::ModelOpts;
use crate::cmd::eval::finite;
use crate::cmd::solve::{parse_horizon, plan_error, HorizonArg};
use crate::envarg;
use crate::error::{CliError, Result};
use crate::output;

const EXAMPLES: &str = "\
Examples:
  carrot solve delivery-grid --policy policy.csv && carrot evaluate-policy delivery-grid policy.csv
  carrot evaluate-policy delivery-grid q.csv --json          a Q-table's greedy policy, ties uniform
  carrot evaluate-policy FrozenLake-v1 policy.json            within its 100-step time limit
  carrot evaluate-policy FrozenLake-v1 policy.json --horizon none
  carrot solve FrozenLake-v1 --horizon 100 --policy timed.csv && carrot evaluate-policy FrozenLake-v1 timed.csv

The file is read by its extension and content: a policy (CSV `state,action` or JSON {\"state\": \"action\"};
every non-terminal state needs an action, named or numbered), a time-dependent policy (CSV `state,t0,t1,...`
or JSON {\"state\": [\"action at t0\", ...]}, as `carrot solve --horizon` writes), or a Q-table (.csv, .json
with a \"q\" key, .npy).
Values are exact: a linear solve for an infinite horizon, H backups under a horizon H. The default horizon
is the environment's time limit (none if it has none), as `carrot eval` and `carrot grade` grade.
The JSON object has start_value, horizon, discount, states and values.";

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
    #[arg(long, visible_alias = "gamma", value_name = "G")]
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

/// A policy read from a file.
pub enum LoadedPolicy {
    /// One action per state.
    Deterministic(TabularPolicy),
    /// A Q-table's greedy policy, uniform over ties.
    Greedy(StochasticPolicy),
    /// `actions[t][s]`.
    Timed(TimedPolicy),
}

impl LoadedPolicy {
    /// What it is, for reports.
    pub fn kind(&self) -> &'static str {
        match self {
            LoadedPolicy::Deterministic(_) => "policy",
            LoadedPolicy::Greedy(_) => "greedy policy of a Q-table (ties uniform)",
            LoadedPolicy::Timed(_) => "time-dependent policy",
        }
    }
}

enum FileKind {
    Policy,
    Timed,
    QTable,
}

fn kind_of(path: &Path) -> Result<FileKind> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if ext == "npy" {
        return Ok(FileKind::QTable);
    }
    let text = std::fs::read_to_string(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    match ext.as_str() {
        "csv" => {
            let header: Vec<String> =
                text.lines().next().unwrap_or("").split(',').map(|f| f.trim().to_string()).collect();
            if header.len() == 2 && header[0] == "state" && header[1] == "action" {
                Ok(FileKind::Policy)
            } else if header.len() >= 2
                && header[0] == "state"
                && header[1..].iter().enumerate().all(|(t, h)| *h == format!("t{t}"))
            {
                Ok(FileKind::Timed)
            } else {
                Ok(FileKind::QTable)
            }
        }
        "json" => match serde_json::from_str::<Value>(&text) {
            Ok(Value::Object(o)) if o.contains_key("q") => Ok(FileKind::QTable),
            Ok(Value::Object(o)) if o.values().next().is_some_and(Value::is_array) => Ok(FileKind::Timed),
            _ => Ok(FileKind::Policy),
        },
        // let the policy reader say what it expects
        _ => Ok(FileKind::Policy),
    }
}

fn action_index(m: &Mdp, a: &str) -> Option<usize> {
    m.action_names().iter().position(|n| n == a).or_else(|| a.parse::<usize>().ok().filter(|&i| i < m.num_actions()))
}

/// Map `(state, action)` name pairs onto the model: every state at most
/// once, every non-terminal state present; terminal states may be omitted.
fn map_pairs(m: &Mdp, pairs: &[(String, String)], file: &str) -> Result<Vec<usize>> {
    let mut actions: Vec<Option<usize>> = vec![None; m.num_states()];
    let mut problems = Vec::new();
    for (i, (s, a)) in pairs.iter().enumerate() {
        let Some(si) = m.state_names().iter().position(|n| n == s) else {
            problems.push(format!("entry {}: no state is named '{s}'", i + 1));
            continue;
        };
        if actions[si].is_some() {
            problems.push(format!("entry {}: state '{s}' is given twice", i + 1));
            continue;
        }
        match action_index(m, a) {
            Some(ai) => actions[si] = Some(ai),
            None => problems.push(format!(
                "entry {}: state '{s}': no action is named '{a}' (the actions are: {})",
                i + 1,
                m.action_names().join(", ")
            )),
        }
    }
    for (s, a) in actions.iter().enumerate() {
        if a.is_none() && !m.is_terminal(s) {
            problems.push(format!("state '{}' has no action (it is not terminal)", m.state_names()[s]));
        }
    }
    if problems.is_empty() {
        return Ok(actions.into_iter().map(|a| a.unwrap_or(0)).collect());
    }
    let more = if problems.len() > 10 { format!("\n  ... and {} more", problems.len() - 10) } else { String::new() };
    Err(CliError::input(format!(
        "{file} does not fit the environment:\n  {}{more}",
        problems.into_iter().take(10).collect::<Vec<_>>().join("\n  ")
    )))
}

fn read_timed(m: &Mdp, path: &Path) -> Result<TimedPolicy> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CliError::input(format!("{file}: {e}")))?;
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    // rows[s] = actions at t = 0.., as (state name, action names)
    let mut rows: Vec<(String, Vec<String>)> = Vec::new();
    if ext == "csv" {
        let mut steps = 0;
        for (i, line) in text.lines().enumerate() {
            let fields: Vec<String> = line.split(',').map(|f| f.trim().trim_matches('"').to_string()).collect();
            if i == 0 {
                steps = fields.len() - 1;
                continue;
            }
            if line.trim().is_empty() {
                continue;
            }
            if fields.len() != steps + 1 {
                return Err(CliError::input(format!(
                    "{file}:{}:1: expected {} fields (a state and one action per time step), found {}",
                    i + 1,
                    steps + 1,
                    fields.len()
                )));
            }
            rows.push((fields[0].clone(), fields[1..].to_vec()));
        }
    } else {
        let v: Value = serde_json::from_str(&text).map_err(|e| {
            CliError::input(format!("{file}:{}:{}: expected JSON: {e}", e.line().max(1), e.column().max(1)))
        })?;
        let Value::Object(o) = v else {
            return Err(CliError::input(format!("{file}: expected an object {{\"state\": [actions...]}}")));
        };
        for (s, acts) in o {
            let list = acts.as_array().map(|a| a.iter().filter_map(|x| x.as_str().map(String::from)).collect());
            match list {
                Some(l) => rows.push((s, l)),
                None => return Err(CliError::input(format!("{file}: state '{s}': expected a list of action names"))),
            }
        }
    }
    let steps = rows.first().map_or(0, |r| r.1.len());
    if steps == 0 || rows.iter().any(|r| r.1.len() != steps) {
        return Err(CliError::input(format!(
            "{file}: expected the same positive number of time steps for every state"
        )));
    }
    let mut timed = Vec::with_capacity(steps);
    for t in 0..steps {
        let pairs: Vec<(String, String)> = rows.iter().map(|(s, a)| (s.clone(), a[t].clone())).collect();
        timed.push(map_pairs(m, &pairs, &format!("{file} (time step {t})"))?);
    }
    Ok(TimedPolicy(timed))
}

/// Read a policy or a Q-table file for model `m`.
pub fn load_policy(m: &Mdp, path: &Path) -> Result<LoadedPolicy> {
    let file = path.display().to_string();
    match kind_of(path)? {
        FileKind::QTable => {
            let q = crate::cmd::read_policy_table(path)?;
            crate::cmd::eval::check_fit(&q, &EnvSpec::of(m), Observe::State, &file)?;
            Ok(LoadedPolicy::Greedy(StochasticPolicy::uniform_greedy(&q, 0.0)))
        }
        FileKind::Policy => {
            let pairs = carrot_formats::qtable_io::read_policy(path)?;
            Ok(LoadedPolicy::Deterministic(TabularPolicy(map_pairs(m, &pairs, &file)?)))
        }
        FileKind::Timed => Ok(LoadedPolicy::Timed(read_timed(m, path)?)),
    }
}

pub fn run(args: EvaluatePolicyArgs) -> Result<()> {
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
        (LoadedPolicy::Greedy(p), h) => evaluate(&m, p.into(), h, args.discount),
    }
    .map_err(|e| plan_error(&format!("{}: {}", args.env, args.file.display()), e))?;
    let discount = args.discount.unwrap_or(m.discount());
    let start = start_value(&m, &values);
    let mut meta = serde_json::Map::new();
    meta.insert("env".into(), json!(args.env));
    meta.insert("file".into(), json!(args.file.display().to_string()));
    meta.insert("policy".into(), json!(policy.kind()));
    meta.insert("horizon".into(), json!(horizon));
    meta.insert("discount".into(), json!(discount));
    meta.insert("start_value".into(), finite(start));
    if let Some(p) = &args.out {
        crate::cmd::solve::write_values(p, m.state_names(), &values, &meta)?;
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
