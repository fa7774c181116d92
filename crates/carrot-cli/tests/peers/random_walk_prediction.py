"""An independent numpy implementation of prediction on Sutton & Barto's
random walk, for crates/carrot-cli/tests/prediction.rs.

Usage: random_walk_prediction.py JSON, where JSON is
{"states": N, "left": R, "algorithm": "nstep-td" | "mc", "n": [..], "alpha": [..],
 "initial_v": V0, "episodes": E, "runs": R, "seed": S}
Prints, as JSON, {"curves": [[n, alpha, [rms after 0, 1, ..., E episodes]], ...]}:
for every (n, alpha) the RMS error over the N cells, averaged over the runs.

The walk, written from the book: cells 1..N between terminal ends 0 and N+1, start
in the middle cell N//2 + 1, each step left or right with probability 1/2, reward
`left` on stepping onto 0, +1 onto N+1, 0 otherwise, gamma 1. True values:
V(k) = k / (N+1) when left = 0, 2k / (N+1) - 1 when left = -1.
n-step TD is the book's box of section 7.1; constant-alpha MC is equation 6.1,
every visit, applied from the last step back to the first.
All runs are simulated at once, one array row each.
"""

import json
import sys

import numpy as np


def episodes(rng, runs, n_cells):
    """One episode per run: states[r, t] for t = 0..T_r (a run that has ended stays
    where it ended), and T[r], its number of steps."""
    start = n_cells // 2 + 1
    pos = np.full(runs, start)
    T = np.zeros(runs, dtype=int)
    done = np.zeros(runs, dtype=bool)
    path = [pos.copy()]
    while not done.all():
        step = rng.choice(np.array([-1, 1]), size=runs)
        pos = np.where(done, pos, pos + step)
        T += ~done
        done = (pos <= 0) | (pos >= n_cells + 1)
        path.append(pos.copy())
        assert len(path) < 100_000, "an episode did not end"
    return np.stack(path, axis=1), T


def main():
    cfg = json.loads(sys.argv[1])
    N, left = cfg["states"], cfg["left"]
    k = np.arange(1, N + 1)
    true = k / (N + 1) if left == 0 else 2 * k / (N + 1) - 1
    true = np.concatenate([[0.0], true, [0.0]])
    runs, E = cfg["runs"], cfg["episodes"]
    alphas = np.array(cfg["alpha"], dtype=float)
    ns = cfg["n"] if cfg["algorithm"] == "nstep-td" else [None]
    out = []
    for n in ns:
        rng = np.random.default_rng(cfg["seed"])
        A = len(alphas)
        V = np.full((runs, A, N + 2), float(cfg["initial_v"]))
        V[:, :, 0] = 0.0
        V[:, :, N + 1] = 0.0
        curve = np.zeros((E + 1, A))

        def record(e):
            err = V[:, :, 1 : N + 1] - true[1 : N + 1]
            curve[e] = np.sqrt((err**2).mean(axis=2)).mean(axis=0)

        record(0)
        rows = np.arange(runs)
        for e in range(E):
            S, T = episodes(rng, runs, N)
            # R[r, t] is the reward of step t (R_{t+1} in the book)
            R = np.zeros((runs, S.shape[1] - 1))
            R[rows, T - 1] = np.where(S[rows, T] == N + 1, 1.0, float(left))
            Tmax = T.max()
            if n is None:
                G = R[rows, T - 1]  # gamma 1 and one nonzero reward: every return is the final one
                for tau in range(Tmax - 1, -1, -1):
                    live = tau < T
                    s = S[:, tau]
                    target = G[:, None]
                    cur = V[rows, :, s]
                    V[rows, :, s] = np.where(live[:, None], cur + alphas * (target - cur), cur)
            else:
                csum = np.concatenate([np.zeros((runs, 1)), np.cumsum(R, axis=1)], axis=1)
                for tau in range(Tmax):
                    live = tau < T
                    end = np.minimum(tau + n, T)
                    G = csum[rows, end] - csum[rows, tau]
                    boot = tau + n < T
                    s_boot = S[rows, np.minimum(tau + n, S.shape[1] - 1)]
                    G = G[:, None] + np.where(boot[:, None], V[rows, :, s_boot], 0.0)
                    s = S[:, tau]
                    cur = V[rows, :, s]
                    V[rows, :, s] = np.where(live[:, None], cur + alphas * (G - cur), cur)
            record(e + 1)
        for i, a in enumerate(alphas):
            out.append([n, float(a), curve[:, i].tolist()])
    print(json.dumps({"curves": out}))


if __name__ == "__main__":
    main()
