"""Value-iteration peers over the .npz that `carrot generate random` writes: scipy CSR, pymdptoolbox.

Each runs a fixed number of Jacobi sweeps V <- max_a [R(s,a) + gamma sum_s' P(s'|s,a) V(s')] from
V = 0 and returns (sweeps, seconds per sweep as the median over sweeps, V after the last sweep).
"""

import time

import numpy as np


def load(path):
    z = np.load(path)
    S = z["terminal"].shape[0]
    A = z["reward"].shape[1]
    return {
        "S": S,
        "A": A,
        "offsets": z["offsets"],
        "next": z["next"],
        "prob": z["prob"],
        "reward": z["reward"],
        "terminal": z["terminal"],
        "discount": float(z["discount"]),
    }


def scipy_csr(m, sweeps, dtype):
    """P as one (S*A, S) CSR matrix, as `carrot generate --help` describes; one mat-vec a sweep."""
    import scipy.sparse as sp

    S, A = m["S"], m["A"]
    P = sp.csr_matrix((m["prob"].astype(dtype), m["next"], m["offsets"]), shape=(S * A, S))
    R = m["reward"].astype(dtype).ravel()
    g = dtype(m["discount"])
    live = ~m["terminal"]
    V = np.zeros(S, dtype=dtype)
    times = []
    for _ in range(sweeps):
        t0 = time.perf_counter()
        Vn = (R + g * (P @ V)).reshape(S, A).max(axis=1)
        Vn[~live] = 0
        V = Vn
        times.append(time.perf_counter() - t0)
    return sweeps, float(np.median(times)), V


def pymdptoolbox(m, sweeps):
    """mdptoolbox.mdp.ValueIteration on P[a] = the rows a::A of the CSR matrix, R = reward.

    Its limits: its input check (mdptoolbox.util.check) subtracts a vector from the (S, 1)
    np.matrix that a CSR row sum is, which broadcasts to a dense S x S array (74.5 GiB at 100k
    states) with current scipy, so it is skipped (the rows sum to 1 by construction); the constructor's _boundIter builds a dense A x S array for every state (quadratic
    in S: hours at 100k states) and then overrides max_iter, so it is skipped here and max_iter is
    set to the sweep budget; it has no terminal states; it stops early when the span of the change
    falls below epsilon(1-gamma)/gamma (epsilon is set to 1e-300 so that it runs every sweep); it only
    reports the total time of run(), so the per-sweep figure is the mean, not the median."""
    import scipy.sparse as sp
    from mdptoolbox import mdp

    S, A = m["S"], m["A"]
    P = sp.csr_matrix((m["prob"], m["next"], m["offsets"]), shape=(S * A, S))
    Ps = [P[a::A].tocsr() for a in range(A)]

    class Budgeted(mdp.ValueIteration):
        def _boundIter(self, epsilon):
            pass

    check = mdp._util.check
    mdp._util.check = lambda P, R: None
    try:
        vi = Budgeted(Ps, m["reward"], m["discount"], epsilon=1e-300, max_iter=sweeps)
    finally:
        mdp._util.check = check
    vi.max_iter = sweeps
    vi.run()
    return vi.iter, vi.time / vi.iter, np.asarray(vi.V)
