"""carrot's environments in Gymnasium."""

import copy
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import carrot
import carrot.gym


def _made(env_id):
    if env_id == "carrot/Env-v0 spec=Mdp":
        return gymnasium.make("carrot/Env-v0", spec=carrot.make("FrozenLake-v1"))
    return gymnasium.make(env_id)


@pytest.mark.parametrize("env_id", carrot.gym.ids() + ["carrot/Env-v0 spec=Mdp"])
def test_registered_environments_pass_gymnasiums_checkers_without_a_warning(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning, Gymnasium's deprecation and passive checker's included, fails
        env = _made(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        # the passive checker gym.make wraps around every environment, over a whole episode
        env.reset(seed=0)
        for _ in range(300):
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            assert "prob" in info and 0 < info["prob"] <= 1
            if terminated or truncated:
                break
        clone = copy.deepcopy(env)  # with the state and random stream
        assert clone.unwrapped.model == env.unwrapped.model


def test_carrot_registers_no_id_gymnasium_retired():
    # Gymnasium 1.x registers Taxi-v4, not Taxi-v3: carrot follows it
    assert ("Taxi-v3" in gymnasium.registry) == ("carrot/Taxi-v3" in gymnasium.registry)
    assert "carrot/Taxi-v4" in gymnasium.registry


def test_info_has_gymnasiums_prob_and_taxis_action_mask():
    for name in ("FrozenLake-v1", "Taxi-v4"):
        ours, theirs = gymnasium.make("carrot/" + name), gymnasium.make(name)
        for seed in range(3):
            (_, a), (_, b) = ours.reset(seed=seed), theirs.reset(seed=seed)
            assert a.keys() == b.keys() and a["prob"] == b["prob"]
            for t in range(40):
                action = (seed + 3 * t) % ours.action_space.n
                ra, rb = ours.step(action), theirs.step(action)
                assert ra[:4] == rb[:4] and ra[4].keys() == rb[4].keys(), (name, seed, t)
                assert ra[4]["prob"] == rb[4]["prob"]
                if "action_mask" in rb[4]:
                    assert np.array_equal(ra[4]["action_mask"], rb[4]["action_mask"])
                    assert ra[4]["action_mask"].dtype == rb[4]["action_mask"].dtype
                if ra[2] or ra[3]:
                    break
    # every state's mask is Gymnasium's
    ours, theirs = gymnasium.make("carrot/Taxi-v4").unwrapped, gymnasium.make("Taxi-v4").unwrapped
    for s in range(500):
        assert np.array_equal(ours.action_mask(s), theirs.action_mask(s)), s


def test_gymnasiums_action_masking_taxi_tutorial_runs_on_carrots_taxi():
    # Gymnasium's Taxi docs: sample only the actions that change the state
    env = gymnasium.make("carrot/Taxi-v4")
    _, info = env.reset(seed=42)
    env.action_space.seed(42)
    q = np.zeros((500, 6))
    for _ in range(200):
        mask = info["action_mask"]
        action = env.action_space.sample(mask)
        s, r, terminated, truncated, info = env.step(action)
        assert mask[action] == 1
        q[s, action] += r
        if terminated or truncated:
            _, info = env.reset()
    valid = np.where(info["action_mask"] == 1)[0]
    assert valid.size > 0 and int(np.argmax(q[s, valid])) in range(valid.size)


def test_a_registered_environment_is_truncated_at_the_models_time_limit():
    env = gymnasium.make("carrot/Env-v0", spec="frozen-lake:map=8x8,slippery=false")
    env.reset(seed=0)
    for t in range(1, 201):
        _, _, terminated, truncated, _ = env.step(0)  # left, into the wall: never terminates
        assert not terminated and truncated == (t == 200)


def test_a_registered_frozen_lake_follows_gymnasiums_own_trajectory():
    # with --rng numpy semantics, the same seed and actions visit the same states as Gymnasium's
    ours, theirs = gymnasium.make("carrot/FrozenLake-v1"), gymnasium.make("FrozenLake-v1")
    for seed in range(5):
        a, _ = ours.reset(seed=seed)
        b, _ = theirs.reset(seed=seed)
        assert a == b
        for t in range(60):
            action = (seed + t) % 4
            ra, rb = ours.step(action), theirs.step(action)
            assert ra[:4] == rb[:4], (seed, t)
            if ra[2] or ra[3]:
                break
