//! The one error type of this crate, [`LabError`]: every failure of a
//! run, with the library error that caused it as its source, and the
//! [`ErrorKind`] a caller maps to its own reporting (the CLI's exit codes).

use std::path::PathBuf;

use carrot_algos::driver::RunError;
use carrot_algos::learners::LearnError;
use carrot_algos::planners::PlanError;
use carrot_algos::prediction::PredictError;
use carrot_core::{EnvError, ScheduleError};
use carrot_envs::EnvsError;
use carrot_formats::FormatError;
use thiserror::Error;

/// What kind of failure a [`LabError`] is, for a caller that reports
/// classes of failures (the CLI maps each to an exit code).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Bad options: an unknown name, a value out of range, options that do not go together.
    Usage,
    /// A file that is not valid: a malformed model, Q-table or experiment file.
    Input,
    /// A run that could not finish: I/O, a planner that failed.
    Runtime,
    /// The environment failed while it ran.
    Environment,
    /// The run was stopped by its observer (Ctrl-C) before it finished.
    Interrupted,
}

/// Why a file could not be written, from the format's error: the system's
/// reason for an I/O failure (without the name of the temporary file it was
/// writing), the error itself otherwise.
fn write_text(e: &FormatError) -> String {
    match e.kind {
        carrot_formats::ErrorKind::Io => {
            let reason = e.message.split(" at path \"").next().unwrap_or(&e.message);
            format!("cannot write {}: {reason}", e.file)
        }
        _ => e.to_string(),
    }
}

fn did_you_mean(h: &Option<&'static str>) -> String {
    h.map(|n| format!(" (did you mean '{n}'?)")).unwrap_or_default()
}

/// What went wrong in a run.
#[derive(Debug, Error)]
pub enum LabError {
    /// A file that could not be read or is not valid.
    #[error(transparent)]
    Read(#[from] FormatError),
    /// A file that could not be written (an I/O failure, or a name whose
    /// extension names no format it can be written in).
    #[error("{}", write_text(.0))]
    Write(#[source] FormatError),
    /// A model file read with terminal states named for a format that declares its own.
    #[error(transparent)]
    TerminalNotSupported(FormatError),
    /// A registry name whose options do not fit.
    #[error(transparent)]
    Env(#[from] EnvsError),
    /// A name that is neither a built-in environment nor an existing file.
    #[error(
        "unknown environment '{spec}'{}: it is neither a built-in environment nor an existing file",
        did_you_mean(.hint)
    )]
    UnknownEnvironment {
        /// The name given.
        spec: String,
        /// The closest built-in name, if close.
        hint: Option<&'static str>,
    },
    /// A relative model path, in an experiment read from a directory, that is
    /// neither a built-in nor a file there. The current directory is not
    /// searched: an experiment's paths mean the same wherever it is run from.
    #[error(
        "unknown environment '{spec}'{}: it is neither a built-in environment nor a file {} (a relative \
         path is resolved from {}, the experiment's directory, not the current directory)",
        did_you_mean(.hint),
        .path.display(),
        .dir.display()
    )]
    ModelNotFound {
        /// The name or path given.
        spec: String,
        /// The path looked for.
        path: PathBuf,
        /// The directory it was resolved from.
        dir: PathBuf,
        /// The closest built-in name, if close.
        hint: Option<&'static str>,
    },
    /// No learner has this name.
    #[error("unknown algorithm '{name}'{}: expected one of {}", did_you_mean(.hint), .known.join(", "))]
    UnknownAlgorithm {
        /// The name given.
        name: String,
        /// The closest learner's name, if close.
        hint: Option<&'static str>,
        /// Every learner's name.
        known: Vec<&'static str>,
    },
    /// A schedule option (`alpha`, `epsilon`, `temperature`) that does not parse.
    #[error("--{flag}: {source}")]
    Schedule {
        /// The option.
        flag: &'static str,
        /// Why.
        #[source]
        source: ScheduleError,
    },
    /// A choice option given a name it does not have.
    #[error("{option}: {source}")]
    Choice {
        /// The option.
        option: &'static str,
        /// Why.
        #[source]
        source: UnknownChoice,
    },
    /// A recipe whose ε schedule is not exponential, given a bare ε₀.
    #[error("the recipe's epsilon is not exponential")]
    RecipeEpsilonNotExponential,
    /// Episodes that could never end: no terminal state and no time limit.
    #[error("this model has no terminal state, so an episode without a time limit never ends: give --time-limit N")]
    NoTimeLimit,
    /// `--time-aware` where the clock cannot be observed (no time limit, uncounted states, too large a table).
    #[error("--time-aware: {0}")]
    TimeAware(#[source] carrot_core::TimeAwareError),
    /// Uniform or exploring starts asked of an environment program.
    #[error("--start uniform|exploring needs an explicit model (a built-in or a file)")]
    StartNeedsModel,
    /// A budget of no episodes or no steps.
    #[error("--steps must be at least 1")]
    EmptyBudget,
    /// Both a step and an episode budget.
    #[error("give either episodes or steps, not both")]
    TwoBudgets,
    /// An evaluation of no episodes.
    #[error("--episodes must be at least 1")]
    NoEvaluationEpisodes,
    /// An action that the environment does not have.
    #[error("unknown action '{action}': expected an index in 0..{actions} or one of: {}", .names.join(", "))]
    UnknownAction {
        /// The action as given.
        action: String,
        /// The number of actions.
        actions: usize,
        /// Their names.
        names: Vec<String>,
    },
    /// The learner could not be built or run.
    #[error(transparent)]
    Learn(LearnError),
    /// The environment failed during the run.
    #[error("environment failed during episode {episode}, step {step}: {source}{}", kept_tail(.kept))]
    EnvFailed {
        /// Episode number.
        episode: u64,
        /// Step within the episode.
        step: u64,
        /// The failure.
        #[source]
        source: EnvError,
        /// The files written with what the run had (`keep_partial`): their partial names.
        kept: Vec<PathBuf>,
    },
    /// A rollout (evaluation) that could not run.
    #[error(transparent)]
    Rollout(#[from] RunError),
    /// The observer stopped the run (Ctrl-C).
    #[error("interrupted after {episodes} episodes ({steps} steps){}", interrupted_tail(.asked, .kept))]
    Interrupted {
        /// Episodes finished.
        episodes: u64,
        /// Steps taken.
        steps: u64,
        /// The files the run was asked to write (none of them was written).
        asked: Vec<PathBuf>,
        /// The files written with what the run had (`keep_partial`): their partial names.
        kept: Vec<PathBuf>,
    },
    /// A run that was never started because the batch was stopped first.
    #[error("not started")]
    NotStarted,
    /// A planner failed (the optimum for the metrics' exact values).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A belief solver that could not run or failed.
    #[error(transparent)]
    Pomdp(#[from] carrot_algos::pomdp::PomdpError),
    /// A finite horizon whose time-dependent policy does not fit in memory.
    #[error(transparent)]
    Horizon(#[from] HorizonTooLong),
    /// A Q-table with a NaN entry, which no greedy policy can act on.
    #[error("{file}: Q({state}, {action}) is NaN: expected a number (a greedy policy needs every entry of the table)")]
    NanInTable {
        /// The table's file.
        file: String,
        /// The entry's state.
        state: String,
        /// The entry's action.
        action: String,
    },
    /// A Q-table that does not fit the environment.
    #[error("{file} does not fit the environment:\n  {}{}", shown(.problems), more(.problems))]
    DoesNotFit {
        /// The table's file (or a description of the table).
        file: String,
        /// What does not match, one line each.
        problems: Vec<String>,
    },
    /// A file that could not be read as an experiment.
    #[error("{file}: {source}")]
    ExperimentRead {
        /// The file.
        file: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An experiment that is not valid TOML or does not fit the schema.
    #[error("{file}: {source}")]
    ExperimentToml {
        /// The file.
        file: String,
        /// Why (boxed, to keep errors small).
        #[source]
        source: Box<toml::de::Error>,
    },
    /// An experiment given as JSON that does not fit the schema.
    #[error("{file}: {source}")]
    ExperimentJson {
        /// What the experiment is called.
        file: String,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// An experiment with no environment or no configuration.
    #[error("{file}: expected at least one env in `envs` and one [[config]]")]
    ExperimentEmpty {
        /// The file.
        file: String,
    },
    /// An experiment whose list of seeds is empty.
    #[error("{file}: `seeds` is empty")]
    ExperimentNoSeeds {
        /// The file.
        file: String,
    },
    /// An experiment whose `seeds` is neither a range text nor a list of seeds.
    #[error("{file}: `seeds`: {found} is not a seed: expected whole numbers from 0 to 2^64 - 1, as a list ([0, 1, 2]) or a range text (\"0..10\", the end excluded)")]
    ExperimentBadSeeds {
        /// The file.
        file: String,
        /// What was found (the first value that is not a seed), as JSON.
        found: String,
    },
    /// An experiment that names one seed twice (its runs would write one file twice).
    #[error("{file}: `seeds` names seed {seed} twice: each seed runs once (remove the repeat)")]
    ExperimentDuplicateSeed {
        /// The file.
        file: String,
        /// The seed.
        seed: u64,
    },
    /// Two configurations (or environments) that would write one directory.
    #[error("{file}: {what} '{}' and '{}' would both write {dir}: give them different names", .labels[0], .labels[1])]
    ExperimentSameDirectory {
        /// The file.
        file: String,
        /// `configurations` or `environments`.
        what: &'static str,
        /// The two labels (boxed, to keep errors small).
        labels: Box<[String; 2]>,
        /// The directory name they share.
        dir: String,
    },
    /// A `[[config]]` that does not fit the learner's options.
    #[error("{file}: config {index}: {source}")]
    ExperimentConfig {
        /// The file.
        file: String,
        /// The configuration, counted from 1.
        index: usize,
        /// Why (boxed, to keep errors small).
        #[source]
        source: Box<toml::de::Error>,
    },
    /// A `[[config]]` whose axes expand past [`crate::experiment::MAX_RUNS`].
    #[error("{file}: config {index} expands to more than {max} configurations")]
    ExperimentConfigTooLarge {
        /// The file.
        file: String,
        /// The configuration, counted from 1.
        index: usize,
        /// The cap.
        max: usize,
    },
    /// An experiment of more runs than [`crate::experiment::MAX_RUNS`].
    #[error("{file}: {runs} runs; at most {max}")]
    ExperimentTooLarge {
        /// The file.
        file: String,
        /// Runs asked for.
        runs: usize,
        /// The cap.
        max: usize,
    },
    /// A seed list that does not parse.
    #[error("bad --seeds '{text}': expected a range such as 0..30 or a list such as 1,5,9")]
    BadSeeds {
        /// The text.
        text: String,
    },
    /// A seed list that names no seed.
    #[error("--seeds '{text}' names no seed")]
    NoSeeds {
        /// The text.
        text: String,
    },
    /// A seed list past [`crate::training::MAX_SEEDS`].
    #[error("--seeds '{text}' names {count} seeds; at most {max}")]
    TooManySeeds {
        /// The text.
        text: String,
        /// Seeds named.
        count: usize,
        /// The cap.
        max: usize,
    },
    /// More runs per configuration than [`crate::prediction::MAX_RUNS`].
    #[error("--runs {runs}: at most {max}")]
    TooManyRuns {
        /// Runs asked for.
        runs: u64,
        /// The cap.
        max: u64,
    },
    /// Snapshots asked of a sweep of several configurations.
    #[error(
        "--snapshot-every keeps the estimates of one combination, and the sweep has {configs}: give one value of each"
    )]
    SnapshotsOfASweep {
        /// Configurations in the sweep.
        configs: usize,
    },
    /// More snapshot cells than a table may hold.
    #[error("{snapshots} snapshots x {states} states is more than the {max} cells a table may hold (raise --snapshot-every)")]
    SnapshotsTooLarge {
        /// Snapshots asked for.
        snapshots: u64,
        /// States of the model.
        states: usize,
        /// The cap.
        max: u64,
    },
    /// A policy file whose distributions are not valid for the model.
    #[error("{file}: {source}")]
    Policy {
        /// The file.
        file: String,
        /// Why.
        #[source]
        source: PlanError,
    },
    /// A prediction run that could not be built or run.
    #[error(transparent)]
    Predict(PredictError),
    /// A hyperparameter given to a run that does not read it.
    #[error("--{} {why}", .name.replace('_', "-"))]
    Unread {
        /// The hyperparameter (`crate::options::HYPERPARAMETERS`).
        name: &'static str,
        /// Why the run does not read it.
        why: Unread,
    },
    /// An experiment's configuration with a key one of its runs does not read.
    #[error("{file}: [[config]] {index} ({}): {} {}", .key.label, .key.name, .key.why)]
    ExperimentUnread {
        /// The file.
        file: String,
        /// The configuration, from 1.
        index: usize,
        /// The run, the key and why it is not read.
        key: Box<UnreadKey>,
    },
    /// A hyperparameter's value that does not parse as its kind.
    #[error("--{}: cannot read '{given}' as its value", .name.replace('_', "-"))]
    HyperparameterValue {
        /// The hyperparameter.
        name: &'static str,
        /// The text given.
        given: String,
    },
    /// A name that is no hyperparameter.
    #[error("'{name}' is no hyperparameter")]
    UnknownHyperparameter {
        /// The name given.
        name: String,
    },
    /// A prediction option that the algorithm does not read.
    #[error("--{flag} does not apply to --algorithm {algorithm}")]
    NotRead {
        /// The option.
        flag: &'static str,
        /// The algorithm.
        algorithm: String,
    },
    /// A prediction sweep larger than [`crate::prediction::MAX_SWEEP_POINTS`].
    #[error(
        "{configs} configurations x {checkpoints} checkpoints is more than the {max} points a sweep may keep \
         (raise --metrics-every or give fewer values)"
    )]
    SweepTooLarge {
        /// Configurations (values of α x n x λ).
        configs: usize,
        /// Checkpoints per configuration.
        checkpoints: u64,
        /// The cap.
        max: u64,
    },
    /// A directory that could not be created.
    #[error("cannot create {}: {source}", .dir.display())]
    CreateDir {
        /// The directory.
        dir: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

fn names(paths: &[PathBuf]) -> String {
    paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" and ")
}

fn interrupted_tail(asked: &[PathBuf], kept: &[PathBuf]) -> String {
    match (asked.is_empty(), kept.is_empty()) {
        (true, _) => String::new(),
        (false, true) => {
            format!("; {} not written (as they were before the run; --keep-partial keeps what a run has)", names(asked))
        }
        (false, false) => format!(
            "; {} not written (as they were before the run); wrote what the run had to {} (--keep-partial)",
            names(asked),
            names(kept)
        ),
    }
}

fn kept_tail(kept: &[PathBuf]) -> String {
    if kept.is_empty() {
        String::new()
    } else {
        format!("; wrote what the run had to {} (--keep-partial)", names(kept))
    }
}

fn shown(problems: &[String]) -> String {
    problems.iter().take(10).cloned().collect::<Vec<_>>().join("\n  ")
}

fn more(problems: &[String]) -> String {
    if problems.len() > 10 {
        format!("\n  ... and {} more", problems.len() - 10)
    } else {
        String::new()
    }
}

impl LabError {
    /// The kind of failure.
    pub fn kind(&self) -> ErrorKind {
        use LabError as E;
        match self {
            E::Read(_) | E::DoesNotFit { .. } | E::NanInTable { .. } | E::Policy { .. } => ErrorKind::Input,
            E::Predict(PredictError::Run(RunError::Env { .. })) => ErrorKind::Environment,
            E::Predict(_)
            | E::NotRead { .. }
            | E::Unread { .. }
            | E::HyperparameterValue { .. }
            | E::UnknownHyperparameter { .. }
            | E::SweepTooLarge { .. }
            | E::SnapshotsOfASweep { .. }
            | E::TooManyRuns { .. }
            | E::SnapshotsTooLarge { .. } => ErrorKind::Usage,
            E::Write(e) => match e.kind {
                carrot_formats::ErrorKind::Io => ErrorKind::Runtime,
                carrot_formats::ErrorKind::Unsupported => ErrorKind::Usage,
                _ => ErrorKind::Input,
            },
            E::ExperimentRead { .. }
            | E::ExperimentToml { .. }
            | E::ExperimentJson { .. }
            | E::ExperimentEmpty { .. }
            | E::ExperimentNoSeeds { .. }
            | E::ExperimentBadSeeds { .. }
            | E::ExperimentDuplicateSeed { .. }
            | E::ExperimentSameDirectory { .. }
            | E::ExperimentConfig { .. }
            | E::ExperimentUnread { .. } => ErrorKind::Input,
            E::TerminalNotSupported(_)
            | E::Env(_)
            | E::UnknownEnvironment { .. }
            | E::ModelNotFound { .. }
            | E::UnknownAlgorithm { .. }
            | E::Schedule { .. }
            | E::Choice { .. }
            | E::RecipeEpsilonNotExponential
            | E::NoTimeLimit
            | E::TimeAware(_)
            | E::StartNeedsModel
            | E::EmptyBudget
            | E::TwoBudgets
            | E::NoEvaluationEpisodes
            | E::UnknownAction { .. }
            | E::Learn(_)
            | E::Horizon(_)
            | E::ExperimentConfigTooLarge { .. }
            | E::ExperimentTooLarge { .. }
            | E::BadSeeds { .. }
            | E::NoSeeds { .. }
            | E::TooManySeeds { .. } => ErrorKind::Usage,
            E::EnvFailed { .. } | E::Rollout(_) => ErrorKind::Environment,
            E::Interrupted { .. } | E::NotStarted | E::Plan(PlanError::Stopped { .. }) => ErrorKind::Interrupted,
            E::Plan(_) | E::CreateDir { .. } => ErrorKind::Runtime,
            E::Pomdp(carrot_algos::pomdp::PomdpError::Lp(_)) => ErrorKind::Runtime,
            E::Pomdp(_) => ErrorKind::Usage,
        }
    }
}

/// `r`, with a failed write as [`LabError::Write`].
pub fn written<T>(r: Result<T, FormatError>) -> Result<T, LabError> {
    r.map_err(LabError::Write)
}

/// A name that is none of a set of choices.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown value '{given}': expected one of {}", .known.join(", "))]
pub struct UnknownChoice {
    /// The name given.
    pub given: String,
    /// The names known.
    pub known: Vec<&'static str>,
}

/// A finite horizon whose time-dependent policy does not fit in memory.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "a horizon of {horizon} steps on {states} states needs about {} of memory for the time-dependent policy, \
     and {} is available",
    crate::memory::gib(*.need),
    crate::memory::gib(*.have)
)]
pub struct HorizonTooLong {
    /// The horizon.
    pub horizon: u32,
    /// The model's states.
    pub states: usize,
    /// Bytes needed.
    pub need: u128,
    /// Bytes available.
    pub have: u128,
}

/// Why a hyperparameter given is not read by the run ([`LabError::Unread`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Unread {
    /// Read only by other learners.
    #[error("is read only by {readers}, not by {algorithm}")]
    Learner {
        /// The run's learner.
        algorithm: &'static str,
        /// The learners that read it.
        readers: String,
    },
    /// Read only when exploring by another strategy.
    #[error("is read only when exploring by {needs}, and this run explores by {explores}")]
    Exploration {
        /// The strategy that reads it.
        needs: &'static str,
        /// The run's strategy.
        explores: &'static str,
    },
    /// A decay's parameter given with a whole ε schedule.
    #[error(
        "shapes the exponential schedule that a number epsilon starts, and epsilon {schedule} is a whole schedule \
         of its own (write its decay into it, or give epsilon as a number)"
    )]
    WholeSchedule {
        /// The schedule given.
        schedule: String,
    },
}

/// A key of an experiment's configuration that one of its runs does not read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnreadKey {
    /// The run's label.
    pub label: String,
    /// The key.
    pub name: &'static str,
    /// Why the run does not read it.
    pub why: Unread,
}
