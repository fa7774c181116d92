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
    learned = carrot.learn(model, seed=1)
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
    BuiltinSimulator,
    Simulator,
    __version__,
)
from .protocol import CarrotClient, EnvProgram, ProtocolError  # noqa: F401
from . import experiments  # noqa: F401,E402

__all__ = [
    "Mdp",
    "BuiltinSimulator",
    "make",
    "solve",
    "learn",
    "evaluate",
    "evaluate_policy",
    "predict",
    "PREDICTORS",
    "Learned",
    "experiments",
    "builtins",
    "formats",
    "METHODS",
    "BELIEF_METHODS",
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

#: The belief solvers ``solve(belief_method=...)`` takes on a model with percepts, as ``carrot solve --belief-method``.
BELIEF_METHODS = tuple(_carrot.BELIEF_METHODS)

#: The planners ``solve(method=...)`` takes, as ``carrot solve --method``.
METHODS = tuple(_carrot.METHODS)

#: The learners ``learn(algorithm=...)`` takes: name -> one-line summary.
ALGORITHMS = dict(_carrot.ALGORITHMS)

#: The prediction rules ``predict(algorithm=...)`` takes: name -> one-line summary.
PREDICTORS = {name: summary for name, summary, _ in _carrot.PREDICTORS}
_PREDICTOR_READS = {name: set(reads) for name, _, reads in _carrot.PREDICTORS}
#: The hyperparameters ``learn`` takes as keywords (the CLI's learner flags):
#: name -> (value, default, range, who reads it, help).
HYPERPARAMETERS = {h[0]: tuple(h[1:]) for h in _carrot.HYPERPARAMETERS}


def make(spec, time_limit=None, rewards=None, terminal=None):
    """The model named by ``spec``, exactly as the CLI reads its ENV argument.

    ``spec`` is a built-in name (``"delivery-grid"``, ``"FrozenLake8x8-v1"``,
    ``"Taxi-v4"``...; ``carrot.builtins()`` lists them), a name with options
    (``"frozen-lake:map=8x8,slippery=false"``, ``"random:states=1000,seed=1"``),
    or the path of a model file in any format carrot reads (course format,
    TOML, ASCII grid, Cassandra's .POMDP/.MDP, gymnasium-json, .npz;
    ``carrot.formats()`` lists them).

    * ``time_limit``: replaces the model's time limit (steps per episode);
      0 removes it, as ``--time-limit 0`` does.
    * ``rewards``: a rewards file, when ``spec`` is a course-format
      transitions file given separately (``--rewards``).
    * ``terminal``: states to treat as terminal, by name or index, for
      formats without terminal states (``--terminal``).

    Returns a ``carrot.Mdp``, or, where the registry has no explicit model
    (``"drone:preset=medium"`` and ``"drone:preset=large"`` past their
    transition cap, ``"drone-continuous"``), a ``carrot.BuiltinSimulator``
    (``name``, ``states``, ``actions``, ``time_limit``, ``why``), which
    ``carrot.learn`` takes as it takes a model (``max_transitions=N`` in the
    spec raises the cap, and the model wins when it fits). Raises
    ``ValueError`` for an unknown name or a bad option,
    ``carrot.FormatError`` for a file carrot cannot read.

    Example::

        >>> m = carrot.make("FrozenLake8x8-v1")
        >>> m.states, m.actions, m.time_limit
        (64, 4, 200)
        >>> carrot.make("drone:preset=large").states
        39813120
    """
    import os

    model, sim = _carrot._make_any(
        os.fsdecode(spec),
        None if rewards is None else os.fsdecode(rewards),
        [str(t) for t in (terminal or [])],
        None if time_limit is None else int(time_limit),
    )
    return model if sim is None else sim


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


def solve(
    model, method="auto", horizon=None, tolerance=None, max_iterations=None, sweeps=None, discount=None,
    criterion="discounted", fully_observed=False, belief_method="auto", gap=None, time_budget=None,
):
    """Plan on an explicit model: V*, Q* and an optimal policy (``carrot solve``);
    on a model with percepts, over beliefs (α-vectors and both bounds).

    Arguments (the defaults are the CLI's):

    * ``model``: a ``carrot.Mdp``, or anything ``carrot.make`` takes.
    * ``method``: one of ``METHODS``, as ``carrot solve --method``:
      ``"auto"`` (the default: ``"vi"``, or ``"span"`` on a model of at least
      100,000 states with 0 < γ < 1 whose episodes never end; the result's
      ``method_chosen`` says so), ``"vi"`` value iteration with Jacobi sweeps
      (parallel), ``"gs"`` value iteration with Gauss-Seidel sweeps, ``"pi"``
      policy iteration (exact evaluation), ``"mpi"`` modified policy
      iteration (``sweeps`` partial evaluation sweeps per step, default 5),
      ``"span"`` value iteration stopped by the span rule (the same guarantee
      in far fewer sweeps when 0 < γ < 1).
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
    * ``criterion``: ``"discounted"`` (the default) or ``"average"``, as
      ``carrot solve --criterion``: the long-run average reward per step of a
      continuing unichain model by relative value iteration; the result's
      ``gain`` is the gain ρ and ``V`` the bias h relative to the start state;
      ``method`` ``"auto"``/``"vi"`` is relative value iteration, ``"pi"``
      policy iteration (``horizon`` and ``discount`` do not apply). A model that is
      episodic or multichain raises ``carrot.PlanError`` saying why.

    On a model with percepts (a Cassandra ``.POMDP`` file, ``personality``)
    the agent senses percepts, not the state, and ``solve`` plans over
    beliefs as ``carrot solve`` does (docs/pomdp.md), unless
    ``fully_observed=True`` asks for the MDP answer above (an upper bound on
    the value over beliefs). The belief solve takes ``belief_method`` (one of
    ``BELIEF_METHODS``: ``"auto"``/``"hsvi"``, ``"pbvi"``, ``"exact"``,
    ``"fib"``, ``"qmdp"``), ``gap`` (stop when the upper minus the lower bound
    at the start belief is at most this; default 1e-3), ``time_budget``
    (seconds, default 60), ``max_iterations``, ``discount`` and ``tolerance``
    (of the quick bounds' sweeps, default 1e-8); ``method``, ``horizon``,
    ``sweeps`` and ``criterion`` do not apply. It returns a dict: ``alphas``
    (n x S numpy array, the lower bound's α-vectors: at belief b act as the
    row with the largest ``b @ alpha``), ``alpha_actions`` (n), ``lower``,
    ``upper`` and ``gap`` at ``start_belief`` (S), ``target_gap``, ``stop``
    (``"converged"``, ``"time-budget"``, ``"iteration-budget"``,
    ``"no-progress"``, ``"size-limit"``, ``"done"``), ``iterations``,
    ``seconds``, ``method``, ``discount``, ``upper_points``, ``beliefs`` and
    ``model`` (``"pomdp"``). A budget that ends before the gap does not
    raise: ``stop`` says so.

    The GIL is released while it plans; Ctrl-C stops it between sweeps
    (a belief solver within a step) within a second and raises
    ``KeyboardInterrupt``.

    Returns a dict:

    * ``V`` (S), ``Q`` (S x A) and ``policy`` (S, action indices; ties go to
      the lowest index) as numpy arrays. Values are in the model's reward
      convention (Russell & Norvig's utilities U = R + γV for a model whose
      rewards are paid for being in a state, as ``robot-nav``).
    * ``stop``: ``"converged"``, ``"exact"`` or ``"max-iterations"``, and
      ``converged_by``, the rule met (``Bound``, ``Estimate``,
      ``PolicyStable``...).
    * ``iterations``, ``residual``, ``method``, ``discount``, ``horizon``,
      ``start_value`` (V under the start distribution), and
      ``method_chosen``: why ``"auto"`` chose the span rule, else None;
      ``criterion`` and ``gain`` (None under the discounted criterion).
    * with a horizon, ``timed_policy`` (H x S): the action to take after t
      steps; ``V``, ``Q`` and ``policy`` are then those of t = 0; and
      pymdptoolbox's ``FiniteHorizon`` shapes: ``V_table`` (S x (H + 1),
      column t the optimal values with t steps taken, the last all 0) and
      ``policy_table`` (S x H, column t the action to take after t steps).

    Example::

        >>> s = carrot.solve("FrozenLake-v1", horizon=100)
        >>> round(s["start_value"], 3)
        0.744
        >>> round(carrot.solve("forest", criterion="average")["gain"], 6)
        3.24
    """
    if not isinstance(model, Mdp):
        model = make(model)
    if model.percepts is not None and not fully_observed:
        given = [name for name, v, default in (
            ("method", method, "auto"), ("horizon", horizon, None), ("sweeps", sweeps, None),
            ("criterion", criterion, "discounted"),
        ) if v != default]
        if given:
            raise ValueError(
                f"{', '.join(given)}: the model has percepts and is solved over beliefs, where this does not "
                "apply; pass fully_observed=True for the MDP answer (an upper bound on the value over beliefs)"
            )
        return dict(_carrot._solve_beliefs(model, belief_method, gap, time_budget, max_iterations, discount, tolerance))
    return Solution(
        _carrot._solve(model, method, _horizon(model, horizon), tolerance, max_iterations, sweeps, discount, criterion),
        model,
    )


class Solution(dict):
    """What ``carrot.solve`` returns: a dict (its keys are documented there)
    that also shows itself in a notebook: a summary table and, on a grid,
    the policy map and value heatmap."""

    def __init__(self, values, model):
        super().__init__(values)
        self.model = model

    def _repr_html_(self):
        from . import _show

        return _show.solution_html(self, self.model)


class Learned:
    """What ``carrot.learn`` returns for one seed.

    * ``q``: the Q-table, an S x A float64 numpy array (the values ``carrot
      learn --seed SEED --out q.npy`` writes, bit for bit); learned with
      ``time_aware=True``, an H x S x A one, ``q[t, s, a]`` after t steps.
    * ``metrics``: one row per episode, the columns of ``carrot learn
      --metrics`` (``episode``, ``return``, ``length``, ``epsilon``,
      ``alpha``, ``mean_abs_td``, ``terminated``, ``truncated``,
      ``greedy_value``, ``first_action``): a pandas DataFrame when pandas is
      installed, else a dict of numpy arrays. ``greedy_value`` is NaN except
      every ``metrics_every`` episodes; ``first_action`` is the index of the
      episode's first action (NaN for an episode that took none).
    * ``summary``: the object ``carrot learn --json`` prints: the run's
      settings (``algorithm``, ``hyperparameters``, ``time_limit``...), the
      greedy ``evaluation`` and, on an explicit model, the exact ``grade``.
    * ``seed``.
    * ``policy``: the greedy policy of ``q`` (ties to the lowest action; per
      step, H x S, for a time-aware ``q``).
    * ``model``: the ``carrot.Mdp`` it was learned on (None for a Gymnasium
      environment).

    In a notebook it shows a summary, its learning curve, and on a grid the
    greedy policy's map and values.
    """

    __slots__ = ("seed", "q", "metrics", "summary", "model")

    def __init__(self, raw, model=None):
        self.model = model
        import json

        self.seed = raw["seed"]
        self.q = raw["q"]
        self.summary = json.loads(raw["summary"])
        cols = raw["metrics"]
        try:
            import pandas
        except ImportError:
            self.metrics = cols
        else:
            self.metrics = pandas.DataFrame(cols)

    @property
    def policy(self):
        return self.q.argmax(axis=-1)

    def _repr_html_(self):
        """In a notebook: a summary, the learning curve, and on a grid the greedy policy's map."""
        from . import _show

        return _show.learned_html(self, self.model)

    def __repr__(self):
        return "carrot.Learned(seed=%d, q=%s, %d episodes)" % (
            self.seed, "x".join(str(n) for n in self.q.shape), len(self.metrics["episode"]))


def _options(algorithm, episodes, options):
    opts = dict(options)
    if algorithm is not None:
        opts["algorithm"] = algorithm
    if episodes is not None:
        opts["episodes"] = episodes
    return {k.replace("-", "_"): v for k, v in opts.items() if v is not None}


def learn(model_or_env, algorithm=None, episodes=None, seed=0, seeds=None, **options):
    """Learn a Q-table by interacting with an environment (``carrot learn``).

    ``model_or_env`` is a ``carrot.Mdp``, anything ``carrot.make`` takes
    (``"FrozenLake8x8-v1"``, a model file, a simulator such as
    ``"drone:preset=medium"``: on a simulator with features the default
    learner is ``tile-q``), or a Gymnasium environment with
    Discrete observation and action spaces, which is run in process: the
    learner calls its ``reset`` and ``step`` directly, keeps ``terminated``
    and ``truncated`` apart, and seeds its first ``reset(seed=...)`` with
    ``seed``.

    * ``algorithm``: ``q-learning`` (the default), ``sarsa``,
      ``expected-sarsa``, ``double-q``, ``nstep-sarsa``, ``tree-backup``,
      ``sarsa-lambda``, ``q-lambda``, ``mc``, ``dyna-q``, ``tile-q``,
      ``tile-sarsa`` (``carrot.ALGORITHMS`` has each one's summary).
    * ``episodes``: how many, exactly [default: the environment's recipe,
      as the CLI, followed on a model with terminal states by the covering
      pass (``cover_visits``)]; 0 learns nothing (the initial table).
    * ``seed``: every random draw flows from it; the same seed gives the same
      table, bit for bit, as ``carrot learn ENV --seed SEED``.
    * ``seeds``: a list of seeds, run in parallel; then a list of results,
      each the run of that seed alone.

    Every other option is a flag of ``carrot learn``, with ``_`` for ``-``,
    and the same default. The hyperparameters (``carrot.HYPERPARAMETERS``,
    the table the CLI's flags are made from; ``lambda_`` or
    ``**{"lambda": 0.9}`` for ``lambda``):

{hyperparameters}

    A hyperparameter the run does not read (``lambda`` with
    ``q-learning``, ``epsilon_decay`` with a whole ``epsilon`` schedule) is
    a ``ValueError`` that says why. The run's own options: ``steps`` (a
    step budget instead of episodes), ``time_limit`` (0: none), ``start``
    (``"model"``, ``"uniform"``, ``"exploring"``), ``cover_visits`` (with
    the default start and budget on a model with terminal states, go on
    from exploring starts until every reachable pair was tried this often;
    30, 0 never), ``time_aware`` (learn Q over (steps taken, state) under
    the time limit: ``q`` is then ``H x S x A``, ``q[t, s, a]``),
    ``time_layers`` (with it, a clock of L layers: the last L-1 steps each
    their own), ``observe``, ``first_actions``, ``rng`` (``"numpy"``:
    Gymnasium's stream), ``metrics_every`` (the greedy policy's exact value
    every K episodes), ``eval_episodes``, ``no_grade``.
    An unknown option is a ``ValueError`` that lists the known ones.

    Returns a ``carrot.Learned`` (``q``, ``metrics``, ``summary``), or a
    list of them with ``seeds``. Ctrl-C stops the run within a second and
    raises ``KeyboardInterrupt``.

    Example::

        >>> model = carrot.make("FrozenLake8x8-v1")
        >>> learned = carrot.learn(model, seed=1)        # the recipe's episodes
        >>> learned.q.shape
        (64, 4)
        >>> learned.summary["grade"]["ratio"] > 0.9
        True
    """
    import json

    if "lambda_" in options:
        options["lambda"] = options.pop("lambda_")
    opts = _options(algorithm, episodes, options)
    many = seeds is not None
    seed_list = [int(s) for s in (seeds if many else [seed])]
    target = model_or_env
    if isinstance(target, (str, bytes)) or hasattr(target, "__fspath__"):
        import os

        target = make(os.fsdecode(target))
    if isinstance(target, Mdp):
        raws = _carrot._learn_model(target, json.dumps(opts), seed_list)
    elif isinstance(target, BuiltinSimulator):
        raws = [_carrot._learn_sim(target, json.dumps(opts), s) for s in seed_list]
    else:
        from . import gym as _gym

        states, actions = _gym.spaces_of(target)
        spec = getattr(target, "spec", None)
        name = spec.id if spec is not None else type(target.unwrapped).__name__
        limit = spec.max_episode_steps if spec is not None else None
        model = _gym.model_of(target)
        raws = [
            _carrot._learn_env(target, name, states, actions, limit, json.dumps(opts), s, model) for s in seed_list
        ]
    results = [Learned(r, target if isinstance(target, Mdp) else None) for r in raws]
    return results if many else results[0]


def _hyperparameter_doc():
    """The hyperparameters as docstring bullets, from the native module's table."""
    import textwrap

    lines = []
    for name, value, default, range_, readers, help_ in _carrot.HYPERPARAMETERS:
        text = "``%s`` (%s; %s; read by %s): %s [default: %s]." % (name, value, range_, readers, help_, default)
        lines.append(textwrap.fill(text, 76, initial_indent="    * ", subsequent_indent="      "))
    return "\n".join(lines)


if learn.__doc__:  # None under python -OO
    learn.__doc__ = learn.__doc__.replace("{hyperparameters}", _hyperparameter_doc())


def evaluate(model, q, episodes=None, seed=0):
    """Grade a Q-table on a model (``carrot eval MODEL Q --json``).

    Runs the greedy policy of ``q`` (an S x A array, e.g. ``learned.q``) for
    ``episodes`` episodes [default: the CLI's] under the model's time limit,
    and, on explicit models, grades it exactly against the optimum. Returns
    the dict ``carrot eval --json`` prints, with the same keys:
    ``mean_return``, ``std_return``, ``ci95``, ``mean_discounted_return``,
    ``mean_length``, ``goal_rate``, ``episodes``; ``policy_value``,
    ``optimal_value``, ``ratio``, ``regret`` (each also ``_all``: from every
    reachable state), ``optimal_action_share``, ``max_q_error``,
    ``max_q_error_greedy``, ``horizon`` ...

    Example::

        >>> g = carrot.evaluate("delivery-grid", carrot.solve("delivery-grid")["Q"])
        >>> g["ratio"]
        1.0
    """
    import json

    import numpy as np

    if not isinstance(model, Mdp):
        model = make(model)
    q = np.ascontiguousarray(q, dtype=np.float64)
    if episodes is None:
        episodes = _carrot.EVAL_EPISODES
    return json.loads(_carrot._evaluate(model, q, int(episodes), int(seed)))


def evaluate_policy(model, policy, horizon="limit", discount=None):
    """The exact value of a policy from every state (``carrot evaluate-policy``), no sampling.

    * ``model``: a ``carrot.Mdp``, or anything ``carrot.make`` takes.
    * ``policy``: one of
      - S integers: the action in each state (deterministic; e.g.
        ``carrot.solve(m)["policy"]``, pymdptoolbox's ``policy``);
      - an S x A array of floats: the probability of each action in each
        state (stochastic; each row sums to 1, e.g. the uniform random
        policy ``np.full((S, A), 1 / A)``);
      - an H x S array of integers: the action after t steps (time-dependent;
        ``carrot.solve(m, horizon=H)["timed_policy"]``), which needs a horizon.
    * ``horizon``: ``"limit"`` (the default, as the CLI: the model's time
      limit, none if it has none), a number of steps, or None (infinite).
    * ``discount``: γ, instead of the model's.

    Returns a dict: ``V`` (S values, in the model's reward convention, as
    ``carrot solve`` reports them), ``start_value``, ``horizon``,
    ``discount``, ``policy`` (its kind) and ``reward_paid``.

    Example (pymdptoolbox's forest; its ``mdp.PolicyIteration`` gives V = 26.244, 29.484, 33.484)::

        >>> import mdptoolbox.example
        >>> m = carrot.Mdp.from_arrays(*mdptoolbox.example.forest(), 0.9)
        >>> carrot.evaluate_policy(m, [0, 0, 0])["V"].round(3).tolist()
        [26.244, 29.484, 33.484]
    """
    import numpy as np

    if not isinstance(model, Mdp):
        model = make(model)
    h = _horizon(model, horizon)
    p = np.asarray(policy)
    if p.ndim == 1 and (np.issubdtype(p.dtype, np.integer) or p.size == 0):
        return _carrot._evaluate_policy(model, h, discount, actions=np.ascontiguousarray(p, dtype=np.int64))
    if p.ndim == 2 and np.issubdtype(p.dtype, np.floating):
        return _carrot._evaluate_policy(model, h, discount, probabilities=np.ascontiguousarray(p, dtype=np.float64))
    if p.ndim == 2 and np.issubdtype(p.dtype, np.integer):
        return _carrot._evaluate_policy(model, h, discount, timed=np.ascontiguousarray(p, dtype=np.int64))
    raise ValueError(
        "policy must be S integers (an action per state), an S x A array of floats (probabilities) or an "
        "H x S array of integers (an action per step), found %s of shape %s" % (p.dtype, p.shape)
    )


def _listed(x):
    """A number or a list of numbers as a list."""
    if isinstance(x, (list, tuple)):
        return list(x)
    if hasattr(x, "tolist") and getattr(x, "ndim", 0) > 0:
        return list(x.tolist())
    return [x]


def predict(
    model,
    policy="uniform",
    algorithm="td0",
    alpha=0.1,
    n=None,
    lam=None,
    episodes=100,
    runs=1,
    seed=0,
    rng="carrot",
    first_visit=False,
    replacing_traces=False,
    initial_v=0.0,
    discount=None,
    metrics_every=0,
    snapshot_every=0,
    time_limit=None,
):
    """Estimate a policy's values from experience (``carrot predict``), beside the exact V^pi.

    * ``model``: a ``carrot.Mdp``, or anything ``carrot.make`` takes.
    * ``policy``: ``"uniform"`` (the uniform random policy, the default), S
      integers (an action per state) or an S x A array of probabilities.
    * ``algorithm``: a name of ``carrot.PREDICTORS`` (``td0``, ``nstep-td``,
      ``mc``, ``td-lambda``).
    * ``alpha``, ``n``, ``lam``: a value or a list each; a list sweeps every
      combination (alpha, then n, then lambda). ``alpha`` is a number or a
      schedule as text (``"visits:1"``); an alpha of 0 is skipped.
      ``n`` is read by ``nstep-td`` only, ``lam`` by ``td-lambda`` only.
    * ``episodes`` per run, ``runs`` per combination (run r has seed
      ``seed + r``, the same for every combination), averaged.
    * ``metrics_every``: the RMS error every K episodes (0: at the end only).
    * ``snapshot_every``: the estimate every K episodes (one combination only).
    * ``time_limit``: steps per episode (0: none) [default: the model's, else its recipe's].

    Returns a dict: ``exact`` (V^pi, S values; None for a time-dependent
    policy), ``configs`` (one dict per combination: ``alpha``, ``n``,
    ``lambda``, ``values`` (the estimate at the end, averaged over the runs),
    ``episodes`` and ``rms`` (the RMS error over the non-terminal states
    after that many episodes, from 0 on), ``mean_rms`` (the mean after the
    first episode, Figure 7.2's measure)), and with ``snapshot_every``
    ``snapshots`` (K x S) and ``snapshot_episodes``. The same numbers as
    ``carrot predict --json`` for the same arguments.

    Example (Sutton & Barto's Example 6.2: the true values are 1/6 .. 5/6)::

        >>> r = carrot.predict("random-walk", episodes=100, runs=10)
        >>> r["exact"][1:6].round(4).tolist()
        [0.1667, 0.3333, 0.5, 0.6667, 0.8333]
    """
    import numpy as np

    if not isinstance(model, Mdp):
        model = make(model)
    if algorithm not in PREDICTORS:
        raise ValueError("algorithm=%r: expected one of %s" % (algorithm, ", ".join(PREDICTORS)))
    reads = (
        ("n", n, "n"),
        ("lam", lam, "lambda"),
        ("first_visit", first_visit, "visits"),
        ("replacing_traces", replacing_traces, "traces"),
    )
    for keyword, given, setting in reads:
        if given not in (None, False) and setting not in _PREDICTOR_READS[algorithm]:
            readers = [p for p, reads in _PREDICTOR_READS.items() if setting in reads]
            raise ValueError("%s= does not apply to algorithm=%r (read by %s)" % (keyword, algorithm, ", ".join(readers)))
    kw = {}
    if isinstance(policy, str):
        if policy != "uniform":
            raise ValueError("policy=%r: expected 'uniform', S actions or an S x A array of probabilities" % policy)
    else:
        p = np.asarray(policy)
        if p.ndim == 1 and (np.issubdtype(p.dtype, np.integer) or p.size == 0):
            kw["actions"] = np.ascontiguousarray(p, dtype=np.int64)
        elif p.ndim == 2 and np.issubdtype(p.dtype, np.floating):
            kw["probabilities"] = np.ascontiguousarray(p, dtype=np.float64)
        else:
            raise ValueError(
                "policy must be 'uniform', S integers (an action per state) or an S x A array of floats, "
                "found %s of shape %s" % (p.dtype, p.shape)
            )
    alphas = [str(a) for a in _listed(alpha)]
    ns = [int(k) for k in _listed(n)] if n is not None else []
    lams = [float(x) for x in _listed(lam)] if lam is not None else []
    return _carrot._predict(
        model, algorithm, alphas, ns, lams, int(episodes), int(runs), int(seed), str(rng), bool(first_visit),
        bool(replacing_traces), float(initial_v), discount, int(metrics_every), int(snapshot_every), time_limit,
        **kw,
    )


def _register_gymnasium():
    import importlib.util

    if importlib.util.find_spec("gymnasium") is not None:
        from . import gym as _gym

        _gym.register_envs()


_register_gymnasium()
