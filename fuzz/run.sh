#!/usr/bin/env bash
# Runs every cargo-fuzz target for a bounded time on a scratch copy of the
# committed corpus (fuzz/corpus/<target>/, seeded from examples/ by seed.sh),
# and prints the executions per target. Exit status 1 if any target found a
# crash (its input is left under fuzz/artifacts/<target>/), 2 if the tools
# are missing.
#
# Usage: fuzz/run.sh [SECONDS_PER_TARGET] [TARGET...]     (default 60, every target)
#
# Needs a nightly toolchain (`rustup toolchain install nightly`) and
# cargo-fuzz (`cargo install cargo-fuzz`). The caps of carrot_formats::limits
# are lowered (through their environment variables) so that each input stays
# fast, and libFuzzer's RSS limit turns an allocation past them into a
# reported failure.
set -uo pipefail
cd "$(dirname "$0")"
secs=${1:-60}
shift || true
rss=${CARROT_FUZZ_RSS_MB:-1024}
export CARROT_MAX_OUTCOMES=${CARROT_MAX_OUTCOMES:-200000}
export CARROT_MAX_ENTRY_UPDATES=${CARROT_MAX_ENTRY_UPDATES:-2000000}
export CARROT_MAX_TABLE_CELLS=${CARROT_MAX_TABLE_CELLS:-4000000}
export CARROT_MAX_MODEL_PAIRS=${CARROT_MAX_MODEL_PAIRS:-1000000}
export CARROT_MAX_METRICS_ROWS=${CARROT_MAX_METRICS_ROWS:-100000}
if ! cargo +nightly --version >/dev/null 2>&1; then
    echo "fuzz: no nightly toolchain (rustup toolchain install nightly)" >&2
    exit 2
fi
if ! cargo +nightly fuzz --version >/dev/null 2>&1; then
    echo "fuzz: cargo-fuzz is missing (cargo install cargo-fuzz)" >&2
    exit 2
fi
targets=("$@")
[ ${#targets[@]} -gt 0 ] || mapfile -t targets < <(cargo +nightly fuzz list)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
status=0
for t in "${targets[@]}"; do
    mkdir -p "$work/$t"
    cp corpus/"$t"/* "$work/$t/" 2>/dev/null || true
    log=$work/$t.log
    if ! cargo +nightly fuzz run "$t" "$work/$t" -- \
        -max_total_time="$secs" -rss_limit_mb="$rss" -timeout=10 -max_len=65536 >"$log" 2>&1; then
        echo "$t: FAILED (see fuzz/artifacts/$t/)"
        tail -40 "$log"
        status=1
    fi
    runs=$(grep -o 'Done [0-9]* runs' "$log" | awk '{print $2}' | tail -1)
    echo "$t: ${runs:-?} executions in ${secs} s"
done
exit $status
