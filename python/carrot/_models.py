"""Models from numpy arrays (pymdptoolbox's shapes) and from Gymnasium's ``P``."""

import json

import numpy as np

from . import _carrot


def _is_sparse(m):
    return hasattr(m, "tocsr") and hasattr(m, "nnz")


def _csr(p, S):
    """``(indptr, indices, data)`` of one S x S matrix, dense or scipy sparse; zeros dropped."""
    if _is_sparse(p):
        c = p.tocsr()
        c.sum_duplicates()
        c.eliminate_zeros()
        if c.shape != (S, S):
            raise ValueError("each P[a] must be S x S = %d x %d, found %s" % (S, S, c.shape))
        return c.indptr.astype(np.int64), c.indices.astype(np.int64), c.data.astype(np.float64)
    d = np.asarray(p, dtype=np.float64)
    if d.shape != (S, S):
        raise ValueError("each P[a] must be S x S = %d x %d, found %s" % (S, S, d.shape))
    rows, cols = np.nonzero(d)
    indptr = np.zeros(S + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=S), out=indptr[1:])
    return indptr, cols.astype(np.int64), d[rows, cols]


def _outcome_rewards(r, rows, cols):
    if _is_sparse(r):
        return np.asarray(r.tocsr()[rows, cols], dtype=np.float64).ravel()
    return np.asarray(r, dtype=np.float64)[rows, cols]


def from_arrays(P, R, discount, start=None, terminal=None, name="arrays", time_limit=None):
    if isinstance(P, np.ndarray):
        if P.ndim != 3 or P.shape[1] != P.shape[2]:
            raise ValueError("P must be A x S x S (pymdptoolbox's shape), found shape %s" % (P.shape,))
        mats = [P[a] for a in range(P.shape[0])]
    else:
        mats = list(P)
    if not mats:
        raise ValueError("P must have at least one action")
    A = len(mats)
    S = mats[0].shape[0]
    csrs = [_csr(p, S) for p in mats]
    counts = np.stack([np.diff(c[0]) for c in csrs], axis=1)  # S x A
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
    if not isinstance(R, np.ndarray) and not any(_is_sparse(r) for r in R):
        R = np.asarray(R, dtype=np.float64)
    if isinstance(R, np.ndarray) and R.ndim == 1:
        if R.shape != (S,):
            raise ValueError("R of one dimension must have S = %d entries, found %d" % (S, R.shape[0]))
        pair_reward = np.repeat(np.asarray(R, dtype=np.float64), A)
    elif isinstance(R, np.ndarray) and R.ndim == 2:
        if R.shape != (S, A):
            raise ValueError("R of two dimensions must be S x A = %d x %d, found %s" % (S, A, R.shape))
        pair_reward = np.ascontiguousarray(R, dtype=np.float64).ravel()
    else:
        rs = list(R)
        if len(rs) != A:
            raise ValueError("R must be S, S x A or A x S x S; found %d matrices for %d actions" % (len(rs), A))
        pair_reward = np.zeros(S * A)
        outcome_reward = np.empty(total, dtype=np.float64)
        for a, (rows, cols, dest) in enumerate(where):
            if tuple(rs[a].shape) != (S, S):
                raise ValueError("each R[a] must be S x S = %d x %d, found %s" % (S, S, tuple(rs[a].shape)))
            outcome_reward[dest] = _outcome_rewards(rs[a], rows, cols)
    if start is None:
        start = np.full(S, 1.0 / S)
    start = np.ascontiguousarray(start, dtype=np.float64)
    term = np.zeros(S, dtype=bool)
    if terminal is not None:
        term[np.asarray(terminal, dtype=np.int64)] = True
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
    P = [[[[float(p), int(n), float(r), bool(d)] for (p, n, r, d) in u.P[s][a]] for a in range(A)] for s in range(S)]
    if start is None:
        start = getattr(u, "initial_state_distrib", None)
    if start is None:
        raise ValueError("%s has no initial_state_distrib: pass start= (S probabilities)" % type(u).__name__)
    spec = getattr(env, "spec", None)
    name = spec.id if spec is not None else type(u).__name__
    limit = spec.max_episode_steps if spec is not None else None
    text = json.dumps({"states": S, "actions": A, "P": P, "initial": [float(x) for x in np.asarray(start)]})
    model = _carrot.Mdp._from_gymnasium_json(text, name, limit)
    return model.with_discount(discount) if discount is not None else model
