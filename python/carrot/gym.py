"""Gymnasium both ways.

* carrot's built-in environments as Gymnasium environments, registered
  under the ``carrot/`` namespace when ``carrot`` is imported:
  ``gymnasium.make("carrot/DeliveryGrid-v0")``, ``"carrot/FrozenLake8x8-v1"``,
  ``"carrot/Taxi-v3"``...; ``gymnasium.make("carrot/Env-v0", spec="frozen-lake:map=8x8")``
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
    Observations are state indices; ``info`` has ``text``, the outcome's
    output string, when the model has one. Time limits come from
    Gymnasium's ``TimeLimit`` wrapper (``max_episode_steps`` is registered
    from the model's own), as for Gymnasium's own environments.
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

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._sim.seed(int(seed))
            self._seeded = True
        elif not self._seeded:
            self._sim.seed(int(self.np_random.integers(0, 2**63)))
            self._seeded = True
        return int(self._sim.reset()), {}

    def step(self, action):
        state, reward, terminated = self._sim.step(int(action))
        text = self._sim.text
        info = {"text": text} if text else {}
        return int(state), float(reward), bool(terminated), False, info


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
    names = [b[0] for b in _carrot.builtins()]
    versioned = {re.sub(r"-v\d+$", "", n) for n in names if re.search(r"-v\d+$", n)}
    for name in names + [None]:
        env_id = "carrot/" + (_camel(name) if name else "Env-v0")
        generic = name and not re.search(r"-v\d+$", name) and re.sub(r"-v0$", "", _camel(name)) in versioned
        if env_id in registry or generic:
            # frozen-lake, taxi...: the versioned ids cover them; options go through carrot/Env-v0
            continue
        gymnasium.register(id=env_id, entry_point="carrot.gym:_make", kwargs={"spec": name} if name else {})
        _IDS.append(env_id)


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
