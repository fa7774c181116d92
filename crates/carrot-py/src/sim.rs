//! `Simulator`: one model run as an environment for the Gymnasium side
//! (`carrot.gym.CarrotEnv`), with `--rng numpy` semantics: seeded with
//! `s`, its stream is numpy's `Generator(PCG64(SeedSequence(s)))`, drawn by
//! Gymnasium's rule, so it visits the states Gymnasium's own environment
//! visits after `reset(seed=s)`. It never truncates: the time limit is
//! Gymnasium's `TimeLimit` wrapper's, as for Gymnasium's own environments.

use std::sync::Arc;

use carrot_core::{CarrotRng, Env, Mdp, MdpEnv};
use pyo3::prelude::*;

use crate::error::{Error, Result};
use crate::model::PyMdp;
use crate::signals::{watched, StopFlag};

/// A model stepped one transition at a time (``carrot.gym.CarrotEnv`` uses it).
#[pyclass(name = "Simulator", module = "carrot._carrot")]
pub struct Simulator {
    // Declared before `mdp`, so dropped before it: `env` borrows the model in `mdp`'s Arc.
    env: MdpEnv<'static>,
    rng: Option<CarrotRng>,
    mdp: Arc<Mdp>,
}

#[pymethods]
impl Simulator {
    #[new]
    fn new(model: &PyMdp) -> Simulator {
        let mdp = Arc::clone(&model.mdp);
        // SAFETY: the model lives in the Arc held by `mdp`, which is never
        // replaced and outlives `env` (fields drop in declaration order);
        // the Arc's content never moves and is never mutated.
        let model: &'static Mdp = unsafe { &*Arc::as_ptr(&mdp) };
        Simulator { env: MdpEnv::new(model), rng: None, mdp }
    }

    /// Start the environment's random stream from ``seed`` (numpy's PCG64 of ``SeedSequence(seed)``).
    fn seed(&mut self, seed: u64) {
        self.rng = Some(carrot_core::rng::numpy_seeded(seed));
    }

    /// Start an episode: the start state.
    fn reset(&mut self) -> Result<usize> {
        let rng =
            self.rng.as_mut().ok_or_else(|| Error::Argument("seed the simulator before the first reset".into()))?;
        Ok(self.env.reset(rng)?.state)
    }

    /// Take ``action``: ``(next_state, reward, terminated)``.
    fn step(&mut self, action: usize) -> Result<(usize, f64, bool)> {
        let rng = self.rng.as_mut().ok_or_else(|| Error::Argument("reset the environment before stepping".into()))?;
        let s = self.env.step(action, rng)?;
        Ok((s.state, s.reward, s.terminated))
    }

    /// The probability of the outcome the last step took (1.0 before the
    /// first step of an episode): Gymnasium's ``info["prob"]``.
    #[getter]
    fn prob(&self) -> f64 {
        self.env.last_outcome().map_or(1.0, |k| self.mdp.probabilities()[k])
    }

    /// A copy in the same state, with the same random stream (``copy.copy``
    /// and ``copy.deepcopy`` of a ``carrot.gym.CarrotEnv``): the model is shared.
    fn __copy__(&self) -> Simulator {
        let mdp = Arc::clone(&self.mdp);
        // SAFETY: as in `new`: the copy holds its own Arc of the model.
        let model: &'static Mdp = unsafe { &*Arc::as_ptr(&mdp) };
        let mut env = MdpEnv::new(model);
        env.clone_from(&self.env);
        Simulator { env, rng: self.rng.clone(), mdp }
    }

    fn __deepcopy__(&self, _memo: Bound<'_, PyAny>) -> Simulator {
        self.__copy__()
    }

    /// The output text of the last transition ("" when none).
    #[getter]
    fn text(&self) -> &str {
        self.env.text()
    }

    /// The current state.
    #[getter]
    fn state(&self) -> usize {
        self.env.state()
    }

    /// The model.
    #[getter]
    fn model(&self) -> PyMdp {
        PyMdp { mdp: Arc::clone(&self.mdp), spec: self.mdp.name().to_string() }
    }
}

/// A built-in simulator with no explicit model (``carrot.make("drone:preset=medium")``,
/// ``"drone-continuous"``): what ``carrot.learn`` takes where there is no ``carrot.Mdp``.
#[pyclass(name = "BuiltinSimulator", module = "carrot._carrot", frozen)]
pub struct BuiltinSimulator {
    pub(crate) sim: carrot_envs::Sim,
}

#[pymethods]
impl BuiltinSimulator {
    /// The spec it was made from.
    #[getter]
    fn name(&self) -> &str {
        self.sim.name()
    }
    /// The number of states its index counts.
    #[getter]
    fn states(&self) -> Option<usize> {
        self.sim.spec().states
    }
    /// The number of actions.
    #[getter]
    fn actions(&self) -> usize {
        self.sim.spec().actions
    }
    /// Steps per episode (``None``: no limit).
    #[getter]
    fn time_limit(&self) -> Option<u32> {
        self.sim.spec().max_steps
    }
    /// Why it has no explicit model.
    #[getter]
    fn why(&self) -> String {
        self.sim.why().to_string()
    }
    fn __repr__(&self) -> String {
        format!("BuiltinSimulator({:?}, states={:?}, actions={})", self.sim.name(), self.states(), self.actions())
    }
}

/// Learn on a built-in simulator: the run `carrot learn SPEC --seed SEED`
/// makes on it (the default learner on a simulator with features is tile-q).
#[pyfunction]
pub fn _learn_sim<'py>(
    py: Python<'py>,
    sim: &BuiltinSimulator,
    options_json: &str,
    seed: u64,
) -> Result<Bound<'py, pyo3::types::PyDict>> {
    let opts = crate::learn::options(options_json)?;
    let opts = carrot_lab::simulator::options_for(&opts, sim.sim.shows_features());
    let mut own = sim.sim.clone();
    let name = own.name().to_string();
    let files = carrot_lab::training::Outputs { record: true, ..Default::default() };
    let run = watched(py, |stop| {
        carrot_envs::with_sim!(own, env => {
            let spec = Env::spec(env).clone();
            let plan = carrot_lab::training::Plan::new(&opts, &name, None, &spec)?;
            let r = carrot_lab::training::run_seed(env, None, &plan, &files, seed, &mut StopFlag(stop))?;
            let summary = r.json(&plan, None);
            Ok::<_, carrot_lab::LabError>((r, summary))
        })
    })?;
    let (r, summary) = run.map_err(crate::learn::in_python_words)?;
    Ok(crate::learn::learned_dict(py, seed, &r.outcome.q, &r.episodes, &summary)?)
}
