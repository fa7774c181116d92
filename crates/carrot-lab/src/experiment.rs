//! Experiment grids (`carrot compare EXPERIMENT.toml`): learners ×
//! hyperparameters × seeds on one or more environments. Each run is the
//! `carrot learn` run of the same options (same seed, same bytes); finished
//! runs are aggregated into learning curves and a ranked summary.
//!
//! The schema, as TOML (a JSON object has the same keys):
//!
//! ```toml
//! envs = ["delivery-grid", "FrozenLake-v1"]
//! seeds = "0..10"            # a range (end excluded) or a list [0, 1, 2]
//! episodes = 2000            # optional: else each environment's recipe
//! steps = 50000              # optional, instead of episodes
//! time_limit = 100           # optional
//! metrics_every = 100        # optional: the greedy policy's exact value every K episodes
//!
//! [[config]]
//! algorithm = "q-learning"
//! alpha = [0.1, 0.5]         # a list is an axis of the grid: two configurations
//!
//! [[config]]
//! name = "sarsa, fixed epsilon"
//! algorithm = "sarsa"
//! epsilon = "const:0.1"
//! ```
//!
//! An environment is a built-in name or a model file; a relative model path
//! is resolved from the experiment file's directory ([`Experiment::read`]),
//! or from the `base_dir` given, never from the current directory.
//!
//! A configuration takes the keys of [`LearnerOptions`]. Run `r` writes
//! `OUT/runs/ENV/CONFIG/seed-N.q.csv` and `.metrics.csv`
//! ([`RunSpec::dir`]; ENV and CONFIG are [`dir_name`]s, one per label, so
//! two labels never share a directory; a seed named twice is refused); [`summarize`] writes `OUT/curves.csv` and
//! `OUT/summary.csv`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use carrot_core::{Observer, ReturnCurve};
use carrot_formats::metrics::CurvePoint;
use serde::Deserialize;

use crate::error::{written, LabError};
use crate::grading::ExactGrade;
use crate::model::{Model, ModelOptions};
use crate::options::{LearnOptions, LearnerOptions, DEFAULT_ALGORITHM};
use crate::training::{aggregate, due_grade, mean_ci, parse_seeds, run_seed, Outputs, Plan};

/// The most runs one experiment may hold, and the most configurations one `[[config]]` may expand to.
pub const MAX_RUNS: usize = 100_000;

/// The columns of `summary.csv`.
pub const SUMMARY_COLUMNS: [&str; 9] =
    ["env", "config", "rank", "runs", "mean_return_last_100", "ci95", "ratio", "ratio_ci95", "worst_ratio"];

/// Seeds as a range text or a list (anything else is kept to say what it is).
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum Seeds {
    Text(String),
    List(Vec<u64>),
    Other(serde_json::Value),
}

/// The experiment as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    envs: Vec<String>,
    seeds: Option<Seeds>,
    episodes: Option<u64>,
    steps: Option<u64>,
    time_limit: Option<u32>,
    metrics_every: Option<u64>,
    #[serde(default, rename = "config")]
    configs: Vec<toml::Table>,
}

/// One configuration of the grid: a label and the learner's options.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The label: the `name` given, else the algorithm, then each axis's `key=value`.
    pub label: String,
    /// The learner's options.
    pub options: LearnerOptions,
}

/// An experiment: its environments (resolved), configurations (expanded), seeds and shared options.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// What the experiment is called in messages (its file's name).
    pub name: String,
    /// The environments.
    pub envs: Vec<Model>,
    /// The configurations, every axis expanded.
    pub configs: Vec<Config>,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Episodes per run (else each environment's recipe).
    pub episodes: Option<u64>,
    /// Steps per run, instead of episodes.
    pub steps: Option<u64>,
    /// The episodes' time limit.
    pub time_limit: Option<u32>,
    /// The greedy policy's exact value every K episodes in the metrics.
    pub metrics_every: Option<u64>,
}

/// One run of the grid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunSpec {
    /// The environment, an index of [`Experiment::envs`].
    pub env: usize,
    /// The configuration, an index of [`Experiment::configs`].
    pub config: usize,
    /// The seed.
    pub seed: u64,
    /// The directory of its files, relative to the output directory: `runs/ENV/CONFIG`.
    pub dir: PathBuf,
    /// A stable identifier: `ENV/CONFIG/seed-N`, with the directory's names.
    pub id: String,
}

impl RunSpec {
    /// Its Q-table file under `out`.
    pub fn q_file(&self, out: &Path) -> PathBuf {
        out.join(&self.dir).join(format!("seed-{}.q.csv", self.seed))
    }
    /// Its metrics file under `out`.
    pub fn metrics_file(&self, out: &Path) -> PathBuf {
        out.join(&self.dir).join(format!("seed-{}.metrics.csv", self.seed))
    }
}

/// What a finished run left: its returns and its exact grade.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The run.
    pub spec: RunSpec,
    /// The undiscounted returns of its episodes.
    pub returns: ReturnCurve,
    /// The exact grade of its table, when the run grades ([`due_grade`]).
    pub grade: Option<ExactGrade>,
    /// The Q-table file written.
    pub q_file: PathBuf,
    /// The metrics file written.
    pub metrics_file: PathBuf,
}

/// The longest directory name of a configuration or an environment.
const MAX_DIR_NAME: usize = 80;

/// The directory name of a label (a configuration's or an environment's):
/// the label itself when it is already a safe name (ASCII letters, digits,
/// `.`, `-` and `_`, at most 80 characters, not `.` or `..`), so that the
/// results of such labels resume as before; else its safe form (other
/// characters as `_`, cut to 63 characters) followed by `-` and 16 hex
/// digits of a stable hash (FNV-1a) of the whole label. Two labels that
/// differ get different directories ("fast learner" and "fast_learner",
/// two long names sharing their first 80 characters), and none escapes
/// `runs/` (`..` is `__-HASH`).
pub fn dir_name(label: &str) -> String {
    let safe: String = label
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') { c } else { '_' })
        .collect();
    let kept = safe == label && !label.is_empty() && label.len() <= MAX_DIR_NAME && label != "." && label != "..";
    if kept {
        return safe;
    }
    let mut base: String = safe.chars().take(63).collect();
    if base.chars().all(|c| c == '.') {
        base = base.replace('.', "_");
    }
    format!("{base}-{:016x}", fnv1a(label.as_bytes()))
}

/// FNV-1a, 64 bits: a hash that stays the same across versions and machines.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// Refuse two labels that would write one directory.
fn distinct_dirs(file: &str, what: &'static str, labels: &[&str]) -> Result<(), LabError> {
    let mut dirs: Vec<(String, &str)> = labels.iter().map(|l| (dir_name(l), *l)).collect();
    dirs.sort();
    for w in dirs.windows(2) {
        if w[0].0 == w[1].0 {
            return Err(LabError::ExperimentSameDirectory {
                file: file.to_string(),
                what,
                labels: Box::new([w[0].1.to_string(), w[1].1.to_string()]),
                dir: w[0].0.clone(),
            });
        }
    }
    Ok(())
}

/// Expand a `[[config]]` table: every list value is an axis.
fn expand(table: &toml::Table, file: &str, index: usize) -> Result<Vec<Config>, LabError> {
    let mut name = None;
    let mut fixed = toml::Table::new();
    let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
    for (k, v) in table {
        match (k.as_str(), v) {
            ("name", toml::Value::String(s)) => name = Some(s.clone()),
            (_, toml::Value::Array(values)) if !values.is_empty() => axes.push((k.clone(), values.clone())),
            _ => {
                fixed.insert(k.clone(), v.clone());
            }
        }
    }
    let mut combos: Vec<Vec<(String, toml::Value)>> = vec![Vec::new()];
    for (k, values) in &axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((k.clone(), v.clone()));
                    c
                })
            })
            .collect();
        if combos.len() > MAX_RUNS {
            return Err(LabError::ExperimentConfigTooLarge { file: file.to_string(), index: index + 1, max: MAX_RUNS });
        }
    }
    combos
        .into_iter()
        .map(|combo| {
            let mut t = fixed.clone();
            let mut parts = Vec::new();
            for (k, v) in &combo {
                t.insert(k.clone(), v.clone());
                let v = v.to_string();
                let v = v.trim_matches('"');
                parts.push(if k == "algorithm" { v.to_string() } else { format!("{k}={v}") });
            }
            let options: LearnerOptions = toml::Value::Table(t).try_into().map_err(|source| {
                LabError::ExperimentConfig { file: file.to_string(), index: index + 1, source: Box::new(source) }
            })?;
            let algorithm_axis = axes.iter().any(|(k, _)| k == "algorithm");
            let base = match (&name, algorithm_axis) {
                (Some(n), _) => n.clone(),
                (None, true) => String::new(),
                (None, false) => options.algorithm.clone().unwrap_or_else(|| DEFAULT_ALGORITHM.into()),
            };
            let label = [base, parts.join(" ")].into_iter().filter(|s| !s.is_empty()).collect::<Vec<_>>().join(" ");
            // a key no run of this configuration reads fails the file before any run starts
            options.check_read().map_err(|e| match e {
                LabError::Unread { name, why } => LabError::ExperimentUnread {
                    file: file.to_string(),
                    index: index + 1,
                    key: Box::new(crate::error::UnreadKey { label: label.clone(), name, why }),
                },
                e => e,
            })?;
            Ok(Config { label, options })
        })
        .collect()
}

impl Experiment {
    /// Read an experiment from TOML text; `base_dir` is where relative model
    /// file paths are found (`""`: the current directory, as `carrot compare` does).
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<Experiment, LabError> {
        Experiment::from_toml_named(text, "experiment", base_dir)
    }

    /// [`Experiment::from_toml_str`], naming the experiment `name` in messages (its file's name).
    pub fn from_toml_named(text: &str, name: &str, base_dir: &Path) -> Result<Experiment, LabError> {
        let file: File = toml::from_str(text)
            .map_err(|source| LabError::ExperimentToml { file: name.to_string(), source: Box::new(source) })?;
        Experiment::build(file, name, base_dir)
    }

    /// Read the experiment file `path`. Relative model paths in it are
    /// resolved from the file's directory, as Cargo resolves the paths of a
    /// Cargo.toml, whatever the current directory; a path not found there is
    /// [`LabError::ModelNotFound`], naming the path and the directory (the
    /// current directory is not searched).
    pub fn read(path: &Path) -> Result<Experiment, LabError> {
        let name = path.display().to_string();
        let read = |source: std::io::Error| LabError::ExperimentRead { file: name.clone(), source };
        let cap = carrot_formats::limits::MAX_EXPERIMENT_BYTES;
        let file = std::fs::File::open(path).map_err(read)?;
        let bytes = carrot_formats::read::read_capped_from(file, &cap, cap.value()).map_err(|e| read(e.into()))?;
        let text =
            String::from_utf8(bytes).map_err(|e| read(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
        Experiment::from_toml_named(text, &name, &Experiment::dir_of(path))
    }

    /// The directory relative model paths of the experiment file `path` are
    /// resolved from: its parent (the current directory for a bare file
    /// name), made absolute so that errors name it.
    pub fn dir_of(path: &Path) -> PathBuf {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf())
    }

    /// Read an experiment from a JSON object with the keys of the TOML schema
    /// (`config` a list of objects); relative model paths are found from the current directory.
    pub fn from_json(value: &serde_json::Value) -> Result<Experiment, LabError> {
        Experiment::from_json_in(value, Path::new(""))
    }

    /// [`Experiment::from_json`], with relative model paths found from `base_dir`.
    pub fn from_json_in(value: &serde_json::Value, base_dir: &Path) -> Result<Experiment, LabError> {
        let name = "experiment";
        let file: File = serde_json::from_value(value.clone())
            .map_err(|source| LabError::ExperimentJson { file: name.to_string(), source })?;
        Experiment::build(file, name, base_dir)
    }

    fn build(file: File, name: &str, base_dir: &Path) -> Result<Experiment, LabError> {
        if file.envs.is_empty() || file.configs.is_empty() {
            return Err(LabError::ExperimentEmpty { file: name.to_string() });
        }
        let seeds = match &file.seeds {
            None => vec![0],
            Some(Seeds::Text(t)) => parse_seeds(t)?,
            Some(Seeds::List(l)) if !l.is_empty() => l.clone(),
            Some(Seeds::List(_)) => return Err(LabError::ExperimentNoSeeds { file: name.to_string() }),
            Some(Seeds::Other(v)) => {
                let bad = match v {
                    serde_json::Value::Array(items) => items.iter().find(|x| x.as_u64().is_none()).unwrap_or(v),
                    _ => v,
                };
                return Err(LabError::ExperimentBadSeeds { file: name.to_string(), found: bad.to_string() });
            }
        };
        let mut sorted = seeds.clone();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(LabError::ExperimentDuplicateSeed { file: name.to_string(), seed: w[0] });
        }
        let mut configs = Vec::new();
        for (i, t) in file.configs.iter().enumerate() {
            configs.extend(expand(t, name, i)?);
        }
        distinct_dirs(name, "configurations", &configs.iter().map(|c| c.label.as_str()).collect::<Vec<_>>())?;
        let runs = file.envs.len().saturating_mul(configs.len()).saturating_mul(seeds.len());
        if runs > MAX_RUNS {
            return Err(LabError::ExperimentTooLarge { file: name.to_string(), runs, max: MAX_RUNS });
        }
        let opts = ModelOptions {
            time_limit: file.time_limit,
            base_dir: (!base_dir.as_os_str().is_empty()).then(|| base_dir.to_path_buf()),
            ..ModelOptions::default()
        };
        let envs = file.envs.iter().map(|e| crate::model::resolve(e, &opts)).collect::<Result<Vec<_>, _>>()?;
        distinct_dirs(name, "environments", &envs.iter().map(|m| m.name.as_str()).collect::<Vec<_>>())?;
        Ok(Experiment {
            name: name.to_string(),
            envs,
            configs,
            seeds,
            episodes: file.episodes,
            steps: file.steps,
            time_limit: file.time_limit,
            metrics_every: file.metrics_every,
        })
    }

    /// Every run, environment by environment, configuration by configuration, seed by seed.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut runs = Vec::new();
        for (e, env) in self.envs.iter().enumerate() {
            for (c, cfg) in self.configs.iter().enumerate() {
                let (env_dir, cfg_dir) = (dir_name(&env.name), dir_name(&cfg.label));
                for &seed in &self.seeds {
                    runs.push(RunSpec {
                        env: e,
                        config: c,
                        seed,
                        dir: Path::new("runs").join(&env_dir).join(&cfg_dir),
                        id: format!("{env_dir}/{cfg_dir}/seed-{seed}"),
                    });
                }
            }
        }
        runs
    }

    /// The options of a run: its configuration's learner options with the
    /// experiment's budget, limit and metrics, no evaluation after learning.
    pub fn options(&self, run: &RunSpec) -> LearnOptions {
        LearnOptions {
            episodes: self.episodes,
            steps: self.steps,
            time_limit: self.time_limit,
            metrics_every: self.metrics_every.unwrap_or(0),
            eval_episodes: 0,
            seed: run.seed,
            ..LearnOptions::from_learner(self.configs[run.config].options.clone())
        }
    }

    /// The plan of a run.
    pub fn plan(&self, run: &RunSpec) -> Result<Plan, LabError> {
        let m = &self.envs[run.env];
        Plan::new(&self.options(run), &m.name, Some(&m.mdp), &m.spec())
    }

    /// Create a run's directory under `out` and make its plan: what
    /// `carrot compare` does for every run before any starts.
    pub fn prepare(&self, run: &RunSpec, out: &Path) -> Result<Plan, LabError> {
        let dir = out.join(&run.dir);
        std::fs::create_dir_all(&dir).map_err(|source| LabError::CreateDir { dir, source })?;
        self.plan(run)
    }
}

/// Run one run of `experiment` and write its files under `out`, the bytes
/// `carrot compare` writes for it.
pub fn run_one(experiment: &Experiment, run: &RunSpec, out: &Path) -> Result<RunResult, LabError> {
    let plan = experiment.prepare(run, out)?;
    run_planned(experiment, run, &plan, out, &mut ())
}

/// [`run_one`] with its plan made ([`Experiment::prepare`]) and an observer
/// that sees every event and can stop the run.
pub fn run_planned<P: Observer>(
    experiment: &Experiment,
    run: &RunSpec,
    plan: &Plan,
    out: &Path,
    observer: &mut P,
) -> Result<RunResult, LabError> {
    let m = &experiment.envs[run.env].mdp;
    let files = Outputs {
        out: Some(run.q_file(out)),
        metrics: Some(run.metrics_file(out)),
        keep_partial: false,
        record: false,
    };
    let r = run_seed(plan.model_env(m), Some(m), plan, &files, run.seed, observer)?;
    Ok(RunResult {
        spec: run.clone(),
        returns: r.returns().clone(),
        grade: r.grade,
        q_file: run.q_file(out),
        metrics_file: run.metrics_file(out),
    })
}

/// One configuration's results on one environment.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranked {
    /// The configuration, an index of [`Experiment::configs`].
    pub config: usize,
    /// The mean over runs of the last 100 episodes' mean return.
    pub mean: f64,
    /// Its 95% half-width.
    pub ci: f64,
    /// The exact grade's ratio over runs: mean, 95% half-width, worst.
    pub grade: Option<(f64, f64, f64)>,
    /// Runs finished.
    pub runs: usize,
}

impl Ranked {
    /// What the ranking sorts on: the grade where there is one, else the mean return.
    fn key(&self) -> f64 {
        self.grade.map_or(self.mean, |g| g.0)
    }
}

/// The aggregate of an experiment's finished runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Per environment (in the experiment's order), its configurations best first.
    pub ranked: Vec<Vec<Ranked>>,
    /// The learning curves (mean return and 95% half-width per episode over seeds).
    pub curves: Vec<CurvePoint>,
    /// Runs finished.
    pub finished: usize,
    labels: Vec<String>,
    envs: Vec<String>,
}

impl Summary {
    /// Aggregate `results` (in any order) of `experiment`.
    pub fn of(experiment: &Experiment, results: &[RunResult]) -> Summary {
        let mut finished: Vec<Vec<Vec<&RunResult>>> =
            experiment.envs.iter().map(|_| experiment.configs.iter().map(|_| Vec::new()).collect()).collect();
        for r in results {
            finished[r.spec.env][r.spec.config].push(r);
        }
        let mut curves = Vec::new();
        let mut ranked_all = Vec::new();
        for (e, env) in experiment.envs.iter().enumerate() {
            let mut ranked: Vec<Ranked> = Vec::new();
            for (c, cfg) in experiment.configs.iter().enumerate() {
                let runs = &mut finished[e][c];
                if runs.is_empty() {
                    continue;
                }
                runs.sort_by_key(|r| experiment.seeds.iter().position(|&s| s == r.spec.seed));
                let returns: Vec<&ReturnCurve> = runs.iter().map(|r| &r.returns).collect();
                curves.extend(aggregate(&env.name, &cfg.label, &returns));
                let last: Vec<f64> = runs.iter().map(|r| r.returns.mean_last()).collect();
                let (m, ci) = mean_ci(&last);
                let ratios: Vec<f64> =
                    runs.iter().filter_map(|r| r.grade.as_ref().and_then(ExactGrade::ratio)).collect();
                let grade = (!ratios.is_empty()).then(|| {
                    let (rm, rci) = mean_ci(&ratios);
                    (rm, rci, ratios.iter().copied().fold(f64::INFINITY, f64::min))
                });
                ranked.push(Ranked { config: c, mean: m, ci, grade, runs: runs.len() });
            }
            ranked.sort_by(|a, b| b.key().partial_cmp(&a.key()).unwrap_or(std::cmp::Ordering::Equal));
            ranked_all.push(ranked);
        }
        Summary {
            ranked: ranked_all,
            curves,
            finished: results.len(),
            labels: experiment.configs.iter().map(|c| c.label.clone()).collect(),
            envs: experiment.envs.iter().map(|m| m.name.clone()).collect(),
        }
    }

    /// The rows of `summary.csv` ([`SUMMARY_COLUMNS`]).
    pub fn rows(&self) -> Vec<Vec<String>> {
        let mut rows = Vec::new();
        for (env, ranked) in self.envs.iter().zip(&self.ranked) {
            for (rank, r) in ranked.iter().enumerate() {
                rows.push(vec![
                    env.clone(),
                    self.labels[r.config].clone(),
                    (rank + 1).to_string(),
                    r.runs.to_string(),
                    format!("{}", r.mean),
                    format!("{}", r.ci),
                    r.grade.map_or(String::new(), |g| g.0.to_string()),
                    r.grade.map_or(String::new(), |g| g.1.to_string()),
                    r.grade.map_or(String::new(), |g| g.2.to_string()),
                ]);
            }
        }
        rows
    }

    /// Write `curves.csv` and `summary.csv` into `out`, atomically.
    pub fn write(&self, out: &Path) -> Result<(), LabError> {
        written(carrot_formats::metrics::write_curves(&out.join("curves.csv"), &self.curves))?;
        written(carrot_formats::metrics::write_table(&out.join("summary.csv"), &SUMMARY_COLUMNS, &self.rows()))
    }

    /// The ranking as text: per environment, a table of its configurations best first.
    pub fn text(&self) -> String {
        let mut text = String::new();
        for (env, ranked) in self.envs.iter().zip(&self.ranked) {
            let _ = writeln!(text, "\n{env}");
            let _ = writeln!(
                text,
                "  {:>4}  {:<40}  {:>5}  {:>20}  {:>18}  {:>7}",
                "rank", "config", "runs", "last-100 return", "ratio", "worst"
            );
            for (rank, r) in ranked.iter().enumerate() {
                let g = r.grade.map_or(("-".to_string(), "-".to_string()), |(rm, rci, w)| {
                    (format!("{rm:.4} ± {rci:.4}"), format!("{w:.4}"))
                });
                let _ = writeln!(
                    text,
                    "  {:>4}  {:<40}  {:>5}  {:>20}  {:>18}  {:>7}",
                    rank + 1,
                    self.labels[r.config],
                    r.runs,
                    format!("{:.3} ± {:.3}", r.mean, r.ci),
                    g.0,
                    g.1
                );
            }
        }
        text
    }
}

/// Aggregate the runs of `experiment` that finished under `out` (those whose
/// Q-table file exists), from their files, and write `curves.csv` and
/// `summary.csv` there: the bytes `carrot compare` writes when those are the runs that finished.
pub fn summarize(experiment: &Experiment, out: &Path) -> Result<Summary, LabError> {
    let summary = finished_on_disk(experiment, out)?;
    summary.write(out)?;
    Ok(summary)
}

/// The aggregate of the runs of `experiment` whose files under `out` are
/// complete (those whose Q-table file exists: a run commits its metrics,
/// then its table, and only when it completes), without writing it.
pub fn finished_on_disk(experiment: &Experiment, out: &Path) -> Result<Summary, LabError> {
    let mut results = Vec::new();
    for run in experiment.runs() {
        let q_file = run.q_file(out);
        if !q_file.exists() {
            continue;
        }
        let metrics_file = run.metrics_file(out);
        let returns = ReturnCurve::of(carrot_formats::metrics::read_metrics(&metrics_file)?.iter().map(|m| m.return_));
        let plan = experiment.plan(&run)?;
        let q = carrot_formats::qtable_io::read_qtable(&q_file)?;
        let grade = due_grade(&experiment.envs[run.env].mdp, &plan, &q);
        results.push(RunResult { spec: run, returns, grade, q_file, metrics_file });
    }
    Ok(Summary::of(experiment, &results))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn experiment(text: &str) -> Result<Experiment, LabError> {
        Experiment::from_toml_str(text, Path::new(""))
    }

    #[test]
    fn configuration_labels_that_sanitise_alike_get_distinct_directories() {
        let e = experiment(
            "envs = [\"delivery-grid\"]\n[[config]]\nname = \"fast learner\"\n[[config]]\nname = \"fast_learner\"\n",
        )
        .unwrap();
        let dirs: Vec<PathBuf> = e.runs().iter().map(|r| r.dir.clone()).collect();
        assert_eq!(dirs.len(), 2);
        assert_ne!(dirs[0], dirs[1]);
        // A name that was already safe keeps today's directory, so its results resume.
        assert_eq!(dirs[1], Path::new("runs/delivery-grid/fast_learner"));
        assert!(dirs[0].to_string_lossy().starts_with("runs/delivery-grid/fast_learner-"), "{dirs:?}");
    }

    #[test]
    fn long_labels_sharing_their_first_80_characters_get_distinct_directories() {
        let long = "a".repeat(80);
        let (x, y) = (dir_name(&format!("{long}x")), dir_name(&format!("{long}y")));
        assert_ne!(x, y);
        assert!(x.len() <= MAX_DIR_NAME && y.len() <= MAX_DIR_NAME);
        assert_eq!(dir_name(&long), long, "80 safe characters are kept as they are");
    }

    #[test]
    fn a_configuration_named_dot_dot_stays_inside_its_directory() {
        let e = experiment("envs = [\"delivery-grid\"]\n[[config]]\nname = \"..\"\n").unwrap();
        let dir = &e.runs()[0].dir;
        assert!(dir.components().all(|c| matches!(c, std::path::Component::Normal(_))), "{dir:?}");
        assert_eq!(dir.components().count(), 3, "runs/ENV/CONFIG: {dir:?}");
        for label in [".", "..", "", "../x", "/etc"] {
            let d = dir_name(label);
            assert!(!d.contains('/') && d != "." && d != ".." && !d.is_empty(), "{label:?} -> {d:?}");
        }
    }

    #[test]
    fn a_key_one_of_a_configurations_runs_does_not_read_fails_the_file() {
        let text =
            "envs = [\"delivery-grid\"]\n[[config]]\nalgorithm = [\"sarsa-lambda\", \"q-learning\"]\nlambda = 0.8\n";
        let e = experiment(text).unwrap_err();
        assert!(matches!(&e, LabError::ExperimentUnread { index: 1, key, .. } if key.name == "lambda"), "{e}");
        assert_eq!(
            e.to_string(),
            "experiment: [[config]] 1 (q-learning): lambda is read only by sarsa-lambda, q-lambda, not by q-learning"
        );
        assert!(experiment(&text.replace("\"q-learning\"", "\"q-lambda\"")).is_ok());
    }

    #[test]
    fn two_configurations_with_one_name_are_refused() {
        let e = experiment("envs = [\"delivery-grid\"]\n[[config]]\nname = \"a\"\n[[config]]\nname = \"a\"\n");
        let e = e.unwrap_err();
        assert!(matches!(e, LabError::ExperimentSameDirectory { .. }), "{e}");
    }

    #[test]
    fn a_seed_named_twice_is_refused() {
        for seeds in ["[0, 0]", "\"3,3\""] {
            let e = experiment(&format!("envs = [\"delivery-grid\"]\nseeds = {seeds}\n[[config]]\n")).unwrap_err();
            assert!(e.to_string().contains("names seed"), "{e}");
            assert_eq!(e.kind(), crate::ErrorKind::Input);
        }
    }

    #[test]
    fn a_negative_seed_says_what_a_seed_is() {
        let e = experiment("envs = [\"delivery-grid\"]\nseeds = [-1]\n[[config]]\n").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("`seeds`: -1 is not a seed: expected whole numbers from 0"), "{text}");
        assert!(!text.contains("untagged"), "{text}");
        let e = experiment("envs = [\"delivery-grid\"]\nseeds = 3\n[[config]]\n").unwrap_err();
        assert!(e.to_string().contains("3 is not a seed"), "{e}");
    }
}
