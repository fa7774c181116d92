"""The Python package's speed, measured in one run (bench/python.sh runs it).

1. carrot.learn on a built-in (FrozenLake8x8-v1, Q-learning, its recipe)
   against `carrot learn` on the same seed: steps per second of learning
   (each side's own `seconds`, the learning loop alone), and wall time.
2. A Python Gymnasium environment (gymnasium.make("FrozenLake-v1"), its
   wrappers included): the environment's own cost per step (a loop that
   only steps it), a plain Python Q-learning loop over it, and carrot.learn
   over it. Overhead per step = time per step - the environment's cost.
3. An experiment grid of N runs, local (threads) against Ray on a 2-node
   loopback cluster (one CPU each): wall time, and the run files compared
   byte for byte.
"""

import argparse
import json
import os
import pathlib
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time

import gymnasium
import numpy as np

import carrot


def builtin(args):
    env, n = "FrozenLake8x8-v1", args.episodes

    def cli():
        out = subprocess.run(
            [args.carrot, "learn", env, "--episodes", str(n), "--seed", "1", "--eval-episodes", "0",
             "--no-grade", "--cover-visits", "0", "--json"], check=True, capture_output=True, text=True).stdout
        j = json.loads(out)
        return j["stats"]["steps"] / j["seconds"]

    def py():
        s = carrot.learn(env, episodes=n, seed=1, eval_episodes=0, no_grade=True, cover_visits=0).summary
        return s["stats"]["steps"] / s["seconds"]

    def py_wall():
        t = time.perf_counter()
        s = carrot.learn(env, episodes=n, seed=1, eval_episodes=0, no_grade=True, cover_visits=0).summary
        return s["stats"]["steps"] / (time.perf_counter() - t)

    # interleaved, so that both sides see the same load on a shared machine
    runs = [(cli(), py(), py_wall()) for _ in range(args.repeats)]
    return {k: statistics.median(r[i] for r in runs) for i, k in enumerate(("cli", "python", "python_wall"))}


def env_only(env, steps, seed):
    rng = np.random.default_rng(seed)
    actions = rng.integers(0, env.action_space.n, size=steps)
    env.reset(seed=seed)
    t = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(int(a))
        if term or trunc:
            env.reset()
    return (time.perf_counter() - t) / steps


def python_q_learning(env, episodes, seed, alpha=0.1, gamma=0.99, eps=0.1):
    """The plain loop a user would write: epsilon-greedy Q-learning over a numpy table."""
    rng = np.random.default_rng(seed)
    q = np.zeros((env.observation_space.n, env.action_space.n))
    steps = 0
    t = time.perf_counter()
    s, _ = env.reset(seed=seed)
    for _ in range(episodes):
        done = False
        while not done:
            a = int(rng.integers(4)) if rng.random() < eps else int(q[s].argmax())
            s2, r, term, trunc, _ = env.step(a)
            target = r if term else r + gamma * q[s2].max()
            q[s, a] += alpha * (target - q[s, a])
            s, done = s2, term or trunc
            steps += 1
        s, _ = env.reset()
    return (time.perf_counter() - t) / steps, steps


def gym_overhead(args):
    env = gymnasium.make("FrozenLake-v1")
    n = args.gym_episodes

    def ours():
        t = time.perf_counter()
        s = carrot.learn(env, episodes=n, seed=1, eval_episodes=0, epsilon="const:0.1", alpha=0.1).summary
        return (time.perf_counter() - t) / s["stats"]["steps"]

    runs = [(env_only(env, 200_000, 1), python_q_learning(env, n, 1)[0], ours()) for _ in range(args.repeats)]
    return {k: statistics.median(r[i] for r in runs) for i, k in enumerate(("env", "python", "carrot"))}


GRID_CONFIGS = [
    {"algorithm": "q-learning", "alpha": [0.1, 0.5]},
    {"algorithm": ["sarsa", "expected-sarsa", "double-q"], "epsilon": "const:0.1", "alpha": 0.5},
]


def grid_of(runs):
    configs = 5
    envs = ["delivery-grid", "FrozenLake-v1"]
    seeds = max(1, runs // (configs * len(envs)))
    return {"envs": envs, "seeds": "0..%d" % seeds, "episodes": 2000, "config": GRID_CONFIGS}


def files_of(out):
    out = pathlib.Path(out)
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted((out / "runs").rglob("*")) if p.is_file()}


def ray_grid(args):
    import ray

    grid = grid_of(args.grid_runs)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="carrot-bench-"))
    t = time.perf_counter()
    local = carrot.experiments.run(grid, out=tmp / "local", progress=False, workers=2)
    t_local = time.perf_counter() - t

    os.environ["RAY_AUTH_MODE"] = "disabled"
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    ray_bin = os.path.join(os.path.dirname(sys.executable), "ray")
    common = ["--num-cpus=1", "--block", "--disable-usage-stats", "--node-ip-address=127.0.0.1"]
    log = open(tmp / "ray.log", "w")
    nodes = [subprocess.Popen([ray_bin, "start", "--head", "--port=%d" % port, "--include-dashboard=false", *common],
                              stdout=log, stderr=subprocess.STDOUT)]
    address = "127.0.0.1:%d" % port
    try:
        while subprocess.run([ray_bin, "status", "--address", address], capture_output=True).returncode != 0:
            time.sleep(0.5)
        nodes.append(subprocess.Popen([ray_bin, "start", "--address=" + address, *common], stdout=log,
                                      stderr=subprocess.STDOUT))
        ray.init(address=address, log_to_driver=False)
        while len([n for n in ray.nodes() if n["Alive"]]) < 2:
            time.sleep(0.5)
        ray.get(ray.remote(lambda: 1).remote())  # workers up before the clock starts
        t = time.perf_counter()
        remote = carrot.experiments.run(grid, backend="ray", out=tmp / "ray", progress=False)
        t_ray = time.perf_counter() - t
        same = files_of(remote["out"]) == files_of(local["out"])
    finally:
        if ray.is_initialized():
            ray.shutdown()
        for p in reversed(nodes):
            p.send_signal(signal.SIGTERM)
        for p in reversed(nodes):
            p.wait(timeout=60)
        record = pathlib.Path("/tmp/ray/ray_current_cluster")
        if record.exists() and record.read_text().strip().endswith(":%d" % port):
            record.unlink()
        shutil.rmtree(tmp, ignore_errors=True)
    return {"runs": local["runs"], "local": t_local, "ray": t_ray, "identical": same}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--carrot", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--episodes", type=int, default=200_000)
    ap.add_argument("--gym-episodes", type=int, default=20_000)
    ap.add_argument("--grid-runs", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    lines = ["| measurement | value |", "|---|---|"]
    b = builtin(args)
    lines += [
        "| FrozenLake8x8-v1 Q-learning, `carrot learn`, steps/s | %.3g |" % b["cli"],
        "| the same, `carrot.learn`, steps/s (learning loop) | %.3g (%.2fx the CLI) |" % (b["python"], b["python"] / b["cli"]),
        "| the same, `carrot.learn`, steps/s (wall, call to return) | %.3g (%.2fx the CLI) |" % (b["python_wall"], b["python_wall"] / b["cli"]),
    ]
    g = gym_overhead(args)
    ours, theirs = g["carrot"] - g["env"], g["python"] - g["env"]
    lines += [
        "| Gymnasium FrozenLake-v1: the env's own step (with reset), us/step | %.2f |" % (g["env"] * 1e6),
        "| plain Python Q-learning over it, us/step (overhead) | %.2f (%.2f) |" % (g["python"] * 1e6, theirs * 1e6),
        "| `carrot.learn` over it, us/step (overhead) | %.2f (%.2f) |" % (g["carrot"] * 1e6, ours * 1e6),
        "| carrot's overhead / the env's step | %.3f |" % (ours / g["env"]),
    ]
    if args.grid_runs:
        r = ray_grid(args)
        lines += [
            "| grid of %d runs, local (2 threads), s | %.1f |" % (r["runs"], r["local"]),
            "| the same on a 2-node Ray cluster (1 CPU each), s | %.1f (%.2fx local) |" % (r["ray"], r["ray"] / r["local"]),
            "| Ray's run files identical to local | %s |" % ("yes" if r["identical"] else "NO"),
        ]
    table = "\n".join(lines) + "\n"
    pathlib.Path(args.out).write_text(table)
    print(table)


if __name__ == "__main__":
    main()
