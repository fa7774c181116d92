"""Gymnasium both ways.

* carrot's built-in environments as Gymnasium environments, registered
  under the ``carrot/`` namespace when ``carrot`` is imported:
  ``gymnasium.make("carrot/DeliveryGrid-v0")``, ``"carrot/FrozenLake8x8-v1"``,
  ``"carrot/Taxi-v4"``...; ``gymnasium.make("carrot/Env-v0", spec="frozen-lake:map=8x8")``
  takes any name with options or a model file. ``carrot.gym.ids()`` lists them.
  Their random stream is carrot's ``--rng numpy``: after ``reset(seed=s)``
  they follow the trajectory ``carrot rollout ENV --seed s --rng numpy`` follows.
* any Gymnasium environment with Discrete observation and action spaces is
  learned in process by ``carrot.learn(env)``.
"""

import re

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _carrot


class CarrotEnv(gymnasium.Env):
    """A carrot model as a ``gymnasium.Env`` with Discrete spaces.

    ``spec`` is anything ``carrot.make`` takes, or a ``carrot.Mdp``.
    Observations are state indices. ``info`` is Gymnasium's toy-text
    ``info``: ``prob``, the probability of the outcome taken (1.0 on
    ``reset``), on every step; ``action_mask`` (int8, 1 for the actions
    that change the state, as Gymnasium's Taxi defines it) when the model
    is a Taxi (by its dynamics, whatever its name); ``text``, the outcome's
    output string, when the model has one. Time limits come from
    Gymnasium's ``TimeLimit`` wrapper (``max_episode_steps`` is registered
    from the model's own), as for Gymnasium's own environments. The
    environment copies (``copy.deepcopy``) with its state and random stream.
    """

    metadata = {"render_modes": []}

    def __init__(self, spec="delivery-grid", render_mode=None):
        model = spec if isinstance(spec, _carrot.Mdp) else _carrot.make(str(spec))
        self.model = model
        self._sim = _carrot.Simulator(model)
        self._seeded = False
        self.observation_space = spaces.Discrete(model.states)
        self.action_space = spaces.Discrete(model.actions)
        self.render_mode = render_mode
        self._masks = _action_masks(model)

    def _info(self, state):
        info = {"prob": float(self._sim.prob)}
        if self._masks is not None:
            info["action_mask"] = self._masks[state].copy()
        text = self._sim.text
        if text:
            info["text"] = text
        return info

    def action_mask(self, state):
        """The actions that change ``state`` (Gymnasium's ``Taxi.action_mask``), for a Taxi model; else None."""
        return None if self._masks is None else self._masks[int(state)].copy()

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._sim.seed(int(seed))
            self._seeded = True
        elif not self._seeded:
            self._sim.seed(int(self.np_random.integers(0, 2**63)))
            self._seeded = True
        state = int(self._sim.reset())
        return state, self._info(state)

    def step(self, action):
        state, reward, terminated = self._sim.step(int(action))
        return int(state), float(reward), bool(terminated), False, self._info(int(state))


def _action_masks(model):
    """S x A int8 masks, Gymnasium's Taxi rule (1 for an action that changes the
    state), when ``model`` has Taxi's dynamics (dry or rainy); else None. An
    action changes the state when its most probable outcome (the intended
    move, in the rain) leads elsewhere."""
    twin = _carrot._identify(model)
    if twin is None or not twin.lower().startswith("taxi"):
        return None
    t = model.transitions()
    S, A = model.states, model.actions
    indptr, nxt, prob = np.asarray(t["indptr"], dtype=np.int64), t["indices"], np.asarray(t["data"])
    masks = np.zeros((S, A), dtype=np.int8)
    for sa in range(S * A):
        lo, hi = indptr[sa], indptr[sa + 1]
        if hi > lo:
            k = lo + int(np.argmax(prob[lo:hi]))
            masks[sa // A, sa % A] = 1 if nxt[k] != sa // A else 0
    return masks


def _camel(name):
    if re.search(r"-v\d+$", name):
        return name
    return "".join(p[:1].upper() + p[1:] for p in re.split(r"[-_]", name)) + "-v0"


_IDS = []


def ids():
    """The ids registered under ``carrot/``."""
    return list(_IDS)


def _make(spec="delivery-grid", render_mode=None):
    """The entry point of every ``carrot/`` id: the model as a ``CarrotEnv``,
    under its own time limit by Gymnasium's ``TimeLimit`` wrapper."""
    env = CarrotEnv(spec, render_mode=render_mode)
    limit = env.model.time_limit
    return gymnasium.wrappers.TimeLimit(env, limit) if limit is not None else env


def register_envs():
    """Register carrot's built-ins with Gymnasium (done on ``import carrot``).

    Nothing is built until ``gymnasium.make`` asks: the entry point makes
    the model and wraps it in Gymnasium's ``TimeLimit`` when it has a time
    limit (so ``env.spec.max_episode_steps`` is None; the limit is the
    wrapper's).
    """
    registry = gymnasium.envs.registration.registry
    # a simulator-only built-in (drone-continuous) has no model for CarrotEnv to run
    simulators = set(_carrot._simulators())
    names = [b[0] for b in _carrot.builtins() if b[0] not in simulators]
    versioned = {re.sub(r"-v\d+$", "", n) for n in names if re.search(r"-v\d+$", n)}
    for name in names + [None]:
        env_id = "carrot/" + (_camel(name) if name else "Env-v0")
        generic = name and not re.search(r"-v\d+$", name) and re.sub(r"-v0$", "", _camel(name)) in versioned
        if env_id in registry or generic or (name and _retired(name, registry)):
            # frozen-lake, taxi...: the versioned ids cover them; options go through carrot/Env-v0
            continue
        gymnasium.register(id=env_id, entry_point="carrot.gym:_make", kwargs={"spec": name} if name else {})
        _IDS.append(env_id)


def model_of(env):
    """The model a Gymnasium environment publishes, if any: a carrot
    environment's own, or the one its ``P`` describes (toy-text). It picks
    the recipe ``carrot.learn`` uses; None when there is none to read."""
    u = env.unwrapped
    if isinstance(u, CarrotEnv):
        return u.model
    if hasattr(u, "P") and hasattr(u, "initial_state_distrib"):
        from ._models import from_gymnasium

        try:
            return from_gymnasium(env)
        except (ValueError, TypeError, KeyError, IndexError, _carrot.CarrotError):
            return None
    return None


def _retired(name, registry):
    """Whether Gymnasium no longer registers the version ``name`` of one of
    its environments while it registers another (Taxi-v3 in Gymnasium 1.x):
    carrot then registers only the current one, as Gymnasium does."""
    m = re.match(r"(.+)-v(\d+)$", name)
    if m is None or name in registry:
        return False
    return any(re.fullmatch(re.escape(m.group(1)) + r"-v\d+", i) for i in registry)


def spaces_of(env):
    """``(observations, actions)`` of a Gymnasium environment with Discrete spaces, else a clear error."""
    obs, act = env.observation_space, env.action_space
    if not isinstance(obs, spaces.Discrete) or not isinstance(act, spaces.Discrete):
        raise ValueError(
            "carrot learns tabular environments: the observation and action spaces must be Discrete, found %s and %s"
            % (obs, act)
        )
    if obs.start != 0 or act.start != 0:
        raise ValueError("Discrete spaces must start at 0, found starts %d and %d" % (obs.start, act.start))
    return int(obs.n), int(act.n)


__all__ = ["CarrotEnv", "register_envs", "ids", "spaces_of", "np"]
