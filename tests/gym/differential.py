#!/usr/bin/env python3
"""Differential test of carrot's Gymnasium environments against the real Gymnasium.

Two checks:

1. Models. For each environment and option set, Gymnasium's `env.unwrapped.P`
   and `initial_state_distrib` are compared with carrot's `gymnasium-json`
   export outcome by outcome: the same number of outcomes per (state, action),
   in the same order, with bit-identical probabilities and rewards (compared
   through `float.hex`), the same next states and terminated flags.

2. Trajectories. For 3 seeds x 3 stochastic environments, a fixed sequence of
   200 actions is played after `env.reset(seed=s)`; whenever a step is
   terminated or truncated the environment is reset without a seed (the
   random stream continues). The list of states after every reset and step
   must equal carrot's rollout with numpy-compatible seeding.

carrot is reached either through the CLI (`--carrot PATH`: runs
`PATH export ENV --format gymnasium-json` and
`PATH rollout ENV --seed S --rng numpy --actions a,b,... --json`) or through
the example program (`--exporter PATH`: runs `PATH ENV` and
`PATH --rollout ENV S a,b,...`).
"""

import argparse
import json
import subprocess
import sys
import warnings

warnings.filterwarnings("ignore")

import gymnasium as gym  # noqa: E402
from gymnasium.envs.toy_text.frozen_lake import generate_random_map  # noqa: E402

CUSTOM_MAP = ["SFFHF", "FHFFF", "FFFHF", "HFHFF", "FFFHG"]

# (carrot name, Gymnasium id, Gymnasium keyword arguments)
MODEL_CASES = [
    ("FrozenLake-v1", "FrozenLake-v1", {}),
    ("frozen-lake:slippery=false", "FrozenLake-v1", {"is_slippery": False}),
    ("frozen-lake:success_rate=0.5", "FrozenLake-v1", {"success_rate": 0.5}),
    ("frozen-lake:success_rate=0.8", "FrozenLake-v1", {"success_rate": 0.8}),
    ("FrozenLake8x8-v1", "FrozenLake8x8-v1", {}),
    ("frozen-lake:map=8x8,slippery=false", "FrozenLake8x8-v1", {"is_slippery": False}),
    ("frozen-lake:map=8x8,success_rate=0.5", "FrozenLake8x8-v1", {"success_rate": 0.5}),
    ("frozen-lake:map=" + "/".join(CUSTOM_MAP), "FrozenLake-v1", {"desc": CUSTOM_MAP}),
    ("frozen-lake:map=SFS/FHF/FFG,success_rate=0.6", "FrozenLake-v1", {"desc": ["SFS", "FHF", "FFG"], "success_rate": 0.6}),
    ("frozen-lake:reward_schedule=2/-1/-0.01", "FrozenLake-v1", {"reward_schedule": (2, -1, -0.01)}),
    ("frozen-lake:map=random,size=6,p=0.7,seed=5", "FrozenLake-v1", {"desc": generate_random_map(size=6, p=0.7, seed=5)}),
    ("frozen-lake:map=random,seed=11", "FrozenLake-v1", {"desc": generate_random_map(size=8, p=0.8, seed=11)}),
    ("CliffWalking-v1", "CliffWalking-v1", {}),
    ("CliffWalkingSlippery-v1", "CliffWalkingSlippery-v1", {}),
    ("cliff-walking:slippery=true", "CliffWalking-v1", {"is_slippery": True}),
    ("Taxi-v4", "Taxi-v4", {}),
    ("Taxi-v3", "Taxi-v4", {}),
    ("taxi:rainy=true", "Taxi-v4", {"is_rainy": True}),
    ("taxi:rainy=true,rainy_probability=0.65", "Taxi-v4", {"is_rainy": True, "rainy_probability": 0.65}),
]

# (carrot name, Gymnasium id, Gymnasium keyword arguments): stochastic ones, with time limits.
ROLLOUT_CASES = [
    ("FrozenLake-v1", "FrozenLake-v1", {}),
    ("CliffWalkingSlippery-v1", "CliffWalkingSlippery-v1", {}),
    ("taxi:rainy=true", "Taxi-v4", {"is_rainy": True}),
]
SEEDS = [0, 7, 12345]
STEPS = 200


def action_sequence(num_actions):
    """A fixed, irregular action sequence."""
    return [(i * 7 + i // 3 + (i * i) % 5) % num_actions for i in range(STEPS)]


class Carrot:
    def __init__(self, carrot=None, exporter=None):
        self.carrot, self.exporter = carrot, exporter

    def run(self, args):
        out = subprocess.run(args, capture_output=True, text=True)
        if out.returncode != 0:
            raise RuntimeError(f"{' '.join(args)} failed ({out.returncode}): {out.stderr.strip()}")
        return json.loads(out.stdout)

    def export(self, env):
        if self.carrot:
            # the dynamics only: Gymnasium's P has no names or time limit
            return self.run([self.carrot, "export", env, "--format", "gymnasium-json", "--drop", "names,time-limit"])
        return self.run([self.exporter, env])

    def rollout(self, env, seed, actions):
        acts = ",".join(map(str, actions))
        if self.carrot:
            args = [self.carrot, "rollout", env, "--seed", str(seed), "--rng", "numpy", "--actions", acts, "--json"]
        else:
            args = [self.exporter, "--rollout", env, str(seed), acts]
        return self.run(args)["states"]


def compare_model(name, model, env):
    u = env.unwrapped
    ns, na = u.observation_space.n, u.action_space.n
    if (model["states"], model["actions"]) != (ns, na):
        return f"size: carrot {model['states']}x{model['actions']}, gymnasium {ns}x{na}"
    for s in range(ns):
        for a in range(na):
            gym_out = u.P[s][a]
            ours = model["P"][s][a]
            if len(gym_out) != len(ours):
                return f"P[{s}][{a}]: carrot has {len(ours)} outcomes, gymnasium {len(gym_out)}: {ours} vs {gym_out}"
            for k, (g, c) in enumerate(zip(gym_out, ours)):
                gp, gn, gr, gt = g
                cp, cn, cr, ct = c
                same = (
                    float(gp).hex() == float(cp).hex()
                    and int(gn) == cn
                    and float(gr).hex() == float(cr).hex()
                    and bool(gt) == ct
                )
                if not same:
                    return f"P[{s}][{a}][{k}]: carrot {c}, gymnasium {(float(gp), int(gn), float(gr), bool(gt))}"
    initial = [float(x) for x in u.initial_state_distrib]
    for s, (g, c) in enumerate(zip(initial, model["initial"])):
        if g.hex() != float(c).hex():
            return f"initial[{s}]: carrot {c!r}, gymnasium {g!r}"
    if len(model["initial"]) != len(initial):
        return "initial: lengths differ"
    return None


def gym_rollout(env, seed, actions):
    s, _ = env.reset(seed=seed)
    states = [int(s)]
    for a in actions:
        s, _, terminated, truncated, _ = env.step(a)
        states.append(int(s))
        if terminated or truncated:
            s, _ = env.reset()
            states.append(int(s))
    return states


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--carrot", help="path of the carrot binary")
    group.add_argument("--exporter", help="path of the gym_export example program")
    args = ap.parse_args()
    carrot = Carrot(args.carrot, args.exporter)
    print(f"gymnasium {gym.__version__}, numpy {__import__('numpy').__version__}")

    failures = 0
    for name, gym_id, kwargs in MODEL_CASES:
        env = gym.make(gym_id, **kwargs)
        try:
            problem = compare_model(name, carrot.export(name), env)
        except Exception as e:  # a crash of carrot is a failure of this case
            problem = str(e)
        u = env.unwrapped
        n = sum(len(u.P[s][a]) for s in u.P for a in u.P[s])
        label = f"{name}  vs  {gym_id} {kwargs if len(str(kwargs)) < 60 else '{...}'}"
        if problem:
            failures += 1
            print(f"FAIL model {label}: {problem}")
        else:
            print(f"ok   model {label}: {n} outcomes identical")

    for name, gym_id, kwargs in ROLLOUT_CASES:
        env = gym.make(gym_id, **kwargs)
        actions = action_sequence(env.action_space.n)
        for seed in SEEDS:
            expected = gym_rollout(env, seed, actions)
            try:
                got = carrot.rollout(name, seed, actions)
            except Exception as e:
                got = None
                problem = str(e)
            if got == expected:
                resets = len(expected) - 1 - STEPS
                print(f"ok   rollout {name} seed {seed}: {STEPS} steps, {resets} resets, states identical")
            else:
                failures += 1
                if got is not None:
                    i = next((i for i, (x, y) in enumerate(zip(got, expected)) if x != y), min(len(got), len(expected)))
                    problem = f"first difference at index {i}: carrot {got[i:i + 5]}, gymnasium {expected[i:i + 5]}"
                print(f"FAIL rollout {name} seed {seed}: {problem}")

    total = len(MODEL_CASES) + len(ROLLOUT_CASES) * len(SEEDS)
    print(f"{total - failures} of {total} checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
