//! Turning an ENV argument into an environment: a built-in name (with
//! options), a model file, or an environment program.

use std::path::Path;
use std::time::Duration;

use carrot_core::{CarrotRng, Mdp};
use carrot_remote::{Limits, RemoteEnv};

use crate::app::{EnvOpts, RngKind};
use crate::error::{CliError, Result};

/// An environment ready to run.
pub enum Loaded {
    /// An explicit model.
    Model(Box<Mdp>),
    /// A program or server speaking the protocol.
    Remote(Box<RemoteEnv>),
}

/// Load an explicit model: a built-in name or a file.
pub fn load_model(spec: &str, opts: &EnvOpts) -> Result<Mdp> {
    let read = carrot_formats::ReadOptions { terminal: opts.terminal.clone(), ..Default::default() };
    let mut mdp = if let Some(rewards) = &opts.rewards {
        carrot_formats::load_model_pair_with(Path::new(spec), rewards, &read)?
    } else {
        match carrot_envs::registry::make(spec) {
            Ok(Some(m)) => m,
            Ok(None) => {
                let path = Path::new(spec);
                if !path.exists() {
                    let names: Vec<&str> = carrot_envs::registry::builtins().iter().map(|b| b.name).collect();
                    let name = spec.split(':').next().unwrap_or(spec);
                    let hint = crate::suggest::did_you_mean(name, &names)
                        .map(|n| format!(" (did you mean '{n}'?)"))
                        .unwrap_or_default();
                    return Err(CliError::usage(format!(
                        "unknown environment '{spec}'{hint}: it is neither a built-in (see `carrot envs`) nor an existing file"
                    )));
                }
                carrot_formats::load_model_with(path, &read).map_err(|e| match e.kind {
                    // --terminal given for a format that declares its own
                    carrot_formats::ErrorKind::Unsupported if !opts.terminal.is_empty() => {
                        CliError::usage(e.to_string())
                    }
                    _ => CliError::from(e),
                })?
            }
            Err(e) => return Err(CliError::usage(e.to_string())),
        }
    };
    if let Some(limit) = opts.time_limit {
        mdp.set_max_steps(if limit == 0 { None } else { Some(limit) });
    }
    Ok(mdp)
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
    Ok(Limits::with_max_states(opts.env_max_states))
}

/// Load whatever the options name: a program, a server, or ENV.
pub fn load(spec: Option<&str>, default: Option<&str>, opts: &EnvOpts) -> Result<Loaded> {
    let timeout = env_timeout(opts)?;
    let limits = env_limits(opts)?;
    if let Some(cmd) = &opts.env_cmd {
        let env = RemoteEnv::spawn_with(cmd, timeout, limits).map_err(|e| CliError::env(e.to_string()))?;
        return Ok(Loaded::Remote(Box::new(env)));
    }
    if let Some(addr) = &opts.env_tcp {
        let env = RemoteEnv::connect_with(addr, timeout, limits).map_err(|e| CliError::env(e.to_string()))?;
        return Ok(Loaded::Remote(Box::new(env)));
    }
    let spec = spec.or(default).ok_or_else(|| CliError::usage("no environment given: name one, or use --env-cmd"))?;
    Ok(Loaded::Model(Box::new(load_model(spec, opts)?)))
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

/// The agent's and the environment's random streams for `seed`.
///
/// The agent's stream drives exploration and tie-breaking; the
/// environment's drives resets and transitions. Keeping them apart means a
/// remote program (which draws nothing here) sees the same agent choices,
/// and `--rng numpy` can reproduce Gymnasium's environment stream exactly.
pub fn rngs(seed: u64, kind: RngKind) -> (CarrotRng, CarrotRng) {
    let agent = carrot_core::seeded(seed);
    let env = match kind {
        RngKind::Carrot => carrot_core::seeded(seed ^ 0x9e37_79b9_7f4a_7c15),
        RngKind::Numpy => carrot_core::rng::numpy_seeded(seed),
    };
    (agent, env)
}

/// Parse actions given by name or index.
pub fn parse_actions(list: &[String], names: &[String], actions: usize) -> Result<Vec<usize>> {
    list.iter()
        .map(|a| {
            let a = a.trim();
            if let Some(i) = names.iter().position(|n| n == a) {
                return Ok(i);
            }
            match a.parse::<usize>() {
                Ok(i) if i < actions => Ok(i),
                _ => Err(CliError::usage(format!(
                    "unknown action '{a}': expected an index in 0..{actions} or one of: {}",
                    names.join(", ")
                ))),
            }
        })
        .collect()
}
