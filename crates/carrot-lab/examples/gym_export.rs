//! Export a Gymnasium environment as `gymnasium-json`, or roll out a fixed
//! action sequence with numpy-compatible seeding.
//!
//! ```text
//! cargo run -p carrot-lab --example gym_export -- FrozenLake8x8-v1
//! cargo run -p carrot-lab --example gym_export -- 'frozen-lake:map=SFFF/FHFH/FFFH/HFFG,slippery=false'
//! cargo run -p carrot-lab --example gym_export -- --rollout Taxi-v3 42 0,1,2,3,4,5
//! ```
//!
//! The rollout prints `{"states":[...]}`: the state after `reset(seed=SEED)`,
//! after each step, and after each reset that follows a terminated or
//! truncated step, as Gymnasium visits them.

use std::process::ExitCode;

use carrot_core::MdpEnv;
use carrot_envs::gym;

fn usage() -> ExitCode {
    eprintln!("usage: gym_export ENV | gym_export --rollout ENV SEED a,b,c,...");
    ExitCode::from(2)
}

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
enum ExportError {
    #[error("unknown environment {0:?}")]
    Unknown(String),
    #[error(transparent)]
    Gym(#[from] carrot_envs::EnvsError),
    #[error("expected a seed, found {0:?}")]
    Seed(String),
    #[error("expected an action index, found {0:?}")]
    Action(String),
    #[error(transparent)]
    Replay(#[from] carrot_algos::driver::RunError),
}

fn build(name: &str) -> Result<carrot_core::Mdp, ExportError> {
    match gym::make(name) {
        None => Err(ExportError::Unknown(name.to_string())),
        Some(r) => Ok(r?),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.as_slice() {
        [env] => build(env).map(|m| print!("{}", carrot_formats::gym_json::to_string(&m))),
        [flag, env, seed, actions] if flag == "--rollout" => rollout(env, seed, actions),
        _ => return usage(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gym_export: {e}");
            ExitCode::FAILURE
        }
    }
}

fn rollout(env: &str, seed: &str, actions: &str) -> Result<(), ExportError> {
    let mdp = build(env)?;
    let seed: u64 = seed.parse().map_err(|_| ExportError::Seed(seed.to_string()))?;
    let actions = actions
        .split(',')
        .filter(|a| !a.is_empty())
        .map(|a| a.trim().parse::<usize>().map_err(|_| ExportError::Action(a.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    let mut rng = carrot_core::rng::numpy_seeded(seed);
    let replay = carrot_algos::evaluation::replay_actions(&mut MdpEnv::timed(&mdp), &actions, &mut rng)?;
    let list: Vec<String> = replay.states.iter().map(|s| s.to_string()).collect();
    println!("{{\"states\":[{}]}}", list.join(","));
    Ok(())
}
