#!/usr/bin/env bash
# Two or more builds of `compare_column` side by side in rounds: each round runs every binary on
# 1 and then 2 threads, back to back, so a VM whose speed drifts within minutes weighs on all of
# them alike. Prints, per binary and thread count, each round's coupled step (ms), its ratio to
# the fluid alone and the coupled state hash, then the medians. Not part of CI.
#
#   benches/compare/column_rounds.sh ROUNDS BINARY... -- [compare_column arguments]
#
# Build a binary per commit with `cargo build --release --example compare_column` and copy
# target/release/examples/compare_column away between builds. For example, the table2 column
# of docs/performance.md ("The r-RESPA step of the table2 column"):
#
#   benches/compare/column_rounds.sh 3 /tmp/cc_old /tmp/cc_new -- --preset table2 --fluid 250000 \
#       --inner-steps 3 --steps 60 --equilibrate 10
set -euo pipefail
ROUNDS=$1
shift
binaries=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  binaries+=("$1")
  shift
done
[ $# -gt 0 ] && shift
if [ ${#binaries[@]} -eq 0 ]; then
  echo "usage: $0 ROUNDS BINARY... -- [compare_column arguments]" >&2
  exit 2
fi
results=$(mktemp)
trap 'rm -f "$results"' EXIT
for round in $(seq "$ROUNDS"); do
  for threads in 1 2; do
    for binary in "${binaries[@]}"; do
      json=$("$binary" "$@" --threads "$threads" 2>/dev/null)
      echo "$binary $threads $round $json" >> "$results"
    done
  done
  echo "round $round of $ROUNDS done" >&2
done
python3 - "$results" <<'PY'
import json, statistics, sys
runs = {}
for line in open(sys.argv[1]):
    binary, threads, round_, text = line.split(" ", 3)
    d = json.loads(text)
    runs.setdefault((binary, int(threads)), []).append(
        (1e3 * d["coupled_seconds_per_step"], d["ratio"], d["state_hash"]["coupled"]))
print("| binary | threads | coupled ms a step (rounds) | coupled / fluid alone (rounds) | median ms | median ratio | state hash |")
print("|---|---|---|---|---|---|---|")
for (binary, threads), rows in sorted(runs.items(), key=lambda kv: (kv[0][1], kv[0][0])):
    ms, ratio, hashes = zip(*rows)
    print(f"| {binary} | {threads} | {' / '.join(f'{m:.1f}' for m in ms)} | {' / '.join(f'{r:.3f}' for r in ratio)} | "
          f"{statistics.median(ms):.1f} | {statistics.median(ratio):.3f} | {' '.join(sorted(set(hashes)))} |")
PY
