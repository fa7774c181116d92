//! `carrot grade`: many Q-tables (a class's submissions) graded exactly
//! against one optimum, into one ranked table.
//!
//! The optimum is computed once. A file that cannot be read, or that does
//! not fit the environment, gets a row with the reason; the others are
//! still graded.

use std::fmt::Write as _;
use std::path::PathBuf;

use carrot_algos::evaluation::grade::{Grade, GradeFrom, Optimum};
use carrot_core::{EnvSpec, Observe};
use serde_json::{json, Value};

use crate::envarg;
use crate::error::{CliError, Result};
use crate::flags::ModelOpts;
use crate::horizon::{parse_horizon, HorizonArg};
use crate::output;
use carrot_lab::grading::{check_fit, finite, read_policy_table, GradeError};

const EXAMPLES: &str = "\
Examples:
  carrot grade delivery-grid submissions/*.csv
  carrot grade FrozenLake8x8-v1 alice.npy bob.json carol.csv --format csv --out grades.csv
  carrot grade Taxi-v3 *.json --format json

Each Q-table's greedy policy (ties uniform, as rollouts break them at random) is evaluated
exactly, with the environment's discount, under its time limit if it has one (--horizon
overrides), and set beside the optimum, which is computed once. --grade-from says where the values
start: `start` (the default) from the environment's start distribution, `all` from a uniform start
over every non-terminal state reachable from it, which also judges the states a good run never
visits. The output says which was used. Rows are ranked by that policy_value, highest first; files
that cannot be read or do not fit the environment come last, with the reason. Columns: rank, file,
policy_value, ratio, regret (all three from --grade-from), optimal_action_share (over the
reachable states), max_q_error (over reachable pairs), max_q_error_greedy (over the greedy actions
of the reachable states), grade_from, error. The JSON object has env, grade_from, optimal_value,
horizon, discount and grades (one object per file). --json is short for --format json, as in the
other commands. The exit code is 0 when at least one file was graded, and 3 when none could be (no
such file, a table that does not fit): the table is still printed, with the reasons.

On a model with percepts, files ending in .alpha (pomdp-solve's α-vectors, `carrot solve --alpha`)
are graded over beliefs: each policy's exact value at the start belief over the infinite horizon
(the beliefs it reaches evaluated exactly; an interval when they are too many, docs/pomdp.md),
policy_value (its lower end) and policy_upper, beside a 10-second HSVI solve's bounds on the
optimum, with regret_at_most = optimal_upper - policy_value. Columns: rank, file, policy_value,
policy_upper, regret_at_most, vectors, beliefs (explored), closed (whether that was all of them).";

/// How `carrot grade` prints its table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum GradeFormat {
    /// An aligned table.
    #[default]
    Text,
    /// CSV with a header row.
    Csv,
    /// One JSON object.
    Json,
}

/// `carrot grade`.
#[derive(Debug, clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct GradeArgs {
    /// The environment (an explicit model).
    #[arg(value_name = "ENV")]
    pub env: String,
    /// The Q-table files (.csv, .json or .npy).
    #[arg(value_name = "Q-FILE", required = true, num_args = 1..)]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// Output format.
    #[arg(long, short, value_enum, default_value_t)]
    pub format: GradeFormat,
    /// Print one JSON object (the same as --format json).
    #[arg(long, conflicts_with = "format")]
    pub json: bool,
    /// Write the table here instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Grade over the first H steps (`none`: infinite horizon) [default: the environment's time limit].
    #[arg(long, value_name = "H", value_parser = parse_horizon)]
    pub horizon: Option<HorizonArg>,
    /// Rank by the value from the start distribution, or from all reachable states (uniform).
    #[arg(long, value_enum, default_value_t)]
    pub grade_from: GradeFromArg,
}

/// `--grade-from`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum GradeFromArg {
    /// From the environment's start distribution.
    #[default]
    Start,
    /// From a uniform start over the non-terminal states reachable from the start distribution.
    All,
}

impl From<GradeFromArg> for GradeFrom {
    fn from(a: GradeFromArg) -> GradeFrom {
        match a {
            GradeFromArg::Start => GradeFrom::Start,
            GradeFromArg::All => GradeFrom::All,
        }
    }
}

/// One row of the table.
struct Row {
    file: String,
    grade: std::result::Result<Grade, CliError>,
}

pub fn run(args: GradeArgs) -> Result<()> {
    if let Some(path) = &args.out {
        // before the optimum is computed: a refused output costs nothing
        carrot_formats::atomic::check_outputs(&[("--out", path)])?;
    }
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let is_alpha = |p: &PathBuf| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("alpha"));
    let alphas = args.files.iter().filter(|p| is_alpha(p)).count();
    if alphas > 0 {
        if alphas < args.files.len() {
            return Err(CliError::usage(
                "α-vector policies (.alpha) are graded over beliefs and Q-tables over states: grade them in two runs",
            ));
        }
        return grade_beliefs(&args, &m);
    }
    let horizon = args.horizon.unwrap_or(HorizonArg::Limit).resolve(&m);
    carrot_lab::grading::check_horizon(&m, horizon).map_err(carrot_lab::LabError::from)?;
    let optimum = Optimum::compute(&m, horizon).map_err(|e| CliError::plan(&args.env, e))?;
    let spec = EnvSpec::of(&m);
    let mut rows: Vec<Row> = args
        .files
        .iter()
        .map(|path| {
            let file = path.display().to_string();
            let grade = read_policy_table(path)
                .and_then(|q| check_fit(&q, &spec, Observe::State, &file).map(|_| q))
                .map_err(CliError::from)
                .and_then(|q| optimum.grade_q_table(&m, &q).map_err(|e| CliError::from(GradeError::Plan(e))));
            Row { file, grade }
        })
        .collect();
    let from = GradeFrom::from(args.grade_from);
    // graded rows by policy value (highest first, then by file name), then the failures in the order given
    rows.sort_by(|a, b| match (&a.grade, &b.grade) {
        (Ok(x), Ok(y)) => {
            y.from(from).policy_value.total_cmp(&x.from(from).policy_value).then_with(|| a.file.cmp(&b.file))
        }
        (Ok(_), Err(_)) => std::cmp::Ordering::Less,
        (Err(_), Ok(_)) => std::cmp::Ordering::Greater,
        (Err(_), Err(_)) => std::cmp::Ordering::Equal,
    });
    let format = if args.json { GradeFormat::Json } else { args.format };
    let text = match format {
        GradeFormat::Text => text_table(&args.env, &optimum, optimum.value_from(&m, from), &rows, from),
        GradeFormat::Csv => csv_table(&rows, from),
        GradeFormat::Json => json_table(&args.env, &optimum, optimum.value_from(&m, from), &rows, from),
    };
    let failed: Vec<String> = rows.iter().filter_map(|r| r.grade.as_ref().err().map(ToString::to_string)).collect();
    finish(&args, &text, rows.len(), &failed)
}

/// One graded α-vector policy.
struct BeliefRow {
    file: String,
    grade: std::result::Result<(usize, carrot_algos::pomdp::PolicyValue), CliError>,
}

/// `carrot grade MODEL *.alpha` on a model with percepts: each policy's exact
/// value at the start belief beside the belief solver's bounds on the optimum.
fn grade_beliefs(args: &GradeArgs, m: &carrot_core::Mdp) -> Result<()> {
    if m.num_percepts().is_none() {
        return Err(CliError::usage(format!(
            "{}: .alpha policies act on beliefs, and the model has no percepts (it is fully observed)",
            args.env
        )));
    }
    if args.horizon.is_some() || args.grade_from != GradeFromArg::Start {
        return Err(CliError::usage(
            "--horizon and --grade-from grade over states; an .alpha policy is graded from the start belief over the \
             infinite horizon",
        ));
    }
    let settings = carrot_lab::pomdp::BeliefSettings {
        seconds: carrot_lab::pomdp::GRADE_SOLVE_SECONDS,
        ..carrot_lab::pomdp::BeliefSettings::default()
    };
    let optimum = carrot_lab::pomdp::solve(m, &settings)?;
    let mut rows: Vec<BeliefRow> = args
        .files
        .iter()
        .map(|path| {
            let file = path.display().to_string();
            let grade = carrot_formats::alpha::read_alpha(path, m.num_states(), m.num_actions())
                .map_err(CliError::from)
                .and_then(|v| {
                    let n = v.actions.len();
                    carrot_lab::pomdp::alpha_value(m, &v, None, settings.tolerance)
                        .map(|pv| (n, pv))
                        .map_err(CliError::from)
                });
            BeliefRow { file, grade }
        })
        .collect();
    rows.sort_by(|a, b| match (&a.grade, &b.grade) {
        (Ok(x), Ok(y)) => y.1.lower.total_cmp(&x.1.lower).then_with(|| a.file.cmp(&b.file)),
        (Ok(_), Err(_)) => std::cmp::Ordering::Less,
        (Err(_), Ok(_)) => std::cmp::Ordering::Greater,
        (Err(_), Err(_)) => std::cmp::Ordering::Equal,
    });
    let regret = |pv: &carrot_algos::pomdp::PolicyValue| (optimum.upper - pv.lower).max(0.0);
    let format = if args.json { GradeFormat::Json } else { args.format };
    let text = match format {
        GradeFormat::Text => {
            let mut out = String::new();
            let _ = writeln!(
                out,
                "Grades on {} over beliefs (infinite horizon, discount {}, from the start belief): optimal value \
                 between {:.6} and {:.6} ({}, {})",
                args.env,
                optimum.discount,
                optimum.lower,
                optimum.upper,
                optimum.method.name(),
                optimum.stop.name()
            );
            let fw = rows.iter().map(|r| r.file.chars().count()).max().unwrap_or(4).max(4);
            let _ = writeln!(
                out,
                "{:>4}  {:<fw$}  {:>12}  {:>12}  {:>14}  {:>7}  {:>7}  {:>6}",
                "rank", "file", "policy_value", "policy_upper", "regret_at_most", "vectors", "beliefs", "closed"
            );
            let mut rank = 0;
            for r in &rows {
                match &r.grade {
                    Ok((n, pv)) => {
                        rank += 1;
                        let _ = writeln!(
                            out,
                            "{rank:>4}  {:<fw$}  {:>12.6}  {:>12.6}  {:>14.6}  {n:>7}  {:>7}  {:>6}",
                            r.file,
                            pv.lower,
                            pv.upper,
                            regret(pv),
                            pv.nodes,
                            if pv.closed { "yes" } else { "no" }
                        );
                    }
                    Err(e) => {
                        let _ = writeln!(out, "{:>4}  {:<fw$}  not graded: {}", "-", r.file, one_line(&e.to_string()));
                    }
                }
            }
            out
        }
        GradeFormat::Csv => {
            let mut out = String::from(
                "rank,file,policy_value,policy_upper,regret_at_most,vectors,beliefs,closed,optimal_lower,optimal_upper,error\n",
            );
            let mut rank = 0;
            for r in &rows {
                let f = carrot_formats::values::csv_field(&r.file);
                match &r.grade {
                    Ok((n, pv)) => {
                        rank += 1;
                        let _ = writeln!(
                            out,
                            "{rank},{f},{},{},{},{n},{},{},{},{},",
                            pv.lower,
                            pv.upper,
                            regret(pv),
                            pv.nodes,
                            pv.closed,
                            optimum.lower,
                            optimum.upper
                        );
                    }
                    Err(e) => {
                        let why = carrot_formats::values::csv_field(&one_line(&e.to_string()));
                        let _ = writeln!(out, ",{f},,,,,,,{},{},{why}", optimum.lower, optimum.upper);
                    }
                }
            }
            out
        }
        GradeFormat::Json => {
            let mut rank = 0;
            let grades: Vec<Value> = rows
                .iter()
                .map(|r| match &r.grade {
                    Ok((n, pv)) => {
                        rank += 1;
                        json!({
                            "rank": rank, "file": r.file, "policy_value": pv.lower, "policy_upper": pv.upper,
                            "regret_at_most": regret(pv), "vectors": n, "beliefs": pv.nodes, "closed": pv.closed,
                            "error": null,
                        })
                    }
                    Err(e) => json!({
                        "rank": null, "file": r.file, "policy_value": null, "policy_upper": null,
                        "regret_at_most": null, "vectors": null, "beliefs": null, "closed": null,
                        "error": one_line(&e.to_string()),
                    }),
                })
                .collect();
            let v = json!({
                "env": args.env, "observed": "belief", "grade_from": "start", "discount": optimum.discount,
                "horizon": null, "optimal_lower": optimum.lower, "optimal_upper": optimum.upper,
                "optimal_method": optimum.method.name(), "optimal_termination": optimum.stop.name(),
                "graded": rank, "files": rows.len(), "grades": grades,
            });
            format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
        }
    };
    let failed: Vec<String> = rows.iter().filter_map(|r| r.grade.as_ref().err().map(ToString::to_string)).collect();
    finish(args, &text, rows.len(), &failed)
}

/// One line's message: the first line of an error, with what follows joined by "; ".
fn one_line(e: &str) -> String {
    e.lines().map(|l| l.trim().trim_end_matches(':')).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ")
}

fn under(o: &Optimum) -> String {
    match o.horizon {
        Some(h) => format!("within {h} steps, discount {}", o.discount),
        None => format!("infinite horizon, discount {}", o.discount),
    }
}

fn text_table(env: &str, o: &Optimum, optimal_value: f64, rows: &[Row], from: GradeFrom) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "Grades on {env} ({}), {}: optimal value {:.6}", under(o), from.describe(), optimal_value);
    let fw = rows.iter().map(|r| r.file.chars().count()).max().unwrap_or(4).max(4);
    let _ = writeln!(
        out,
        "{:>4}  {:<fw$}  {:>12}  {:>8}  {:>12}  {:>14}  {:>11}  {:>11}",
        "rank", "file", "policy_value", "ratio", "regret", "optimal_action", "max_q_error", "greedy_q_err"
    );
    let mut rank = 0;
    for r in rows {
        match &r.grade {
            Ok(g) => {
                rank += 1;
                let v = g.from(from);
                let ratio = v.ratio.map_or("-".to_string(), |x| format!("{x:.4}"));
                let _ = writeln!(
                    out,
                    "{rank:>4}  {:<fw$}  {:>12.6}  {ratio:>8}  {:>12.6}  {:>14.4}  {:>11.4}  {:>11.4}",
                    r.file,
                    v.policy_value,
                    v.regret,
                    g.optimal_action_share,
                    g.max_q_error.unwrap_or(f64::NAN),
                    g.max_q_error_greedy.unwrap_or(f64::NAN)
                );
            }
            Err(e) => {
                let _ = writeln!(out, "{:>4}  {:<fw$}  not graded: {}", "-", r.file, one_line(&e.to_string()));
            }
        }
    }
    out
}

fn csv_table(rows: &[Row], from: GradeFrom) -> String {
    let mut out = String::from(
        "rank,file,policy_value,ratio,regret,optimal_action_share,max_q_error,max_q_error_greedy,grade_from,error\n",
    );
    let mut rank = 0;
    for r in rows {
        match &r.grade {
            Ok(g) => {
                rank += 1;
                let v = g.from(from);
                let _ = writeln!(
                    out,
                    "{rank},{},{},{},{},{},{},{},{},",
                    carrot_formats::values::csv_field(&r.file),
                    v.policy_value,
                    v.ratio.map_or(String::new(), |x| x.to_string()),
                    v.regret,
                    g.optimal_action_share,
                    g.max_q_error.map_or(String::new(), |x| x.to_string()),
                    g.max_q_error_greedy.map_or(String::new(), |x| x.to_string()),
                    from.name()
                );
            }
            Err(e) => {
                let _ = writeln!(
                    out,
                    ",{},,,,,,,{},{}",
                    carrot_formats::values::csv_field(&r.file),
                    from.name(),
                    carrot_formats::values::csv_field(&one_line(&e.to_string()))
                );
            }
        }
    }
    out
}

fn json_table(env: &str, o: &Optimum, optimal_value: f64, rows: &[Row], from: GradeFrom) -> String {
    let mut rank = 0;
    let grades: Vec<Value> = rows
        .iter()
        .map(|r| match &r.grade {
            Ok(g) => {
                rank += 1;
                let v = g.from(from);
                json!({
                    "rank": rank, "file": r.file, "policy_value": finite(v.policy_value),
                    "ratio": v.ratio.map(finite), "regret": finite(v.regret),
                    "optimal_action_share": g.optimal_action_share, "max_q_error": g.max_q_error.map(finite),
                    "max_q_error_greedy": g.max_q_error_greedy.map(finite),
                    "error": null,
                })
            }
            Err(e) => json!({
                "rank": null, "file": r.file, "policy_value": null, "ratio": null, "regret": null,
                "optimal_action_share": null, "max_q_error": null, "max_q_error_greedy": null,
                "error": one_line(&e.to_string()),
            }),
        })
        .collect();
    let v = json!({
        "env": env, "grade_from": from.name(), "optimal_value": finite(optimal_value),
        "horizon": o.horizon, "discount": o.discount, "graded": rank, "files": rows.len(), "grades": grades,
    });
    format!("{}\n", serde_json::to_string_pretty(&v).unwrap_or_default())
}

/// Write the table (to `--out`, or standard output); a run in which none of
/// the `files` could be graded (`failed` holds every file's error) is an
/// input error naming the first.
fn finish(args: &GradeArgs, text: &str, files: usize, failed: &[String]) -> Result<()> {
    match &args.out {
        Some(p) => crate::error::written(carrot_formats::qtable_io::write_atomic(p, text.as_bytes()))?,
        None => output::print(text)?,
    }
    if failed.len() == files {
        let first = failed.first().cloned().unwrap_or_default();
        return Err(CliError::input(format!("none of the {files} files could be graded; the first: {first}")));
    }
    Ok(())
}
