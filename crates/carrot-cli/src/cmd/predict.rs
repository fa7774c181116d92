//! `carrot predict`: estimate a given policy's values from the experience
//! of following it (TD(0), n-step TD, constant-α Monte Carlo, TD(λ)), with
//! the exact `V^π` beside the estimate and the RMS error over the
//! non-terminal states every K episodes, averaged over runs, for every
//! value of a sweep over α, n and λ (`carrot_lab::prediction`).

use std::fmt::Write as _;
use std::path::PathBuf;

use carrot_algos::learners::Traces;
use carrot_algos::prediction::PREDICTORS;
use carrot_core::{EnvSpec, Schedule};
use carrot_lab::policy::load_policy_or_uniform;
use carrot_lab::prediction::{predict, PredictOptions, CURVE_HEADER};
use carrot_lab::recipes::{recipe_for, time_limit};
use serde_json::json;

use crate::envarg;
use crate::error::{CliError, Result};
use crate::flags::{ModelOpts, Seeding};
use crate::output;

const EXAMPLES: &str = "\
Examples:
  carrot predict random-walk uniform --algorithm td0 --alpha 0.1 --initial-v 0.5 --episodes 100
  carrot predict random-walk uniform --algorithm mc --alpha 0.01,0.02,0.03,0.04 --initial-v 0.5 \\
      --episodes 100 --runs 100 --metrics-every 1 --metrics ex6.2-mc.csv          (Example 6.2)
  carrot predict random-walk:states=19,left=-1 uniform --algorithm nstep-td --n 1,2,4,8,16,32,64,128,256,512 \\
      --alpha 0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1 --episodes 10 --runs 100 --metrics-every 1   (Figure 7.2)
  carrot predict delivery-grid policy.csv --algorithm td-lambda --lambda 0.8 --out v.csv

POLICY is `uniform` (the uniform random policy) or a policy file, read as `carrot evaluate-policy`
reads it: deterministic (`state,action`), stochastic (`state,P(a),...`, `state,action,probability`
or JSON), time-dependent (`state,t0,t1,...`), or a Q-table whose greedy policy acts (ties uniform).
--alpha, --n and --lambda take comma-separated lists: every combination runs --runs times (run r
with seed --seed + r, the same seeds for every combination), and each one's RMS error curve is the
mean over its runs of sqrt(mean over the non-terminal states of (V(s) - V^pi(s))^2), from the
initial values (0 episodes) every --metrics-every K episodes and at the end; `mean RMS` is the mean
of the curve after 0 episodes (Figure 7.2's measure with K = 1 over its 10 episodes). An alpha of 0
in a list is skipped (it learns nothing). A time-dependent policy has no stationary V^pi: its
estimate is shown without an error. --metrics writes the curves as CSV (columns algorithm, alpha,
n, lambda, episodes, runs, rms); --out writes the final estimate (averaged over the runs) of a
single combination as .csv, .json or .npy; --snapshot-every K --snapshots FILE.npz keeps its
estimate (averaged over the runs) after 0, K, 2K, ... episodes: numpy.load(FILE)['v'] has shape
(snapshots, states), ['episodes'] the episodes done at each. Episodes last at most the environment's time limit
(--time-limit sets it), else its recipe's; a truncated episode bootstraps.";

/// `carrot predict`.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct PredictArgs {
    /// The environment (an explicit model).
    #[arg(value_name = "ENV")]
    pub env: String,
    /// The policy that acts: `uniform`, or a policy or Q-table file.
    #[arg(value_name = "POLICY")]
    pub policy: String,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// The prediction rule.
    #[arg(long, short, default_value = "td0", value_parser = algorithm_names())]
    pub algorithm: String,
    /// Step sizes α, comma-separated (each a schedule such as 0.1, exp:0.5:0.99:0.01 or visits:1).
    #[arg(long, value_name = "SCHEDULE,...", value_delimiter = ',', default_value = "0.1")]
    pub alpha: Vec<Schedule>,
    /// n of n-step TD, comma-separated [default: 4].
    #[arg(long, value_name = "N,...", value_delimiter = ',')]
    pub n: Vec<usize>,
    /// λ of TD(λ), comma-separated [default: 0.9].
    #[arg(long, value_name = "L,...", value_delimiter = ',')]
    pub lambda: Vec<f64>,
    /// Monte Carlo from first visits only (every visit otherwise).
    #[arg(long)]
    pub first_visit: bool,
    /// TD(λ)'s traces replace (e <- 1) instead of accumulating (e <- e + 1).
    #[arg(long)]
    pub replacing_traces: bool,
    /// The initial value of every state (Example 6.2 starts from 0.5).
    #[arg(long, value_name = "V0", default_value_t = 0.0, allow_negative_numbers = true)]
    pub initial_v: f64,
    /// Discount γ in [0, 1] [default: the environment's].
    #[arg(long, visible_alias = "gamma", value_name = "G")]
    pub discount: Option<f64>,
    /// Episodes per run.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub episodes: u64,
    /// Runs per combination, averaged.
    #[arg(long, value_name = "R", default_value_t = 1)]
    pub runs: u64,
    /// The RMS error every K episodes (0: at the start and the end only).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub metrics_every: u64,
    /// Write the RMS error curves here (CSV).
    #[arg(long, value_name = "FILE")]
    pub metrics: Option<PathBuf>,
    /// Keep the estimate every K episodes (one combination only; with --snapshots).
    #[arg(long, value_name = "K", requires = "snapshots")]
    pub snapshot_every: Option<u64>,
    /// Write the snapshots here (.npz: `v` float64 of shape (k, states), `episodes` int64 of shape (k,)).
    #[arg(long, value_name = "FILE.npz", requires = "snapshot_every")]
    pub snapshots: Option<PathBuf>,
    /// Write the final estimate here (.csv, .json or .npy; one combination only).
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub seeding: Seeding,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Digits after the decimal point.
    #[arg(long, default_value_t = 4)]
    pub precision: usize,
}

fn algorithm_names() -> clap::builder::PossibleValuesParser {
    use clap::builder::PossibleValue;
    clap::builder::PossibleValuesParser::new(PREDICTORS.iter().map(|p| PossibleValue::new(p.name).help(p.summary)))
}

pub fn run(args: PredictArgs) -> Result<()> {
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let policy = load_policy_or_uniform(&m, &args.policy)?;
    // An α of 0 learns nothing: a sweep that starts its axis at 0 (as Figure 7.2's does) skips it.
    let alpha: Vec<Schedule> = args.alpha.iter().copied().filter(|a| a.range() != (0.0, 0.0)).collect();
    if alpha.is_empty() {
        return Err(CliError::usage("--alpha: every value is 0, which learns nothing"));
    }
    let opts = PredictOptions {
        algorithm: args.algorithm.clone(),
        alpha,
        n: args.n.clone(),
        lambda: args.lambda.clone(),
        first_visit: args.first_visit,
        traces: if args.replacing_traces { Traces::Replacing } else { Traces::Accumulating },
        initial_v: args.initial_v,
        gamma: args.discount,
        episodes: args.episodes,
        runs: args.runs,
        metrics_every: args.metrics_every,
        snapshot_every: args.snapshot_every.unwrap_or(0),
        seed: args.seeding.seed,
        rng: args.seeding.rng,
    };
    if args.snapshot_every == Some(0) {
        return Err(CliError::usage("--snapshot-every must be at least 1"));
    }
    if let Some(p) = &args.snapshots {
        if p.extension().is_none_or(|e| !e.eq_ignore_ascii_case("npz")) {
            return Err(CliError::usage(format!("--snapshots {}: expected a file name ending in .npz", p.display())));
        }
    }
    if args.replacing_traces && args.algorithm != "td-lambda" {
        return Err(CliError::usage(format!("--replacing-traces does not apply to --algorithm {}", args.algorithm)));
    }
    let (limit, _) = time_limit(args.env_opts.time_limit, &EnvSpec::of(&m), &recipe_for(&args.env, Some(&m)));
    let configs = carrot_lab::prediction::configs(&opts)?;
    if args.out.is_some() && configs.len() > 1 {
        return Err(CliError::usage(format!(
            "--out writes one estimate, and the sweep has {} combinations: give one value of each",
            configs.len()
        )));
    }
    // Refuse outputs that cannot be written (or that name one file) before the work, not after it.
    let outputs: Vec<(&str, &std::path::Path)> =
        [("--metrics", &args.metrics), ("--snapshots", &args.snapshots), ("--out", &args.out)]
            .into_iter()
            .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
            .collect();
    carrot_formats::atomic::check_outputs(&outputs)?;
    let result = predict(&m, &policy, &opts, limit, &mut ())?;
    if let Some(p) = &args.metrics {
        crate::error::written(carrot_formats::metrics::write_table(p, &CURVE_HEADER, &result.rows(&args.algorithm)))?;
    }
    if let (Some(p), Some(snaps)) = (&args.snapshots, &result.snapshots) {
        use carrot_formats::qtable_io::{write_npz, NpyArray};
        let k = snaps.episodes.len();
        let v = NpyArray::F64 { shape: vec![k, m.num_states()], data: snaps.values.clone() };
        let episodes = NpyArray::I64 {
            shape: vec![k],
            data: snaps.episodes.iter().map(|&e| i64::try_from(e).unwrap_or(i64::MAX)).collect(),
        };
        crate::error::written(write_npz(p, &[("v", v), ("episodes", episodes)]))?;
    }
    if let (Some(p), Some(r)) = (&args.out, result.results.first()) {
        let mut meta = serde_json::Map::new();
        meta.insert("env".into(), json!(args.env));
        meta.insert("policy".into(), json!(args.policy));
        meta.insert("algorithm".into(), json!(args.algorithm));
        meta.insert("episodes".into(), json!(args.episodes));
        meta.insert("runs".into(), json!(args.runs));
        crate::error::written(carrot_formats::values::write_values(p, m.state_names(), &r.values, &meta))?;
    }
    if args.json {
        let mut v = result.json(&m, &args.algorithm);
        v["env"] = json!(args.env);
        v["policy"] = json!(args.policy);
        return output::print(&format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default()));
    }
    let prec = args.precision;
    let mut out = String::new();
    let counted = (0..m.num_states()).filter(|&s| !m.is_terminal(s)).count();
    let _ = writeln!(
        out,
        "{} on {}, {} {}: {} episodes x {} runs per combination",
        args.algorithm,
        args.env,
        policy.kind(),
        args.policy,
        args.episodes,
        args.runs
    );
    if result.exact.is_some() {
        let _ = writeln!(out, "RMS error of V against the exact V^pi over the {counted} non-terminal states\n");
    } else {
        let _ = writeln!(out, "a time-dependent policy has no stationary V^pi: no error is shown\n");
    }
    let first = &result.results[0].config;
    let mut header = String::from("alpha");
    if first.shows_n {
        header.push_str("  n");
    }
    if first.shows_lambda {
        header.push_str("  lambda");
    }
    let rows: Vec<(String, &carrot_lab::prediction::ConfigResult)> = result
        .results
        .iter()
        .map(|r| {
            let s = &r.config.settings;
            let mut key = carrot_lab::prediction::alpha_text(&s.alpha);
            if r.config.shows_n {
                let _ = write!(key, "  {}", s.n);
            }
            if r.config.shows_lambda {
                let _ = write!(key, "  {}", s.lambda);
            }
            (key, r)
        })
        .collect();
    let w = rows.iter().map(|(k, _)| k.len()).max().unwrap_or(0).max(header.len());
    if result.exact.is_some() {
        let _ = writeln!(out, "{header:<w$}  mean RMS  final RMS");
        for (key, r) in &rows {
            let mean = r.mean_rms.unwrap_or(f64::NAN);
            let last = r.curve.last().map_or(f64::NAN, |c| c.1);
            let _ = writeln!(out, "{key:<w$}  {mean:>8.prec$}  {last:>9.prec$}");
        }
        if let Some((key, best)) = rows
            .iter()
            .filter(|(_, r)| r.mean_rms.is_some())
            .min_by(|a, b| a.1.mean_rms.unwrap_or(f64::INFINITY).total_cmp(&b.1.mean_rms.unwrap_or(f64::INFINITY)))
        {
            if rows.len() > 1 {
                let _ = writeln!(out, "\nleast mean RMS: {} ({})", best.mean_rms.unwrap_or(f64::NAN), key.trim());
            }
        }
    }
    if rows.len() == 1 {
        let r = rows[0].1;
        let sw = m.state_names().iter().map(|n| n.chars().count()).max().unwrap_or(0).max(5);
        let _ = writeln!(out, "\n{:<sw$}  {:>10}  {:>10}", "state", "estimate", "V^pi");
        for (s, name) in m.state_names().iter().enumerate().take(1000) {
            let exact = result.exact.as_ref().map_or(f64::NAN, |e| e[s]);
            let _ = writeln!(out, "{name:<sw$}  {:>10.prec$}  {exact:>10.prec$}", r.values[s]);
        }
        if m.num_states() > 1000 {
            let _ = writeln!(out, "... ({} states; write them all with --out)", m.num_states());
        }
    }
    output::print(&out)
}
