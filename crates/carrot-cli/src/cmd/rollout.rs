//! `carrot rollout`: a fixed action sequence, restarting on episode end;
//! prints every state visited (after each reset and each step).

use carrot_algos::evaluation::replay_actions;
use carrot_core::MdpEnv;
use serde_json::json;

use crate::app::RolloutArgs;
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
