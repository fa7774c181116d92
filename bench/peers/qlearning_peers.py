"""Q-learning peers: a Gymnasium + numpy loop, the fastest pure-Python loop we know, numba.

Every peer runs the same learner as `carrot learn ... --algorithm q-learning`:
eps = max(0.01, 0.999^episode), computed once per episode; epsilon-greedy with ties broken at
random; Q(s,a) += alpha (r + gamma max_a' Q(s',a') - Q(s,a)), with no bootstrap from a terminal
outcome (a time-limit truncation does bootstrap). Each returns (steps, seconds, mean return of the
last 100 episodes); seconds cover the learning loop only, as carrot's own timer does.
"""

import random
import time

import numpy as np


class Model:
    """A model from `carrot export ENV --format gymnasium-json`, as flat arrays and as tuples."""

    def __init__(self, doc):
        self.S = doc["states"]
        self.A = doc["actions"]
        offsets, nxt, cum, rew, term = [0], [], [], [], []
        self.outcomes = []  # outcomes[s][a] = ((cumulative prob, next, reward, terminated), ...)
        for s in range(self.S):
            row = []
            for a in range(self.A):
                c = 0.0
                pair = []
                for prob, s2, r, d in doc["P"][s][a]:
                    c += prob
                    pair.append((c, int(s2), float(r), bool(d)))
                    nxt.append(int(s2))
                    cum.append(c)
                    rew.append(float(r))
                    term.append(bool(d))
                offsets.append(len(nxt))
                row.append(tuple(pair))
            self.outcomes.append(tuple(row))
        self.offsets = np.asarray(offsets, dtype=np.int64)
        self.next = np.asarray(nxt, dtype=np.int32)
        self.cum = np.asarray(cum, dtype=np.float64)
        self.reward = np.asarray(rew, dtype=np.float64)
        self.term = np.asarray(term, dtype=np.uint8)
        self.start_cum = np.cumsum(np.asarray(doc["initial"], dtype=np.float64))

    def write_binary(self, path):
        """The layout bench/peers/qlearning.c reads."""
        with open(path, "wb") as f:
            f.write(np.asarray([self.S, self.A, len(self.next)], dtype="<i4").tobytes())
            f.write(self.offsets.astype("<i8").tobytes())
            f.write(self.next.astype("<i4").tobytes())
            f.write(self.cum.astype("<f8").tobytes())
            f.write(self.reward.astype("<f8").tobytes())
            f.write(self.term.astype("u1").tobytes())
            f.write(self.start_cum.astype("<f8").tobytes())


def gymnasium_loop(env_id, episodes, alpha, gamma, seed):
    """The loop of the Gymnasium tutorials: env.step per step, a numpy Q-table."""
    import gymnasium as gym

    env = gym.make(env_id)  # its own map, slipperiness and time limit (TimeLimit wrapper)
    rng = np.random.default_rng(seed)
    S, A = env.observation_space.n, env.action_space.n
    Q = np.zeros((S, A))
    returns = []
    steps = 0
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=seed)
    for ep in range(episodes):
        if ep:
            obs, _ = env.reset()
        eps = max(0.01, 0.999**ep)
        ret = 0.0
        while True:
            if rng.random() < eps:
                a = int(rng.integers(A))
            else:
                q = Q[obs]
                a = int(rng.choice(np.flatnonzero(q == q.max())))
            obs2, r, terminated, truncated, _ = env.step(a)
            target = r if terminated else r + gamma * Q[obs2].max()
            Q[obs, a] += alpha * (target - Q[obs, a])
            ret += r
            steps += 1
            obs = obs2
            if terminated or truncated:
                break
        returns.append(ret)
    secs = time.perf_counter() - t0
    env.close()
    return steps, secs, float(np.mean(returns[-100:]))


def pure_python(model, episodes, time_limit, alpha, gamma, seed):
    """The fastest plain-Python loop we know: lists, tuples, locals, random.random."""
    rng = random.Random(seed)
    rand = rng.random
    A = model.A
    actions = range(A)
    outcomes = model.outcomes
    start_cum = model.start_cum.tolist()
    Q = [[0.0] * A for _ in range(model.S)]
    returns = []
    steps = 0
    t0 = time.perf_counter()
    for ep in range(episodes):
        eps = max(0.01, 0.999**ep)
        u = rand()
        s = 0
        while s < len(start_cum) - 1 and u >= start_cum[s]:
            s += 1
        ret = 0.0
        for _ in range(time_limit):
            q = Q[s]
            if rand() < eps:
                a = int(rand() * A)
            else:
                m = max(q)
                if q.count(m) == 1:
                    a = q.index(m)
                else:
                    ties = [b for b in actions if q[b] == m]
                    a = ties[int(rand() * len(ties))]
            v = rand()
            for c, s2, r, d in outcomes[s][a]:
                if v < c:
                    break
            if d:
                q[a] += alpha * (r - q[a])
            else:
                q[a] += alpha * (r + gamma * max(Q[s2]) - q[a])
            ret += r
            steps += 1
            if d:
                break
            s = s2
        returns.append(ret)
    secs = time.perf_counter() - t0
    return steps, secs, sum(returns[-100:]) / len(returns[-100:])


_numba_kernel = None


def _kernel():
    global _numba_kernel
    if _numba_kernel is None:
        from numba import njit

        @njit(cache=False)
        def q_learning(offsets, nxt, cum, rew, term, start_cum, S, A, episodes, time_limit,
                       alpha, gamma, seed):
            np.random.seed(seed)
            Q = np.zeros((S, A))
            last = np.zeros(100)
            steps = 0
            for ep in range(episodes):
                eps = max(0.01, 0.999**ep)
                u = np.random.random()
                s = 0
                while s < S - 1 and u >= start_cum[s]:
                    s += 1
                ret = 0.0
                for _ in range(time_limit):
                    if np.random.random() < eps:
                        a = int(np.random.random() * A)
                    else:
                        m = Q[s, 0]
                        a = 0
                        ties = 1
                        for b in range(1, A):
                            if Q[s, b] > m:
                                m = Q[s, b]
                                a = b
                                ties = 1
                            elif Q[s, b] == m:
                                ties += 1
                        if ties > 1:
                            k = int(np.random.random() * ties)
                            for b in range(A):
                                if Q[s, b] == m:
                                    if k == 0:
                                        a = b
                                        break
                                    k -= 1
                    k = offsets[s * A + a]
                    end = offsets[s * A + a + 1] - 1
                    v = np.random.random()
                    while k < end and v >= cum[k]:
                        k += 1
                    s2 = nxt[k]
                    r = rew[k]
                    target = r
                    if not term[k]:
                        m2 = Q[s2, 0]
                        for b in range(1, A):
                            if Q[s2, b] > m2:
                                m2 = Q[s2, b]
                        target += gamma * m2
                    Q[s, a] += alpha * (target - Q[s, a])
                    ret += r
                    steps += 1
                    if term[k]:
                        break
                    s = s2
                last[ep % 100] = ret
            n = min(episodes, 100)
            return steps, last[:n].mean()

        _numba_kernel = q_learning
    return _numba_kernel


def numba_loop(model, episodes, time_limit, alpha, gamma, seed):
    """numba's njit over the exported arrays; the first (compiling) call is not timed."""
    kernel = _kernel()
    args = (model.offsets, model.next, model.cum, model.reward, model.term, model.start_cum,
            model.S, model.A)
    kernel(*args, 2, time_limit, alpha, gamma, seed)  # compile
    t0 = time.perf_counter()
    steps, mean_last = kernel(*args, episodes, time_limit, alpha, gamma, seed)
    secs = time.perf_counter() - t0
    return int(steps), secs, float(mean_last)
