"""carrot: tabular reinforcement learning on MDPs, from Python.

The same engine as the ``carrot`` command line, with numpy arrays in and out:

* models: ``carrot.make("FrozenLake8x8-v1")`` (every built-in name and model
  file the CLI takes), ``carrot.Mdp.from_arrays(P, R, discount)``
  (pymdptoolbox's shapes), ``carrot.Mdp.from_gymnasium(env)``;
* planning: ``carrot.solve(model)`` gives V*, Q* and the optimal policy;
* learning: ``carrot.learn(model_or_env)`` gives a Q-table and per-episode
  metrics, bit for bit what ``carrot learn`` gives for the same seed, on a
  built-in, a model, or any Gymnasium environment with Discrete spaces;
* grading: ``carrot.evaluate(model, q)``, the keys of ``carrot eval --json``;
* Gymnasium: carrot's environments as ``gymnasium.make("carrot/DeliveryGrid-v0")``;
* sweeps: ``carrot.experiments.run(grid, backend="local" | "ray")``.

The environment-program protocol (``EnvProgram``, ``CarrotClient``,
``CarrotGymEnv``) is ``carrot.protocol``.

A first script::

    import carrot
    model = carrot.make("FrozenLake8x8-v1")
    learned = carrot.learn(model, episodes=20000, seed=1)
    print(carrot.evaluate(model, learned.q)["ratio"])
"""

from . import _carrot
from ._carrot import (  # noqa: F401
    CarrotError,
    EnvironmentError,
    FormatError,
    LearnError,
    Mdp,
    ModelError,
    PlanError,
    Simulator,
    __version__,
)
from .protocol import CarrotClient, EnvProgram, ProtocolError  # noqa: F401

__all__ = [
    "Mdp",
    "make",
    "solve",
    "builtins",
    "formats",
    "METHODS",
    "CarrotError",
    "ModelError",
    "FormatError",
    "EnvironmentError",
    "PlanError",
    "LearnError",
    "EnvProgram",
    "CarrotClient",
    "ProtocolError",
]

#: The planners ``solve(method=...)`` takes, as ``carrot solve --method``.
METHODS = tuple(_carrot.METHODS)


def make(spec, time_limit=None):
    """The model named by ``spec``, exactly as the CLI reads its ENV argument.

    ``spec`` is a built-in name (``"delivery-grid"``, ``"FrozenLake8x8-v1"``,
    ``"Taxi-v3"``...; ``carrot.builtins()`` lists them), a name with options
    (``"frozen-lake:map=8x8,slippery=false"``, ``"random:states=1000,seed=1"``),
    or the path of a model file in any format carrot reads (course format,
    TOML, ASCII grid, Cassandra's .POMDP/.MDP, gymnasium-json, .npz;
    ``carrot.formats()`` lists them).

    ``time_limit`` replaces the model's time limit (steps per episode); 0
    removes it, as ``--time-limit 0`` does.

    Returns a ``carrot.Mdp``. Raises ``ValueError`` for an unknown name or a
    bad option, ``carrot.FormatError`` for a file carrot cannot read.

    Example::

        >>> m = carrot.make("FrozenLake8x8-v1")
        >>> m.states, m.actions, m.time_limit
        (64, 4, 200)
    """
    model = _carrot.make(str(spec))
    if time_limit is not None:
        model = model.with_time_limit(None if time_limit == 0 else int(time_limit))
    return model


def builtins():
    """The built-in environments, as ``carrot envs`` lists them: a list of
    ``(name, summary, options)``."""
    return _carrot.builtins()


def formats():
    """The model formats: a list of ``(name, extensions, summary, writable)``.
    ``Mdp.save(path)`` picks the writable format by the path's extension."""
    return _carrot.formats()


def _horizon(model, horizon):
    if horizon is None or horizon == "none":
        return None
    if horizon == "limit":
        return model.time_limit
    h = int(horizon)
    if h < 1:
        raise ValueError("the horizon must be at least 1 step (None: infinite)")
    return h


def solve(model, method="vi", horizon=None, tolerance=None, max_iterations=None, sweeps=None, discount=None):
    """Plan on an explicit model: V*, Q* and an optimal policy (``carrot solve``).

    Arguments (the defaults are the CLI's):

    * ``model``: a ``carrot.Mdp``, or anything ``carrot.make`` takes.
    * ``method``: ``"vi"`` value iteration with Jacobi sweeps (parallel,
      the default), ``"gs"`` value iteration with Gauss-Seidel sweeps,
      ``"pi"`` policy iteration (exact evaluation), ``"mpi"`` modified policy
      iteration (``sweeps`` partial evaluation sweeps per step, default 5).
    * ``horizon``: plan over the first H steps by backward induction; an
      int, ``"limit"`` (the model's time limit) or None (infinite horizon,
      the default; a time limit is then ignored).
    * ``tolerance``: with 0 < γ < 1, vi/gs/mpi stop on the first sweep whose
      residual guarantees ``||V - V*|| <= tolerance / 2`` (default 1e-8);
      with γ = 1, when the residual and the estimated distance still to go
      are both below it.
    * ``max_iterations``: budget of sweeps (vi, gs, mpi; default 100000) or
      improvement steps (pi; default 10000). A run cut short says so in
      ``stop``; it does not raise.
    * ``discount``: γ, instead of the model's.

    Returns a dict:

    * ``V`` (S), ``Q`` (S x A) and ``policy`` (S, action indices; ties go to
      the lowest index) as numpy arrays. Values are in the model's reward
      convention (Russell & Norvig's utilities U = R + γV for a model whose
      rewards are paid for being in a state, as ``robot-nav``).
    * ``stop``: ``"converged"``, ``"exact"`` or ``"max-iterations"``, and
      ``converged_by``, the rule met (``Bound``, ``Estimate``,
      ``PolicyStable``...).
    * ``iterations``, ``residual``, ``method``, ``discount``, ``horizon``,
      ``start_value`` (V under the start distribution).
    * with a horizon, ``timed_policy`` (H x S): the action to take after t
      steps; ``V``, ``Q`` and ``policy`` are then those of t = 0.

    Example::

        >>> s = carrot.solve("FrozenLake-v1", horizon=100)
        >>> round(s["start_value"], 3)
        0.744
    """
    if not isinstance(model, Mdp):
        model = make(model)
    return _carrot._solve(model, method, _horizon(model, horizon), tolerance, max_iterations, sweeps, discount)


def _register_gymnasium():
    import importlib.util

    if importlib.util.find_spec("gymnasium") is not None:
        from . import gym as _gym

        _gym.register_envs()


_register_gymnasium()
