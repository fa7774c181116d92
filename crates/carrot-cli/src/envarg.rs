//! Turning an ENV argument into an environment: a built-in name (with
//! options), a model file, or an environment program.

use std::time::Duration;

use carrot_core::Mdp;
use carrot_envs::registry::NoModel;
use carrot_lab::model::Resolved;
use carrot_remote::{Limits, RemoteEnv};

use crate::error::{CliError, Result};
use crate::flags::EnvOpts;

/// An environment ready to run.
pub enum Loaded {
    /// An explicit model.
    Model(Box<Mdp>),
    /// A program or server speaking the protocol.
    Remote(Box<RemoteEnv>),
    /// A built-in simulator, where the registry has no model
    /// (`drone:preset=large`, `drone-continuous`).
    Simulator(Box<carrot_envs::Sim>),
}

/// Load an explicit model: a built-in name or a file.
pub fn load_model(spec: &str, opts: &EnvOpts) -> Result<Mdp> {
    let shared = carrot_lab::model::resolve(spec, &model_options(opts))?.mdp;
    // Just resolved, so held only here: unwrapped without a copy.
    Ok(std::sync::Arc::try_unwrap(shared).unwrap_or_else(|m| (*m).clone()))
}

/// The options of [`carrot_lab::model::resolve`] that `opts` gives.
pub fn model_options(opts: &EnvOpts) -> carrot_lab::model::ModelOptions {
    carrot_lab::model::ModelOptions {
        rewards: opts.rewards.clone(),
        terminal: opts.terminal.clone(),
        time_limit: opts.time_limit,
        base_dir: None,
    }
}

/// `--env-timeout` as a duration: a positive, finite number of seconds (at
/// most a day; a longer wait is no timeout at all).
pub fn env_timeout(opts: &EnvOpts) -> Result<Duration> {
    let s = opts.env_timeout;
    if !(s.is_finite() && s > 0.0 && s <= 86_400.0) {
        return Err(CliError::usage(format!(
            "--env-timeout must be a positive number of seconds, at most 86400 (a day), found {s}"
        )));
    }
    Ok(Duration::from_secs_f64(s.max(0.001)))
}

/// The caps on a remote environment's replies, with `--env-max-states`.
pub fn env_limits(opts: &EnvOpts) -> Result<Limits> {
    if opts.env_max_states == 0 {
        return Err(CliError::usage("--env-max-states must be at least 1"));
    }
    Ok(Limits::from_env_with_max_states(opts.env_max_states))
}

/// Load whatever the options name: a program, a server, or ENV.
pub fn load(spec: Option<&str>, default: Option<&str>, opts: &EnvOpts) -> Result<Loaded> {
    let timeout = env_timeout(opts)?;
    let limits = env_limits(opts)?;
    if let Some(cmd) = &opts.env_cmd {
        let env = RemoteEnv::spawn_with(cmd, timeout, limits)?;
        return Ok(Loaded::Remote(Box::new(env)));
    }
    if let Some(addr) = &opts.env_tcp {
        let env = RemoteEnv::connect_with(addr, timeout, limits)?;
        return Ok(Loaded::Remote(Box::new(env)));
    }
    let spec = spec.or(default).ok_or_else(|| CliError::usage("no environment given: name one, or use --env-cmd"))?;
    match carrot_lab::model::resolve_env(spec, &model_options(opts))? {
        Resolved::Model(m) => {
            // Just resolved, so held only here: unwrapped without a copy.
            Ok(Loaded::Model(Box::new(std::sync::Arc::try_unwrap(m.mdp).unwrap_or_else(|m| (*m).clone()))))
        }
        Resolved::Simulator(sim) => {
            if !opts.terminal.is_empty() {
                return Err(CliError::usage(format!(
                    "--terminal needs an explicit model; {} is a simulator",
                    sim.name()
                )));
            }
            say_simulator(&sim);
            Ok(Loaded::Simulator(sim))
        }
    }
}

/// The one line on stderr that says a spec past its model's cap runs on its
/// simulator (a simulator-only built-in, `drone-continuous`, says nothing).
pub fn say_simulator(sim: &carrot_envs::Sim) {
    if let NoModel::OverCap { .. } = sim.why() {
        crate::output::eprint_line(&format!("carrot: {}: running the simulator; {}", sim.name(), sim.why()));
    }
}

/// A display name for the environment.
pub fn display_name(spec: Option<&str>, default: &str, opts: &EnvOpts) -> String {
    if let Some(c) = &opts.env_cmd {
        format!("cmd:{c}")
    } else if let Some(a) = &opts.env_tcp {
        format!("tcp:{a}")
    } else {
        spec.unwrap_or(default).to_string()
    }
}

pub use carrot_lab::training::{parse_actions, rngs};
