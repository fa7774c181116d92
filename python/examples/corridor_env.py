"""A 1-D corridor as an environment program: the smallest deterministic example.

States 0..N-1 (N = 5 unless given as the first argument); actions 0 left,
1 right. The walk starts in 0; every step costs -1, reaching N-1 pays +10
and ends the episode. Walking left from 0 stays in 0.

    python3 python/examples/corridor_env.py [N]
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from carrot_env import EnvProgram  # noqa: E402


class Corridor(EnvProgram):
    action_names = ["left", "right"]
    actions = 2
    discount = 0.9

    def __init__(self, n=5):
        self.states = n
        self.state_names = ["c%d" % i for i in range(n)]
        self.pos = 0

    def reset(self, seed):
        self.pos = 0
        return 0

    def step(self, action):
        self.pos = max(0, self.pos - 1) if action == 0 else self.pos + 1
        goal = self.pos == self.states - 1
        return self.pos, 10.0 if goal else -1.0, goal, False

    def model(self):
        n = self.states
        p = []
        for s in range(n):
            row = []
            for a in range(2):
                if s == n - 1:
                    row.append([])
                    continue
                t = max(0, s - 1) if a == 0 else s + 1
                row.append([[1.0, t, 10.0 if t == n - 1 else -1.0, t == n - 1]])
            p.append(row)
        return {"states": n, "actions": 2, "P": p, "initial": [1.0] + [0.0] * (n - 1)}


if __name__ == "__main__":
    Corridor(int(sys.argv[1]) if len(sys.argv) > 1 else 5).serve_stdio()
