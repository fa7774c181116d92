"""carrot's environments in Gymnasium."""

import gymnasium
import pytest
from gymnasium.utils.env_checker import check_env

import carrot
import carrot.gym


@pytest.mark.parametrize("env_id", [i for i in carrot.gym.ids() if i != "carrot/Env-v0"])
def test_registered_environments_pass_gymnasiums_env_checker(env_id):
    env = gymnasium.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)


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
