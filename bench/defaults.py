#!/usr/bin/env python3
"""`carrot learn ENV` with no flags, over seeds: the exact grade ratio per seed and a pass/fail.

    python3 bench/defaults.py                      every built-in and Gymnasium id, seeds 0..10
    python3 bench/defaults.py drone Taxi-v3        only these
    python3 bench/defaults.py --seeds 0..3 --threshold 0.9 --need 3 'drone:preset=medium,max_transitions=40000000'
    python3 bench/defaults.py --algorithms sarsa,mc forest:states=10   these learners on this model
    python3 bench/defaults.py --continuing         only the continuing models, every learner

Builds carrot in release (--no-build skips it; CARROT_BIN names another binary), runs
`carrot learn ENV --seeds S --json --progress none` for each environment, and prints one row per
environment: the ratio to the optimum (from the start distribution) of every seed, how many reach
the threshold, the wall time of the run, and PASS when at least --need seeds do. Exits 1 if any
environment fails. The continuing models (no terminal state, no recipe of their own: CONTINUING)
run with every learner (`--algorithm A`, nothing else given), since on-policy and off-policy
learners get different recipes there; the others with the default learner, unless --algorithms
names some. The ratios depend only on the seeds; the times on the machine.
"""

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Every built-in and Gymnasium id with actions to choose and episodes that end or a recipe of its own.
ENVS = [
    "FrozenLake-v1",
    "FrozenLake8x8-v1",
    "Taxi-v3",
    "CliffWalking-v1",
    "delivery-grid",
    "robot-nav",
    "personality",
    "grid4x4",
    "random-walk",
    "drone",
]

# Models with no terminal state and no recipe of their own, run with every learner: pymdptoolbox's
# forest (3 and 10 states) and a Russell & Norvig maze with no exits.
CONTINUING = ["forest:states=3", "forest:states=10", "examples/rn-maze.grid"]

LEARNERS = [
    "q-learning", "sarsa", "expected-sarsa", "double-q", "nstep-sarsa", "tree-backup",
    "sarsa-lambda", "q-lambda", "mc", "dyna-q", "tile-q", "tile-sarsa",
]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("envs", nargs="*")
    p.add_argument("--continuing", action="store_true", help="only the continuing models, every learner")
    p.add_argument("--algorithms", help="comma-separated learners to run on every environment named")
    p.add_argument("--seeds", default="0..10")
    p.add_argument("--threshold", type=float, default=0.95)
    p.add_argument("--need", type=int, default=9, help="seeds that must reach the threshold")
    p.add_argument("--no-build", action="store_true")
    args = p.parse_args()

    binary = os.environ.get("CARROT_BIN", os.path.join(ROOT, "target", "release", "carrot"))
    if not args.no_build and "CARROT_BIN" not in os.environ:
        subprocess.run(["cargo", "build", "--release", "--locked", "-p", "carrot-cli"], cwd=ROOT, check=True)

    algorithms = args.algorithms.split(",") if args.algorithms else None
    if args.envs:
        runs = [(env, a) for env in args.envs for a in (algorithms or [None])]
    else:
        runs = [] if args.continuing else [(env, a) for env in ENVS for a in (algorithms or [None])]
        runs += [(env, a) for env in CONTINUING for a in (algorithms or LEARNERS)]

    rows, failed = [], []
    for env, algorithm in runs:
        started = time.monotonic()
        cmd = [binary, "learn", env, "--seeds", args.seeds, "--json", "--progress", "none"]
        if algorithm:
            cmd += ["--algorithm", algorithm]
            env = f"{env} [{algorithm}]"
        o = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        secs = time.monotonic() - started
        if o.returncode != 0:
            rows.append((env, [], 0, secs, "ERROR: " + o.stderr.strip().splitlines()[-1] if o.stderr else "ERROR"))
            failed.append(env)
            continue
        seeds = json.loads(o.stdout)["seeds"]
        ratios = [s["ratio"] for s in seeds]
        good = sum(1 for r in ratios if r is not None and r >= args.threshold)
        verdict = "PASS" if good >= args.need else "FAIL"
        if verdict == "FAIL":
            failed.append(env)
        rows.append((env, ratios, good, secs, verdict))

    width = max(len(r[0]) for r in rows)
    n = max((len(r[1]) for r in rows), default=0)
    print(f"carrot learn ENV --seeds {args.seeds} (no other flag): ratio to the optimum from the start")
    print(f"{'env':<{width}}  " + "  ".join(f"{'s' + str(i):>6}" for i in range(n)) + f"  {'>=' + str(args.threshold):>6}  {'secs':>7}  verdict")
    for env, ratios, good, secs, verdict in rows:
        cells = "  ".join("     -" if r is None else f"{r:6.3f}" for r in ratios)
        cells = cells.ljust(n * 8 - 2)
        print(f"{env:<{width}}  {cells}  {good:>3}/{len(ratios):<2}  {secs:7.1f}  {verdict}")
    if failed:
        print(f"\n{len(failed)} of {len(rows)} below {args.need} seeds at {args.threshold}: {', '.join(failed)}")
        sys.exit(1)
    print(f"\nall {len(rows)} at {args.threshold} or better in at least {args.need} seeds")


if __name__ == "__main__":
    main()
