//! Turning an environment's name into an explicit model: a built-in name
//! with options (`drone:preset=small`, `frozen-lake:map=8x8`), a Gymnasium
//! id, or a model file in any format carrot reads. (Environment programs,
//! which have no explicit model, are the CLI's business.)

use std::path::{Path, PathBuf};

use carrot_core::Mdp;

use crate::error::LabError;

/// An explicit model and the name it was resolved from.
#[derive(Debug, Clone)]
pub struct Model {
    /// The model, shared (a million-state model is not copied to learn in it).
    pub mdp: std::sync::Arc<Mdp>,
    /// The name as given: what chooses the recipe ([`crate::recipes::recipe_for`])
    /// and what run files record as `env`.
    pub name: String,
}

impl Model {
    /// The model's shape and names.
    pub fn spec(&self) -> carrot_core::EnvSpec {
        carrot_core::EnvSpec::of(&self.mdp)
    }
}

/// How a name is resolved.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ModelOptions {
    /// A rewards file, when the name is a course-format transitions file given separately.
    pub rewards: Option<PathBuf>,
    /// States to treat as terminal (for formats without terminal states, such as Cassandra's).
    pub terminal: Vec<String>,
    /// The episodes' time limit (0: none), set on the model.
    pub time_limit: Option<u32>,
    /// Where a relative file path is resolved from (`None`: the current
    /// directory); a relative path not found there is
    /// [`LabError::ModelNotFound`], and the current directory is not searched.
    pub base_dir: Option<PathBuf>,
}

/// Resolve `spec`: every registry name (with options) and every model file
/// path that `carrot` accepts.
///
/// ```
/// let m = carrot_lab::model::resolve("frozen-lake:map=4x4,slippery=false", &Default::default()).unwrap();
/// assert_eq!(m.mdp.num_states(), 16);
/// assert!(carrot_lab::model::resolve("no-such-env", &Default::default()).is_err());
/// ```
pub fn resolve(spec: &str, opts: &ModelOptions) -> Result<Model, LabError> {
    match resolve_env(spec, opts)? {
        Resolved::Model(m) => Ok(m),
        Resolved::Simulator(sim) => {
            Err(carrot_envs::EnvsError::NoModel { env: sim.name().to_string(), why: sim.why().clone() }.into())
        }
    }
}

/// What [`resolve_env`] finds: an explicit model, or a simulator where the
/// registry has no model ([`carrot_envs::registry::make_env`]).
#[derive(Debug)]
pub enum Resolved {
    /// An explicit model.
    Model(Model),
    /// A simulator (`drone:preset=large`, `drone-continuous`).
    Simulator(Box<carrot_envs::Sim>),
}

/// Resolve `spec` as [`resolve`] does, and where the registry builds a
/// simulator rather than a model, return the simulator. (`time_limit` is
/// the run's business there: the simulator keeps its own, which a run's
/// `--time-limit` overrides.)
///
/// ```
/// use carrot_lab::model::{resolve_env, Resolved};
/// let r = resolve_env("drone:preset=large", &Default::default()).unwrap();
/// assert!(matches!(r, Resolved::Simulator(_)));
/// ```
pub fn resolve_env(spec: &str, opts: &ModelOptions) -> Result<Resolved, LabError> {
    let read = carrot_formats::ReadOptions { terminal: opts.terminal.clone(), ..Default::default() };
    let path = match &opts.base_dir {
        Some(dir) => dir.join(spec),
        None => PathBuf::from(spec),
    };
    let mut mdp = if let Some(rewards) = &opts.rewards {
        let rewards = match &opts.base_dir {
            Some(dir) => dir.join(rewards),
            None => rewards.clone(),
        };
        carrot_formats::load_model_pair_with(&path, &rewards, &read)?
    } else {
        match carrot_envs::registry::make_env(spec) {
            Ok(carrot_envs::Made::Model(m)) => *m,
            Ok(carrot_envs::Made::Simulator(sim)) => return Ok(Resolved::Simulator(Box::new(sim))),
            Err(carrot_envs::EnvsError::UnknownEnv { .. }) => load_file(spec, &path, opts.base_dir.as_deref(), &read)?,
            Err(e) => return Err(e.into()),
        }
    };
    if let Some(limit) = opts.time_limit {
        mdp.set_max_steps(if limit == 0 { None } else { Some(limit) });
    }
    Ok(Resolved::Model(Model { mdp: mdp.into(), name: spec.to_string() }))
}

fn load_file(
    spec: &str,
    path: &Path,
    base_dir: Option<&Path>,
    read: &carrot_formats::ReadOptions,
) -> Result<Mdp, LabError> {
    if !path.exists() {
        let names: Vec<&'static str> = carrot_envs::registry::builtins().iter().map(|b| b.name).collect();
        let name = carrot_envs::registry::split_spec(spec).0;
        let hint = carrot_core::suggest::did_you_mean(name, &names);
        return Err(match base_dir {
            Some(dir) if Path::new(spec).is_relative() => LabError::ModelNotFound {
                spec: spec.to_string(),
                path: path.to_path_buf(),
                dir: dir.to_path_buf(),
                hint,
            },
            _ => LabError::UnknownEnvironment { spec: spec.to_string(), hint },
        });
    }
    carrot_formats::load_model_with(path, read).map_err(|e| match e.kind {
        // terminal states named for a format that declares its own
        carrot_formats::ErrorKind::Unsupported if !read.terminal.is_empty() => LabError::TerminalNotSupported(e),
        _ => LabError::Read(e),
    })
}
