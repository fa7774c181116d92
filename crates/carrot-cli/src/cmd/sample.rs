//! `carrot sample`: run a behaviour policy in an environment and log every
//! transition, one row each, as a training set for `carrot learn --from`.
//!
//! The behaviour policy is uniform random, the greedy policy of a Q-table, or
//! an ε-greedy mix of the two. The agent's draws (its actions and ties) come
//! from one random stream and the environment's from another, both seeded by
//! `--seed`, so the same seed gives the same log in-process and through an
//! environment program.

use std::path::{Path, PathBuf};

use carrot_core::{Env, MdpEnv, Observe, QTable, Transition};
use carrot_formats::transitions::{TransitionFormat, TransitionWriter};
use rand::Rng;

use crate::app::{EnvOpts, ObserveKind, Seeding};
use crate::envarg::{self, Loaded};
use crate::error::{CliError, Result};
use crate::output;

const SAMPLE_EXAMPLES: &str = "\
Examples:
  carrot sample delivery-grid --episodes 200 --policy random --seed 1 --out t.csv
  carrot sample personality --episodes 100 --policy epsilon:0.1:q.csv --out t.jsonl
  carrot sample --env-cmd \"python3 my_env.py\" --episodes 50 --out t.csv
  carrot learn delivery-grid --from t.csv --offline model

Columns: episode, t, state, action, reward, next_state, percept, terminated, truncated, text.
The format follows the extension: .jsonl (or .ndjson, .json) is JSON Lines, anything else CSV.
An episode cut by --max-episode-steps ends with a row marked truncated.
A run that fails part-way writes nothing, unless --keep-partial is given.";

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
    /// Cap on steps per episode (the last step of a capped episode is marked truncated).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub max_episode_steps: u64,
    /// What a Q-table policy is keyed on: states or percepts.
    #[arg(long, value_enum, default_value_t)]
    pub observe: ObserveKind,
    #[command(flatten)]
    pub seeding: Seeding,
    /// Write the training set here (.csv or .jsonl).
    #[arg(long, short, value_name = "FILE")]
    pub out: PathBuf,
    /// Write the rows sampled so far even when the run fails part-way (with a warning).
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
        let q = crate::cmd::read_policy_table(path)?;
        Ok(Behaviour::Greedy { q, epsilon })
    }

    /// The action in observation `obs` of an environment with `actions` actions.
    /// An observation the table has no row for gets a uniform action.
    fn choose<R: Rng + ?Sized>(&self, obs: usize, actions: usize, rng: &mut R) -> usize {
        match self {
            Behaviour::Random => rng.random_range(0..actions),
            Behaviour::Greedy { q, epsilon } => {
                if (*epsilon > 0.0 && rng.random::<f64>() < *epsilon) || obs >= q.rows() {
                    rng.random_range(0..actions)
                } else {
                    q.greedy(obs, rng)
                }
            }
        }
    }
}

pub fn run(args: SampleArgs) -> Result<()> {
    if args.episodes == 0 || args.max_episode_steps == 0 {
        return Err(CliError::usage("--episodes and --max-episode-steps must be at least 1"));
    }
    let behaviour = Behaviour::parse(&args.policy)?;
    let remote = args.env_opts.env_cmd.is_some() || args.env_opts.env_tcp.is_some();
    if remote && args.env.is_some() {
        return Err(CliError::usage("give either ENV or --env-cmd/--env-tcp, not both"));
    }
    let loaded = envarg::load(args.env.as_deref(), None, &args.env_opts)?;
    match loaded {
        Loaded::Model(m) => run_in(&mut MdpEnv::new(&m), &behaviour, &args),
        Loaded::Remote(mut r) => run_in(r.as_mut(), &behaviour, &args),
    }
}

fn run_in<E: Env>(env: &mut E, behaviour: &Behaviour, args: &SampleArgs) -> Result<()> {
    let spec = env.spec().clone();
    if spec.actions == 0 {
        return Err(CliError::env("the environment has no actions"));
    }
    let observe = match args.observe {
        ObserveKind::State => Observe::State,
        ObserveKind::Percept => Observe::Percept,
    };
    if let Behaviour::Greedy { q, .. } = behaviour {
        crate::cmd::eval::check_fit(q, &spec, observe, &args.policy)?;
    }
    let mut writer =
        crate::error::written(TransitionWriter::create(&args.out, TransitionFormat::from_path(&args.out)))?;
    let (mut agent_rng, mut env_rng) = args.seeding.streams(0);
    let mut episodes_done = 0u64;
    let mut failure = None;
    'episodes: for episode in 0..args.episodes {
        let start = match env.reset(&mut env_rng) {
            Ok(r) => r,
            Err(e) => {
                failure = Some(format!("environment failed at the reset of episode {episode}: {e}"));
                break;
            }
        };
        let (mut state, mut obs) = (start.state, observe.of_reset(&start));
        for t in 0..args.max_episode_steps {
            let action = behaviour.choose(obs, spec.actions, &mut agent_rng);
            let step = match env.step(action, &mut env_rng) {
                Ok(s) => s,
                Err(e) => {
                    failure = Some(format!("environment failed during episode {episode}, step {t}: {e}"));
                    break 'episodes;
                }
            };
            let capped = t + 1 == args.max_episode_steps && !step.terminated;
            crate::error::written(writer.write(&Transition {
                episode,
                t,
                state,
                action,
                reward: step.reward,
                next_state: step.state,
                percept: step.percept,
                terminated: step.terminated,
                truncated: step.truncated || capped,
                text: env.text().to_string(),
            }))?;
            state = step.state;
            obs = observe.of_step(&step);
            if step.terminated || step.truncated {
                break;
            }
        }
        episodes_done += 1;
    }
    let out = args.out.display();
    if let Some(msg) = failure {
        if args.keep_partial {
            let rows = crate::error::written(writer.finish())?;
            eprintln!(
                "warning: the run failed; wrote the {rows} transitions sampled before the failure ({episodes_done} complete episodes) to {out} (--keep-partial)"
            );
        }
        return Err(CliError::env(msg));
    }
    let rows = crate::error::written(writer.finish())?;
    output::print(&format!("wrote {rows} transitions ({episodes_done} episodes) to {out}\n"))
}
