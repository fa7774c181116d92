//! `carrot sample`: run a behaviour policy in an environment and log every
//! transition, one row each, as a training set for `carrot learn --from`.
//!
//! The behaviour policy is uniform random, the greedy policy of a Q-table, or
//! an ε-greedy mix of the two. The agent's draws (its actions and ties) come
//! from one random stream and the environment's from another, both seeded by
//! `--seed`, so the same seed gives the same log in-process and through an
//! environment program.

use std::path::{Path, PathBuf};

use carrot_algos::driver::{run_episodes, Agent, Budget, Clock, Run, RunError, Stop};
use carrot_core::{Env, Experience, Mdp, MdpEnv, Observe, Observer, QTable, TimeLimit, Transition};
use carrot_formats::transitions::{TransitionFormat, TransitionWriter};
use rand::Rng;

use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::flags::{EnvOpts, ObserveKind, Seeding};
use crate::output;
use carrot_lab::recipes::{recipe_for, time_limit};

const SAMPLE_EXAMPLES: &str = "\
Examples:
  carrot sample delivery-grid --episodes 200 --policy random --seed 1 --out t.csv
  carrot sample personality --episodes 100 --policy epsilon:0.1:q.csv --out t.jsonl
  carrot sample --env-cmd \"python3 my_env.py\" --episodes 50 --out t.csv
  carrot learn delivery-grid --from t.csv --offline model

Columns: episode, t, state, action, reward, next_state, percept, terminated, truncated, text.
The format follows the extension: .jsonl (or .ndjson, .json) is JSON Lines, anything else CSV.
Episodes last at most the environment's time limit (--time-limit sets it), else its recipe's
(1000 steps unless the recipe says otherwise); a cut episode ends with a row marked truncated.
A run that fails or is interrupted part-way (Ctrl-C, SIGTERM) leaves --out as it was; with --keep-partial
the rows sampled so far go to its partial name (t.partial.csv) and the message names it.";

/// `carrot sample`.
#[derive(Debug, clap::Args)]
#[command(after_help = SAMPLE_EXAMPLES)]
pub struct SampleArgs {
    /// The environment (omitted with --env-cmd/--env-tcp).
    #[arg(value_name = "ENV")]
    pub env: Option<String>,
    #[command(flatten)]
    pub env_opts: EnvOpts,
    /// Number of episodes to sample.
    #[arg(long, value_name = "N", default_value_t = 100)]
    pub episodes: u64,
    /// The behaviour policy: `random`, a Q-table file (its greedy policy), or `epsilon:EPS:Q-FILE`.
    #[arg(long, value_name = "POLICY", default_value = "random")]
    pub policy: String,
    /// What a Q-table policy is keyed on: states or percepts.
    #[arg(long, value_parser = crate::flags::choice(ObserveKind::ALL), default_value_t)]
    pub observe: ObserveKind,
    #[command(flatten)]
    pub seeding: Seeding,
    /// Write the training set here (.csv or .jsonl).
    #[arg(long, short, value_name = "FILE")]
    pub out: PathBuf,
    /// When the run fails or is interrupted part-way, keep the rows sampled so far as FILE's partial name (t.partial.csv).
    #[arg(long)]
    pub keep_partial: bool,
}

/// A behaviour policy, parsed from `--policy`.
#[derive(Debug)]
pub enum Behaviour {
    /// Uniform over the actions.
    Random,
    /// With probability `epsilon` a uniform action, else the table's greedy one (ties at random).
    Greedy {
        /// The table.
        q: QTable,
        /// The exploration rate (0 for the plain greedy policy).
        epsilon: f64,
    },
}

impl Behaviour {
    /// Parse `random`, `Q-FILE` or `epsilon:EPS:Q-FILE`.
    pub fn parse(spec: &str) -> Result<Behaviour> {
        let spec = spec.trim();
        if spec == "random" {
            return Ok(Behaviour::Random);
        }
        let bad = |why: String| {
            CliError::usage(format!(
                "bad --policy '{spec}': {why}; expected `random`, a Q-table file, or `epsilon:EPS:Q-FILE` (e.g. epsilon:0.1:q.csv)"
            ))
        };
        let (epsilon, file) = if let Some(rest) = spec.strip_prefix("epsilon:") {
            let Some((eps, file)) = rest.split_once(':') else {
                return Err(bad(String::from("`epsilon:` needs a rate and a file")));
            };
            let eps: f64 = eps.trim().parse().map_err(|_| bad(format!("'{eps}' is not a number")))?;
            if !(0.0..=1.0).contains(&eps) {
                return Err(bad(format!("epsilon must be in [0, 1], found {eps}")));
            }
            (eps, file)
        } else {
            (0.0, spec)
        };
        if file.is_empty() {
            return Err(bad(String::from("no Q-table file given")));
        }
        let path = Path::new(file);
        if !path.is_file() {
            return Err(bad(format!("there is no file '{file}'")));
        }
        let q = carrot_lab::grading::read_policy_table(path)?;
        Ok(Behaviour::Greedy { q, epsilon })
    }
}

/// The behaviour policy acting in an environment with `actions` actions.
struct Acting<'b> {
    behaviour: &'b Behaviour,
    actions: usize,
}

impl Agent for Acting<'_> {
    /// An observation the table has no row for gets a uniform action.
    #[inline]
    fn act<R: Rng + ?Sized>(&mut self, _clock: &Clock, obs: usize, rng: &mut R) -> usize {
        match self.behaviour {
            Behaviour::Random => rng.random_range(0..self.actions),
            Behaviour::Greedy { q, epsilon } => {
                if (*epsilon > 0.0 && rng.random::<f64>() < *epsilon) || obs >= q.rows() {
                    rng.random_range(0..self.actions)
                } else {
                    q.greedy(obs, rng)
                }
            }
        }
    }
}

/// Writes every transition as a row; a failed write stops the run.
struct Log {
    writer: TransitionWriter,
    failed: Option<CliError>,
}

impl Observer for Log {
    fn step(&mut self, e: &Experience<'_>) {
        if self.failed.is_some() {
            return;
        }
        let row = Transition {
            episode: e.episode,
            t: e.t,
            state: e.state,
            action: e.action,
            reward: e.reward,
            next_state: e.next_state,
            percept: e.percept,
            terminated: e.terminated,
            truncated: e.truncated,
            text: e.text.to_string(),
        };
        if let Err(err) = crate::error::written(self.writer.write(&row)) {
            self.failed = Some(err);
        }
    }
    fn should_stop(&self) -> bool {
        self.failed.is_some() || crate::interrupt::requested()
    }
}

pub fn run(args: SampleArgs) -> Result<()> {
    if args.episodes == 0 {
        return Err(CliError::usage("--episodes must be at least 1"));
    }
    let behaviour = Behaviour::parse(&args.policy)?;
    carrot_formats::atomic::check_outputs(&[("--out", &args.out)])?;
    let remote = args.env_opts.env_cmd.is_some() || args.env_opts.env_tcp.is_some();
    if remote && args.env.is_some() {
        return Err(CliError::usage("give either ENV or --env-cmd/--env-tcp, not both"));
    }
    let name = envarg::display_name(args.env.as_deref(), "", &args.env_opts);
    let loaded = envarg::load(args.env.as_deref(), None, &args.env_opts)?;
    match loaded {
        Loaded::Model(m) => run_in(MdpEnv::new(&m), Some(&m), &name, &behaviour, &args),
        Loaded::Remote(mut r) => run_in(r.as_mut(), None, &name, &behaviour, &args),
        Loaded::Simulator(mut s) => carrot_envs::with_sim!(s, env => run_in(env, None, &name, &behaviour, &args)),
    }
}

fn run_in<E: Env>(env: E, model: Option<&Mdp>, name: &str, behaviour: &Behaviour, args: &SampleArgs) -> Result<()> {
    let spec = env.spec().clone();
    if spec.actions == 0 {
        return Err(CliError::Environment("the environment has no actions".into()));
    }
    let observe = match args.observe {
        ObserveKind::State => Observe::State,
        ObserveKind::Percept => Observe::Percept,
    };
    if let Behaviour::Greedy { q, .. } = behaviour {
        carrot_lab::grading::check_fit(q, &spec, observe, &args.policy)?;
    }
    let (limit, _) = time_limit(args.env_opts.time_limit, &spec, &recipe_for(name, model));
    let mut env = TimeLimit::with_limit(env, limit);
    let writer = crate::error::written(TransitionWriter::create(&args.out, TransitionFormat::from_path(&args.out)))?;
    let mut log = Log { writer, failed: None };
    let (mut agent_rng, mut env_rng) = args.seeding.streams(0);
    let run = Run::new(Budget::Episodes(args.episodes)).observing(observe);
    let mut agent = Acting { behaviour, actions: spec.actions };
    crate::interrupt::install();
    let result = run_episodes(&mut env, &mut agent, &run, &mut agent_rng, &mut env_rng, &mut log);
    if let Some(e) = log.failed {
        return Err(e);
    }
    let out = args.out.display();
    // What a run that stops early keeps: nothing (the file is as it was), or with
    // --keep-partial the rows sampled so far under the file's partial name.
    let kept = |writer: TransitionWriter| -> Result<String> {
        if !args.keep_partial {
            return Ok(format!("{out} not written (as it was before the run; --keep-partial keeps the rows sampled)"));
        }
        let (path, rows) = crate::error::written(writer.finish_partial())?;
        Ok(format!(
            "{out} not written (as it was before the run); wrote the {rows} transitions sampled to {} (--keep-partial)",
            path.display()
        ))
    };
    match result {
        Ok(summary) if summary.stop == Stop::Observer => {
            let what = kept(log.writer)?;
            Err(CliError::interrupted(format!("interrupted after {} episodes; {what}", summary.episodes)))
        }
        Ok(summary) => {
            let rows = crate::error::written(log.writer.finish())?;
            output::print(&format!("wrote {rows} transitions ({} episodes) to {out}\n", summary.episodes))
        }
        Err(RunError::Env { episode, step, source }) => {
            output::eprint_line(&format!("warning: the run failed; {}", kept(log.writer)?));
            Err(CliError::EnvFailed { episode, step, source })
        }
        Err(e) => Err(CliError::Sampling(e)),
    }
}
