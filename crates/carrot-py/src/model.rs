//! `carrot.Mdp`: an explicit model, shared with Python behind an `Arc`.
//!
//! The model is immutable once built, so its flat CSR arrays (offsets,
//! probabilities, expected rewards) are handed to numpy without copying:
//! the arrays keep the Python object, and so the model, alive, and are
//! read-only. Next states are stored with the terminated flag in their top
//! bit, so they are copied out masked.

use std::sync::Arc;

use carrot_core::{Mdp, MdpBuilder, OutcomeSpec};
use numpy::ndarray::ArrayView1;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{Error, Result};

/// An explicit tabular MDP: states, actions, outcomes with probabilities and
/// rewards, terminal states, a start distribution, a discount and perhaps a
/// time limit.
///
/// Build one with ``carrot.make(name_or_path)``, ``Mdp.from_arrays(P, R,
/// discount)`` (pymdptoolbox's shapes) or ``Mdp.from_gymnasium(env)``.
#[pyclass(name = "Mdp", module = "carrot._carrot", frozen)]
pub struct PyMdp {
    /// The model.
    pub mdp: Arc<Mdp>,
    /// The name it was made from (a built-in's spec, a path): what picks its
    /// recipe when it is learned, as the CLI's ENV argument does.
    pub spec: String,
}

impl PyMdp {
    /// A model made from `spec`.
    pub fn new(mdp: impl Into<Arc<Mdp>>, spec: impl Into<String>) -> PyMdp {
        PyMdp { mdp: mdp.into(), spec: spec.into() }
    }
    /// The same spec, another model (a changed time limit or discount).
    fn derived(&self, mdp: Mdp) -> PyMdp {
        PyMdp { mdp: Arc::new(mdp), spec: self.spec.clone() }
    }
}

/// A read-only numpy view of `data`, owned by `owner`.
fn view<'py, T: numpy::Element>(owner: &Bound<'py, PyMdp>, data: &[T]) -> PyResult<Bound<'py, PyArray1<T>>> {
    let v = ArrayView1::from(data);
    // SAFETY: `data` lives in the model behind `owner`'s Arc; the class is
    // frozen and the model is never mutated or reallocated, and the array
    // holds a reference to `owner` as its base, so the memory outlives it.
    let arr = unsafe { PyArray1::borrow_from_array(&v, owner.clone().into_any()) };
    arr.call_method1("setflags", (false,))?;
    Ok(arr)
}

#[pymethods]
impl PyMdp {
    /// Build a model from CSR arrays over (state, action) rows (used by
    /// ``Mdp.from_arrays``): row ``s * A + a`` lists the outcomes of taking
    /// ``a`` in ``s``. ``reward`` is one expected reward per pair, or, with
    /// ``outcome_reward``, a reward per outcome.
    #[staticmethod]
    #[pyo3(signature = (name, states, actions, indptr, indices, data, reward, terminal, start, discount, outcome_reward=None))]
    #[allow(clippy::too_many_arguments)]
    fn _from_csr(
        py: Python<'_>,
        name: String,
        states: usize,
        actions: usize,
        indptr: PyReadonlyArray1<'_, u64>,
        indices: PyReadonlyArray1<'_, u32>,
        data: PyReadonlyArray1<'_, f64>,
        reward: PyReadonlyArray1<'_, f64>,
        terminal: PyReadonlyArray1<'_, bool>,
        start: PyReadonlyArray1<'_, f64>,
        discount: f64,
        outcome_reward: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<PyMdp> {
        let indptr = indptr.as_slice()?.to_vec();
        let indices = indices.as_slice()?.to_vec();
        let data = data.as_slice()?.to_vec();
        let reward = reward.as_slice()?.to_vec();
        let terminal = terminal.as_slice()?.to_vec();
        let start: Vec<(u32, f64)> =
            start.as_slice()?.iter().enumerate().filter(|(_, &p)| p != 0.0).map(|(s, &p)| (s as u32, p)).collect();
        let outcome_reward = outcome_reward.map(|r| r.as_slice().map(<[f64]>::to_vec)).transpose()?;
        let spec = name.clone();
        let built = py.detach(move || -> Result<Mdp> {
            match outcome_reward {
                None => {
                    Ok(Mdp::from_csr(name, states, actions, indptr, indices, data, reward, terminal, start, discount)?)
                }
                Some(r) => build_with_outcome_rewards(
                    name, states, actions, &indptr, &indices, &data, &r, &terminal, start, discount,
                ),
            }
        })?;
        Ok(PyMdp::new(built, spec))
    }

    /// A model from numpy arrays in pymdptoolbox's shapes
    /// (``mdptoolbox.mdp.ValueIteration(P, R, discount)`` takes the same).
    ///
    /// * ``P``: the transition probabilities, an A x S x S array
    ///   (``P[a, s, s2]``), or a list of A S x S matrices, dense or scipy
    ///   sparse. Each row must sum to 1.
    /// * ``R``: the rewards, one of pymdptoolbox's three shapes: S (a reward
    ///   per state, paid for every action taken there), S x A (a reward per
    ///   pair), or A x S x S (a reward per transition, an array or a list of
    ///   matrices; carrot keeps it per outcome, so sampled rewards are exact).
    /// * ``discount``: γ in [0, 1].
    /// * ``start``: the start distribution, S probabilities (default: uniform
    ///   over all states, as pymdptoolbox has none).
    /// * ``terminal``: indices of terminal states (default: none; an absorbing
    ///   state of pymdptoolbox is an ordinary state looping on itself).
    /// * ``name``, ``time_limit``: the model's name and steps per episode.
    ///
    /// Example (pymdptoolbox's forest management problem):
    ///
    /// ```python
    /// import mdptoolbox.example, carrot
    /// P, R = mdptoolbox.example.forest()
    /// model = carrot.Mdp.from_arrays(P, R, 0.9)
    /// carrot.solve(model, method="pi")["V"]   # 26.244, 29.484, 33.484
    /// ```
    #[staticmethod]
    #[pyo3(signature = (P, R, discount, start=None, terminal=None, name="arrays", time_limit=None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn from_arrays<'py>(
        py: Python<'py>,
        P: Bound<'py, PyAny>,
        R: Bound<'py, PyAny>,
        discount: f64,
        start: Option<Bound<'py, PyAny>>,
        terminal: Option<Bound<'py, PyAny>>,
        name: &str,
        time_limit: Option<u32>,
    ) -> PyResult<Bound<'py, PyAny>> {
        py.import("carrot._models")?.getattr("from_arrays")?.call1((P, R, discount, start, terminal, name, time_limit))
    }

    /// The model of a Gymnasium environment that publishes one
    /// (``env.unwrapped.P``, as the toy-text environments do), outcome for
    /// outcome in Gymnasium's order: its start distribution
    /// (``initial_state_distrib``, or ``start=``), its time limit
    /// (``env.spec.max_episode_steps``) and discount 1 unless ``discount=``
    /// (Gymnasium's returns are undiscounted). A state entered only by
    /// terminated outcomes is terminal.
    ///
    /// ```python
    /// env = gymnasium.make("FrozenLake-v1")
    /// carrot.Mdp.from_gymnasium(env)   # the same dynamics as carrot.make("FrozenLake-v1")
    /// ```
    #[staticmethod]
    #[pyo3(signature = (env, discount=None, start=None))]
    fn from_gymnasium<'py>(
        py: Python<'py>,
        env: Bound<'py, PyAny>,
        discount: Option<f64>,
        start: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        py.import("carrot._models")?.getattr("from_gymnasium")?.call1((env, discount, start))
    }

    /// Refuse, before numpy sizes anything, a model of ``states`` x ``actions``
    /// pairs and ``transitions`` outcomes past the caps or the memory budget
    /// (used by ``Mdp.from_arrays``).
    #[staticmethod]
    fn _check_size(states: usize, actions: usize, transitions: u64) -> Result<()> {
        let pairs = carrot_core::mdp::check_size(states, actions)?;
        // each outcome: its next state (4 bytes), probability and reward (8 each), beyond the pairs' own
        let need = pairs as u128 * carrot_core::limits::MIN_BYTES_PER_PAIR + u128::from(transitions) * 20;
        carrot_core::mdp::check_memory(
            need,
            &format!("a model of {states} states, {actions} actions and {transitions} outcomes"),
        )?;
        Ok(())
    }

    /// A model from Gymnasium's ``P[s][a]`` lists of ``(probability, next
    /// state, reward, terminated)`` and the start distribution, read from the
    /// Python objects (used by ``Mdp.from_gymnasium``).
    #[staticmethod]
    fn _from_gymnasium_table(
        py: Python<'_>,
        states: u64,
        actions: u64,
        p: Vec<Vec<Vec<carrot_formats::gym_json::Entry>>>,
        initial: Vec<f64>,
        name: &str,
        time_limit: Option<u32>,
    ) -> Result<PyMdp> {
        let table = carrot_formats::gym_json::Table { states, actions, p, initial };
        let mut m = py.detach(|| carrot_formats::gym_json::from_table(&table, name))?;
        m.set_name(name);
        m.set_max_steps(time_limit);
        Ok(PyMdp::new(m, name))
    }

    /// The name the model was made from (``carrot.make``'s argument, ``from_arrays``'
    /// ``name``, the Gymnasium id): what chooses its recipe in ``carrot.learn``.
    #[getter]
    fn spec(&self) -> &str {
        &self.spec
    }
    /// The model's name (a built-in's name, a file's stem...).
    #[getter]
    fn name(&self) -> &str {
        self.mdp.name()
    }
    /// Number of states S.
    #[getter]
    fn states(&self) -> usize {
        self.mdp.num_states()
    }
    /// Number of actions A.
    #[getter]
    fn actions(&self) -> usize {
        self.mdp.num_actions()
    }
    /// Number of stored outcomes (the CSR arrays' length).
    #[getter]
    fn transitions_count(&self) -> usize {
        self.mdp.num_transitions()
    }
    /// Number of percepts, or None for a fully observed model.
    #[getter]
    fn percepts(&self) -> Option<usize> {
        self.mdp.num_percepts()
    }
    /// The states' names, in index order.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.mdp.state_names().to_vec()
    }
    /// The actions' names, in index order.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.mdp.action_names().to_vec()
    }
    /// The discount γ in [0, 1].
    #[getter]
    fn discount(&self) -> f64 {
        self.mdp.discount()
    }
    /// The time limit in steps per episode, or None.
    #[getter]
    fn time_limit(&self) -> Option<u32> {
        self.mdp.max_steps()
    }
    /// Which states are terminal (bool array of length S).
    #[getter]
    fn terminal<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        view(slf, slf.get().mdp.terminal_states())
    }
    /// The start distribution as S probabilities.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.mdp.start_dense())
    }
    /// Expected rewards R(s, a) as a read-only S x A array (no copy).
    #[getter]
    fn rewards<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let m = &slf.get().mdp;
        view(slf, m.expected_rewards())?.call_method1("reshape", ((m.num_states(), m.num_actions()),))
    }

    /// The transitions as CSR arrays over (state, action) rows: a dict with
    /// ``indptr`` (uint64, S*A + 1), ``indices`` (next states, int64),
    /// ``data`` (probabilities, float64), ``rewards`` (each outcome's reward),
    /// ``terminated`` (whether each outcome ends the episode) and ``shape``
    /// ``(S*A, S)``: ``scipy.sparse.csr_array((data, indices, indptr), shape)``
    /// is P with row ``s * A + a``. ``indptr`` and ``data`` share the model's
    /// memory (read-only); the others are copies.
    fn transitions<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let m = &slf.get().mdp;
        let d = PyDict::new(py);
        d.set_item("indptr", view(slf, m.offsets())?)?;
        d.set_item("data", view(slf, m.probabilities())?)?;
        let n = m.num_transitions();
        let next: Vec<i64> = (0..n).map(|k| m.next_state(k) as i64).collect();
        let done: Vec<bool> = (0..n).map(|k| m.terminates(k)).collect();
        let mut rewards = vec![0.0; n];
        for sa in 0..m.num_states() * m.num_actions() {
            let (lo, hi) = (m.offsets()[sa] as usize, m.offsets()[sa + 1] as usize);
            for (k, r) in rewards.iter_mut().enumerate().take(hi).skip(lo) {
                *r = m.reward(sa, k);
            }
        }
        d.set_item("indices", PyArray1::from_vec(py, next))?;
        d.set_item("rewards", PyArray1::from_vec(py, rewards))?;
        d.set_item("terminated", PyArray1::from_vec(py, done))?;
        d.set_item("shape", (m.num_states() * m.num_actions(), m.num_states()))?;
        Ok(d)
    }

    /// The same model with another time limit (None: no limit).
    fn with_time_limit(&self, time_limit: Option<u32>) -> PyMdp {
        let mut m = (*self.mdp).clone();
        m.set_max_steps(time_limit);
        self.derived(m)
    }

    /// The same model with another discount.
    fn with_discount(&self, discount: f64) -> Result<PyMdp> {
        let mut m = (*self.mdp).clone();
        m.set_discount(discount);
        m.validate()?;
        Ok(self.derived(m))
    }

    /// Write the model to ``path``, in the format of its extension, or in
    /// ``format`` (a name from ``carrot.formats()``): the bytes ``carrot
    /// export MODEL --format FORMAT`` writes. The file is written
    /// atomically: a failed write leaves nothing behind. A format that
    /// cannot say a field the model has (its discount, state and action
    /// names, percepts, output texts, time limit, reward convention or
    /// rewards per outcome) raises ``carrot.FormatError`` naming the field
    /// and the formats that can, and writes nothing; ``drop=["names",
    /// "time-limit"]`` writes the model without those fields (``carrot
    /// export --drop``).
    ///
    /// ```python
    /// model.save("lake.toml")                 # TOML, by extension: every field
    /// model.save("lake.json", "gym-json", drop=["names", "time-limit"])   # Gymnasium's P[s][a]
    /// model.save("lake.npz", drop=["names", "time-limit"])                # CSR arrays for numpy and scipy
    /// ```
    #[pyo3(signature = (path, format=None, drop=Vec::new()))]
    fn save(&self, py: Python<'_>, path: std::path::PathBuf, format: Option<String>, drop: Vec<String>) -> Result<()> {
        let m = Arc::clone(&self.mdp);
        let drop = fields(&drop)?;
        py.detach(move || -> Result<()> {
            let format = match format {
                None => carrot_formats::registry::writer_for(&path)?,
                Some(f) => format_named(&f)?,
            };
            carrot_formats::registry::write_model_dropping(&m, format, &path, &drop)?;
            Ok(())
        })
    }

    /// The model's bytes in ``format`` (a name from ``carrot.formats()``);
    /// ``drop`` as for ``save``.
    #[pyo3(signature = (format, drop=Vec::new()))]
    fn to_bytes<'py>(
        &self,
        py: Python<'py>,
        format: &str,
        drop: Vec<String>,
    ) -> Result<Bound<'py, pyo3::types::PyBytes>> {
        let f = format_named(format)?;
        let bytes = carrot_formats::registry::to_bytes_dropping(&self.mdp, f, self.mdp.name(), &fields(&drop)?)?;
        Ok(pyo3::types::PyBytes::new(py, &bytes))
    }

    fn __repr__(&self) -> String {
        let m = &self.mdp;
        format!(
            "carrot.Mdp({:?}: {} states, {} actions, {} outcomes, discount {}, time limit {})",
            m.name(),
            m.num_states(),
            m.num_actions(),
            m.num_transitions(),
            m.discount(),
            m.max_steps().map_or("none".to_string(), |t| t.to_string())
        )
    }

    /// The model in a notebook: a summary table and, on a grid, the optimal
    /// policy map and value heatmap (``carrot._show``).
    fn _repr_html_<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.py().import("carrot._show")?.getattr("mdp_html")?.call1((slf,))
    }

    fn __eq__(&self, other: &PyMdp) -> bool {
        self.mdp == other.mdp
    }

    /// Pickling (and so ``copy``, ``copy.deepcopy``, ``multiprocessing``
    /// and Ray): the model's stored arrays and names, rebuilt unchanged by
    /// ``Mdp._from_pickle``, so the copy equals the model bit for bit.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (PickleState,))> {
        Ok((slf.get_type().getattr("_from_pickle")?, (PickleState::of(slf.get()),)))
    }

    /// The model a pickled state holds (see ``__reduce__``); every length
    /// and index is checked before the model is built.
    #[staticmethod]
    fn _from_pickle(py: Python<'_>, state: PickleState) -> Result<PyMdp> {
        py.detach(move || state.model())
    }

    /// A model is immutable: its copy is itself.
    fn __copy__(slf: Bound<'_, Self>) -> Bound<'_, Self> {
        slf
    }

    /// A model is immutable: its deep copy is itself (as for a tuple of numbers).
    fn __deepcopy__<'py>(slf: Bound<'py, Self>, _memo: Bound<'py, PyAny>) -> Bound<'py, Self> {
        slf
    }
}

/// The writable format called `name`.
fn format_named(name: &str) -> Result<&'static carrot_formats::registry::Format> {
    carrot_formats::registry::by_name(name)
        .filter(|f| f.write.is_some())
        .ok_or_else(|| Error::Argument(format!("unknown format '{name}': expected one of {}", writable().join(", "))))
}

/// The fields `drop=` names.
fn fields(names: &[String]) -> Result<Vec<carrot_formats::registry::Field>> {
    use carrot_formats::registry::Field;
    names
        .iter()
        .map(|n| {
            Field::from_name(n).ok_or_else(|| {
                let known: Vec<&str> = Field::ALL.iter().map(|f| f.name()).collect();
                Error::Argument(format!("drop: unknown field '{n}': expected one of {}", known.join(", ")))
            })
        })
        .collect()
}

/// The formats a model can be written in.
pub fn writable() -> Vec<&'static str> {
    carrot_formats::FORMATS.iter().filter(|f| f.write.is_some()).map(|f| f.name).collect()
}

#[allow(clippy::too_many_arguments)]
fn build_with_outcome_rewards(
    name: String,
    states: usize,
    actions: usize,
    indptr: &[u64],
    indices: &[u32],
    data: &[f64],
    reward: &[f64],
    terminal: &[bool],
    start: Vec<(u32, f64)>,
    discount: f64,
) -> Result<Mdp> {
    let pairs = states.checked_mul(actions).ok_or_else(|| Error::Argument("S x A overflows".into()))?;
    if indptr.len() != pairs + 1
        || indices.len() != data.len()
        || reward.len() != data.len()
        || terminal.len() != states
    {
        return Err(Error::Argument("CSR arrays do not agree in length".into()));
    }
    let mut b = MdpBuilder::new(states, actions);
    b.name(name).discount(discount).reserve_outcomes(data.len());
    for (s, &t) in terminal.iter().enumerate() {
        if t {
            b.terminal(s);
        }
    }
    for sa in 0..pairs {
        let (lo, hi) = (indptr[sa] as usize, indptr[sa + 1] as usize);
        if lo > hi || hi > data.len() {
            return Err(Error::Argument(format!(
                "indptr[{sa}..{}] = {lo}..{hi} is not a range of the outcomes",
                sa + 1
            )));
        }
        for k in lo..hi {
            b.outcome(sa / actions, sa % actions, OutcomeSpec::new(indices[k] as usize, data[k], reward[k]));
        }
    }
    b.start(start.into_iter().map(|(s, p)| (s as usize, p)).collect());
    Ok(b.build()?)
}

/// The version of the pickled form, first in the state tuple.
const PICKLE_VERSION: u32 = 1;

/// Little-endian bytes of a slice of plain numbers.
fn le_bytes<T: Copy, const N: usize>(v: &[T], f: fn(T) -> [u8; N]) -> Vec<u8> {
    let mut out = Vec::with_capacity(v.len() * N);
    for &x in v {
        out.extend_from_slice(&f(x));
    }
    out
}

/// The numbers `bytes` holds, `N` bytes each; `what` names them in errors.
fn from_le<T, const N: usize>(what: &str, bytes: &[u8], f: fn([u8; N]) -> T) -> Result<Vec<T>> {
    if !bytes.len().is_multiple_of(N) {
        return Err(Error::Argument(format!("pickled model: {what} has {} bytes, not a multiple of {N}", bytes.len())));
    }
    Ok(bytes.chunks_exact(N).map(|c| f(c.try_into().unwrap_or([0; N]))).collect())
}

fn direction_name(d: carrot_core::Direction) -> &'static str {
    match d {
        carrot_core::Direction::Up => "up",
        carrot_core::Direction::Down => "down",
        carrot_core::Direction::Left => "left",
        carrot_core::Direction::Right => "right",
    }
}

fn direction_of(name: &str) -> Result<carrot_core::Direction> {
    use carrot_core::Direction::*;
    [Up, Down, Left, Right]
        .into_iter()
        .find(|&d| direction_name(d) == name)
        .ok_or_else(|| Error::Argument(format!("pickled model: unknown direction {name:?}")))
}

/// The layout of a grid as plain values: rows, cols, the cells as text,
/// each cell's state (-1 for a wall), each action's direction.
type LayoutState = (usize, usize, String, Vec<i64>, Vec<Option<String>>);

/// A reset run as plain values (`carrot_core::ResetRun`).
type RunState = (u64, u32, u32, f64, bool);

/// The pickled state of a model: every stored field of `carrot_core::MdpParts`,
/// numbers as little-endian bytes, names as lists of strings.
#[derive(FromPyObject, IntoPyObject)]
#[pyo3(from_item_all)]
struct PickleState {
    version: u32,
    spec: String,
    name: String,
    shape: (usize, usize),
    names: (Vec<String>, Vec<String>, Vec<String>),
    offsets: Vec<u8>,
    next: Vec<u8>,
    prob: Vec<u8>,
    pair_reward: Vec<u8>,
    outcome_reward: Option<Vec<u8>>,
    percept: Option<Vec<u8>>,
    text: Option<Vec<u8>>,
    texts: Vec<String>,
    /// One byte per state, 1 for terminal.
    terminal: Vec<u8>,
    start: (Vec<u8>, Vec<u8>),
    discount: f64,
    max_steps: Option<u32>,
    state_reward: Option<Vec<u8>>,
    layout: Option<LayoutState>,
    reset: Vec<u8>,
    reset_runs: Vec<RunState>,
    reward_timing: String,
}

impl PickleState {
    fn of(m: &PyMdp) -> PickleState {
        let p = m.mdp.to_parts();
        let f64s = |v: &[f64]| le_bytes(v, f64::to_le_bytes);
        let u32s = |v: &[u32]| le_bytes(v, u32::to_le_bytes);
        let (start_states, start_probs): (Vec<u32>, Vec<f64>) = p.start.iter().copied().unzip();
        PickleState {
            version: PICKLE_VERSION,
            spec: m.spec.clone(),
            name: p.name,
            shape: (p.num_states, p.num_actions),
            names: (p.state_names.to_vec(), p.action_names.to_vec(), p.percept_names.to_vec()),
            offsets: le_bytes(&p.offsets, u64::to_le_bytes),
            next: u32s(&p.next),
            prob: f64s(&p.prob),
            pair_reward: f64s(&p.pair_reward),
            outcome_reward: p.outcome_reward.as_deref().map(f64s),
            percept: p.percept.as_deref().map(u32s),
            text: p.text.as_deref().map(u32s),
            texts: p.texts,
            terminal: p.terminal.iter().map(|&t| u8::from(t)).collect(),
            start: (u32s(&start_states), f64s(&start_probs)),
            discount: p.discount,
            max_steps: p.max_steps,
            state_reward: p.state_reward.as_deref().map(f64s),
            layout: p.layout.map(|l| {
                (
                    l.rows,
                    l.cols,
                    l.cells.iter().collect(),
                    l.cell_state.iter().map(|c| c.map_or(-1, i64::from)).collect(),
                    l.action_dirs.iter().map(|d| d.map(|d| direction_name(d).to_string())).collect(),
                )
            }),
            reset: u32s(&p.reset),
            reset_runs: p.reset_runs.iter().map(|r| (r.first, r.len, r.reset, r.prob, r.terminates)).collect(),
            reward_timing: p.reward_timing.name().to_string(),
        }
    }

    fn model(self) -> Result<PyMdp> {
        if self.version != PICKLE_VERSION {
            return Err(Error::Argument(format!(
                "pickled model of version {}: this carrot reads version {PICKLE_VERSION}",
                self.version
            )));
        }
        let f64s = |what: &str, b: &[u8]| from_le(what, b, f64::from_le_bytes);
        let u32s = |what: &str, b: &[u8]| from_le(what, b, u32::from_le_bytes);
        let opt = |what: &str, b: Option<Vec<u8>>| b.map(|b| f64s(what, &b)).transpose();
        let start_states = u32s("start states", &self.start.0)?;
        let start_probs = f64s("start probabilities", &self.start.1)?;
        if start_states.len() != start_probs.len() {
            return Err(Error::Argument("pickled model: start states and probabilities differ in number".into()));
        }
        let layout = match self.layout {
            None => None,
            Some((rows, cols, cells, cell_state, dirs)) => Some(carrot_core::GridLayout {
                rows,
                cols,
                cells: cells.chars().collect(),
                cell_state: cell_state
                    .iter()
                    .map(|&c| if c < 0 { Ok(None) } else { u32::try_from(c).map(Some) })
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| Error::Argument("pickled model: a grid cell's state is out of range".into()))?,
                action_dirs: dirs.iter().map(|d| d.as_deref().map(direction_of).transpose()).collect::<Result<_>>()?,
            }),
        };
        let parts = carrot_core::MdpParts {
            name: self.name,
            num_states: self.shape.0,
            num_actions: self.shape.1,
            state_names: Arc::new(self.names.0),
            action_names: Arc::new(self.names.1),
            percept_names: Arc::new(self.names.2),
            offsets: from_le("offsets", &self.offsets, u64::from_le_bytes)?,
            next: u32s("next states", &self.next)?,
            prob: f64s("probabilities", &self.prob)?,
            pair_reward: f64s("pair rewards", &self.pair_reward)?,
            outcome_reward: opt("outcome rewards", self.outcome_reward)?,
            percept: self.percept.map(|b| u32s("percepts", &b)).transpose()?,
            text: self.text.map(|b| u32s("texts", &b)).transpose()?,
            texts: self.texts,
            terminal: self.terminal.iter().map(|&t| t != 0).collect(),
            start: start_states.into_iter().zip(start_probs).collect(),
            discount: self.discount,
            max_steps: self.max_steps,
            state_reward: opt("state rewards", self.state_reward)?,
            layout,
            reset: u32s("reset states", &self.reset)?,
            reset_runs: self
                .reset_runs
                .into_iter()
                .map(|(first, len, reset, prob, terminates)| carrot_core::ResetRun {
                    first,
                    len,
                    reset,
                    prob,
                    terminates,
                })
                .collect(),
            reward_timing: carrot_core::RewardTiming::from_name(&self.reward_timing).ok_or_else(|| {
                Error::Argument(format!("pickled model: unknown reward convention {:?}", self.reward_timing))
            })?,
        };
        Ok(PyMdp::new(Mdp::from_parts(parts)?, self.spec))
    }
}
