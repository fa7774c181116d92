"""carrot.predict: the same run as `carrot predict`, with numpy arrays out,
on Sutton & Barto's random walks (Example 6.2, Figure 7.2)."""

import json
import os
import subprocess

import numpy as np
import pytest

import carrot


def test_example_6_2_exact_values_are_one_sixth_to_five_sixths_and_td_learns_them():
    r = carrot.predict("random-walk", alpha=0.1, episodes=100, runs=20, metrics_every=10)
    assert np.allclose(r["exact"][1:6], np.arange(1, 6) / 6, atol=1e-12)
    (c,) = r["configs"]
    assert c["episodes"].tolist() == list(range(0, 101, 10))
    # from V0 = 0 the RMS error is that of the true values; TD(0) brings it down
    assert c["rms"][0] == pytest.approx(np.sqrt(np.mean((np.arange(1, 6) / 6) ** 2)))
    assert c["rms"][-1] < 0.5 * c["rms"][0]


def test_the_numbers_equal_the_clis_json_for_the_same_arguments():
    cli = os.environ.get("CARROT_BIN")
    if not cli:
        if os.environ.get("CI"):
            raise AssertionError("CARROT_BIN is not set under CI")
        pytest.skip("CARROT_BIN not set")
    args = ["--algorithm", "nstep-td", "--n", "2,4", "--alpha", "0.2,0.4", "--episodes", "10", "--runs", "5"]
    out = subprocess.run([cli, "predict", "random-walk:states=19,left=-1", "uniform", *args, "--json"],
                         check=True, capture_output=True, text=True).stdout
    theirs = json.loads(out)
    ours = carrot.predict("random-walk:states=19,left=-1", algorithm="nstep-td", n=[2, 4], alpha=[0.2, 0.4],
                          episodes=10, runs=5)
    assert ours["exact"].tolist() == theirs["exact"]
    assert [(c["alpha"], c["n"]) for c in ours["configs"]] == [(c["alpha"], c["n"]) for c in theirs["configs"]]
    for a, b in zip(ours["configs"], theirs["configs"]):
        assert a["values"].tolist() == b["values"]
        assert a["mean_rms"] == b["mean_rms"]


def test_figure_7_2_best_is_n_4_near_0_26():
    r = carrot.predict("random-walk:states=19,left=-1", algorithm="nstep-td", n=[1, 2, 4, 8],
                       alpha=[0.2, 0.4, 0.6, 0.8], episodes=10, runs=100, metrics_every=1)
    best = min(r["configs"], key=lambda c: c["mean_rms"])
    assert (best["n"], best["alpha"]) == (4, "0.4")
    assert 0.25 < best["mean_rms"] < 0.3


def test_a_deterministic_policy_array_and_snapshots():
    m = carrot.make("random-walk")
    right = np.ones(m.states, dtype=np.int64)
    r = carrot.predict(m, right, algorithm="mc", alpha="visits:1", episodes=5, snapshot_every=1)
    # going right always ends at the right end, whose reward is 1
    assert np.allclose(r["exact"][1:6], 1.0)
    assert r["snapshots"].shape == (6, m.states)
    assert r["snapshot_episodes"].tolist() == [0, 1, 2, 3, 4, 5]
    assert np.allclose(r["snapshots"][-1], r["configs"][0]["values"])


def test_keywords_a_rule_does_not_read_are_refused_in_pythons_words():
    with pytest.raises(ValueError, match=r"n= does not apply to algorithm='td0' \(read by nstep-td\)"):
        carrot.predict("random-walk", n=2)
    with pytest.raises(ValueError, match="lam= does not apply"):
        carrot.predict("random-walk", algorithm="mc", lam=0.5)
    with pytest.raises(ValueError, match="algorithm='td1': expected one of"):
        carrot.predict("random-walk", algorithm="td1")
    with pytest.raises(ValueError, match="learns nothing"):
        carrot.predict("random-walk", alpha=0)
    assert set(carrot.PREDICTORS) == {"td0", "nstep-td", "mc", "td-lambda"}
