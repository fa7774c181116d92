//! The CLI's errors and their exit codes.
//!
//! | code | meaning |
//! |------|---------|
//! | 0 | success (a closed output pipe counts as success) |
//! | 1 | runtime failure (I/O, a run that could not finish) |
//! | 2 | usage error (bad flags, unknown environment name, bad option) |
//! | 3 | invalid input file (malformed model, Q-table or policy; names that do not match) |
//! | 4 | an environment program failed (crashed, timed out, broke the protocol) |
//! | 5 | `solve` stopped at its iteration limit before its stopping rule (results are still written; `--allow-unconverged` exits 0) |
//! | 130 | interrupted (Ctrl-C or SIGTERM): a run stopped within a second and wrote none of its files; with `--keep-partial` what it had is kept under their partial names |

use carrot_algos::driver::RunError;
use carrot_algos::planners::PlanError;
use carrot_formats::FormatError;
use carrot_lab::{ErrorKind, LabError};
use carrot_remote::RemoteError;
use thiserror::Error;

/// Success.
pub const EXIT_OK: i32 = 0;
/// A run that could not finish.
pub const EXIT_RUNTIME: i32 = 1;
/// Bad command line.
pub const EXIT_USAGE: i32 = 2;
/// A file that is not valid.
pub const EXIT_INPUT: i32 = 3;
/// An environment program that failed.
pub const EXIT_ENV: i32 = 4;
/// A planner that stopped at its iteration limit before its stopping rule.
pub const EXIT_UNCONVERGED: i32 = 5;
/// Interrupted by Ctrl-C.
pub const EXIT_INTERRUPTED: i32 = 130;

/// The help text's table of exit codes.
pub const EXIT_CODES_HELP: &str = "\
Exit codes:
  0  success
  1  runtime failure
  2  usage error (bad flag, unknown environment, bad option)
  3  invalid input file (malformed model, Q-table or policy, names that do not match)
  4  environment program failure (crashed, timed out, broke the protocol)
  5  solve stopped at its iteration limit before its stopping rule (see --allow-unconverged)
  130  interrupted (Ctrl-C, SIGTERM): no file of the run written; --keep-partial keeps q.partial.csv";

/// What went wrong, with the exit code it maps to ([`CliError::code`]).
///
/// The CLI's own complaints (a bad flag, a file that does not fit) are
/// messages of the class they belong to; a library's failure is carried as
/// the variant's source, and its message is the library error's own.
#[derive(Debug, Error)]
pub enum CliError {
    /// A bad command line (exit code 2).
    #[error("{0}")]
    Usage(String),
    /// A file that is not valid (exit code 3).
    #[error("{0}")]
    Input(String),
    /// A run that could not finish (exit code 1).
    #[error("{0}")]
    Runtime(String),
    /// Stopped by Ctrl-C (exit code 130).
    #[error("{0}")]
    Interrupted(String),
    /// A planner that stopped at its iteration limit (exit code 5).
    #[error("{0}")]
    Unconverged(String),
    /// A run, an evaluation, a grade or an experiment of the library (its [`carrot_lab::ErrorKind`] gives the code).
    #[error(transparent)]
    Lab(#[from] LabError),
    /// A file that could not be read or is not valid (exit code 3).
    #[error(transparent)]
    Read(#[from] FormatError),
    /// An output that cannot be written, found before the run: two outputs
    /// naming one file (exit code 2), anything else (exit code 1).
    #[error(transparent)]
    Output(#[from] carrot_formats::atomic::OutputError),
    /// An environment program or server that failed (exit code 4).
    #[error(transparent)]
    Remote(#[from] RemoteError),
    /// The server could not listen or serve (exit code 1).
    #[error(transparent)]
    Serve(RemoteError),
    /// A planner that failed on the environment `env`: a bad setting (exit
    /// code 2), a policy that does not fit (3), anything else (1).
    #[error("{env}: {source}")]
    Plan {
        /// What was being planned: the environment's name, or the step.
        env: String,
        /// Why.
        #[source]
        source: PlanError,
    },
    /// An environment that cannot be run (exit code 4), in the CLI's words.
    #[error("{0}")]
    Environment(String),
    /// An environment that failed while it was sampled (exit code 4).
    #[error("environment failed during episode {episode}, step {step}: {source}")]
    EnvFailed {
        /// Episode number.
        episode: u64,
        /// Step within the episode.
        step: u64,
        /// The failure.
        #[source]
        source: carrot_core::EnvError,
    },
    /// A sampling run that could not start (exit code 4).
    #[error(transparent)]
    Sampling(RunError),
    /// A file that could not be read, or read as what it should be (exit code 3).
    #[error("{file}: {source}")]
    InvalidFile {
        /// The file.
        file: String,
        /// Why: the system's or the reader's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A picture that could not be drawn, or a picture's file name whose
    /// extension is not .svg or .png: the one variant of every command that
    /// draws (`plot`, `report`, `learn --plot`, `play --route/--profile`).
    /// A file name is a usage error (exit code 2), a figure that cannot be
    /// drawn a runtime failure (exit code 1).
    #[error("{what}: {source}")]
    Draw {
        /// What was being drawn, or the flag that named the file.
        what: String,
        /// Why.
        #[source]
        source: carrot_plot::PlotError,
    },
    /// A generated model that cannot be built from the flags given (exit code 2).
    #[error("generate {what}: {source}")]
    Generate {
        /// The generator.
        what: &'static str,
        /// Why.
        #[source]
        source: carrot_core::ModelError,
    },
    /// A table that could not be graded (exit code 3).
    #[error(transparent)]
    Grade(#[from] carrot_lab::grading::GradeError),
    /// A fixed action sequence or a policy that could not be rolled out (exit code 1).
    #[error(transparent)]
    Rollout(#[from] RunError),
    /// The thread pool could not be built (exit code 1).
    #[error(transparent)]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// The step-by-step trace could not be written (exit code 1; a closed pipe is success).
    #[error("writing the trace: {0}")]
    Trace(#[source] std::io::Error),
    /// An I/O failure, such as writing standard output (exit code 1; a closed pipe is success).
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

impl CliError {
    /// Exit code 2.
    pub fn usage(m: impl Into<String>) -> CliError {
        CliError::Usage(m.into())
    }
    /// Exit code 3.
    pub fn input(m: impl Into<String>) -> CliError {
        CliError::Input(m.into())
    }
    /// Exit code 1.
    pub fn runtime(m: impl Into<String>) -> CliError {
        CliError::Runtime(m.into())
    }
    /// Exit code 130.
    pub fn interrupted(m: impl Into<String>) -> CliError {
        CliError::Interrupted(m.into())
    }
    /// Exit code 5.
    pub fn unconverged(m: impl Into<String>) -> CliError {
        CliError::Unconverged(m.into())
    }
    /// `file` could not be read, or read as what it should be.
    pub fn invalid_file(
        file: impl std::fmt::Display,
        source: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> CliError {
        CliError::InvalidFile { file: file.to_string(), source: source.into() }
    }
    /// A picture that could not be drawn (`what`: "cannot draw FILE"), or whose file name is not .svg or .png (`what`: the flag).
    pub fn draw(what: impl Into<String>, source: carrot_plot::PlotError) -> CliError {
        CliError::Draw { what: what.into(), source }
    }
    /// The picture format of `path`, given with `flag`: a name that is not .svg or .png is [`CliError::Draw`] (exit code 2).
    pub fn image_format(flag: &str, path: &std::path::Path) -> Result<carrot_plot::ImageFormat> {
        carrot_plot::ImageFormat::for_path(path).map_err(|e| CliError::draw(flag, e))
    }
    /// A planner's failure on `env`.
    pub fn plan(env: impl Into<String>, source: PlanError) -> CliError {
        CliError::Plan { env: env.into(), source }
    }

    /// The exit code.
    pub fn code(&self) -> i32 {
        match self {
            CliError::Usage(_) | CliError::Generate { .. } => EXIT_USAGE,
            CliError::Input(_) | CliError::Read(_) | CliError::Grade(_) | CliError::InvalidFile { .. } => EXIT_INPUT,
            CliError::Runtime(_)
            | CliError::Rollout(_)
            | CliError::Threads(_)
            | CliError::Trace(_)
            | CliError::Serve(_)
            | CliError::Io(_) => EXIT_RUNTIME,
            CliError::Draw { source, .. } => match source {
                carrot_plot::PlotError::UnknownImageFormat(_) => EXIT_USAGE,
                _ => EXIT_RUNTIME,
            },
            CliError::Output(e) => match e {
                carrot_formats::atomic::OutputError::SameFile { .. } => EXIT_USAGE,
                _ => EXIT_RUNTIME,
            },
            CliError::Interrupted(_) => EXIT_INTERRUPTED,
            CliError::Unconverged(_) => EXIT_UNCONVERGED,
            CliError::Remote(_) | CliError::Environment(_) | CliError::EnvFailed { .. } | CliError::Sampling(_) => {
                EXIT_ENV
            }
            CliError::Plan { source, .. } => match source {
                PlanError::InvalidSetting(_)
                | PlanError::NotContinuing { .. }
                | PlanError::Multichain { .. }
                | PlanError::GainNotConstant { .. } => EXIT_USAGE,
                PlanError::InvalidPolicy(_) => EXIT_INPUT,
                PlanError::Stopped { .. } => EXIT_INTERRUPTED,
                _ => EXIT_RUNTIME,
            },
            CliError::Lab(e) => match e.kind() {
                ErrorKind::Usage => EXIT_USAGE,
                ErrorKind::Input => EXIT_INPUT,
                ErrorKind::Runtime => EXIT_RUNTIME,
                ErrorKind::Environment => EXIT_ENV,
                ErrorKind::Interrupted => EXIT_INTERRUPTED,
            },
        }
    }

    /// The CLI's own advice after a library's error, where a command helps
    /// (the libraries' messages name no command).
    pub fn advice(&self) -> Option<&'static str> {
        match self {
            CliError::Lab(
                LabError::UnknownEnvironment { .. }
                | LabError::ModelNotFound { .. }
                | LabError::Env(carrot_envs::EnvsError::UnknownEnv { .. }),
            ) => Some("`carrot envs` lists the built-in environments"),
            CliError::Lab(LabError::Env(carrot_envs::EnvsError::NoModel { .. })) => Some(
                "solve, evaluate-policy, grade, export and the exact grade need an explicit model; \
                 learn, eval, play, sample and serve run on the simulator",
            ),
            _ => None,
        }
    }

    /// Whether this is a closed output pipe (`carrot ... | head`), which is
    /// success: a write of the CLI's own output whose I/O error is `BrokenPipe`.
    /// (A broken pipe to an environment program is that program's failure,
    /// and is carried inside [`CliError::Remote`], never here.)
    pub fn is_broken_pipe(&self) -> bool {
        match self {
            CliError::Io(e) | CliError::Trace(e) => e.kind() == std::io::ErrorKind::BrokenPipe,
            _ => false,
        }
    }
}

/// A failure to write an output file as a CLI error: an I/O failure (no such
/// directory, no permission) is a runtime failure (exit code 1), a file name
/// whose extension names no format it can be written in is a usage error
/// (exit code 2), anything else an invalid input (exit code 3).
pub fn written<T>(r: std::result::Result<T, FormatError>) -> Result<T> {
    Ok(carrot_lab::error::written(r)?)
}

/// Result alias.
pub type Result<T> = std::result::Result<T, CliError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_closed_pipe_is_known_by_its_io_kind_not_by_its_text() {
        let pipe = || std::io::Error::from(std::io::ErrorKind::BrokenPipe);
        assert!(CliError::Io(pipe()).is_broken_pipe());
        assert!(CliError::Trace(pipe()).is_broken_pipe());
        assert!(!CliError::runtime("Broken pipe").is_broken_pipe());
        assert!(!CliError::Io(std::io::Error::from(std::io::ErrorKind::PermissionDenied)).is_broken_pipe());
        let remote = RemoteError::Spawn { command: "env".into(), source: pipe() };
        assert!(!CliError::from(remote).is_broken_pipe());
    }

    #[test]
    fn every_error_keeps_its_documented_exit_code() {
        assert_eq!(CliError::usage("x").code(), 2);
        assert_eq!(CliError::input("x").code(), 3);
        assert_eq!(CliError::runtime("x").code(), 1);
        assert_eq!(CliError::interrupted("x").code(), 130);
        assert_eq!(CliError::unconverged("x").code(), 5);
        assert_eq!(CliError::from(LabError::NoTimeLimit).code(), 2);
        assert_eq!(CliError::from(LabError::NotStarted).code(), 130);
        let remote = RemoteError::Spawn { command: "env".into(), source: std::io::Error::other("no") };
        assert_eq!(CliError::from(remote).code(), 4);
    }

    #[test]
    fn a_picture_named_neither_svg_nor_png_is_a_usage_error_and_one_that_cannot_be_drawn_a_runtime_failure() {
        let named = CliError::image_format("--out", std::path::Path::new("curve.gif")).unwrap_err();
        assert_eq!(named.code(), EXIT_USAGE, "{named}");
        assert_eq!(named.to_string(), "--out: curve.gif: name a .svg or .png file");
        let big = carrot_plot::PlotError::TooLarge { width: 9000, height: 10, max: 8192 };
        assert_eq!(CliError::draw("--out curve.svg", big).code(), EXIT_RUNTIME);
        let many = carrot_plot::PlotError::OverLimit { what: "curves", found: 33, max: 32, setting: "max_curves" };
        assert_eq!(CliError::draw("--plot curve.png", many).code(), EXIT_RUNTIME);
    }
}
