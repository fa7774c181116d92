//! `carrot rollout`: a fixed action sequence, restarting on episode end;
//! prints every state visited (after each reset and each step).

use carrot_core::{Env, MdpEnv};
use serde_json::json;

use crate::app::RolloutArgs;
use crate::envarg;
use crate::error::{CliError, Result};
use crate::output;

pub fn run(args: RolloutArgs) -> Result<()> {
    let m = envarg::load_model(&args.env, &args.env_opts.to_env_opts())?;
    let actions = envarg::parse_actions(&args.actions, m.action_names(), m.num_actions())?;
    let (_, mut rng) = args.seeding.streams(0);
    let mut env = MdpEnv::new(&m);
    let fail = |e: carrot_core::EnvError| CliError::runtime(e.to_string());
    let (mut states, mut rewards, mut terminated, mut truncated) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    states.push(env.reset(&mut rng).map_err(fail)?.state);
    for &a in &actions {
        let st = env.step(a, &mut rng).map_err(fail)?;
        states.push(st.state);
        rewards.push(st.reward);
        terminated.push(st.terminated);
        truncated.push(st.truncated);
        if st.terminated || st.truncated {
            states.push(env.reset(&mut rng).map_err(fail)?.state);
        }
    }
    if args.json {
        let v = json!({"states": states, "rewards": rewards, "terminated": terminated, "truncated": truncated});
        return output::print(&format!("{v}\n"));
    }
    let names: Vec<&str> = states.iter().map(|&s| m.state_names()[s].as_str()).collect();
    output::print(&format!("{}\n", names.join(" ")))
}
