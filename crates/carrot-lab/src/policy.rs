//! A policy read from a file for a model, as `carrot evaluate-policy`,
//! `carrot predict` and the Python package read it: a deterministic, a
//! stochastic or a time-dependent policy, or a Q-table's greedy policy
//! (ties uniform). The file's kind is told by
//! [`carrot_formats::policy_io`]; `uniform` names Sutton & Barto's
//! uniform random policy without a file.

use std::path::Path;

use carrot_algos::planners::{PolicyRef, StochasticPolicy};
use carrot_core::{EnvSpec, Mdp, Observe, Policy, TabularPolicy, TimedPolicy};
use carrot_formats::policy_io::{read_policy_file, PolicyFile};
use rand::Rng;

use crate::error::LabError;

/// The name of the uniform random policy, in place of a file.
pub const UNIFORM: &str = "uniform";

/// A policy read from a file.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadedPolicy {
    /// One action per state.
    Deterministic(TabularPolicy),
    /// A Q-table's greedy policy, uniform over ties.
    Greedy(StochasticPolicy),
    /// A distribution over actions per state, from a stochastic policy file (or `uniform`).
    Stochastic(StochasticPolicy),
    /// `actions[t][s]`.
    Timed(TimedPolicy),
}

impl LoadedPolicy {
    /// What it is, for reports.
    pub fn kind(&self) -> &'static str {
        match self {
            LoadedPolicy::Deterministic(_) => "policy",
            LoadedPolicy::Greedy(_) => "greedy policy of a Q-table (ties uniform)",
            LoadedPolicy::Stochastic(_) => "stochastic policy",
            LoadedPolicy::Timed(_) => "time-dependent policy",
        }
    }

    /// The policy as the exact evaluator takes it (`None` for a time-dependent one).
    pub fn stationary(&self) -> Option<PolicyRef<'_>> {
        match self {
            LoadedPolicy::Deterministic(p) => Some(p.into()),
            LoadedPolicy::Greedy(p) | LoadedPolicy::Stochastic(p) => Some(p.into()),
            LoadedPolicy::Timed(_) => None,
        }
    }

    /// The uniform random policy over the `actions` actions of `states` states.
    pub fn uniform(states: usize, actions: usize) -> Result<LoadedPolicy, LabError> {
        let w = 1.0 / actions.max(1) as f64;
        let rows: Vec<Vec<(usize, f64)>> = vec![(0..actions).map(|a| (a, w)).collect(); states];
        let p = StochasticPolicy::from_rows(&rows, actions)
            .map_err(|source| LabError::Policy { file: UNIFORM.to_string(), source })?;
        Ok(LoadedPolicy::Stochastic(p))
    }
}

/// Acting by the policy: a stochastic one draws once per step from the agent's stream.
impl Policy for LoadedPolicy {
    #[inline]
    fn action<R: Rng + ?Sized>(&self, obs: usize, t: usize, rng: &mut R) -> usize {
        match self {
            LoadedPolicy::Deterministic(p) => p.action(obs, t, rng),
            LoadedPolicy::Greedy(p) | LoadedPolicy::Stochastic(p) => p.action(obs, t, rng),
            LoadedPolicy::Timed(p) => p.action(obs, t, rng),
        }
    }
}

/// Read a policy or a Q-table file for model `m` (see the module documentation).
pub fn load_policy(m: &Mdp, path: &Path) -> Result<LoadedPolicy, LabError> {
    let file = path.display().to_string();
    Ok(match read_policy_file(m, path)? {
        PolicyFile::QTable(q) => {
            let q = crate::grading::no_nan(q, &file)?;
            crate::grading::check_fit(&q, &EnvSpec::of(m), Observe::State, &file)?;
            LoadedPolicy::Greedy(StochasticPolicy::uniform_greedy(&q, 0.0))
        }
        PolicyFile::Deterministic(p) => LoadedPolicy::Deterministic(p),
        PolicyFile::Timed(t) => LoadedPolicy::Timed(t),
        PolicyFile::Stochastic(rows) => LoadedPolicy::Stochastic(
            StochasticPolicy::from_rows(&rows, m.num_actions()).map_err(|source| LabError::Policy { file, source })?,
        ),
    })
}

/// [`load_policy`], or the uniform random policy for [`UNIFORM`].
pub fn load_policy_or_uniform(m: &Mdp, spec: &str) -> Result<LoadedPolicy, LabError> {
    if spec == UNIFORM {
        return LoadedPolicy::uniform(m.num_states(), m.num_actions());
    }
    load_policy(m, Path::new(spec))
}
