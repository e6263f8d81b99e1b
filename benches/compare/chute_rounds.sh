#!/usr/bin/env bash
# The granular chute against LAMMPS in tight rounds: each round runs LAMMPS serial, LAMMPS on 2
# MPI ranks, then dpdem on 1 and 2 threads, back to back, and takes each dpdem run's ratio to
# the LAMMPS run of the same round and thread count. Prints each code's median and the median
# (and each round's) ratio. On a VM whose speed drifts by 2x within minutes, a round's runs are
# seconds apart, where run.sh's repeats are minutes apart. Not part of CI; LAMMPS is built on
# first use as for run.sh (benches/compare/lammps.sh).
#
#   benches/compare/chute_rounds.sh [rounds]        (default 10)
#
# Environment: LAMMPS_BUILD_DIR and LAMMPS_RECIPE, as benches/compare/lammps.sh says.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROUNDS=${1:-10}
source benches/compare/lammps.sh
cargo build --release --example compare_chute >&2
DATA=$CHUTE/data.chute
args=(-in "$ROOT/benches/compare/in.chute" -var data "$DATA" -var neq 10 -var nrun 1000 -screen none)
results=$OUT/chute_rounds.txt
: > "$results"
dpdem_mps() {
  "$ROOT/target/release/examples/compare_chute" --data "$DATA" --threads "$1" --equilibrate 10 --steps 1000 2>/dev/null \
    | python3 -c "import json,sys; print(round(json.load(sys.stdin)['mps'], 4))"
}
for round in $(seq "$ROUNDS"); do
  "$LMP" "${args[@]}" -log "$OUT/r1.log" > /dev/null
  mpirun --allow-run-as-root --oversubscribe -np 2 "$LMP" "${args[@]}" -log "$OUT/r2.log" > /dev/null < /dev/null
  echo "$round $(lammps_mps "$OUT/r1.log") $(lammps_mps "$OUT/r2.log") $(dpdem_mps 1) $(dpdem_mps 2)" >> "$results"
  echo "round $round of $ROUNDS done" >&2
done
python3 - "$results" <<'PY'
import statistics, sys
rows = [[float(v) for v in line.split()[1:]] for line in open(sys.argv[1])]
med = lambda v: statistics.median(v)
print("| threads | LAMMPS (median) | dpdem (median) | ratio within rounds: median (each) |")
print("|---|---|---|---|")
for threads, (l, d) in ((1, (0, 2)), (2, (1, 3))):
    ratios = [r[d] / r[l] for r in rows]
    label = "serial" if threads == 1 else "2 MPI ranks"
    print(f"| {threads} | {med([r[l] for r in rows]):.3f} ({label}) | {med([r[d] for r in rows]):.3f} | "
          f"{med(ratios):.2f}x ({' / '.join(f'{q:.2f}' for q in ratios)}) |")
PY
