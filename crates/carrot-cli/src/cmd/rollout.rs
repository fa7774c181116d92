//! `carrot rollout`: a fixed action sequence, restarting on episode end;
//! prints every state visited (after each reset and each step).

use clap::Args;

use crate::flags::{ModelOpts, Seeding};

use carrot_algos::evaluation::replay_actions;
use carrot_core::MdpEnv;
use serde_json::json;

use crate::envarg;
use crate::error::{CliError, Result};
use crate::output;

pub fn run(args: RolloutArgs) -> Result<()> {
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let actions = envarg::parse_actions(&args.actions, m.action_names(), m.num_actions())?;
    let (_, mut rng) = args.seeding.streams(0);
    let replay = replay_actions(&mut MdpEnv::timed(&m), &actions, &mut rng).map_err(CliError::Rollout)?;
    if args.json {
        let v = json!({"states": replay.states, "rewards": replay.rewards, "terminated": replay.terminated, "truncated": replay.truncated});
        return output::print(&format!("{v}\n"));
    }
    let names: Vec<&str> = replay.states.iter().map(|&s| m.state_names()[s].as_str()).collect();
    output::print(&format!("{}\n", names.join(" ")))
}

const ROLLOUT_EXAMPLES: &str = "\
Examples:
  carrot rollout FrozenLake-v1 --seed 42 --rng numpy --actions 1,2,2,1 --json

The episode restarts (without a new seed) whenever it terminates or is truncated. With --rng numpy
the environment's draws reproduce Gymnasium's: reset(seed=S) then one uniform per reset and per
step.";

/// `carrot rollout`.
#[derive(Debug, Args)]
#[command(after_help = ROLLOUT_EXAMPLES)]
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
