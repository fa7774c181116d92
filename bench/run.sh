#!/usr/bin/env bash
# carrot against its peers, side by side: bash bench/run.sh [--big] [harness flags]
#
# Builds carrot in release, makes a venv in target/bench-venv from bench/requirements.txt (and
# bench/requirements-optional.txt when it installs), then runs bench/harness.py, which prints one
# ratio table and writes it to target/bench/results.md. See docs/PERFORMANCE.md.
#   --big               value iteration at 1M states instead of 100k
#   --fl-episodes N     FrozenLake 8x8 episodes (default 50000)
#   --dg-episodes N     delivery-grid episodes (default 500000)
#   --taxi-episodes N   Taxi-v3 episodes, time limit 200 (default 20000; 0 leaves it out)
#   --scale-states N    states of the random model for Q-learning at scale, 1 seed against 8 (default 1000000; 0 leaves it out)
#   --scale-episodes N  episodes per seed at scale (default 300)
#   --repeats N         runs per Q-learning system, the median is reported (default 5)
#   --sweeps N          value-iteration sweeps per system (default 50)
#   --drone-sweeps N    value-iteration sweeps on the drone's medium city (default 10; 0 leaves it out)
# PYTHON picks the interpreter that makes the venv (default python3); gcc compiles the C peer.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/target/bench-venv"
out="$root/target/bench"
mkdir -p "$out"

cargo build --release --locked -p carrot-cli >&2
cargo build --release --locked -p carrot-algos --example span_solve >&2

stamp="$venv/.requirements"
want="$(cat bench/requirements.txt bench/requirements-optional.txt)"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    echo "making $venv" >&2
    "${PYTHON:-python3}" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet -r bench/requirements.txt >&2
    if ! "$venv/bin/python" -m pip install --quiet -r bench/requirements-optional.txt >&2; then
        echo "note: the optional peers did not install; the table says which are missing" >&2
    fi
    printf '%s' "$want" > "$stamp"
fi

exec "$venv/bin/python" bench/harness.py --carrot "$root/target/release/carrot" \
    --span-solve "$root/target/release/examples/span_solve" --out-dir "$out" "$@"
