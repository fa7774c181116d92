"""carrot against its peers, side by side, on identical workloads, in one run.

Run through bench/run.sh (it builds carrot in release and makes the venv); see docs/PERFORMANCE.md.
Prints one ratio table (markdown) and writes it to OUT_DIR/results.md.
"""

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "peers"))
import qlearning_peers as qp  # noqa: E402
import vi_peers as vp  # noqa: E402

ALPHA, GAMMA, SEED = 0.1, 0.99, 0
EPSILON = "exp:1:0.999:0.01"  # max(0.01, 0.999^episode), as every peer computes it


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run(cmd, env=None):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env)
    return out.stdout, out.stderr


def median_row(samples):
    """samples: [(steps, seconds, mean_last)]; the run with the median steps/s."""
    samples = sorted(samples, key=lambda x: x[0] / x[1])
    return samples[len(samples) // 2], len(samples)


# ---------------------------------------------------------------------------------- Q-learning


def check_same_map(model, env_id):
    """carrot's exported FrozenLake is Gymnasium's, outcome for outcome (non-terminal states)."""
    import gymnasium as gym

    env = gym.make(env_id)
    P = env.unwrapped.P
    desc = env.unwrapped.desc.flatten()
    for s in range(model.S):
        if desc[s] in (b"H", b"G"):
            continue
        for a in range(model.A):
            ours = [(c, s2, r, d) for c, s2, r, d in model.outcomes[s][a]]
            theirs = P[s][a]
            assert len(ours) == len(theirs), (s, a)
            prev = 0.0
            for (c, s2, r, d), (p, t2, tr, td) in zip(ours, theirs):
                assert abs((c - prev) - p) < 1e-12 and s2 == t2 and r == tr and d == td, (s, a)
                prev = c
    env.close()


def carrot_learn(carrot, env_name, episodes, time_limit):
    cmd = [carrot, "learn", env_name, "--episodes", str(episodes), "--alpha", str(ALPHA),
           "--gamma", str(GAMMA), "--epsilon", EPSILON, "--time-limit", str(time_limit),
           "--seed", str(SEED), "--eval-episodes", "0", "--no-grade", "--progress", "none",
           # the peers run exactly these episodes: no covering pass after them
           "--cover-visits", "0", "--json"]
    t0 = time.perf_counter()
    out, _ = run(cmd)
    wall = time.perf_counter() - t0
    d = json.loads(out)
    return d["stats"]["steps"], d["seconds"], d["stats"]["mean_return_last_100"], wall


def qlearning_workload(a, name, env_name, gym_id, episodes, time_limit, cbin):
    log(f"== Q-learning on {env_name}: {episodes} episodes, time limit {time_limit}")
    path = os.path.join(a.out_dir, f"{env_name}.json")
    run([a.carrot, "export", env_name, "--format", "gymnasium-json", "--drop", "names,time-limit,discount", "--out", path])
    with open(path) as f:
        model = qp.Model(json.load(f))
    if gym_id:
        check_same_map(model, gym_id)
        log(f"   the exported model is Gymnasium's {gym_id}, outcome for outcome")
    binpath = os.path.join(a.out_dir, f"{env_name}.bin")
    model.write_binary(binpath)

    rows = []
    # carrot, the C loop and numba run in turn, repeat by repeat (A B C A B C ...), so that a
    # drift in the machine's speed during the workload reaches every system alike.
    runs, c_samples, numba_samples = [], [], []
    numba_error = None
    for _ in range(a.repeats):
        runs.append(carrot_learn(a.carrot, env_name, episodes, time_limit))
        if cbin:
            out, _ = run([cbin, binpath, str(episodes), str(time_limit), str(ALPHA), str(GAMMA),
                          str(SEED + 1)])
            st, sc, rt = out.split()
            c_samples.append((int(st), float(sc), float(rt)))
        if numba_error is None:
            try:
                numba_samples.append(qp.numba_loop(model, episodes, time_limit, ALPHA, GAMMA, SEED))
            except Exception as e:  # noqa: BLE001 - a peer that cannot run is reported, not fatal
                numba_error = e
    # carrot: its own learning timer (the loop only, as for the peers) and the whole CLI's wall time
    (steps, secs, ret), n = median_row([r[:3] for r in runs])
    rows.append(("carrot learn (learning loop)", steps, secs, ret, n))
    walls = sorted(runs, key=lambda r: r[3])
    w = walls[len(walls) // 2]
    rows.append(("carrot learn (whole CLI, wall)", w[0], w[3], w[2], n))
    log(f"   carrot: {steps / secs / 1e6:.2f} M steps/s")
    if c_samples:
        (st, sc, rt), n = median_row(c_samples)
        rows.append(("naive C loop (gcc -O2)", st, sc, rt, n))
        log(f"   C: {st / sc / 1e6:.2f} M steps/s")
    if numba_error is not None:
        a.notes.append(f"numba did not run on {env_name}: {numba_error!r}")
    elif numba_samples:
        (st, sc, rt), n = median_row(numba_samples)
        rows.append(("numba (njit over the exported arrays)", st, sc, rt, n))
        log(f"   numba: {st / sc / 1e6:.2f} M steps/s")

    samples = [qp.pure_python(model, episodes, time_limit, ALPHA, GAMMA, SEED)
               for _ in range(min(a.repeats, 3))]
    (st, sc, rt), n = median_row(samples)
    rows.append(("pure Python (lists, tuples, locals)", st, sc, rt, n))
    log(f"   pure Python: {st / sc / 1e6:.2f} M steps/s")

    if gym_id:
        st, sc, rt = qp.gymnasium_loop(gym_id, episodes, ALPHA, GAMMA, SEED)
        rows.append((f"Gymnasium {gym_id} + numpy loop", st, sc, rt, 1))
        log(f"   Gymnasium: {st / sc / 1e6:.3f} M steps/s")

    carrot_rate = rows[0][1] / rows[0][2]
    lines = []
    for system, st, sc, rt, n in rows:
        rate = st / sc
        if system.startswith("carrot"):
            ratio = "1" if "loop" in system else "n/a (start-up included)"
        else:
            ratio = f"{carrot_rate / rate:.2f}x"
        lines.append(f"| {name} | {system} | {n} | {st:,} | {rate / 1e6:.3f} | {1e9 / rate:.1f} "
                     f"| {rt:.3f} | {ratio} |")
    return lines


def scale_workload(a):
    """Q-learning at scale: one seed on one thread against 8 seeds on 2 threads, on a random model
    too big for the caches, in the same run. carrot only: the ratio is carrot's own."""
    env = f"random:states={a.scale_states}"
    log(f"== Q-learning at scale on {env}: {a.scale_episodes} episodes per seed, time limit 1000")
    base = [a.carrot, "learn", env, "--episodes", str(a.scale_episodes), "--alpha", str(ALPHA),
            "--gamma", str(GAMMA), "--epsilon", EPSILON, "--time-limit", "1000", "--eval-episodes",
            "0", "--no-grade", "--progress", "none", "--cover-visits", "0", "--json"]
    out, _ = run(base + ["--seed", str(SEED), "--threads", "1"])
    d = json.loads(out)
    one = (d["stats"]["steps"], d["seconds"])
    out, _ = run(base + ["--seeds", "0..8", "--threads", "2"])
    d = json.loads(out)
    many = (d["steps"], d["seconds"])
    rate1 = one[0] / one[1]
    rows = [("1 seed", 1, one), ("8 seeds (--seeds 0..8)", 2, many)]
    lines = []
    for label, threads, (st, sc) in rows:
        lines.append(f"| {label} | {threads} | {st:,} | {sc:.2f} | {st / sc / 1e6:.3f} "
                     f"| {st / sc / rate1:.2f}x |")
    log(f"   1 seed {rate1 / 1e6:.2f} M steps/s; 8 seeds on 2 threads "
        f"{many[0] / many[1] / 1e6:.2f} M steps/s in all")
    return lines


# ---------------------------------------------------------------------------- value iteration


def carrot_solve(carrot, npz, threads, sweeps, values=None):
    cmd = [carrot, "solve", npz, "--method", "vi", "--progress", "none"]
    if sweeps:
        cmd += ["--max-iterations", str(sweeps), "--allow-unconverged"]
    if values:
        cmd += ["--values", values]
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    t0 = time.perf_counter()
    out, err = run(cmd, env=env)
    wall = time.perf_counter() - t0
    text = out + err
    n = re.search(r"\((\d+) sweeps\)|in (\d+) sweeps|(\d+) sweeps", text)
    s = re.search(r" in ([0-9.]+) s\b", text)
    if not n or not s:
        raise RuntimeError(f"cannot read sweeps and time from carrot solve's report:\n{text}")
    k = int(next(g for g in n.groups() if g))
    return k, float(s.group(1)), wall


def vi_workload(a):
    S = 1_000_000 if a.big else 100_000
    npz = os.path.join(a.out_dir, f"random-{S}.npz")
    if not os.path.exists(npz):
        run([a.carrot, "generate", "random", "--states", str(S), "--actions", "4",
             "--successors", "6", "--seed", "1", "--out", npz])
    K = a.sweeps
    log(f"== value iteration on {npz}: {S} states x 4 actions x 6 successors, {K} sweeps each")
    m = vp.load(npz)
    rows = []  # (system, threads, sweeps, seconds per sweep, note)
    carrot_ms = {}
    vpath = os.path.join(a.out_dir, "carrot-v.npy")
    for threads in (1, 2):
        runs = [carrot_solve(a.carrot, npz, threads, K, vpath) for _ in range(a.vi_repeats)]
        per = sorted(r[1] / r[0] for r in runs)
        carrot_ms[threads] = per[len(per) // 2]
        rows.append(("carrot solve --method vi", threads, runs[0][0], carrot_ms[threads],
                     f"median of {len(runs)} runs (mean per sweep of each)"))
        log(f"   carrot, {threads} thread(s): {carrot_ms[threads] * 1e3:.2f} ms/sweep")
    v_carrot = np.load(vpath)

    for dtype, label in ((np.float64, "f64"), (np.float32, "f32")):
        k, per, V = vp.scipy_csr(m, K, dtype)
        diff = float(np.max(np.abs(V.astype(np.float64) - v_carrot)))
        rows.append((f"scipy CSR mat-vec, {label}", 1, k, per,
                     f"median sweep; max |V - V_carrot| = {diff:.1e}"))
        log(f"   scipy {label}: {per * 1e3:.2f} ms/sweep (max |V - V_carrot| {diff:.1e})")

    try:
        import mdptoolbox  # noqa: F401

        k, per, V = vp.pymdptoolbox(m, K)
        diff = float(np.max(np.abs(V - v_carrot)))
        rows.append(("pymdptoolbox ValueIteration (bound skipped)", 1, k, per,
                     f"mean sweep; max |V - V_carrot| = {diff:.1e}"))
        log(f"   pymdptoolbox: {per * 1e3:.2f} ms/sweep")
    except ImportError:
        a.notes.append("pymdptoolbox is not installed (bench/requirements-optional.txt failed)")
    except Exception as e:  # noqa: BLE001 - a peer that cannot run is reported, not fatal
        a.notes.append(f"pymdptoolbox did not run: {e!r}")

    lines = []
    for system, threads, k, per, note in rows:
        r1 = per / carrot_ms[1]
        r2 = per / carrot_ms[2]
        lines.append(f"| {system} | {threads} | {k} | {per * 1e3:.2f} | {r1:.2f}x | {r2:.2f}x "
                     f"| {note} |")

    # the whole solve to carrot's documented guarantee (default tolerance), on 2 threads
    k, secs, wall = carrot_solve(a.carrot, npz, 2, None)
    a.notes.append(f"carrot solve {os.path.basename(npz)} --method vi to its default tolerance on "
                   f"2 threads: {k} sweeps, {secs:.2f} s solving, {wall:.2f} s wall for the "
                   f"whole command")
    log(f"   carrot full solve: {k} sweeps, {secs:.2f} s")
    # the library's span rule (SpanValueIteration, the same guarantee), build, solve and extract included
    if a.span_solve:
        env = dict(os.environ, RAYON_NUM_THREADS="2")
        t0 = time.perf_counter()
        out, _ = run([a.span_solve, str(S), "1"], env=env)
        wall = time.perf_counter() - t0
        d = json.loads(out)
        a.notes.append(f"carrot library, SpanValueIteration (the span rule, the same guarantee "
                       f"||V - V*|| < eps/2) on the same model, 2 threads: {d['sweeps']} sweeps, "
                       f"{d['solve_seconds']:.2f} s solving (Q* and the policy included), "
                       f"{d['build_seconds']:.2f} s building the model, {wall:.2f} s wall")
        log(f"   carrot span rule: {d['sweeps']} sweeps, {d['solve_seconds']:.2f} s")
    return S, K, lines


DRONE = "drone:preset=medium,max_transitions=40000000"


def drone_vi_workload(a):
    """Value iteration on the drone's medium city (a model with locality and terminating
    outcomes), carrot only; and the peak memory of building its model (`carrot check`)."""
    K = a.drone_sweeps
    log(f"== value iteration on {DRONE}, {K} sweeps")
    check = os.path.join(a.out_dir, "drone-check.time")
    t0 = time.perf_counter()
    out, _ = run(["/usr/bin/time", "-f", "%M", "-o", check, a.carrot, "check", DRONE])
    wall = time.perf_counter() - t0
    with open(check) as f:
        peak_kb = int(f.read().split()[-1])
    transitions = int(re.search(r"transitions\s+(\d+)", out).group(1))
    states = int(re.search(r"states\s+(\d+)", out).group(1))
    a.notes.append(f"`carrot check {DRONE}` (builds and validates the model: {states:,} states, "
                   f"{transitions:,} transitions): peak {peak_kb / 1024:.0f} MiB, {wall:.1f} s wall")
    lines = []
    for threads in (1, 2):
        runs = [carrot_solve(a.carrot, DRONE, threads, K) for _ in range(a.vi_repeats)]
        per = sorted(r[1] / r[0] for r in runs)[len(runs) // 2]
        lines.append(f"| carrot solve --method vi, drone medium | {threads} | {runs[0][0]} "
                     f"| {per * 1e3:.2f} | {transitions / per / 1e6:.0f} |")
        log(f"   carrot, drone medium, {threads} thread(s): {per * 1e3:.2f} ms/sweep")
    return states, transitions, lines


# ------------------------------------------------------------------------------------- main


def machine():
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return cpu, os.cpu_count()


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--carrot", required=True)
    p.add_argument("--out-dir", required=True)
    p.add_argument("--big", action="store_true", help="value iteration at 1M states, not 100k")
    p.add_argument("--fl-episodes", type=int, default=50_000)
    p.add_argument("--dg-episodes", type=int, default=500_000)
    p.add_argument("--taxi-episodes", type=int, default=20_000, help="0 leaves Taxi out")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--vi-repeats", type=int, default=3)
    p.add_argument("--sweeps", type=int, default=50)
    p.add_argument("--drone-sweeps", type=int, default=10,
                   help="value-iteration sweeps on the drone's medium city (0 leaves it out)")
    p.add_argument("--scale-states", type=int, default=1_000_000,
                   help="states of the random model for Q-learning at scale (0 leaves it out)")
    p.add_argument("--scale-episodes", type=int, default=300, help="episodes per seed at scale")
    p.add_argument("--no-c", action="store_true")
    p.add_argument("--span-solve", help="the span_solve example binary (bench/run.sh builds it)")
    a = p.parse_args()
    a.notes = []
    os.makedirs(a.out_dir, exist_ok=True)
    t_start = time.perf_counter()

    cbin = None
    if not a.no_c:
        cc = shutil.which("gcc") or shutil.which("cc")
        if cc:
            cbin = os.path.join(a.out_dir, "qlearning-c")
            src = os.path.join(os.path.dirname(os.path.abspath(__file__)), "peers", "qlearning.c")
            run([cc, "-O2", "-o", cbin, src, "-lm"])
        else:
            a.notes.append("no C compiler found: the naive C loop did not run")

    ql = []
    ql += qlearning_workload(a, "FrozenLake 8x8 slippery", "FrozenLake8x8-v1",
                             "FrozenLake8x8-v1", a.fl_episodes, 200, cbin)
    ql += qlearning_workload(a, "delivery-grid (short episodes)", "delivery-grid", None,
                             a.dg_episodes, 1000, cbin)
    if a.taxi_episodes > 0:
        ql += qlearning_workload(a, "Taxi-v3", "Taxi-v3", None, a.taxi_episodes, 200, cbin)
    scale = scale_workload(a) if a.scale_states > 0 else []
    S, K, vi = vi_workload(a)
    drone = drone_vi_workload(a) if a.drone_sweeps > 0 else None

    import numba
    import scipy
    import gymnasium

    cpu, ncpu = machine()
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    versions = (f"Python {platform.python_version()}, numpy {np.__version__}, numba "
                f"{numba.__version__}, scipy {scipy.__version__}, gymnasium {gymnasium.__version__}")
    try:
        from importlib.metadata import version

        versions += f", pymdptoolbox {version('pymdptoolbox')}"
    except Exception:  # noqa: BLE001
        pass
    cc_version = ""
    if cbin:
        cc_version = subprocess.run(["gcc", "--version"], capture_output=True,
                                    text=True).stdout.splitlines()[0]
    out = [
        f"Measured {now} on {cpu}, {ncpu} logical CPUs; {versions}; {cc_version}.",
        "",
        f"**Q-learning**, one thread: alpha {ALPHA}, gamma {GAMMA}, "
        "epsilon max(0.01, 0.999^episode), ties at random. "
        "carrot, the C loop and numba run in turn, repeat by repeat; each row is the median run "
        "by steps/s; seconds are the learning loop's (no start-up, no compile), except the "
        "wall-time row. carrot ÷ peer > 1 means carrot is faster.",
        "",
        "| workload | system | runs | steps | M steps/s | ns/step | mean return, last 100 "
        "| carrot ÷ peer |",
        "|---|---|---|---|---|---|---|---|",
        *ql,
        "",
        *([f"**Q-learning at scale**, random MDP {a.scale_states:,} states x 4 actions x 6 "
           f"successors, {a.scale_episodes} episodes of 1000 steps per seed, the same flags. "
           "Seconds: one seed's learning loop; for 8 seeds, the wall time of all of them "
           "together. The last column is total steps/s over one seed's.",
           "",
           "| run | threads | steps | seconds | M steps/s in all | ÷ one seed |",
           "|---|---|---|---|---|---|",
           *scale, ""] if scale else []),
        f"**Value iteration**, random MDP {S:,} states x 4 actions x 6 successors "
        f"(seed 1), {K} Jacobi sweeps from V = 0; per sweep. "
        "carrot ÷ peer = the peer's time over carrot's.",
        "",
        "| system | threads | sweeps | ms/sweep | carrot 1 thread ÷ peer | carrot 2 threads ÷ peer "
        "| note |",
        "|---|---|---|---|---|---|---|",
        *vi,
        *(["", f"**Value iteration on the drone's medium city** (`{DRONE}`: {drone[0]:,} states x 7 "
           f"actions, {drone[1]:,} transitions), {a.drone_sweeps} Jacobi sweeps from V = 0, per "
           "sweep (carrot only: its terminating outcomes are not a plain mat-vec); median of "
           f"{a.vi_repeats} runs.", "",
           "| system | threads | sweeps | ms/sweep | M transitions/s |", "|---|---|---|---|---|",
           *drone[2]] if drone else []),
    ]
    a.notes.append(f"the whole harness took {time.perf_counter() - t_start:.0f} s")
    out += ["", "Notes:", *[f"- {n}" for n in a.notes]]
    text = "\n".join(out) + "\n"
    with open(os.path.join(a.out_dir, "results.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
