#!/usr/bin/env bash
# How dpdem's DPD fluid step scales with the particle count and the thread count: the cost per
# particle-step from 3,000 to 768,000 particles on one and two threads, and two one-thread runs
# at once (the machine's own ceiling for a two-thread speed-up), sizes and thread counts
# interleaved run by run; prints one table of medians. Not part of CI (about 10 minutes at the
# default 3 repeats). docs/performance.md records its output.
#
#   benches/compare/scaling.sh [repeats] [skin]        (defaults 3 and 0)
#
# Same fluid as run.sh (rho = 3, a = 25, gamma = 4.5, k_BT = 1, r_c = 1, dt = 0.04, check every
# step); each size runs about the same number of particle-steps.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
REPEATS=${1:-3}
SKIN=${2:-0}
OUT=$ROOT/target/compare
mkdir -p "$OUT"
cargo build --release --example compare >&2
DPDEM=$ROOT/target/release/examples/compare

# Box edge (N = 3 L^3: 3,000, 24,000, 192,000 and 768,000), untimed steps, timed steps.
CASES=("10 200 4000" "20 200 500" "40 100 64" "63.496 100 16")

results=$OUT/scaling.txt
: > "$results"
for rep in $(seq "$REPEATS"); do
  echo "repeat $rep of $REPEATS" >&2
  for case in "${CASES[@]}"; do
    read -r box neq nrun <<< "$case"
    for threads in 1 2; do
      "$DPDEM" --box "$box" --threads "$threads" --steps "$nrun" --equilibrate "$neq" --skin "$SKIN" 2> /dev/null \
        | python3 -c "import json,sys; d=json.load(sys.stdin); print(d['particles'], $threads, d['mps'], d['temperature'])" >> "$results"
    done
    # The machine's own ceiling for a two-thread speed-up: two independent one-thread runs at
    # once (no shared work, no synchronisation); their summed throughput over one run's.
    for copy in 1 2; do
      "$DPDEM" --box "$box" --threads 1 --steps "$nrun" --equilibrate "$neq" --skin "$SKIN" 2> /dev/null \
        | python3 -c "import json,sys; d=json.load(sys.stdin); print(d['particles'], 'pair', d['mps'], d['temperature'])" > "$OUT/scaling-copy$copy.txt" &
    done
    wait
    python3 -c "import sys; a, b = (open(f).read().split() for f in sys.argv[1:]); print(a[0], 'pair', float(a[2]) + float(b[2]), a[3])" \
      "$OUT/scaling-copy1.txt" "$OUT/scaling-copy2.txt" >> "$results"
  done
done

python3 - "$results" "$SKIN" <<'PY'
import statistics, sys
from collections import defaultdict
runs = defaultdict(list)
temperature = defaultdict(list)
for line in open(sys.argv[1]):
    n, threads, mps, t = line.split()
    runs[(int(n), threads)].append(float(mps))
    temperature[(int(n), threads)].append(float(t))
med = {k: statistics.median(v) for k, v in runs.items()}
print(f"DPD fluid, skin {sys.argv[2]}: medians of {max(len(v) for v in runs.values())} runs; 'pair' is two one-thread runs at once, their summed throughput")
print()
print("| N | threads | Mparticle-steps/s | ns per particle-step | runs (Mparticle-steps/s) | temperature | speed-up over 1 thread |")
print("|---|---|---|---|---|---|---|")
for n, threads in sorted(med, key=lambda k: (k[0], k[1])):
    speedup = f"{med[(n, threads)] / med[(n, '1')]:.2f}x" if threads != "1" and (n, "1") in med else ""
    spread = " / ".join(f"{v:.3f}" for v in runs[(n, threads)])
    cost = f"{1e3 / med[(n, threads)]:.0f}" if threads != "pair" else ""
    print(f"| {n:,} | {threads} | {med[(n, threads)]:.3f} | {cost} | {spread} | {statistics.median(temperature[(n, threads)]):.3f} | {speedup} |")
print()
for threads in ("1", "2"):
    costs = [1e3 / v for (n, t), v in med.items() if t == threads]
    print(f"{threads} thread(s): cost per particle-step from {min(costs):.0f} to {max(costs):.0f} ns, max/min {max(costs) / min(costs):.3f}")
PY
