//! Flag groups shared by several commands: where the environment comes
//! from, where random draws come from, how progress is reported, when to
//! colour, and the parser of the library's closed sets of choices.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

/// Where the environment comes from. Shared by every command that runs one.
#[derive(Debug, Args, Clone, Default)]
pub struct EnvOpts {
    /// Rewards file, when ENV is a course-format transitions file given separately.
    #[arg(long, value_name = "FILE")]
    pub rewards: Option<PathBuf>,
    /// Run this environment program (protocol v1 over its stdin/stdout) instead of ENV.
    #[arg(long, value_name = "COMMAND", conflicts_with = "env_tcp")]
    pub env_cmd: Option<String>,
    /// Connect to an environment server (`carrot serve`) instead of ENV.
    #[arg(long, value_name = "HOST:PORT")]
    pub env_tcp: Option<String>,
    /// Seconds an environment program or server has for each request: to take it and to send its whole reply.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0, allow_negative_numbers = true)]
    pub env_timeout: f64,
    /// The most states an environment program or server may declare (its Q-table is sized from them);
    /// it also allows 16 Q-table cells (state × action) per state, or 2^28 cells if more.
    #[arg(long, value_name = "N", default_value_t = carrot_remote::limits::DEFAULT_MAX_STATES)]
    pub env_max_states: usize,
    /// States to treat as terminal (for formats without terminal states, such as Cassandra's).
    #[arg(long, value_name = "STATE", num_args = 1..)]
    pub terminal: Vec<String>,
    /// Override the environment's time limit (steps per episode; 0 removes it). Training, evaluation and
    /// grading share it; an environment without one gets its recipe's (1000 steps unless the recipe says otherwise).
    #[arg(long, visible_alias = "max-episode-steps", value_name = "N")]
    pub time_limit: Option<u32>,
}

/// Options of commands that need an explicit model (a built-in or a file):
/// the file-side subset of [`EnvOpts`].
#[derive(Debug, Args, Clone, Default)]
pub struct ModelOpts {
    /// Rewards file, when ENV is a course-format transitions file given separately.
    #[arg(long, value_name = "FILE")]
    pub rewards: Option<PathBuf>,
    /// States to treat as terminal (for formats without terminal states, such as Cassandra's).
    #[arg(long, value_name = "STATE", num_args = 1..)]
    pub terminal: Vec<String>,
    /// Override the environment's time limit (steps per episode; 0 removes it). Training, evaluation and
    /// grading share it; an environment without one gets its recipe's (1000 steps unless the recipe says otherwise).
    #[arg(long, visible_alias = "max-episode-steps", value_name = "N")]
    pub time_limit: Option<u32>,
}

impl ModelOpts {
    /// The same options, with no environment program.
    pub fn to_env_opts(&self) -> EnvOpts {
        EnvOpts {
            rewards: self.rewards.clone(),
            terminal: self.terminal.clone(),
            time_limit: self.time_limit,
            env_timeout: 10.0,
            env_max_states: carrot_remote::limits::DEFAULT_MAX_STATES,
            ..EnvOpts::default()
        }
    }
}

pub use carrot_lab::options::{ObserveKind, RngKind, StartKind};

/// A clap parser for a closed set of choices defined once in the library
/// ([`carrot_lab::options::Choice`]): the names it accepts and their help.
pub fn choice<T: Copy + Send + Sync + 'static>(
    all: &'static [carrot_lab::options::Choice<T>],
) -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(all.iter().map(|c| PossibleValue::new(c.name).help(c.help)))
        // The parser accepts only the table's names, so the lookup always finds one.
        .map(move |name: String| all.iter().find(|c| c.name == name).map_or(all[0].value, |c| c.value))
}

/// Where random draws come from. Shared by every command that draws.
#[derive(Debug, Args, Clone, Copy)]
pub struct Seeding {
    /// Seed of every random draw (fixed by default, so runs are reproducible).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The environment's random stream.
    #[arg(long, value_parser = choice(RngKind::ALL), default_value_t)]
    pub rng: RngKind,
}

impl Seeding {
    /// The agent's and the environment's streams ([`carrot_lab::training::rngs`]),
    /// for the seed moved on by `offset` (evaluation after learning uses 1).
    pub fn streams(&self, offset: u64) -> (carrot_core::CarrotRng, carrot_core::CarrotRng) {
        carrot_lab::training::rngs(self.seed.wrapping_add(offset), self.rng)
    }
}

/// How progress is reported on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ProgressKind {
    /// A progress bar when stderr is a terminal and the run lasts over a second.
    #[default]
    Auto,
    /// JSON lines, one per episode or sweep.
    Json,
    /// Nothing.
    None,
}

/// When to colour terminal output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ColorKind {
    /// On a terminal, unless NO_COLOR is set.
    #[default]
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// The most threads `--threads` may ask for: past it a machine spends its
/// time creating threads (and the system refuses them, EAGAIN) before any work.
pub const MAX_THREADS: usize = 1024;

/// `--threads N`, checked against [`MAX_THREADS`] before any thread is
/// created (`None`, the default, is one per core: rayon's 0).
pub fn threads(n: Option<usize>) -> crate::error::Result<usize> {
    match n {
        Some(0) => Err(crate::error::CliError::usage("--threads must be at least 1 (leave it out for one per core)")),
        Some(n) if n > MAX_THREADS => Err(crate::error::CliError::usage(format!(
            "--threads {n} is more than the {MAX_THREADS} threads carrot runs at most"
        ))),
        Some(n) => Ok(n),
        None => Ok(0),
    }
}
