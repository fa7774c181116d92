//! The command line: one struct per subcommand, whose doc comments are the
//! help text.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::error::EXIT_CODES_HELP;

const ABOUT: &str = "Tabular reinforcement learning on Markov decision processes: \
learn a Q-table, plan the optimum, grade what was learned, show it.";

const TOP_EXAMPLES: &str = "\
Examples:
  carrot learn                              learn the 3x3 delivery grid and grade it
  carrot learn personality --out q.csv      learn Agent_with_Personality, save Q
  carrot eval personality q.csv             run q.csv's greedy policy, report return
  carrot solve delivery-grid --out q_star.csv
  carrot check examples/personality.course  validate a model file, summarise it
  carrot envs                               list the built-in environments

An ENV is a built-in name (see `carrot envs`), a name with options
(frozen-lake:map=8x8,slippery=false) or a model file: course format, TOML,
ASCII grid, Cassandra .POMDP/.MDP or gymnasium-json.";

/// carrot: carrots for good behaviour, sticks for bad.
#[derive(Debug, Parser)]
#[command(name = "carrot", version, about = ABOUT, after_help = format!("{TOP_EXAMPLES}\n\n{EXIT_CODES_HELP}"))]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Learn a Q-table (Q-learning, SARSA, Double Q, n-step, traces, Monte Carlo, Dyna-Q), then show and grade it.
    #[command(after_help = LEARN_EXAMPLES)]
    Learn(Box<LearnArgs>),
    /// Run a Q-table's greedy policy in an environment and report the reward it collects.
    #[command(after_help = EVAL_EXAMPLES)]
    Eval(EvalArgs),
    /// Print a Q-table and, for grid environments, its greedy policy as arrows.
    #[command(after_help = SHOW_EXAMPLES)]
    Show(ShowArgs),
    /// Validate a model file and summarise it.
    #[command(after_help = CHECK_EXAMPLES)]
    Check(CheckArgs),
    /// List the built-in environments.
    #[command(after_help = ENVS_EXAMPLES)]
    Envs(EnvsArgs),
    /// Write an environment's model to a file format.
    #[command(after_help = EXPORT_EXAMPLES)]
    Export(ExportArgs),
    /// Roll out a fixed action sequence and print the states visited.
    #[command(after_help = ROLLOUT_EXAMPLES)]
    Rollout(RolloutArgs),
    /// Plan: V*, Q* and the optimal policy by value or policy iteration, or under a finite horizon.
    Solve(crate::cmd::solve::SolveArgs),
    /// The exact value of a policy (or a Q-table's greedy policy) from every state, with no sampling.
    EvaluatePolicy(crate::cmd::evaluate_policy::EvaluatePolicyArgs),
    /// Grade many Q-tables at once against the optimum, into one ranked table.
    Grade(crate::cmd::grade::GradeArgs),
    /// Generate a model: random sparse MDPs, pymdptoolbox's forest.
    Generate(crate::cmd::generate::GenerateArgs),
    /// Sample a training set: one row per transition, as CSV or JSONL.
    Sample(crate::cmd::sample::SampleArgs),
    /// Serve an environment over TCP with protocol v1 (docs/protocol.md).
    Serve(crate::cmd::serve::ServeArgs),
    /// Run a grid of learners x hyperparameters x seeds on environments, in parallel; rank the results.
    Compare(crate::cmd::compare::CompareArgs),
    /// Plot learning curves or schedules from metrics files, as PNG or SVG.
    Plot(crate::cmd::plot::PlotArgs),
    /// Play a Q-table's greedy policy step by step, with each step's reward and output text.
    Play(crate::cmd::play::PlayArgs),
    /// Write one self-contained HTML report: environment, hyperparameters, curves, policy map, grade.
    Report(crate::cmd::report::ReportArgs),
}

const LEARN_EXAMPLES: &str = "\
Examples:
  carrot learn                                      the refresher's 3x3 delivery grid, default recipe
  carrot learn delivery-grid --episodes 2000 --alpha 0.1 --gamma 0.9 --out q.csv
  carrot learn delivery-grid --algorithm sarsa --epsilon const:0.1
  carrot learn FrozenLake-v1 --algorithm q-lambda --lambda 0.8 --traces accumulating
  carrot learn personality --alpha visits:1 --observe percept --out q.json
  carrot learn delivery-grid --first-actions right --steps 1   replay the refresher's first update
  carrot learn FrozenLake8x8-v1 --seeds 0..30 --out q.npy --metrics m.csv   30 seeds in parallel
  carrot learn robot-nav --start exploring --metrics m.csv --metrics-every 50
  carrot learn --env-cmd \"python3 my_env.py\" --episodes 500 --out q.csv
  carrot learn delivery-grid --from transitions.csv --offline model   offline, from a log

Epsilon-greedy: eps_t = max(eps_min, eps0 * decay^t); t counts episodes (or steps with --decay-per step).
Update (q-learning): Q(S,A) <- Q(S,A) + alpha [R + gamma max_a Q(S',a) - Q(S,A)]; no bootstrap from a
terminal S', a time-limit truncation does bootstrap. Ties in argmax are broken at random from the seed.
docs/algorithms.md writes out every learner's update and how it treats terminated and truncated episodes.

Schedules (--alpha, --epsilon, --temperature): a number, const:V, exp:START:DECAY:MIN
(max(MIN, START*DECAY^t)), linear:START:END:T, poly:START:POWER:MIN (max(MIN, START/(1+t)^POWER)),
or visits:SCALE[:POWER] (SCALE/n^POWER, n the visits of the pair: visits:1 is the sample average);
append @episode, @step or @visit to choose what t counts.

Episodes last at most the environment's time limit (--time-limit sets it), else the recipe's (1000
steps unless the recipe says otherwise); evaluation and grading use the same limit. A model with no
terminal state learns from uniform starts unless --start says otherwise; a model with terminal
states learns from its start, then goes on from exploring starts until every reachable pair was tried
--cover-visits times (30), and says so.
Defaults come from the environment's recipe (printed with the results); flags override them.
The Q-table file format follows the extension: .csv (state,<actions> rows), .json (with metadata), .npy.
Ctrl-C stops after the episode in progress; with --keep-partial the table learned so far is written.";

const EVAL_EXAMPLES: &str = "\
Examples:
  carrot eval delivery-grid q.csv
  carrot eval personality q.csv --episodes 10000 --seed 7 --json
  carrot eval --env-cmd \"python3 my_env.py\" q.csv

The JSON object has the keys mean_return (undiscounted, \"the reward given\"), std_return, ci95
(half-width), mean_discounted_return, mean_length, goal_rate and episodes.
The Q-table's state and action names must match the environment's.";

const SHOW_EXAMPLES: &str = "\
Examples:
  carrot show q.csv
  carrot show q.csv --env delivery-grid

The policy draws each state's first maximal action. When a state's maximum is tied, a list follows the
map, headed \"Tied maxima\": each such state with all its tied actions (terminal and reset states left out). Grading
(eval's exact grade, evaluate-policy, learn's report) takes tied actions with equal probability, as a greedy
agent breaks ties at random, so a tied state scores the average of its tied actions.";

const CHECK_EXAMPLES: &str = "\
Examples:
  carrot check examples/personality.course
  carrot check transitions.txt --rewards rewards.txt
  carrot check maze.grid --json";

const ENVS_EXAMPLES: &str = "\
Examples:
  carrot envs
  carrot envs --json";

const EXPORT_EXAMPLES: &str = "\
Examples:
  carrot export personality --format course
  carrot export delivery-grid --format toml --out delivery.toml
  carrot export FrozenLake-v1 --format gymnasium-json --out frozen.json
  carrot export examples/tiger.POMDP --format cassandra";

const ROLLOUT_EXAMPLES: &str = "\
Examples:
  carrot rollout FrozenLake-v1 --seed 42 --rng numpy --actions 1,2,2,1 --json

The episode restarts (without a new seed) whenever it terminates or is truncated. With --rng numpy
the environment's draws reproduce Gymnasium's: reset(seed=S) then one uniform per reset and per step.";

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
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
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

/// `carrot learn`.
#[derive(Debug, Args)]
pub struct LearnArgs {
    /// The environment [default: delivery-grid].
    #[arg(value_name = "ENV")]
    pub env: Option<String>,
    #[command(flatten)]
    pub env_opts: EnvOpts,
    #[command(flatten)]
    pub learner: crate::learner_opts::LearnerArgs,
    /// Number of episodes to learn for [default: the recipe's].
    #[arg(long, value_name = "N", conflicts_with = "steps")]
    pub episodes: Option<u64>,
    /// Number of steps to learn for (instead of episodes).
    #[arg(long, value_name = "N")]
    pub steps: Option<u64>,
    /// Where episodes start [default: model, then a covering pass (see --cover-visits); uniform for a
    /// model with no terminal state].
    #[arg(long, value_parser = choice(StartKind::ALL), value_name = "WHERE")]
    pub start: Option<StartKind>,
    /// With the default start on a model with terminal states: after the run, go on from exploring
    /// starts at the states whose pairs were tried fewer than K times, until none is (at most as many
    /// episodes again); 0 never does. `--start model` turns it off too.
    #[arg(long, value_name = "K", default_value_t = carrot_lab::training::DEFAULT_COVER_VISITS)]
    pub cover_visits: u64,
    /// Learn over states or over percepts.
    #[arg(long, value_parser = choice(ObserveKind::ALL), default_value_t)]
    pub observe: ObserveKind,
    /// Force the first actions of the run (names or indices, comma-separated), e.g. to replay a worked example.
    #[arg(long, value_name = "A,B,...", value_delimiter = ',')]
    pub first_actions: Vec<String>,
    #[command(flatten)]
    pub seeding: Seeding,
    /// Run these seeds in parallel instead of --seed: a range 0..30 (30 excluded) or a list 1,5,9.
    /// Each seed's files get `.seedN` before their extension and are byte-identical to a run of that seed alone.
    #[arg(long, value_name = "SEEDS", conflicts_with = "first_actions")]
    pub seeds: Option<String>,
    /// Threads for --seeds [default: one per core].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Write the Q-table here (.csv, .json or .npy).
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write per-episode metrics here (.csv or .jsonl): return, length, epsilon, alpha, mean |TD error|,
    /// and the exact value of the greedy policy every --metrics-every episodes on explicit models.
    #[arg(long, value_name = "FILE")]
    pub metrics: Option<PathBuf>,
    /// Draw the learning curve here (.png or .svg): return per episode with a rolling mean; with --seeds,
    /// the mean over seeds with a 95% band.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// With --metrics: compute the greedy policy's exact value every K episodes (0: never).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub metrics_every: u64,
    /// Episodes of greedy evaluation after learning (0 to skip).
    #[arg(long, value_name = "N", default_value_t = carrot_lab::options::DEFAULT_EVAL_EPISODES)]
    pub eval_episodes: u64,
    /// Skip the exact grade against the optimum (it is skipped anyway above 200,000 states).
    #[arg(long)]
    pub no_grade: bool,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    pub json: bool,
    /// Print only the summary: no Q-table and no policy map.
    #[arg(long, short)]
    pub quiet: bool,
    /// Progress reporting on stderr.
    #[arg(long, value_enum, default_value_t)]
    pub progress: ProgressKind,
    /// Write the output file even when the run fails or is interrupted part-way (with a warning).
    #[arg(long)]
    pub keep_partial: bool,
    /// Learn offline from a training set (`carrot sample` writes one) instead of running the environment.
    #[arg(long, value_name = "TRANSITIONS")]
    pub from: Option<PathBuf>,
    /// With --from: replay the log by batch Q-learning, or plan in the maximum-likelihood model.
    #[arg(long, value_enum, default_value_t, requires = "from")]
    pub offline: crate::cmd::offline::OfflineMethod,
}

impl LearnArgs {
    /// The run's options, as the library takes them.
    pub fn options(&self) -> carrot_lab::LearnOptions {
        carrot_lab::LearnOptions {
            episodes: self.episodes,
            steps: self.steps,
            time_limit: self.env_opts.time_limit,
            start: self.start,
            cover_visits: Some(self.cover_visits),
            observe: self.observe,
            first_actions: self.first_actions.clone(),
            seed: self.seeding.seed,
            rng: self.seeding.rng,
            metrics_every: self.metrics_every,
            eval_episodes: self.eval_episodes,
            no_grade: self.no_grade,
            ..carrot_lab::LearnOptions::from_learner(self.learner.options())
        }
    }
}

/// `carrot eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The environment, then the Q-table file (the environment is omitted with --env-cmd/--env-tcp).
    #[arg(value_name = "ENV Q-FILE", num_args = 1..=2, required = true)]
    pub args: Vec<String>,
    #[command(flatten)]
    pub env_opts: EnvOpts,
    /// Number of episodes.
    #[arg(long, value_name = "N", default_value_t = carrot_lab::grading::DEFAULT_EVAL_RUN_EPISODES)]
    pub episodes: u64,
    /// Observe states or percepts (must match how the table was learned).
    #[arg(long, value_parser = choice(ObserveKind::ALL), default_value_t)]
    pub observe: ObserveKind,
    #[command(flatten)]
    pub seeding: Seeding,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `carrot show`.
#[derive(Debug, Args)]
pub struct ShowArgs {
    /// The Q-table file.
    #[arg(value_name = "Q-FILE")]
    pub qfile: PathBuf,
    /// The environment, to draw the policy on its grid.
    #[arg(long, value_name = "ENV")]
    pub env: Option<String>,
    /// Digits after the decimal point.
    #[arg(long, default_value_t = 3)]
    pub precision: usize,
    /// Colour the greedy actions, the map and the values: auto (a terminal, unless NO_COLOR is set), always, never.
    #[arg(long, value_enum, default_value_t)]
    pub color: ColorKind,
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

/// `carrot check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The model file.
    #[arg(value_name = "FILE")]
    pub file: String,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `carrot envs`.
#[derive(Debug, Args)]
pub struct EnvsArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `carrot export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The environment.
    #[arg(value_name = "ENV")]
    pub env: String,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// The format.
    #[arg(long, short, value_parser = crate::cmd::export::format_values())]
    pub format: String,
    /// Write here instead of standard output.
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `carrot rollout`.
#[derive(Debug, Args)]
pub struct RolloutArgs {
    /// The environment.
    #[arg(value_name = "ENV")]
    pub env: String,
    #[command(flatten)]
    pub env_opts: ModelOpts,
    /// The actions, comma-separated (names or indices).
    #[arg(long, value_name = "A,B,...", value_delimiter = ',', required = true)]
    pub actions: Vec<String>,
    #[command(flatten)]
    pub seeding: Seeding,
    /// Print JSON: {"states": [...], "rewards": [...], "terminated": [...], "truncated": [...]}.
    #[arg(long)]
    pub json: bool,
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn every_subcommand_s_flags_are_consistent() {
        // Duplicate or clashing flag names (an alias included) panic here, not in a user's hands.
        super::Cli::command().debug_assert();
    }
}
