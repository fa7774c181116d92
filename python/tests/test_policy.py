"""carrot.evaluate_policy (deterministic, stochastic, time-dependent) and the
finite-horizon solution's whole table, against pymdptoolbox and the CLI."""

import json
import subprocess

import mdptoolbox.example
import mdptoolbox.mdp
import numpy as np
import pytest

import carrot


def forest():
    return mdptoolbox.example.forest()


def test_a_deterministic_policy_has_pymdptoolboxs_values():
    P, R = forest()
    m = carrot.Mdp.from_arrays(P, R, 0.9)
    pi = mdptoolbox.mdp.PolicyIteration(P, R, 0.9)
    pi.run()
    e = carrot.evaluate_policy(m, np.array(pi.policy))
    assert np.allclose(e["V"], pi.V, atol=1e-9) and e["policy"] == "policy" and e["horizon"] is None
    # pymdptoolbox's own evaluation of another policy: always cut
    ev = mdptoolbox.mdp.PolicyIteration(P, R, 0.9, policy0=[1, 1, 1], max_iter=1)
    ev._evalPolicyMatrix()
    assert np.allclose(carrot.evaluate_policy(m, [1, 1, 1])["V"], ev.V, atol=1e-9)


def test_a_stochastic_policy_is_the_mixture_of_its_actions():
    P, R = forest()
    m = carrot.Mdp.from_arrays(P, R, 0.9)
    uniform = np.full((3, 2), 0.5)
    e = carrot.evaluate_policy(m, uniform)
    # V = (I - γ P_π)^-1 R_π with P_π, R_π the averages over the two actions
    Ppi, Rpi = P.mean(axis=0), R.mean(axis=1)
    assert np.allclose(e["V"], np.linalg.solve(np.eye(3) - 0.9 * Ppi, Rpi), atol=1e-9)
    assert e["policy"] == "stochastic policy"
    with pytest.raises(carrot.PlanError):
        carrot.evaluate_policy(m, np.full((3, 2), 0.4))


def test_a_time_dependent_policy_gives_the_finite_horizon_optimum(carrot_bin):
    s = carrot.solve("FrozenLake-v1", horizon=100)
    e = carrot.evaluate_policy("FrozenLake-v1", s["timed_policy"])
    assert e["horizon"] == 100 and e["start_value"] == pytest.approx(s["start_value"], abs=1e-12)
    assert np.allclose(e["V"], s["V"], atol=1e-12)
    with pytest.raises(ValueError, match="needs a horizon"):
        carrot.evaluate_policy("FrozenLake-v1", s["timed_policy"], horizon=None)


def test_evaluate_policy_gives_the_clis_values(carrot_bin, tmp_path):
    q = carrot.solve("delivery-grid")["Q"]
    policy = q.argmax(axis=1)
    m = carrot.make("delivery-grid")
    path = tmp_path / "p.csv"
    path.write_text("state,action\n" + "".join(
        "%s,%s\n" % (m.state_names[s], m.action_names[a]) for s, a in enumerate(policy) if not m.terminal[s]))
    cli = json.loads(subprocess.run([carrot_bin, "evaluate-policy", "delivery-grid", str(path), "--json"],
                                    check=True, capture_output=True, text=True).stdout)
    ours = carrot.evaluate_policy(m, policy)
    assert np.allclose(ours["V"], cli["values"], atol=1e-12) and ours["start_value"] == cli["start_value"]


def test_a_policy_of_the_wrong_shape_is_refused_with_both_shapes():
    with pytest.raises(ValueError, match=r"expected S = 9 actions, found 3"):
        carrot.evaluate_policy("delivery-grid", [0, 1, 2])
    with pytest.raises(ValueError, match=r"S x A = \(9, 4\)"):
        carrot.evaluate_policy("delivery-grid", np.full((9, 3), 1 / 3))
    with pytest.raises(ValueError, match=r"action 7 in state 0 is out of range 0..4"):
        carrot.evaluate_policy("delivery-grid", [7] * 9)


def test_the_finite_horizon_solution_has_pymdptoolboxs_whole_tables():
    P, R = forest()
    fh = mdptoolbox.mdp.FiniteHorizon(P, R, 0.9, 3)
    fh.run()
    s = carrot.solve(carrot.Mdp.from_arrays(P, R, 0.9), horizon=3)
    assert s["V_table"].shape == (3, 4) and s["policy_table"].shape == (3, 3)
    assert np.allclose(s["V_table"], fh.V, atol=1e-12)
    assert np.array_equal(s["policy_table"], fh.policy)
    assert np.array_equal(s["policy_table"].T, s["timed_policy"])
