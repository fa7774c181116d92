"""Experiment grids (``carrot compare``), run locally or as Ray tasks.

A grid is an EXPERIMENT.toml file (``examples/experiments/delivery.toml``)
or the same keys as a dict::

    grid = {"envs": ["delivery-grid"], "seeds": "0..5", "episodes": 300,
            "config": [{"algorithm": "q-learning", "alpha": [0.1, 0.5]}]}
    result = carrot.experiments.run(grid, backend="ray", out="results")
    print(result["summary"])

Every run writes the files ``carrot compare`` writes for it (under
``out/runs/ENV/CONFIG/``: the Q-table and the metrics, each written
atomically), so a run's result is the same bytes on any backend, and a rerun
into the same ``out`` skips the runs whose files are there (it resumes).
The summary (``summary.csv``, ``curves.csv`` and the ranking) is made from
those files at the end, as ``carrot compare`` makes it.
"""

import json
import os
import sys
import time

from . import _carrot

__all__ = ["run", "load"]


def load(grid):
    """``(experiment, payload)`` of a grid: a path to a TOML file, TOML text, or a dict.

    The payload is what a remote worker needs to rebuild the experiment
    (plain strings, so it pickles small).
    """
    if isinstance(grid, dict):
        # relative model paths are the caller's, wherever the runs execute
        text, base = json.dumps(grid), os.getcwd()
        return _carrot.Experiment.from_json(text, base), ("json", text, "experiment", base)
    path = os.fspath(grid)
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            text = f.read()
        base = os.path.dirname(os.path.abspath(path))
        name = os.path.splitext(os.path.basename(path))[0]
        return _carrot.Experiment.from_toml(text, name, base), ("toml", text, name, base)
    raise FileNotFoundError("no experiment file %s (pass a path to an EXPERIMENT.toml or a dict)" % path)


def _rebuild(payload):
    kind, text, name, base = payload
    if kind == "json":
        return _carrot.Experiment.from_json(text, base)
    return _carrot.Experiment.from_toml(text, name, base)


def _run_remote(payload, index, out):
    """One run, on whatever process executes it (a Ray worker)."""
    return _rebuild(payload).run_one(index, out)


class _Progress:
    """One progress bar over all runs, on stderr."""

    def __init__(self, total, done, enabled):
        self.total, self.done, self.enabled = total, done, enabled and total > 0
        self.started = time.monotonic()
        self._draw()

    def tick(self):
        self.done += 1
        self._draw()

    def _draw(self):
        if not self.enabled:
            return
        width = 30
        filled = width * self.done // self.total
        secs = time.monotonic() - self.started
        sys.stderr.write("\r[%s%s] %d/%d runs  %.1fs" % ("#" * filled, "." * (width - filled), self.done, self.total, secs))
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _ray():
    try:
        import ray
    except ImportError:
        raise ImportError(
            'backend="ray" needs Ray: pip install "./python[ray]" (or pip install "ray[default,tune]")'
        ) from None
    return ray


def run(grid, backend="local", out=None, max_retries=3, progress=True, address=None, workers=None):
    """Run an experiment grid: learners x hyperparameters x seeds x environments.

    * ``grid``: the path of an EXPERIMENT.toml (``carrot compare``'s file)
      or a dict of the same keys.
    * ``backend``: ``"local"`` (a thread per core, as ``carrot compare``)
      or ``"ray"``: one Ray task per run on the cluster ``ray.init`` is
      connected to (``address``: passed to ``ray.init`` when Ray is not
      initialised yet; default ``"auto"`` if a cluster is running, else a
      local one). Ray is an optional extra: ``pip install "./python[ray]"``.
    * ``out``: the results directory [default: the file's name +
      ``-results``, as ``carrot compare``; ``NAME-results`` for a dict].
      Runs whose files are already there are not run again.
    * ``max_retries``: how often Ray resubmits a run whose worker died or
      was lost (a killed process, a lost node); a run that raises is not
      retried (the same seed would raise again).
    * ``progress``: one progress bar over all runs on stderr, advanced as
      each result comes back.
    * ``workers``: threads of the local backend [default: the cores].

    Returns a dict: ``out``, ``runs`` (how many the grid has), ``ran``,
    ``resumed`` (found finished), ``summary`` (the ranking as ``carrot
    compare`` prints it; also written to ``out/summary.csv`` and
    ``out/curves.csv``).
    """
    experiment, payload = load(grid)
    if out is None:
        if payload[0] == "toml":
            out = os.path.join(payload[3], payload[2] + "-results")
        else:
            out = experiment.name + "-results"
    out = os.path.abspath(os.fspath(out))
    os.makedirs(out, exist_ok=True)
    runs = experiment.runs()
    todo = [r["index"] for r in runs if not experiment.finished(r["index"], out)]
    bar = _Progress(len(runs), len(runs) - len(todo), progress)
    if backend == "local":
        _run_local(experiment, todo, out, bar, workers)
    elif backend == "ray":
        _run_ray(payload, todo, out, bar, max_retries, address)
    else:
        raise ValueError('backend must be "local" or "ray", found %r' % (backend,))
    summary = experiment.summarize(out)
    return {"out": out, "runs": len(runs), "ran": len(todo), "resumed": len(runs) - len(todo), "summary": summary}


def _run_local(experiment, todo, out, bar, workers):
    from concurrent.futures import ThreadPoolExecutor, as_completed

    # run_one releases the GIL: the threads run in parallel
    pool = ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1)
    futures = [pool.submit(experiment.run_one, i, out) for i in todo]
    try:
        for f in as_completed(futures):
            f.result()
            bar.tick()
    except BaseException:
        # Ctrl-C or a failed run: nothing more starts; the runs under way finish
        # and keep their files, as carrot compare keeps the runs that finished
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _run_ray(payload, todo, out, bar, max_retries, address):
    ray = _ray()
    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False)  # None: $RAY_ADDRESS, else a local cluster
    task = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=False)(_run_remote)
    pending = [task.remote(payload, i, out) for i in todo]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            ray.get(done)
            bar.tick()
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
