"""carrot.solve on a model with percepts: planning over beliefs, as `carrot solve` does."""

import json
import pathlib
import subprocess

import numpy as np
import pytest

import carrot

ROOT = pathlib.Path(__file__).resolve().parents[2]
TIGER = str(ROOT / "examples" / "tiger.POMDP")
# Tiger's optimum at the uniform belief: carrot's incremental pruning brackets it
# in [19.37136828, 19.37136837] to 8 decimals (rounded outward here), about pomdp-solve's 19.37 (docs/pomdp.md).
V_TIGER = (19.3713682, 19.3713685)


def test_tiger_is_solved_over_beliefs_with_alpha_vectors_as_a_numpy_array():
    s = carrot.solve(TIGER, gap=1e-4)
    assert s["model"] == "pomdp" and s["method"] == "hsvi" and s["stop"] == "converged"
    assert s["lower"] <= V_TIGER[1] and V_TIGER[0] <= s["upper"] and s["gap"] <= 1e-4
    a = s["alphas"]
    assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (len(s["alpha_actions"]), 2)
    # The policy: at the start belief the best vector is worth the lower bound, and listens.
    b0 = s["start_belief"]
    assert np.allclose(b0, [0.5, 0.5])
    best = int(np.argmax(a @ b0))
    assert abs(float(a[best] @ b0) - s["lower"]) < 1e-9
    assert s["alpha_actions"][best] == 0


def test_the_belief_solve_gives_the_cli_bounds_and_vectors(tmp_path, carrot_bin):
    out = tmp_path / "t.alpha"
    cli = json.loads(subprocess.run(
        [carrot_bin, "solve", TIGER, "--json", "--gap", "1e-3", "--max-iterations", "40", "--allow-unconverged",
         "--alpha", str(out)], check=True, capture_output=True, text=True).stdout)
    s = carrot.solve(TIGER, gap=1e-3, max_iterations=40)
    assert (s["lower"], s["upper"], s["stop"], s["iterations"]) == (
        cli["lower"], cli["upper"], cli["termination"], cli["iterations"])
    blocks = [b.split() for b in out.read_text().strip().split("\n\n")]
    assert [int(b[0]) for b in blocks] == list(s["alpha_actions"])
    assert np.array_equal(np.array([[float(x) for x in b[1:]] for b in blocks]), s["alphas"])


def test_every_belief_method_brackets_tigers_value():
    for m in carrot.BELIEF_METHODS:
        s = carrot.solve(TIGER, belief_method=m, gap=0.05)
        assert s["lower"] <= V_TIGER[1] and V_TIGER[0] <= s["upper"], m


def test_fully_observed_is_the_mdp_answer_and_mdp_options_ask_for_it():
    s = carrot.solve(TIGER, fully_observed=True)
    assert abs(s["start_value"] - 200.0) < 1e-6
    with pytest.raises(ValueError, match="fully_observed=True"):
        carrot.solve(TIGER, horizon=5)
    with pytest.raises(ValueError, match="gap must be positive"):
        carrot.solve(TIGER, gap=0.0)
