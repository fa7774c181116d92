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
//! Stochastic policy files come in three shapes, told apart by their header
//! or structure (never by their numbers, so a Q-table is never mistaken for
//! one):
//!
//! * CSV, a row per state: header `state,P(up),P(down),...`, one `P(action)`
//!   column per action of the model, in any order; a row's probabilities
//!   sum to 1 (within 1e-9);
//! * CSV, a row per (state, action): header `state,action,probability`;
//!   actions not listed have probability 0;
//! * JSON, `{"state": {"action": probability, ...}, ...}`.
//!
//! Terminal states may be left out; every other state needs a distribution.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use carrot_algos::planners::{
    evaluate_exact, evaluate_finite_horizon, evaluate_timed, start_value, PolicyRef, StochasticPolicy,
};
use carrot_core::{EnvSpec, Mdp, Observe, TabularPolicy, TimedPolicy};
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
    /// A distribution over actions per state, from a stochastic policy file.
    Stochastic(StochasticPolicy),
    /// `actions[t][s]`.
    Timed(TimedPolicy),
}

impl LoadedPolicy {
    /// What it is, for reports.
    pub fn kind(&self) -> &'static str {
        match self {
            LoadedPolicy::Deterministic(_) => "policy",
            LoadedPolicy::Greedy(_) => "greedy policy of a Q-table (ties uniform)",
            LoadedPolicy::Stochastic(_) => "stochastic policy",
            LoadedPolicy::Timed(_) => "time-dependent policy",
        }
    }
}

enum FileKind {
    Policy,
    Timed,
    QTable,
    /// A stochastic policy, a row per state (`state,P(a),...`).
    StochasticWide,
    /// A stochastic policy, a row per pair (`state,action,probability`).
    StochasticLong,
    /// A stochastic policy in JSON (`{"state": {"action": p}}`).
    StochasticJson,
}

/// The action of a `P(action)` column header.
fn probability_column(h: &str) -> Option<&str> {
    h.strip_prefix("P(").and_then(|r| r.strip_suffix(')'))
}

fn kind_of(path: &Path) -> Result<FileKind> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if ext == "npy" {
        return Ok(FileKind::QTable);
    }
    let text = std::fs::read_to_string(path).map_err(|e| CliError::invalid_file(path.display(), e))?;
    match ext.as_str() {
        "csv" => {
            let header: Vec<String> =
                text.lines().next().unwrap_or("").split(',').map(|f| f.trim().to_string()).collect();
            if header.len() == 2 && header[0] == "state" && header[1] == "action" {
                Ok(FileKind::Policy)
            } else if header.len() == 3 && header[0] == "state" && header[1] == "action" && header[2] == "probability" {
                Ok(FileKind::StochasticLong)
            } else if header.len() >= 2
                && header[0] == "state"
                && header[1..].iter().all(|h| probability_column(h).is_some())
            {
                Ok(FileKind::StochasticWide)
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
            Ok(Value::Object(o)) if o.values().next().is_some_and(Value::is_object) => Ok(FileKind::StochasticJson),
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
    let text = std::fs::read_to_string(path).map_err(|e| CliError::invalid_file(&file, e))?;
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
        let v = carrot_formats::qtable_io::parse_json(&text, &file)?;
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
            let q = carrot_lab::grading::read_policy_table(path)?;
            carrot_lab::grading::check_fit(&q, &EnvSpec::of(m), Observe::State, &file)?;
            Ok(LoadedPolicy::Greedy(StochasticPolicy::uniform_greedy(&q, 0.0)))
        }
        FileKind::Policy => {
            let pairs = carrot_formats::qtable_io::read_policy(path)?;
            Ok(LoadedPolicy::Deterministic(TabularPolicy(map_pairs(m, &pairs, &file)?)))
        }
        FileKind::Timed => Ok(LoadedPolicy::Timed(read_timed(m, path)?)),
        FileKind::StochasticWide | FileKind::StochasticLong | FileKind::StochasticJson => {
            Ok(LoadedPolicy::Stochastic(read_stochastic(m, path)?))
        }
    }
}

/// One state's distribution as written: where, the state, `(action, probability)`.
struct Written {
    at: String,
    state: String,
    probs: Vec<(String, f64)>,
}

fn probability(file: &str, at: &str, text: &str) -> Result<f64> {
    match text.trim().parse::<f64>() {
        Ok(p) if p.is_finite() && (0.0..=1.0).contains(&p) => Ok(p),
        _ => Err(CliError::input(format!("{file}:{at}: expected a probability in [0, 1], found \"{}\"", text.trim()))),
    }
}

/// Read a stochastic policy file (see the module documentation) for model `m`.
fn read_stochastic(m: &Mdp, path: &Path) -> Result<StochasticPolicy> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CliError::invalid_file(&file, e))?;
    let mut written: Vec<Written> = Vec::new();
    match kind_of(path)? {
        FileKind::StochasticJson => {
            let v = carrot_formats::qtable_io::parse_json(&text, &file)?;
            let Value::Object(o) = v else {
                return Err(CliError::input(format!("{file}: expected an object {{\"state\": {{\"action\": p}}}}")));
            };
            for (s, dist) in o {
                let at = format!("state '{s}'");
                let Value::Object(d) = dist else {
                    return Err(CliError::input(format!(
                        "{file}: {at}: expected an object {{\"action\": probability}}"
                    )));
                };
                let mut probs = Vec::with_capacity(d.len());
                for (a, p) in d {
                    let p = p.as_f64().map_or_else(|| p.to_string(), |x| x.to_string());
                    probs.push((a.clone(), probability(&file, &format!("{at}, action '{a}'"), &p)?));
                }
                written.push(Written { at, state: s, probs });
            }
        }
        kind => {
            let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
            let header: Vec<String> = lines
                .next()
                .map(|(_, l)| l.split(',').map(|f| f.trim().trim_matches('"').to_string()).collect())
                .unwrap_or_default();
            for (i, line) in lines {
                let at = format!("{}", i + 1);
                let fields: Vec<&str> = line.split(',').map(|f| f.trim().trim_matches('"')).collect();
                if fields.len() != header.len() {
                    return Err(CliError::input(format!(
                        "{file}:{at}: expected {} fields, as in the header, found {}",
                        header.len(),
                        fields.len()
                    )));
                }
                if matches!(kind, FileKind::StochasticLong) {
                    let p = probability(&file, &at, fields[2])?;
                    match written.iter_mut().find(|w| w.state == fields[0]) {
                        Some(w) => w.probs.push((fields[1].to_string(), p)),
                        None => written.push(Written {
                            at: format!("line {at}"),
                            state: fields[0].to_string(),
                            probs: vec![(fields[1].to_string(), p)],
                        }),
                    }
                } else {
                    let mut probs = Vec::with_capacity(header.len() - 1);
                    for (h, f) in header[1..].iter().zip(&fields[1..]) {
                        let a = probability_column(h).unwrap_or(h);
                        probs.push((a.to_string(), probability(&file, &at, f)?));
                    }
                    written.push(Written { at: format!("line {at}"), state: fields[0].to_string(), probs });
                }
            }
        }
    }
    let mut rows: Vec<Option<Vec<(usize, f64)>>> = vec![None; m.num_states()];
    let mut problems = Vec::new();
    for w in &written {
        let Some(s) = m.state_names().iter().position(|n| *n == w.state) else {
            problems.push(format!("{}: no state is named '{}'", w.at, w.state));
            continue;
        };
        if rows[s].is_some() {
            problems.push(format!("{}: state '{}' is given twice", w.at, w.state));
            continue;
        }
        let mut row = Vec::with_capacity(w.probs.len());
        for (a, p) in &w.probs {
            match action_index(m, a) {
                Some(ai) if row.iter().any(|&(x, _)| x == ai) => {
                    problems.push(format!("{}: state '{}': action '{a}' is given twice", w.at, w.state))
                }
                Some(ai) => row.push((ai, *p)),
                None => problems.push(format!(
                    "{}: state '{}': no action is named '{a}' (the actions are: {})",
                    w.at,
                    w.state,
                    m.action_names().join(", ")
                )),
            }
        }
        let sum: f64 = row.iter().map(|&(_, p)| p).sum();
        if (sum - 1.0).abs() > 1e-9 {
            problems.push(format!("{}: state '{}': the probabilities sum to {sum}, expected 1", w.at, w.state));
        }
        rows[s] = Some(row);
    }
    for (s, r) in rows.iter().enumerate() {
        if r.is_none() && !m.is_terminal(s) {
            problems.push(format!("state '{}' has no distribution (it is not terminal)", m.state_names()[s]));
        }
    }
    if !problems.is_empty() {
        let more =
            if problems.len() > 10 { format!("\n  ... and {} more", problems.len() - 10) } else { String::new() };
        return Err(CliError::input(format!(
            "{file} does not fit the environment:\n  {}{more}",
            problems.into_iter().take(10).collect::<Vec<_>>().join("\n  ")
        )));
    }
    // terminal states take no action; any distribution will do
    let rows: Vec<Vec<(usize, f64)>> = rows.into_iter().map(|r| r.unwrap_or_else(|| vec![(0, 1.0)])).collect();
    StochasticPolicy::from_rows(&rows, m.num_actions()).map_err(|e| CliError::invalid_file(file, e))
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
    fn a_malformed_json_policy_is_a_typed_format_error_at_its_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        std::fs::write(&path, "{\n  \"s0\": [\"up\", oops]\n}\n").unwrap();
        let m = carrot_envs::make("grid4x4").unwrap().unwrap();
        let Err(CliError::Read(e)) = read_timed(&m, &path) else { panic!("not a typed format error") };
        assert_eq!((e.kind.clone(), e.line, e.column), (carrot_formats::ErrorKind::Syntax, Some(2), Some(16)), "{e}");
        assert!(e.to_string().starts_with(&format!("{}:2:16: expected JSON", path.display())), "{e}");
        assert_eq!(CliError::Read(e).code(), crate::error::EXIT_INPUT);
    }
}
