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
