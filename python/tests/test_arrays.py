"""``Mdp.from_arrays`` on every input pymdptoolbox's ``mdptoolbox.util.check`` accepts.

The first group ports pymdptoolbox's own input tests (its ``src/tests/test_utils.py``:
P as an array, object arrays, lists and dicts of dense, ``numpy.matrix`` and
sparse matrices; R per pair dense and sparse, per transition as an array and
as object arrays): each builds a model whose values are pymdptoolbox's. The
rest are the refusals, in pymdptoolbox's words with the shapes named.
"""

import os

import mdptoolbox
import mdptoolbox.example
import mdptoolbox.mdp
import mdptoolbox.util
import numpy as np
import pytest
import scipy.sparse as sp

import carrot

STATES, ACTIONS = 10, 3


def _eye_P(kind, container):
    one = {
        "array": lambda: np.eye(STATES),
        "matrix": lambda: np.matrix(np.eye(STATES)),
        "sparse": lambda: sp.eye(STATES, STATES).tocsr(),
        "list": lambda: np.eye(STATES).tolist(),
    }[kind]
    if container == "object":
        P = np.empty(ACTIONS, dtype=object)
        for a in range(ACTIONS):
            P[a] = one()
        return P
    if container == "list":
        return [one() for _ in range(ACTIONS)]
    if container == "tuple":
        return tuple(one() for _ in range(ACTIONS))
    if container == "dict":
        return {a: one() for a in range(ACTIONS)}
    raise AssertionError(container)


def _same_values_as_pymdptoolbox(P, R, discount=0.9):
    mdptoolbox.util.check(P, R)  # pymdptoolbox accepts it
    m = carrot.Mdp.from_arrays(P, R, discount)
    vi = mdptoolbox.mdp.PolicyIteration(P, R, discount)
    vi.run()
    s = carrot.solve(m, method="pi")
    assert np.allclose(s["V"], vi.V, atol=1e-9)
    return m


def test_check_square_stochastic_nonnegative_array_1():
    rng = np.random.default_rng(1)
    P = np.stack([np.eye(STATES)] * ACTIONS)
    R = rng.random((STATES, ACTIONS))
    _same_values_as_pymdptoolbox(P, R)


def test_check_square_stochastic_nonnegative_array_2():
    rng = np.random.default_rng(2)
    P = np.stack([np.eye(STATES)] * ACTIONS)
    R = rng.random((ACTIONS, STATES, STATES))
    m = _same_values_as_pymdptoolbox(P, R)
    # per transition: the only outcome of (s, a) is s -> s, paying R[a, s, s]
    assert np.allclose(m.rewards, np.stack([np.diag(R[a]) for a in range(ACTIONS)], axis=1))


@pytest.mark.parametrize("container", ["object", "list", "tuple", "dict"])
@pytest.mark.parametrize("kind", ["array", "matrix", "sparse"])
def test_check_P_square_stochastic_nonnegative(container, kind):
    rng = np.random.default_rng(3)
    R = rng.random((STATES, ACTIONS))
    P = _eye_P(kind, container)
    mdptoolbox.util.check(P, R)  # pymdptoolbox accepts it: so must carrot
    m = carrot.Mdp.from_arrays(P, R, 0.9)
    assert m == carrot.Mdp.from_arrays(np.stack([np.eye(STATES)] * ACTIONS), R, 0.9)


def test_nested_lists_are_taken_as_arrays():
    P = _eye_P("list", "list")
    R = np.arange(STATES * ACTIONS, dtype=float).reshape(STATES, ACTIONS).tolist()
    m = carrot.Mdp.from_arrays(P, R, 0.9)
    assert m == carrot.Mdp.from_arrays(np.stack([np.eye(STATES)] * ACTIONS), np.asarray(R), 0.9)


def test_check_R_square_stochastic_nonnegative_sparse():
    rng = np.random.default_rng(4)
    P = np.stack([np.eye(STATES)] * ACTIONS)
    dense = rng.random((STATES, ACTIONS))
    R = sp.csr_matrix(dense)
    mdptoolbox.util.check(P, R)
    assert carrot.Mdp.from_arrays(P, R, 0.9) == carrot.Mdp.from_arrays(P, dense, 0.9)


@pytest.mark.parametrize("kind", ["array", "matrix", "sparse"])
def test_check_R_square_stochastic_nonnegative_object(kind):
    rng = np.random.default_rng(5)
    P = np.stack([np.eye(STATES)] * ACTIONS)
    dense = rng.random((ACTIONS, STATES, STATES))
    R = np.empty(ACTIONS, dtype=object)
    for a in range(ACTIONS):
        R[a] = {"array": np.array, "matrix": np.matrix, "sparse": sp.csr_matrix}[kind](dense[a])
    mdptoolbox.util.check(P, R)
    assert carrot.Mdp.from_arrays(P, R, 0.9) == carrot.Mdp.from_arrays(P, dense, 0.9)


def test_pymdptoolbox_P_sparse_and_P_small_give_the_same_model():
    # pymdptoolbox's tests/utils.py: P_small and P_sparse are one model
    P_small = np.array([[[0.5, 0.5], [0.8, 0.2]], [[0, 1], [0.1, 0.9]]])
    R_small = np.array([[5, 10], [-1, 2]])
    P_sparse = np.empty(2, dtype=object)
    P_sparse[0] = sp.csr_matrix([[0.5, 0.5], [0.8, 0.2]])
    P_sparse[1] = sp.csr_matrix([[0, 1], [0.1, 0.9]])
    a = _same_values_as_pymdptoolbox(P_small, R_small, 0.9)
    b = _same_values_as_pymdptoolbox(P_sparse, R_small, 0.9)
    assert a == b


def test_pymdptoolbox_rand_dense_and_sparse():
    np.random.seed(0)
    P, R = mdptoolbox.example.rand(STATES, ACTIONS)
    _same_values_as_pymdptoolbox(P, R, 0.9)
    Ps, Rs = mdptoolbox.example.rand(STATES, ACTIONS, is_sparse=True)
    _same_values_as_pymdptoolbox(Ps, Rs, 0.9)


def test_a_reward_per_state_is_paid_for_every_action():
    P, R = mdptoolbox.example.forest()
    m = carrot.Mdp.from_arrays(P, R[:, 0], 0.9)
    assert np.array_equal(m.rewards, np.repeat(R[:, :1], 2, axis=1))


# Refusals: pymdptoolbox's sentence, then the shape found and the shape expected.


def test_P_of_two_dimensions_is_refused_with_its_shape():
    with pytest.raises(ValueError, match=r"must have the shape \(A, S, S\).*Found shape \(3, 3\)"):
        carrot.Mdp.from_arrays(np.eye(3), np.zeros(3), 0.9)


def test_an_object_array_of_two_dimensions_is_refused():
    P = np.empty((2, 1), dtype=object)
    with pytest.raises(ValueError, match=r"only 1 dimension.*shape \(2, 1\), expected \(A,\)"):
        carrot.Mdp.from_arrays(P, np.zeros(3), 0.9)


def test_matrices_of_different_shapes_are_refused():
    with pytest.raises(ValueError, match=r"SxS ndarray or matrix.*Found P\[1\] of shape \(2, 2\), expected \(S, S\) = \(3, 3\)"):
        carrot.Mdp.from_arrays([np.eye(3), np.eye(2)], np.zeros(3), 0.9)


def test_a_non_square_matrix_is_refused():
    with pytest.raises(ValueError, match=r"must be square.*Found P\[0\] of shape \(2, 3\)"):
        carrot.Mdp.from_arrays([np.ones((2, 3)) / 3], np.zeros(2), 0.9)


def test_R_of_the_wrong_shape_names_both_shapes():
    P = np.stack([np.eye(4)] * 2)
    with pytest.raises(ValueError, match=r"Found R of shape \(3,\); a reward per state has shape \(S,\) = \(4,\)"):
        carrot.Mdp.from_arrays(P, np.zeros(3), 0.9)
    with pytest.raises(ValueError, match=r"Found R of shape \(2, 4\), expected \(S, A\) = \(4, 2\) \(transposed"):
        carrot.Mdp.from_arrays(P, np.zeros((2, 4)), 0.9)
    with pytest.raises(ValueError, match=r"Found a sparse R of shape \(2, 4\), expected \(S, A\) = \(4, 2\)"):
        carrot.Mdp.from_arrays(P, sp.csr_matrix(np.zeros((2, 4))), 0.9)
    with pytest.raises(ValueError, match=r"Found 3 matrices in R, expected one per action: A = 2"):
        carrot.Mdp.from_arrays(P, [np.zeros((4, 4))] * 3, 0.9)


def test_a_dict_not_keyed_by_the_actions_is_refused():
    with pytest.raises(ValueError, match=r"keyed by the actions 0..A-1"):
        carrot.Mdp.from_arrays({"a": np.eye(2), "b": np.eye(2)}, np.zeros(2), 0.9)


def test_rows_that_do_not_sum_to_one_are_refused_in_pymdptoolboxs_words():
    P, R = mdptoolbox.example.forest()
    P = P.copy()
    P[1, 2, 0] += 0.5
    with pytest.raises(carrot.ModelError, match=r"must sum to one \(1\)\. Found row 2 of P\[1\] summing to 1.5"):
        carrot.Mdp.from_arrays(P, R, 0.9)
    P[1, 2, 0] = -0.5
    with pytest.raises(carrot.ModelError, match=r"must be non-negative\. Found P\[1\]\[2, 0\] = -0.5"):
        carrot.Mdp.from_arrays(P, R, 0.9)


def test_terminal_states_without_start_get_a_start_over_the_others():
    P = np.stack([np.eye(4)] * 2)
    m = carrot.Mdp.from_arrays(P, np.zeros(4), 0.9, terminal=[3])
    assert np.allclose(m.start, [1 / 3, 1 / 3, 1 / 3, 0])
    assert list(m.terminal) == [False, False, False, True]


def test_a_boolean_terminal_mask_is_a_mask_not_indices():
    P = np.stack([np.eye(4)] * 2)
    mask = np.array([False, True, False, True])
    m = carrot.Mdp.from_arrays(P, np.zeros(4), 0.9, terminal=mask)
    assert list(m.terminal) == list(mask)
    with pytest.raises(ValueError, match=r"boolean terminal mask must have S = 4 entries, found shape \(3,\)"):
        carrot.Mdp.from_arrays(P, np.zeros(4), 0.9, terminal=[True, False, True])


def test_an_out_of_range_terminal_state_is_a_clear_error():
    P = np.stack([np.eye(4)] * 2)
    with pytest.raises(ValueError, match=r"terminal state 4 is out of range: the model has S = 4 states \(0..3\)"):
        carrot.Mdp.from_arrays(P, np.zeros(4), 0.9, terminal=[1, 4])


def test_a_start_of_the_wrong_length_is_refused():
    P = np.stack([np.eye(4)] * 2)
    with pytest.raises(ValueError, match=r"start must be S = 4 probabilities .* found shape \(3,\)"):
        carrot.Mdp.from_arrays(P, np.zeros(4), 0.9, start=[0.5, 0.5, 0.0])
    assert list(carrot.Mdp.from_arrays(P, np.zeros(4), 0.9, start=2).start) == [0, 0, 1, 0]


def test_the_callers_csr_matrices_are_never_changed():
    dup = sp.csr_matrix((np.array([0.25, 0.25, 0.0, 0.5, 1.0]), np.array([1, 1, 0, 0, 1]), np.array([0, 4, 5])), shape=(2, 2))
    before = (dup.data.copy(), dup.indices.copy(), dup.indptr.copy())
    m = carrot.Mdp.from_arrays([dup], np.zeros(2), 0.9)
    assert np.array_equal(dup.data, before[0]) and np.array_equal(dup.indices, before[1])
    assert np.array_equal(dup.indptr, before[2]) and not dup.has_canonical_format
    t = m.transitions()
    assert list(t["data"]) == [0.5, 0.5, 1.0] and list(t["indices"]) == [0, 1, 1]


def test_an_invalid_indptr_is_refused_before_scipy_or_carrot_read_it():
    bad = sp.csr_matrix(np.eye(3))
    bad.indptr = np.array([0, 1, 5, 3], dtype=bad.indptr.dtype)  # past the data, and decreasing
    with pytest.raises(ValueError, match=r"P\[0\] is not a valid sparse matrix"):
        carrot.Mdp.from_arrays([bad], np.zeros(3), 0.9)


def test_a_model_past_the_pair_cap_is_refused_before_anything_is_staged():
    huge = 2**27 + 1
    # an empty COO matrix holds no arrays: the only cost would be carrot's staging (about 7 GB)
    P = [sp.coo_matrix((huge, huge))]
    with pytest.raises(carrot.ModelError, match=r"134217729 states x 1 actions is more than the cap"):
        carrot.Mdp.from_arrays(P, np.zeros(1), 0.9)
    os.environ["CARROT_MAX_MODEL_PAIRS"] = "10"
    try:
        with pytest.raises(carrot.ModelError, match=r"6 states x 2 actions"):
            carrot.Mdp.from_arrays([np.eye(6)] * 2, np.zeros(6), 0.9)
    finally:
        del os.environ["CARROT_MAX_MODEL_PAIRS"]


def test_a_model_past_the_pair_cap_is_refused_before_its_arrays_are_sized(monkeypatch):
    P, R = mdptoolbox.example.forest(S=10)
    monkeypatch.setenv("CARROT_MAX_MODEL_PAIRS", "19")
    with pytest.raises(carrot.ModelError, match="19"):
        carrot.Mdp.from_arrays(P, R, 0.9)
    monkeypatch.setenv("CARROT_MAX_MODEL_PAIRS", "20")
    assert carrot.Mdp.from_arrays(P, R, 0.9).states == 10
