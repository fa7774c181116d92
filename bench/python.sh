#!/usr/bin/env bash
# The Python package against the CLI and against plain Python: bash bench/python.sh [flags]
#
# Builds carrot-cli and the Python package in release (maturin, the workspace's target/), into
# the venv CI uses (target/py-venv, from python/requirements-test.txt; CI reinstalls its dev build
# over it), then runs bench/python_bench.py, which prints one table and writes it to
# target/bench/python.md. See docs/PERFORMANCE.md.
#   --episodes N        FrozenLake 8x8 episodes for the built-in comparison (default 200000)
#   --gym-episodes N    episodes on the Python Gymnasium environment (default 20000)
#   --grid-runs N       runs of the experiment grid, local against a 2-node Ray cluster (default 200; 0 skips)
#   --repeats N         runs per measurement, the median is reported (default 3)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/target/py-venv"
mkdir -p "$root/target/bench"

cargo build --release --locked -p carrot-cli >&2
if ! cmp -s python/requirements-test.txt "$venv/requirements-test.txt"; then
    rm -rf "$venv"
    "${PYTHON:-python3}" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r python/requirements-test.txt >&2
    cp python/requirements-test.txt "$venv/requirements-test.txt"
fi
PATH="$venv/bin:$PATH" CARGO_TARGET_DIR="$root/target" \
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-build-isolation \
    --force-reinstall --no-deps ./python >&2

exec "$venv/bin/python" bench/python_bench.py --carrot "$root/target/release/carrot" \
    --out "$root/target/bench/python.md" "$@"
