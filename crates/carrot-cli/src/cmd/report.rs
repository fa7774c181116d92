//! `carrot report`: one self-contained HTML page (inline SVG and CSS,
//! nothing fetched) with a section per Q-table and a summary row for each.

use std::path::{Path, PathBuf};

use carrot_algos::driver::{Budget, Run};
use carrot_algos::evaluation::evaluate;
use carrot_algos::evaluation::grade::{default_horizon, Optimum};
use carrot_algos::planners::PlanError;
use carrot_core::{Mdp, MdpEnv, QTable};
use carrot_plot::compose::{self, SectionInput};
use carrot_plot::html::{Report, Section};
use carrot_plot::read::{self, MetricsFile};
use carrot_plot::PlotLimits;
use clap::Args;

use crate::envarg;
use crate::error::{CliError, Result};
use crate::flags::{ModelOpts, RngKind};

/// `carrot report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The environment: a built-in name (with options) or a model file.
    #[arg(value_name = "ENV")]
    pub env: String,
    /// Q-tables, one section each (with a summary row per table when there are several).
    #[arg(value_name = "Q-FILE")]
    pub qfiles: Vec<PathBuf>,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// Metrics files (one run each) for the learning curves; files whose names differ only in a final `-seedN`
    /// are seeds of one run. With one Q-table they go in its section, otherwise in a section of their own.
    #[arg(long = "metrics", value_name = "FILE")]
    pub metrics: Vec<PathBuf>,
    /// Aggregated curves files (`carrot compare`'s env,config,episode,n,mean,ci95), drawn in a section of their own.
    #[arg(long = "curves", value_name = "FILE")]
    pub curves: Vec<PathBuf>,
    /// The page to write.
    #[arg(long, short, value_name = "FILE", default_value = "report.html")]
    pub out: PathBuf,
    /// The page title.
    #[arg(long)]
    pub title: Option<String>,
    /// Episodes of the sampled evaluation of each Q-table.
    #[arg(long, default_value_t = carrot_lab::grading::DEFAULT_EVAL_RUN_EPISODES)]
    pub eval_episodes: u64,
    /// Seed of the sampled evaluation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

fn num(v: f64) -> String {
    format!("{v:.4}")
}

/// The page, in four phases: check the flags, read the curves, a section
/// per Q-table (evaluated and graded), then the curves' own section; the
/// page is written whole or not at all.
pub fn run(args: ReportArgs) -> Result<()> {
    check(&args)?;
    let mdp = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let limits = PlotLimits::default();
    let (mut runs, curves) = read_curves(&args)?;
    let optimum = Optimum::compute(&mdp, default_horizon(&mdp));
    let mut sections = Vec::new();
    let one_table = args.qfiles.len() == 1;
    for path in &args.qfiles {
        let runs = if one_table { std::mem::take(&mut runs) } else { Vec::new() };
        sections.push(table_section(&args, &mdp, &optimum, path, runs, &limits)?);
    }
    if !runs.is_empty() || !curves.is_empty() {
        let section = compose::section(
            SectionInput { title: "Learning curves".into(), mdp: Some(&mdp), runs, curves, ..SectionInput::default() },
            &limits,
        )
        .map_err(|e| CliError::draw("cannot draw the learning curves", e))?;
        sections.push(section);
    }
    let report = Report {
        title: args.title.clone().unwrap_or_else(|| format!("carrot report: {}", args.env)),
        subtitle: format!("{} Q-table(s) on {}", args.qfiles.len(), mdp.name()),
        sections,
    };
    crate::error::written(carrot_formats::atomic::write_atomic(&args.out, report.to_html().as_bytes()))
}

/// Something to report, and an evaluation that runs.
fn check(args: &ReportArgs) -> Result<()> {
    if args.qfiles.is_empty() && args.metrics.is_empty() && args.curves.is_empty() {
        return Err(CliError::usage("nothing to report: give Q-tables, --metrics or --curves"));
    }
    if args.eval_episodes == 0 {
        return Err(CliError::usage("--eval-episodes must be at least 1"));
    }
    // before any table is evaluated: a refused page costs nothing
    Ok(carrot_formats::atomic::check_outputs(&[("--out", &args.out)])?)
}

/// The runs of `--metrics` and the aggregated curves of both flags, in the
/// order given (`--metrics` first).
fn read_curves(args: &ReportArgs) -> Result<(Vec<compose::Run>, Vec<carrot_plot::Curve>)> {
    let read_all = |paths: &[PathBuf]| -> Result<Vec<(String, MetricsFile)>> {
        paths.iter().map(|p| Ok((compose::label_of_path(p), read::read_path(p)?))).collect()
    };
    let mut runs = Vec::new();
    let mut curves = Vec::new();
    for (label, f) in read_all(&args.metrics)?.into_iter().chain(read_all(&args.curves)?) {
        match f {
            MetricsFile::Run(metrics) => runs.push(compose::Run { label, metrics }),
            MetricsFile::Curves(c) => curves.extend(c),
        }
    }
    Ok((runs, curves))
}

/// The section of the Q-table at `path`: its sampled evaluation, its grade
/// against the optimum (or why there is none), and `runs` drawn with it.
fn table_section(
    args: &ReportArgs,
    mdp: &Mdp,
    optimum: &std::result::Result<Optimum, PlanError>,
    path: &Path,
    runs: Vec<compose::Run>,
    limits: &PlotLimits,
) -> Result<Section> {
    let q = carrot_lab::grading::read_policy_table(path)?;
    if q.rows() != mdp.num_states() || q.actions() != mdp.num_actions() {
        return Err(CliError::input(format!(
            "{}: a {}x{} table does not fit {} ({} states, {} actions)",
            path.display(),
            q.rows(),
            q.actions(),
            args.env,
            mdp.num_states(),
            mdp.num_actions()
        )));
    }
    let evaluation = evaluation_rows(args, mdp, &q)?;
    let mut summary = vec![("mean return".to_string(), evaluation[1].1.clone())];
    let graded =
        optimum.as_ref().map_err(|e| e.to_string()).and_then(|o| o.grade_q_table(mdp, &q).map_err(|e| e.to_string()));
    let grade = match graded {
        Ok(g) => {
            let ratio = g.ratio.map_or_else(|| "n/a".to_string(), num);
            summary.push(("grade (ratio)".to_string(), ratio.clone()));
            vec![
                ("value of the greedy policy".to_string(), num(g.policy_value)),
                ("optimal value".to_string(), num(g.optimal_value)),
                ("ratio".to_string(), ratio),
                ("regret".to_string(), num(g.regret)),
                ("optimal actions".to_string(), format!("{:.1}%", 100.0 * g.optimal_action_share)),
            ]
        }
        Err(why) => vec![("grade".to_string(), format!("no optimum to grade against: {why}"))],
    };
    compose::section(
        SectionInput {
            title: path.display().to_string(),
            mdp: Some(mdp),
            q: Some(&q),
            runs,
            evaluation,
            grade,
            summary,
            ..SectionInput::default()
        },
        limits,
    )
    .map_err(|e| CliError::draw(format!("cannot draw the section of {}", path.display()), e))
}

/// The sampled evaluation of `q`'s greedy policy, as the section's rows
/// (the mean return second).
fn evaluation_rows(args: &ReportArgs, mdp: &Mdp, q: &QTable) -> Result<Vec<(String, String)>> {
    let (mut a, mut e) = envarg::rngs(args.seed, RngKind::Carrot);
    let eval = evaluate(
        &mut MdpEnv::timed(mdp),
        q,
        &Run::new(Budget::Episodes(args.eval_episodes)),
        &mut a,
        &mut e,
        carrot_lab::grading::goal_rule(Some(mdp)),
    )
    .map_err(CliError::Rollout)?;
    Ok(vec![
        ("episodes".to_string(), eval.episodes.to_string()),
        ("mean return".to_string(), num(eval.mean_return)),
        ("95% CI half-width".to_string(), num(eval.ci95)),
        ("mean discounted return".to_string(), num(eval.mean_discounted_return)),
        ("mean length (steps)".to_string(), num(eval.mean_length)),
        ("goal rate".to_string(), num(eval.goal_rate)),
    ])
}
