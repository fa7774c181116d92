"""Simulators are environments: ``carrot.make`` returns one where the
registry has no explicit model, and ``carrot.learn`` takes it."""

import json

import pytest

import carrot


def test_make_returns_a_simulator_past_the_cap_and_a_model_when_it_fits():
    sim = carrot.make("drone:preset=large")
    assert isinstance(sim, carrot.BuiltinSimulator)
    assert (sim.name, sim.states, sim.actions, sim.time_limit) == ("drone:preset=large", 39_813_120, 7, 400)
    assert "at least" in sim.why and "max_transitions=N" in sim.why
    assert isinstance(carrot.make("drone"), carrot.Mdp)
    continuous = carrot.make("drone-continuous")
    assert isinstance(continuous, carrot.BuiltinSimulator)
    assert "real-valued" in continuous.why


def test_learn_takes_the_medium_simulator_and_learns_with_tile_q_by_default():
    sim = carrot.make("drone:preset=medium")
    learned = carrot.learn(sim, episodes=20, eval_episodes=3, seed=1)
    summary = learned.summary
    assert summary["algorithm"] == "tile-q"
    assert summary["env"] == "drone:preset=medium"
    assert learned.q.shape == (829_440, 7)
    # the same seed gives the same table
    again = carrot.learn(sim, episodes=20, eval_episodes=3, seed=1)
    assert (again.q == learned.q).all()


@pytest.mark.parametrize("algorithm", ["tile-sarsa", "tile-q"])
def test_the_continuous_drone_learns_from_python(algorithm):
    learned = carrot.learn("drone-continuous", algorithm=algorithm, episodes=30, eval_episodes=3)
    assert learned.summary["algorithm"] == algorithm
    assert learned.summary["evaluation"]["episodes"] == 3


def test_the_simulator_only_builtins_are_named_and_left_out_of_gymnasiums_registry():
    assert carrot._carrot._simulators() == ["drone-continuous"]
    assert "carrot/DroneContinuous-v0" not in carrot.gym.ids()
