"""Models pickle, copy and deep-copy bit for bit, so they travel to other processes."""

import copy
import multiprocessing
import pickle

import gymnasium
import mdptoolbox.example
import numpy as np
import pytest

import carrot


def _same(a, b):
    assert a == b  # every stored field, compared by the native model's equality
    assert a.spec == b.spec and a.name == b.name
    ta, tb = a.transitions(), b.transitions()
    for key in ("indptr", "indices", "data", "rewards", "terminated"):
        assert ta[key].tobytes() == tb[key].tobytes(), key
    assert a.start.tobytes() == b.start.tobytes() and a.terminal.tobytes() == b.terminal.tobytes()


@pytest.mark.parametrize("name", [b[0] for b in carrot.builtins() if b[0] not in carrot._carrot._simulators()])
def test_every_builtin_pickles_bit_for_bit(name):
    m = carrot.make(name)
    for protocol in (2, pickle.HIGHEST_PROTOCOL):
        _same(pickle.loads(pickle.dumps(m, protocol=protocol)), m)
    _same(copy.copy(m), m)
    _same(copy.deepcopy(m), m)
    if m.transitions_count < 100_000:
        # the TOML export is the whole model: the same bytes before and after the trip
        assert pickle.loads(pickle.dumps(m)).to_bytes("toml") == m.to_bytes("toml")


def test_models_from_arrays_and_gymnasium_pickle_too():
    P, R = mdptoolbox.example.forest()
    R3 = np.stack([np.outer(R[:, a], np.ones(3)) for a in range(2)])
    for m in [
        carrot.Mdp.from_arrays(P, R3, 0.9, terminal=[2], time_limit=9, name="f"),
        carrot.Mdp.from_gymnasium(gymnasium.make("Taxi-v4")),
        carrot.make("FrozenLake-v1").with_discount(0.5).with_time_limit(3),
    ]:
        _same(pickle.loads(pickle.dumps(m)), m)


def test_a_tampered_pickle_is_an_error_not_a_crash():
    m = carrot.make("delivery-grid")
    fn, (state,) = m.__reduce__()
    for key, value in [("next", state["next"][:-4]), ("offsets", b"\x00" * 3), ("texts", ["not empty"]),
                       ("version", 99), ("shape", (10**12, 4))]:
        bad = dict(state, **{key: value})
        with pytest.raises((ValueError, carrot.ModelError)):
            fn(bad)


def _solve_in_child(model):
    return carrot.solve(model)["V"].tolist()


def test_a_model_goes_to_a_multiprocessing_worker():
    model = carrot.Mdp.from_arrays(*mdptoolbox.example.forest(), 0.9)
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        values = pool.apply(_solve_in_child, (model,))
    assert values == carrot.solve(model)["V"].tolist()
