//! The crate's error type and how each kind reaches Python.
//!
//! Every variant carries its source; [`From<Error> for PyErr`] picks the
//! Python exception class by variant (never by message text).

use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::PyErr;

pyo3::create_exception!(
    carrot,
    CarrotError,
    pyo3::exceptions::PyException,
    "Base class of carrot's errors: a model, file, environment or setting carrot refuses."
);
pyo3::create_exception!(
    carrot,
    ModelError,
    CarrotError,
    "A model that breaks an invariant (rows that do not sum to 1, a bad discount...)."
);
pyo3::create_exception!(carrot, FormatError, CarrotError, "A model or table file carrot cannot read or write.");
pyo3::create_exception!(carrot, EnvironmentError, CarrotError, "An environment failed while it was run.");
pyo3::create_exception!(carrot, PlanError, CarrotError, "A planner refused its settings or could not finish.");
pyo3::create_exception!(carrot, LearnError, CarrotError, "A learner refused its settings or its environment.");

/// What can go wrong in the native module.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An argument Python passed is unusable.
    #[error("{0}")]
    Argument(String),
    /// A built-in's name or options are wrong.
    #[error(transparent)]
    Envs(#[from] carrot_envs::registry::EnvsError),
    /// A model breaks an invariant.
    #[error(transparent)]
    Model(#[from] carrot_core::ModelError),
    /// A file could not be read or written.
    #[error(transparent)]
    Format(#[from] carrot_formats::FormatError),
    /// A planner failed.
    #[error(transparent)]
    Plan(#[from] carrot_algos::planners::PlanError),
    /// A learner failed.
    #[error(transparent)]
    Learn(#[from] carrot_algos::learners::LearnError),
    /// An environment failed outside the episode loop.
    #[error(transparent)]
    Env(#[from] carrot_core::EnvError),
    /// The episode loop failed (the environment, most often).
    #[error(transparent)]
    Run(#[from] carrot_algos::driver::RunError),
    /// A run of carrot-lab (learning, evaluation, an experiment) failed.
    #[error(transparent)]
    Lab(#[from] carrot_lab::LabError),
    /// Ctrl-C arrived during a long run.
    #[error("interrupted")]
    Interrupted,
    /// An exception raised by Python code carrot called (a Gymnasium environment).
    #[error(transparent)]
    Python(#[from] PyErr),
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        let text = e.to_string();
        match e {
            Error::Argument(_) => PyValueError::new_err(text),
            Error::Envs(_) => PyValueError::new_err(text),
            Error::Model(_) => ModelError::new_err(text),
            Error::Format(_) => FormatError::new_err(text),
            Error::Plan(_) => PlanError::new_err(text),
            Error::Learn(_) => LearnError::new_err(text),
            Error::Env(_) | Error::Run(_) => EnvironmentError::new_err(text),
            Error::Lab(e) => match e.kind() {
                carrot_lab::ErrorKind::Usage => PyValueError::new_err(text),
                carrot_lab::ErrorKind::Input => FormatError::new_err(text),
                carrot_lab::ErrorKind::Runtime => CarrotError::new_err(text),
                carrot_lab::ErrorKind::Environment => EnvironmentError::new_err(text),
                carrot_lab::ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(text),
            },
            Error::Interrupted => PyKeyboardInterrupt::new_err(text),
            Error::Python(err) => err,
        }
    }
}

/// Results of the native module.
pub type Result<T> = std::result::Result<T, Error>;
