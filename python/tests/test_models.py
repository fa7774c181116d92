"""Models: built-ins and files as the CLI reads them, pymdptoolbox's arrays, Gymnasium's P."""

import subprocess

import mdptoolbox.example
import mdptoolbox.mdp
import numpy as np
import pytest
import scipy.sparse

import carrot
import gymnasium

from conftest import ROOT


def test_every_builtin_name_makes_a_model():
    for name, _summary, _options in carrot.builtins():
        m = carrot.make(name)
        assert m.states > 0 and m.actions > 0, name


def test_make_reads_names_with_options_and_model_files():
    assert carrot.make("frozen-lake:map=8x8,slippery=false").states == 64
    course = carrot.make(str(ROOT / "examples" / "personality.course"))
    assert course.state_names == carrot.make("personality").state_names


def test_make_takes_the_clis_terminal_and_rewards_options(tmp_path):
    (tmp_path / "t.txt").write_text("0 0 1 0 1.0\n")
    (tmp_path / "r.txt").write_text("1 5\n")
    pair = carrot.make(str(tmp_path / "t.txt"), rewards=str(tmp_path / "r.txt"), terminal=["1"])
    assert pair.states == 2 and pair.terminal[1] and pair.rewards[0, 0] == 5.0
    with pytest.raises(ValueError, match="--terminal applies"):
        carrot.make(str(ROOT / "examples" / "chain.toml"), terminal=["left"])


def test_make_refuses_an_unknown_name_with_a_value_error():
    with pytest.raises(ValueError, match="unknown environment"):
        carrot.make("no-such-env")


def test_a_model_exposes_sizes_names_discount_and_time_limit():
    m = carrot.make("FrozenLake8x8-v1")
    assert (m.states, m.actions, m.discount, m.time_limit) == (64, 4, 1.0, 200)
    assert m.action_names == ["left", "down", "right", "up"]
    assert carrot.make("FrozenLake8x8-v1", time_limit=0).time_limit is None


def test_transitions_are_csr_arrays_sharing_the_models_memory():
    m = carrot.make("FrozenLake-v1")
    t = m.transitions()
    P = scipy.sparse.csr_array((t["data"], t["indices"], t["indptr"]), shape=t["shape"])
    assert np.allclose(P.sum(axis=1)[~np.repeat(m.terminal, m.actions)], 1.0)
    # indptr and data are views of the model, read-only
    assert not t["data"].flags.writeable and not t["data"].flags.owndata
    assert not t["indptr"].flags.owndata
    assert m.rewards.shape == (16, 4) and not m.rewards.flags.writeable


def test_from_arrays_on_pymdptoolbox_forest_gives_its_documented_values():
    # mdptoolbox.mdp.PolicyIteration's docstring: forest(), discount 0.9,
    # V = (26.244, 29.484, 33.484), policy (0, 0, 0)
    P, R = mdptoolbox.example.forest()
    m = carrot.Mdp.from_arrays(P, R, 0.9)
    s = carrot.solve(m, method="pi")
    assert np.allclose(s["V"], [26.244, 29.484, 33.484], atol=1e-9)
    assert list(s["policy"]) == [0, 0, 0]
    vi = carrot.solve(m)
    assert np.allclose(vi["V"], s["V"], atol=1e-7)


def test_from_arrays_takes_sparse_matrices_and_every_reward_shape():
    P, R = mdptoolbox.example.forest(S=5)
    dense = carrot.Mdp.from_arrays(P, R, 0.95)
    sparse = carrot.Mdp.from_arrays([scipy.sparse.csr_matrix(p) for p in P], R, 0.95)
    assert dense == sparse
    per_state = carrot.Mdp.from_arrays(P, R[:, 0], 0.95)
    assert np.allclose(per_state.rewards, np.repeat(R[:, :1], 2, axis=1))
    # A x S x S: rewards per transition, whose expectation is pymdptoolbox's R(s, a)
    R3 = np.stack([np.outer(R[:, a], np.ones(5)) for a in range(2)])
    per_outcome = carrot.Mdp.from_arrays(P, R3, 0.95)
    assert np.allclose(per_outcome.rewards, R)
    for method in carrot.METHODS:
        s = carrot.solve(per_outcome, method=method)
        pm = mdptoolbox.mdp.PolicyIteration(P, R, 0.95)
        pm.run()
        assert np.allclose(s["V"], pm.V, atol=1e-6), method


def test_from_arrays_refuses_rows_that_do_not_sum_to_one():
    P, R = mdptoolbox.example.forest()
    P = P.copy()
    P[0, 0, 0] += 0.5
    with pytest.raises(carrot.ModelError):
        carrot.Mdp.from_arrays(P, R, 0.9)


@pytest.mark.parametrize("name", ["FrozenLake-v1", "FrozenLake8x8-v1", "CliffWalking-v1", "CliffWalkingSlippery-v1", "Taxi-v4"])
def test_from_gymnasium_equals_carrot_make(name):
    env = gymnasium.make(name)
    g = carrot.Mdp.from_gymnasium(env)
    c = carrot.make(name)
    a, b = g.transitions(), c.transitions()
    for key in ("indptr", "indices", "data", "rewards", "terminated"):
        assert np.array_equal(a[key], b[key]), key
    assert np.array_equal(g.start, c.start) and np.array_equal(g.terminal, c.terminal)
    assert (g.time_limit, g.discount) == (c.time_limit, c.discount)


WRITABLE = [f[0] for f in carrot.formats() if f[3]]


@pytest.mark.parametrize("fmt", WRITABLE)
def test_save_writes_the_bytes_carrot_export_writes(tmp_path, carrot_bin, fmt):
    ext = [f[1][0] for f in carrot.formats() if f[0] == fmt][0]
    for spec in ("delivery-grid", "FrozenLake-v1", "personality"):
        ours, theirs = tmp_path / ("ours." + ext), tmp_path / ("theirs." + ext)
        model = carrot.make(spec)
        try:
            model.save(str(ours))
            assert fmt in ("toml", "course", "cassandra"), "%s wrote %s: it cannot say its names" % (fmt, spec)
        except carrot.FormatError:
            # the format cannot hold this model: the CLI refuses it too
            assert subprocess.run([carrot_bin, "export", spec, "--format", fmt, "--out", str(theirs)]).returncode != 0
            continue
        subprocess.run([carrot_bin, "export", spec, "--format", fmt, "--out", str(theirs)], check=True)
        assert ours.read_bytes() == theirs.read_bytes(), (spec, fmt)
        assert model.to_bytes(fmt) == ours.read_bytes()


@pytest.mark.parametrize(
    "spec,fmt", [("grid4x4", f) for f in WRITABLE if f != "gym-json"] + [("CliffWalking-v1", "gym-json")]
)
def test_a_saved_model_reads_back_with_the_same_optimum(tmp_path, spec, fmt):
    ext = [f[1][0] for f in carrot.formats() if f[0] == fmt][0]
    path = tmp_path / ("model." + ext)
    m = carrot.make(spec)
    m.save(str(path), drop=["names", "time-limit", "discount", "outcome-rewards"])
    back = carrot.make(str(path))
    assert (back.states, back.actions) == (m.states, m.actions)
    assert np.allclose(carrot.solve(back)["V"], carrot.solve(m)["V"], atol=1e-6)


def test_solve_under_a_horizon_gives_the_time_dependent_optimum():
    s = carrot.solve("FrozenLake-v1", horizon=100)
    assert round(s["start_value"], 3) == 0.744 and s["stop"] == "exact"
    assert s["timed_policy"].shape == (100, 16)
    assert carrot.solve("FrozenLake-v1", horizon="limit")["horizon"] == 100


def test_solve_reports_an_iteration_limit_as_its_stop():
    s = carrot.solve("FrozenLake8x8-v1", max_iterations=3)
    assert s["stop"] == "max-iterations" and s["iterations"] == 3


def test_saving_refuses_a_field_the_format_cannot_say_and_writes_nothing(tmp_path):
    # gymnasium-json has no discount: the file would read back undiscounted
    m = carrot.Mdp.from_arrays(*mdptoolbox.example.forest(), 0.9)
    path = tmp_path / "m.json"
    with pytest.raises(carrot.FormatError, match=r"cannot say the model's discount 0.9.*toml"):
        m.save(str(path))
    assert not path.exists()
    m.save(str(path), drop=["discount"])
    assert carrot.make(str(path)).discount == 1.0
    with pytest.raises(ValueError, match=r"unknown field 'colour'"):
        m.to_bytes("toml", drop=["colour"])


def test_a_saved_toml_model_is_the_same_model(tmp_path):
    for spec in ("delivery-grid", "personality", "robot-nav", "FrozenLake-v1"):
        m = carrot.make(spec)
        m.save(str(tmp_path / "m.toml"))
        back = carrot.make(str(tmp_path / "m.toml"))
        assert (back.discount, back.time_limit, back.state_names, back.action_names, back.percepts) == (
            m.discount, m.time_limit, m.state_names, m.action_names, m.percepts), spec
