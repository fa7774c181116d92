//! Export a Gymnasium environment as `gymnasium-json`, or roll out a fixed
//! action sequence with numpy-compatible seeding.
//!
//! ```text
//! cargo run -p carrot-envs --example gym_export -- FrozenLake8x8-v1
//! cargo run -p carrot-envs --example gym_export -- 'frozen-lake:map=SFFF/FHFH/FFFH/HFFG,slippery=false'
//! cargo run -p carrot-envs --example gym_export -- --rollout Taxi-v3 42 0,1,2,3,4,5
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

fn build(name: &str) -> Result<carrot_core::Mdp, String> {
    match gym::make(name) {
        None => Err(format!("unknown environment {name:?}")),
        Some(r) => r.map_err(|e| e.to_string()),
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

fn rollout(env: &str, seed: &str, actions: &str) -> Result<(), String> {
    let mdp = build(env)?;
    let seed: u64 = seed.parse().map_err(|_| format!("expected a seed, found {seed:?}"))?;
    let actions = actions
        .split(',')
        .filter(|a| !a.is_empty())
        .map(|a| a.trim().parse::<usize>().map_err(|_| format!("expected an action index, found {a:?}")))
        .collect::<Result<Vec<_>, _>>()?;
    let mut rng = carrot_core::rng::numpy_seeded(seed);
    let replay = carrot_algos::evaluation::replay_actions(&mut MdpEnv::timed(&mdp), &actions, &mut rng)
        .map_err(|e| e.to_string())?;
    let list: Vec<String> = replay.states.iter().map(|s| s.to_string()).collect();
    println!("{{\"states\":[{}]}}", list.join(","));
    Ok(())
}
