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
//! | 130 | interrupted (Ctrl-C): a learning run stopped after the episode in progress; with `--keep-partial` its table was written |

use std::fmt;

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
  130  interrupted (Ctrl-C); learn --keep-partial keeps the table learned so far";

/// An error with the exit code it maps to.
#[derive(Debug)]
pub struct CliError {
    /// Exit code.
    pub code: i32,
    /// Message, with its context.
    pub message: String,
}

impl CliError {
    /// Exit code 2.
    pub fn usage(m: impl Into<String>) -> CliError {
        CliError { code: EXIT_USAGE, message: m.into() }
    }
    /// Exit code 3.
    pub fn input(m: impl Into<String>) -> CliError {
        CliError { code: EXIT_INPUT, message: m.into() }
    }
    /// Exit code 1.
    pub fn runtime(m: impl Into<String>) -> CliError {
        CliError { code: EXIT_RUNTIME, message: m.into() }
    }
    /// Exit code 130.
    pub fn interrupted(m: impl Into<String>) -> CliError {
        CliError { code: EXIT_INTERRUPTED, message: m.into() }
    }
    /// Exit code 4.
    pub fn env(m: impl Into<String>) -> CliError {
        CliError { code: EXIT_ENV, message: m.into() }
    }
    /// Exit code 5.
    pub fn unconverged(m: impl Into<String>) -> CliError {
        CliError { code: EXIT_UNCONVERGED, message: m.into() }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<carrot_formats::FormatError> for CliError {
    fn from(e: carrot_formats::FormatError) -> Self {
        CliError::input(e.to_string())
    }
}

impl From<carrot_lab::LabError> for CliError {
    fn from(e: carrot_lab::LabError) -> Self {
        use carrot_lab::ErrorKind;
        let code = match e.kind() {
            ErrorKind::Usage => EXIT_USAGE,
            ErrorKind::Input => EXIT_INPUT,
            ErrorKind::Runtime => EXIT_RUNTIME,
            ErrorKind::Environment => EXIT_ENV,
            ErrorKind::Interrupted => EXIT_INTERRUPTED,
        };
        CliError { code, message: e.to_string() }
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError::runtime(e.to_string())
    }
}

/// A failure to write an output file as a CLI error: an I/O failure (no such
/// directory, no permission) is a runtime failure (exit code 1), a file name
/// whose extension names no format it can be written in is a usage error
/// (exit code 2), anything else an invalid input (exit code 3).
pub fn written<T>(r: std::result::Result<T, carrot_formats::FormatError>) -> Result<T> {
    Ok(carrot_lab::error::written(r)?)
}

pub use carrot_lab::grading::chain;

/// Result alias.
pub type Result<T> = std::result::Result<T, CliError>;
