"""Models from numpy arrays (pymdptoolbox's shapes) and from Gymnasium's ``P``.

``from_arrays`` takes every form pymdptoolbox's ``mdptoolbox.util.check``
accepts, and nested Python lists:

* ``P``: an A x S x S array; a list, tuple or 1-d object array of A S x S
  matrices (numpy arrays, ``numpy.matrix``, scipy sparse matrices or arrays,
  nested lists); a dict keyed by the actions 0..A-1 of such matrices;
* ``R``: S (per state), S x A (per pair; dense or scipy sparse) or A x S x S
  (per transition: an array, or a list, tuple, object array or dict of A
  S x S matrices, dense or sparse).

Where it refuses, it says what pymdptoolbox says (its ``util._MDPERR``
sentences) followed by the shape found and the shape expected. Nothing the
caller passed is changed: sparse matrices are checked (``check_format``)
and normalised on copies, before anything reaches scipy's arithmetic or
the native module.
"""


import numpy as np

from . import _carrot

# pymdptoolbox's own sentences (mdptoolbox.util._MDPERR), so that a refusal
# reads as the toolbox's users know it.
_MDPERR = {
    "mat_nonneg": "Transition probabilities must be non-negative.",
    "mat_square": "A transition probability matrix must be square, with dimensions S×S.",
    "mat_stoch": "Each row of a transition probability matrix must sum to one (1).",
    "obj_shape": "Object arrays for transition probabilities and rewards must have only 1 dimension: "
    "the number of actions A. Each element of the object array contains an SxS ndarray or matrix.",
    "obj_square": "Each element of an object array for transition probabilities and rewards must contain "
    "an SxS ndarray or matrix; i.e. P[a].shape = (S, S) or R[a].shape = (S, S).",
    "P_shape": "The transition probability array must have the shape (A, S, S)  with S : number of states "
    "greater than 0 and A : number of actions greater than 0. i.e. R.shape = (A, S, S)",
    "R_shape": "The reward matrix R must be an array of shape (A, S, S) or (S, A) with S : number of states "
    "greater than 0 and A : number of actions greater than 0. i.e. R.shape = (S, A) or (A, S, S).",
}

#: carrot's tolerance on |sum of a row - 1| (carrot_core::PROBABILITY_TOLERANCE).
PROBABILITY_TOLERANCE = 1e-9


def _is_sparse(m):
    return hasattr(m, "tocsr") and hasattr(m, "nnz")


def _shape(m):
    return tuple(int(d) for d in m.shape)


def _by_action(x, what):
    """The elements of a dict keyed by the actions 0..A-1, in action order."""
    keys = list(x.keys())
    if set(keys) != set(range(len(keys))) or not all(isinstance(k, (int, np.integer)) for k in keys):
        raise ValueError(
            "a dict %s must be keyed by the actions 0..A-1 (A = %d), found keys %r" % (what, len(keys), keys)
        )
    return [x[a] for a in range(len(keys))]


def _matrix(m, what):
    """One S x S matrix: a scipy sparse matrix (a checked copy, in CSR) or a float64 ndarray."""
    if _is_sparse(m):
        c = m.copy()  # the caller's matrix is never changed
        check = getattr(c, "check_format", None)
        try:
            if check is not None:
                check(full_check=True)
            c = c.tocsr()
            c.check_format(full_check=True)
        except ValueError as e:
            raise ValueError("%s is not a valid sparse matrix: %s" % (what, e)) from None
        if c.ndim != 2:
            raise ValueError("%s must be an S x S matrix, found shape %s" % (what, _shape(c)))
        return c
    try:
        d = np.asarray(m, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError("%s must be an S x S matrix of numbers: %s" % (what, e)) from None
    if d.ndim != 2:
        raise ValueError("%s must be an S x S matrix, found shape %s" % (what, _shape(d)))
    return d


def _transition_matrices(P):
    """P as a list of A checked S x S matrices, and S."""
    if isinstance(P, dict):
        mats = _by_action(P, "P")
    elif _is_sparse(P):
        raise ValueError(
            "%s Found one sparse matrix of shape %s: pass a list of A of them" % (_MDPERR["P_shape"], _shape(P))
        )
    elif isinstance(P, np.ndarray) and P.dtype == object:
        if P.ndim != 1:
            raise ValueError("%s Found an object array of shape %s, expected (A,)" % (_MDPERR["obj_shape"], P.shape))
        mats = list(P)
    elif isinstance(P, np.ndarray):
        if P.ndim != 3:
            raise ValueError("%s Found shape %s" % (_MDPERR["P_shape"], P.shape))
        mats = [P[a] for a in range(P.shape[0])]
    elif isinstance(P, (list, tuple)):
        mats = list(P)
    else:
        raise ValueError(
            "%s Found %s: pass an A x S x S array, or a list, tuple, dict or object array of A S x S matrices"
            % (_MDPERR["P_shape"], type(P).__name__)
        )
    if not mats:
        raise ValueError("The number of actions in P must be greater than 0. Found P with no matrices")
    shapes = [_shape(m) if hasattr(m, "shape") else np.shape(m) for m in mats]
    if len(shapes[0]) == 2 and shapes[0][0] == shapes[0][1]:
        # the size is checked against carrot's cap before any matrix is copied or staged
        _carrot._check_size(shapes[0][0], len(mats))
    mats = [_matrix(m, "P[%d]" % a) for a, m in enumerate(mats)]
    first = _shape(mats[0])
    if first[0] != first[1]:
        raise ValueError("%s Found P[0] of shape %s" % (_MDPERR["mat_square"], first))
    for a, m in enumerate(mats):
        if _shape(m) != first:
            raise ValueError(
                "%s Found P[%d] of shape %s, expected (S, S) = %s as P[0]" % (_MDPERR["obj_square"], a, _shape(m), first)
            )
    if first[0] == 0:
        raise ValueError("The number of states in P must be greater than 0. Found P[0] of shape (0, 0)")
    return mats, first[0]


def _csr_of(m, S):
    """``(indptr, indices, data)`` of one checked S x S matrix; zeros dropped, duplicates summed."""
    if _is_sparse(m):
        c = m  # already the checked copy _matrix made
        c.sum_duplicates()
        c.eliminate_zeros()
        return c.indptr.astype(np.int64), c.indices.astype(np.int64), c.data.astype(np.float64)
    rows, cols = np.nonzero(m)
    indptr = np.zeros(S + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=S), out=indptr[1:])
    return indptr, cols.astype(np.int64), m[rows, cols]


def _check_stochastic(csrs, S, term):
    for a, (ip, _ix, d) in enumerate(csrs):
        if d.size and not (d >= 0).all():
            k = int(np.flatnonzero(~(d >= 0))[0])
            s = int(np.searchsorted(ip, k, side="right") - 1)
            raise _carrot.ModelError(
                "%s Found P[%d][%d, %d] = %r" % (_MDPERR["mat_nonneg"], a, s, int(_ix[k]), float(d[k]))
            )
        sums = np.add.reduceat(d, ip[:-1]) if d.size else np.zeros(S)
        sums[ip[:-1] == ip[1:]] = 0.0  # reduceat gives the next entry for an empty row
        bad = np.abs(sums - 1.0) > PROBABILITY_TOLERANCE
        bad &= ~(term & (sums == 0.0))  # a terminal state may have no outcomes
        if bad.any():
            s = int(np.flatnonzero(bad)[0])
            raise _carrot.ModelError(
                "%s Found row %d of P[%d] summing to %r (%d rows of P[%d] do not)"
                % (_MDPERR["mat_stoch"], s, a, float(sums[s]), int(bad.sum()), a)
            )


def _reward_matrices(R, S, A):
    """R as ``("pair", S*A array)`` or ``("outcome", [A matrices])``."""
    if isinstance(R, dict):
        R = _by_action(R, "R")
    if _is_sparse(R):
        if _shape(R) != (S, A):
            raise ValueError("%s Found a sparse R of shape %s, expected (S, A) = %s" % (_MDPERR["R_shape"], _shape(R), (S, A)))
        return "pair", np.ascontiguousarray(_matrix(R, "R").toarray(), dtype=np.float64).ravel()
    if isinstance(R, np.ndarray) and R.dtype == object:
        if R.ndim != 1:
            raise ValueError("%s Found an object array R of shape %s, expected (A,) = (%d,)" % (_MDPERR["obj_shape"], R.shape, A))
        R = list(R)
    if isinstance(R, (list, tuple)) and len(R) > 0 and all(_is_sparse(r) or np.ndim(r) == 2 for r in R):
        if len(R) != A:
            raise ValueError(
                "%s Found %d matrices in R, expected one per action: A = %d" % (_MDPERR["R_shape"], len(R), A)
            )
        mats = [_matrix(r, "R[%d]" % a) for a, r in enumerate(R)]
        for a, m in enumerate(mats):
            if _shape(m) != (S, S):
                raise ValueError("%s Found R[%d] of shape %s, expected (S, S) = %s" % (_MDPERR["obj_square"], a, _shape(m), (S, S)))
        return "outcome", mats
    try:
        r = np.asarray(R, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError("%s Found R that is not an array of numbers: %s" % (_MDPERR["R_shape"], e)) from None
    if r.ndim == 1:
        if r.shape != (S,):
            raise ValueError(
                "%s Found R of shape %s; a reward per state has shape (S,) = (%d,)" % (_MDPERR["R_shape"], r.shape, S)
            )
        return "pair", np.repeat(r, A)
    if r.ndim == 2:
        if r.shape != (S, A):
            hint = " (transposed? R[s, a] is pymdptoolbox's layout)" if r.shape == (A, S) else ""
            raise ValueError("%s Found R of shape %s, expected (S, A) = %s%s" % (_MDPERR["R_shape"], r.shape, (S, A), hint))
        return "pair", np.ascontiguousarray(r).ravel()
    if r.ndim == 3:
        if r.shape != (A, S, S):
            raise ValueError("%s Found R of shape %s, expected (A, S, S) = %s" % (_MDPERR["R_shape"], r.shape, (A, S, S)))
        return "outcome", [r[a] for a in range(A)]
    raise ValueError("%s Found R of shape %s" % (_MDPERR["R_shape"], r.shape))


def _outcome_rewards(r, rows, cols):
    if _is_sparse(r):
        return np.asarray(r.tocsr()[rows, cols], dtype=np.float64).ravel()
    return r[rows, cols]


def _terminal_mask(terminal, S):
    term = np.zeros(S, dtype=bool)
    if terminal is None:
        return term
    t = np.asarray(terminal)
    if t.dtype == bool:
        if t.shape != (S,):
            raise ValueError("a boolean terminal mask must have S = %d entries, found shape %s" % (S, t.shape))
        return t.copy()
    t = t.ravel()
    if t.size and not np.issubdtype(t.dtype, np.integer):
        raise ValueError("terminal must be state indices or a boolean mask of S = %d entries, found %s" % (S, t.dtype))
    bad = t[(t < 0) | (t >= S)]
    if bad.size:
        raise ValueError("terminal state %d is out of range: the model has S = %d states (0..%d)" % (int(bad[0]), S, S - 1))
    term[t.astype(np.int64)] = True
    return term


def _start(start, S, term):
    if start is None:
        live = ~term
        if not live.any():
            raise ValueError("every state is terminal: there is no state to start in")
        return np.where(live, 1.0 / live.sum(), 0.0)
    if np.ndim(start) == 0 and np.issubdtype(np.asarray(start).dtype, np.integer):
        s = int(start)
        if not 0 <= s < S:
            raise ValueError("start state %d is out of range: the model has S = %d states" % (s, S))
        d = np.zeros(S)
        d[s] = 1.0
        return d
    d = np.ascontiguousarray(start, dtype=np.float64)
    if d.shape != (S,):
        raise ValueError("start must be S = %d probabilities (or one state index), found shape %s" % (S, d.shape))
    return d


def from_arrays(P, R, discount, start=None, terminal=None, name="arrays", time_limit=None):
    mats, S = _transition_matrices(P)
    A = len(mats)
    _carrot.Mdp._check_size(S, A, 0)
    term = _terminal_mask(terminal, S)
    start = _start(start, S, term)
    kind, R = _reward_matrices(R, S, A)
    csrs = [_csr_of(p, S) for p in mats]
    _check_stochastic(csrs, S, term)
    counts = np.stack([np.diff(c[0]) for c in csrs], axis=1)  # S x A
    _carrot.Mdp._check_size(S, A, int(counts.sum()))
    indptr = np.zeros(S * A + 1, dtype=np.uint64)
    np.cumsum(counts.ravel(), out=indptr[1:])
    total = int(indptr[-1])
    indices = np.empty(total, dtype=np.uint32)
    data = np.empty(total, dtype=np.float64)
    where = []
    for a, (ip, ix, d) in enumerate(csrs):
        rows = np.repeat(np.arange(S), np.diff(ip))
        dest = indptr[rows * A + a].astype(np.int64) + (np.arange(len(ix)) - ip[rows])
        indices[dest] = ix
        data[dest] = d
        where.append((rows, ix, dest))
    outcome_reward = None
    if kind == "pair":
        pair_reward = R
    else:
        pair_reward = np.zeros(S * A)
        outcome_reward = np.empty(total, dtype=np.float64)
        for a, (rows, cols, dest) in enumerate(where):
            outcome_reward[dest] = _outcome_rewards(R[a], rows, cols)
    model = _carrot.Mdp._from_csr(
        name, S, A, indptr, indices, data, pair_reward, term, start, float(discount), outcome_reward
    )
    return model.with_time_limit(time_limit) if time_limit is not None else model


def from_gymnasium(env, discount=None, start=None):
    u = env.unwrapped
    if not hasattr(u, "P"):
        raise ValueError(
            "%s has no explicit model (env.unwrapped.P): learn it with carrot.learn(env) instead" % type(u).__name__
        )
    S = int(env.observation_space.n)
    A = int(env.action_space.n)
    P = [[[(float(p), int(n), float(r), bool(d)) for (p, n, r, d) in u.P[s][a]] for a in range(A)] for s in range(S)]
    if start is None:
        start = getattr(u, "initial_state_distrib", None)
    if start is None:
        raise ValueError("%s has no initial_state_distrib: pass start= (S probabilities)" % type(u).__name__)
    spec = getattr(env, "spec", None)
    name = spec.id if spec is not None else type(u).__name__
    limit = spec.max_episode_steps if spec is not None else None
    initial = [float(x) for x in np.asarray(start)]
    model = _carrot.Mdp._from_gymnasium_table(S, A, P, initial, name, limit)
    return model.with_discount(discount) if discount is not None else model
