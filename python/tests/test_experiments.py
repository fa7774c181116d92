"""Experiment grids: local and Ray backends give the same bytes; reruns resume; a killed worker is survived."""

import os
import pathlib
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

import psutil
import pytest

import carrot
from conftest import ROOT

GRID = {
    "envs": ["delivery-grid", "FrozenLake-v1"],
    "seeds": "0..3",
    "episodes": 300,
    "config": [
        {"algorithm": "q-learning", "alpha": [0.1, 0.5]},
        {"algorithm": "sarsa", "epsilon": "const:0.1", "alpha": 0.5},
    ],
}


def files_of(out):
    out = pathlib.Path(out)
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted((out / "runs").rglob("*")) if p.is_file()}


def test_a_local_grid_writes_the_bytes_carrot_compare_writes(tmp_path, carrot_bin):
    toml = ROOT / "examples" / "experiments" / "delivery.toml"
    ours = carrot.experiments.run(str(toml), out=tmp_path / "ours", progress=False)
    subprocess.run([carrot_bin, "compare", str(toml), "--out", str(tmp_path / "theirs")], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert ours["runs"] == ours["ran"] == 20
    theirs = files_of(tmp_path / "theirs")
    assert files_of(ours["out"]) == theirs and len(theirs) == 40
    for name in ("summary.csv", "curves.csv"):
        assert (tmp_path / "ours" / name).read_bytes() == (tmp_path / "theirs" / name).read_bytes()


def test_a_rerun_resumes_from_the_finished_runs_files(tmp_path):
    first = carrot.experiments.run(GRID, out=tmp_path / "r", progress=False)
    before = files_of(first["out"])
    victim = sorted(k for k in before if k.endswith(".csv") and "metrics" in k)[0]
    os.remove(tmp_path / "r" / victim)
    again = carrot.experiments.run(GRID, out=tmp_path / "r", progress=False)
    assert (again["ran"], again["resumed"]) == (1, first["runs"] - 1)
    assert files_of(again["out"]) == before


def test_ray_missing_says_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ImportError, match=r'pip install "\./python\[ray\]"'):
        carrot.experiments.run(GRID, backend="ray", out=tmp_path / "x", progress=False)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def ray_cluster(tmp_path_factory):
    """A two-node Ray cluster on loopback: `ray start --head` plus one worker node,
    each a foreground process (--block) this fixture stops by its id."""
    import ray

    port = free_port()
    ray_bin = os.path.join(os.path.dirname(sys.executable), "ray")
    common = ["--num-cpus=1", "--block", "--disable-usage-stats", "--node-ip-address=127.0.0.1"]
    # a throwaway cluster on this machine: no token authentication (Ray's
    # default depends on files left by earlier clusters), the same for every
    # process of the test
    os.environ["RAY_AUTH_MODE"] = "disabled"
    env = dict(os.environ)
    logs = tmp_path_factory.mktemp("ray")
    head = subprocess.Popen([ray_bin, "start", "--head", "--port=%d" % port, "--include-dashboard=false", *common],
                            stdout=open(logs / "head.log", "w"), stderr=subprocess.STDOUT, env=env)
    address = "127.0.0.1:%d" % port
    nodes = [head]
    try:
        deadline = time.monotonic() + 60
        while True:
            probe = subprocess.run([ray_bin, "status", "--address", address], capture_output=True)
            if probe.returncode == 0:
                break
            assert time.monotonic() < deadline, "the Ray head did not come up: %s" % (logs / "head.log").read_text()
            time.sleep(0.5)
        nodes.append(subprocess.Popen([ray_bin, "start", "--address=" + address, *common],
                                      stdout=open(logs / "worker.log", "w"), stderr=subprocess.STDOUT, env=env))
        ray.init(address=address, log_to_driver=False)
        deadline = time.monotonic() + 60
        while len([n for n in ray.nodes() if n["Alive"]]) < 2:
            assert time.monotonic() < deadline, "the worker node did not join"
            time.sleep(0.5)
        yield address
    finally:
        if ray.is_initialized():
            ray.shutdown()
        for p in reversed(nodes):
            p.send_signal(signal.SIGTERM)
        for p in reversed(nodes):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
        # `ray start` records the cluster for later ray.init() calls to join;
        # a cluster stopped by signal leaves the record behind
        record = pathlib.Path("/tmp/ray/ray_current_cluster")
        if record.exists() and record.read_text().strip().endswith(":%d" % port):
            record.unlink()


def running_tasks():
    """Worker processes executing a run right now (their title is ray::_run_remote)."""
    found = []
    for p in psutil.process_iter(["cmdline"]):
        cmd = " ".join(p.info["cmdline"] or [])
        if cmd.startswith("ray::_run_remote"):
            found.append(p)
    return found


def test_the_ray_backend_gives_the_local_bytes_and_survives_a_killed_worker(tmp_path, ray_cluster, monkeypatch):
    # a model file by a path relative to the caller's directory, wherever the workers run
    monkeypatch.chdir(ROOT)
    grid = dict(GRID, episodes=3000, envs=GRID["envs"] + ["examples/chain.toml"])
    local = carrot.experiments.run(grid, out=tmp_path / "local", progress=False)
    killed = []

    def kill_one():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for p in running_tasks():
                p.kill()
                killed.append(p.pid)
                break
            time.sleep(0.05)

    killer = threading.Thread(target=kill_one)
    killer.start()
    remote = carrot.experiments.run(grid, backend="ray", out=tmp_path / "ray", progress=False)
    killer.join()
    assert killed, "no worker was caught running a task: the test proved nothing"
    assert remote["ran"] == local["ran"] == local["runs"] == 27
    assert files_of(remote["out"]) == files_of(local["out"])
    assert remote["summary"] == local["summary"]


def test_a_model_passes_to_a_ray_task_and_back_unchanged(ray_cluster):
    import ray

    import numpy as np

    # a model made in this process, from arrays: only its pickled state can carry it
    P = np.array([[[0.5, 0.5], [0.8, 0.2]], [[0.0, 1.0], [0.1, 0.9]]])
    model = carrot.Mdp.from_arrays(P, np.array([[5.0, 10.0], [-1.0, 2.0]]), 0.96, name="small")
    def start_value_on_a_worker(m):  # nested: Ray sends it by value, not by this module's name
        import carrot as c

        return c.solve(m)["start_value"], m

    task = ray.remote(max_retries=0)(start_value_on_a_worker)
    value, back = ray.get(task.remote(model), timeout=120)
    assert value == carrot.solve(model)["start_value"]
    assert back == model and back.spec == "small"
