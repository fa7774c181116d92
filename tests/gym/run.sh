#!/usr/bin/env bash
# Differential test against the real Gymnasium.
#
#   tests/gym/run.sh                          # builds and uses the gym_export example
#   tests/gym/run.sh --carrot target/debug/carrot
#   tests/gym/run.sh --exporter path/to/gym_export
#
# The venv lives at ${CARROT_GYM_VENV:-target/gym-venv}; it is created and
# gymnasium 1.4.0 installed from PyPI on first use. PYTHON picks the interpreter.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
venv=${CARROT_GYM_VENV:-$root/target/gym-venv}
python=${PYTHON:-python3}

if ! "$venv/bin/python" -c 'import gymnasium, sys; sys.exit(gymnasium.__version__ != "1.4.0")' 2>/dev/null; then
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt"
fi

if [ "$#" -eq 0 ]; then
    (cd "$root" && cargo build --quiet -p carrot-lab --example gym_export)
    set -- --exporter "${CARGO_TARGET_DIR:-$root/target}/debug/examples/gym_export"
fi
exec "$venv/bin/python" "$here/differential.py" "$@"
