//! Any Gymnasium environment with Discrete spaces as a carrot [`Env`], so
//! that carrot's learners run it in process through the one episode loop
//! (`carrot_algos::driver::run_episodes`), with no protocol in between.
//!
//! * `reset` calls `env.reset(seed=...)`: the first reset of a run gets the
//!   run's seed, later ones `seed=None`, Gymnasium's convention (seed once,
//!   then the environment's own stream continues).
//! * `step` calls `env.step(action)` and keeps `terminated` and `truncated`
//!   apart, as Gymnasium returns them.
//! * An exception raised by the environment (KeyboardInterrupt included)
//!   stops the run and is re-raised as itself once the loop has returned.

use std::cell::{Cell, RefCell};
use std::time::{Duration, Instant};

use carrot_core::{Env, EnvError, EnvSpec, Observer, Reset, Step};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use rand::Rng;

/// A Gymnasium environment, called with the GIL held.
pub struct PyEnv<'py> {
    env: Bound<'py, PyAny>,
    spec: EnvSpec,
    seed: Option<u64>,
    error: Option<PyErr>,
}

impl<'py> PyEnv<'py> {
    /// Wrap `env`, which has `states` observations and `actions` actions;
    /// its first reset is seeded with `seed`. The sizes are checked against
    /// the caps on a model's pairs and against the memory before any name
    /// is made (a `Discrete(2**40)` space is an error, not an abort).
    pub fn new(
        env: Bound<'py, PyAny>,
        states: usize,
        actions: usize,
        discount: f64,
        time_limit: Option<u32>,
        seed: u64,
    ) -> Result<PyEnv<'py>, carrot_core::ModelError> {
        carrot_core::mdp::check_size(states, actions)?;
        let spec = EnvSpec {
            states: Some(states),
            actions,
            percepts: None,
            state_names: (0..states).map(|s| s.to_string()).collect::<Vec<_>>().into(),
            action_names: (0..actions).map(|a| a.to_string()).collect::<Vec<_>>().into(),
            percept_names: Vec::new().into(),
            discount,
            max_steps: time_limit,
        };
        Ok(PyEnv { env, spec, seed: Some(seed), error: None })
    }

    /// The exception that stopped the run, if one did.
    pub fn take_error(&mut self) -> Option<PyErr> {
        self.error.take()
    }

    fn fail(&mut self, what: &str, e: PyErr) -> EnvError {
        let text = format!("{what} raised {e}");
        self.error = Some(e);
        EnvError::new(text)
    }

    fn observation(&self, obs: &Bound<'py, PyAny>) -> PyResult<usize> {
        let n = self.spec.states.unwrap_or(0);
        let s: usize = obs.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!("an observation must be an int in 0..{n}, found {obs}"))
        })?;
        if s >= n {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "observation {s} is outside the observation space Discrete({n})"
            )));
        }
        Ok(s)
    }

    fn call_reset(&mut self) -> PyResult<usize> {
        let py = self.env.py();
        let kwargs = PyDict::new(py);
        kwargs.set_item(intern!(py, "seed"), self.seed.take())?;
        let reply = self.env.call_method(intern!(py, "reset"), (), Some(&kwargs))?;
        let reply = reply.cast_into::<PyTuple>().map_err(|e| {
            pyo3::exceptions::PyTypeError::new_err(format!("reset() must return (observation, info), found {e}"))
        })?;
        self.observation(&reply.get_item(0)?)
    }

    fn call_step(&mut self, action: usize) -> PyResult<Step> {
        let py = self.env.py();
        let reply = self.env.call_method1(intern!(py, "step"), (action,))?;
        let t = reply.cast_into::<PyTuple>().map_err(|e| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "step() must return (observation, reward, terminated, truncated, info), found {e}"
            ))
        })?;
        if t.len() != 5 {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "step() must return 5 items (observation, reward, terminated, truncated, info), found {}",
                t.len()
            )));
        }
        let state = self.observation(&t.get_item(0)?)?;
        let reward: f64 = t.get_item(1)?.extract()?;
        let terminated = t.get_item(2)?.is_truthy()?;
        let truncated = t.get_item(3)?.is_truthy()?;
        Ok(Step { state, percept: None, reward, terminated, truncated })
    }
}

impl Env for PyEnv<'_> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset<R: Rng + ?Sized>(&mut self, _rng: &mut R) -> Result<Reset, EnvError> {
        match self.call_reset() {
            Ok(state) => Ok(Reset { state, percept: None }),
            Err(e) => Err(self.fail("reset()", e)),
        }
    }

    fn step<R: Rng + ?Sized>(&mut self, action: usize, _rng: &mut R) -> Result<Step, EnvError> {
        match self.call_step(action) {
            Ok(s) => Ok(s),
            Err(e) => Err(self.fail("step()", e)),
        }
    }
}

/// How often a long run asks Python whether a signal (Ctrl-C) arrived.
pub const SIGNAL_CHECK_EVERY: Duration = Duration::from_millis(100);

/// The observer that stops a run when Python has a pending signal: asked
/// between episodes, it checks at most every [`SIGNAL_CHECK_EVERY`], taking
/// the GIL for the check only.
pub struct Interrupt {
    last: Cell<Instant>,
    raised: RefCell<Option<PyErr>>,
}

impl Default for Interrupt {
    fn default() -> Self {
        Interrupt { last: Cell::new(Instant::now()), raised: RefCell::new(None) }
    }
}

impl Interrupt {
    /// The exception a signal handler raised (KeyboardInterrupt), if one did.
    pub fn take(&self) -> Option<PyErr> {
        self.raised.borrow_mut().take()
    }
}

impl Observer for Interrupt {
    fn should_stop(&self) -> bool {
        if self.raised.borrow().is_some() {
            return true;
        }
        if self.last.get().elapsed() < SIGNAL_CHECK_EVERY {
            return false;
        }
        self.last.set(Instant::now());
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => false,
            Err(e) => {
                *self.raised.borrow_mut() = Some(e);
                true
            }
        }
    }
}
