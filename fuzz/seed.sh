#!/usr/bin/env bash
# Rebuilds fuzz/corpus/ from examples/ and from files carrot itself writes
# (Q-tables, training sets, archives, every export format), and the
# reproducers of fixed bugs kept in fuzz/reproducers/<target>/. The corpus is
# committed; run this after adding an example or a format.
# Usage: fuzz/seed.sh [path/to/carrot]   (default: target/debug/carrot, built if missing)
set -euo pipefail
cd "$(dirname "$0")/.."
carrot=${1:-target/debug/carrot}
[ -x "$carrot" ] || cargo build -p carrot-cli
c=fuzz/corpus
rm -rf "$c"
mkdir -p "$c"/{course,toml,grid,cassandra,gym_json,npz,qtable_csv,qtable_json,qtable_npy,transitions,detect}
mkdir -p "$c"/{policy_csv,policy_json,metrics,experiment}
cp examples/*.course "$c/course/"
cp examples/*.toml "$c/toml/"
cp examples/*.grid "$c/grid/"
cp examples/*.POMDP "$c/cassandra/"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$carrot" export delivery-grid --format course --out "$c/course/delivery-grid.course"
"$carrot" export delivery-grid --format toml --out "$c/toml/delivery-grid.toml"
"$carrot" export FrozenLake-v1 --format gymnasium-json --out "$c/gym_json/frozen-lake.json"
"$carrot" export delivery-grid --format cassandra --out "$c/cassandra/delivery-grid.mdp"
"$carrot" generate random --states 6 --actions 2 --successors 2 --seed 1 --out "$c/npz/random.npz" >/dev/null
"$carrot" generate forest --states 3 --out "$c/npz/forest.npz" >/dev/null
for ext in csv json npy; do
    "$carrot" solve delivery-grid --out "$tmp/q.$ext" >/dev/null
    cp "$tmp/q.$ext" "$c/qtable_$ext/delivery-grid.$ext"
done
"$carrot" solve delivery-grid --policy "$c/qtable_csv/policy.csv" >/dev/null
"$carrot" solve delivery-grid --policy "$c/qtable_json/policy.json" >/dev/null
"$carrot" sample delivery-grid --episodes 2 --max-episode-steps 20 --out "$c/transitions/log.csv" >/dev/null
"$carrot" sample personality --episodes 2 --max-episode-steps 20 --out "$c/transitions/log.jsonl" >/dev/null
"$carrot" solve delivery-grid --policy "$c/policy_csv/policy.csv" >/dev/null
"$carrot" solve delivery-grid --policy "$c/policy_json/policy.json" >/dev/null
"$carrot" solve delivery-grid --horizon 3 --policy "$c/policy_csv/timed.csv" >/dev/null
"$carrot" solve delivery-grid --horizon 3 --policy "$c/policy_json/timed.json" >/dev/null
"$carrot" learn delivery-grid --episodes 20 --quiet --out "$tmp/q.csv" --metrics "$c/metrics/run.csv" >/dev/null
"$carrot" learn delivery-grid --episodes 20 --quiet --out "$tmp/q.csv" --metrics "$c/metrics/run.jsonl" >/dev/null
cp examples/experiments/*.toml "$c/experiment/"
for d in fuzz/reproducers/*/; do cp "$d"* "$c/$(basename "$d")/"; done
for d in course toml grid cassandra gym_json npz; do cp "$c/$d"/* "$c/detect/"; done
ls "$c"/* | wc -l
