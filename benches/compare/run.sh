#!/usr/bin/env bash
# Side-by-side speed of dpdem and LAMMPS on the same inputs, on this machine, alternating the
# two codes run by run; prints one table of medians. Not part of CI (it builds LAMMPS: about 6
# minutes and 900 MB the first time, as root for apt). docs/performance.md records its output.
#
#   benches/compare/run.sh [repeats]        (default 3)
#
# Environment: LAMMPS_BUILD_DIR and LAMMPS_RECIPE, as benches/compare/lammps.sh says.
set -euo pipefail
cd "$(dirname "$0")/../.."
REPEATS=${1:-3}
source benches/compare/lammps.sh
cargo build --release --example compare --example compare_chute >&2
DPDEM=$ROOT/target/release/examples/compare
CHUTE_DPDEM=$ROOT/target/release/examples/compare_chute

# Kinetic and rotational energy (thermo columns ke and c_1) of the last thermo line of a log.
lammps_energies() {
  awk '/^Loop time of/ { print e; exit } /^ *[0-9]+ +[0-9]+ +[-0-9.e+]+ +[-0-9.e+]+ +[-0-9.e+]+ *$/ { e = $3 " " $4 }' "$1"
}

# Fluid cases: box edge (N = 3 L^3: 24,000 and 192,000), timed steps, untimed steps, skin.
# Both codes run both skins with the same rule (check every step, rebuild when needed, no
# delay); skin 0 rebuilds at every step (LAMMPS then counts every build as "dangerous" by its
# definition, moved more than skin/2, although no pair can be missed).
CASES=("20 500 200 0.5" "20 500 200 0.0" "40 100 50 0.5" "40 100 50 0.0")

results=$OUT/results.txt
: > "$results"
for rep in $(seq "$REPEATS"); do
  echo "repeat $rep of $REPEATS" >&2
  for case in "${CASES[@]}"; do
    read -r box nrun neq skin <<< "$case"
    args=(-in "$ROOT/benches/compare/in.dpd_fluid" -var L "$box" -var nrun "$nrun" -var neq "$neq" -var skin "$skin" -screen none)
    # LAMMPS, one core: its fastest single-core form, dpd/omp with one thread.
    OMP_NUM_THREADS=1 "$LMP" -sf omp -pk omp 1 "${args[@]}" -log "$OUT/l1.log" > /dev/null
    n=$((3 * box * box * box))
    echo "dpd@$skin $n 1 lammps $(lammps_mps "$OUT/l1.log")" >> "$results"
    "$DPDEM" --box "$box" --threads 1 --steps "$nrun" --equilibrate "$neq" --skin "$skin" \
      | python3 -c "import json,sys; d=json.load(sys.stdin); print('dpd@$skin', d['particles'], 1, 'dpdem', round(d['mps'], 4), round(d['bytes_per_particle'], 1))" >> "$results"
    # Two cores: 2 MPI ranks and 2 OpenMP threads; the faster counts.
    mpirun --allow-run-as-root --oversubscribe -np 2 "$LMP" "${args[@]}" -log "$OUT/l2.log" > /dev/null < /dev/null
    echo "dpd@$skin $n 2 lammps-mpi $(lammps_mps "$OUT/l2.log")" >> "$results"
    OMP_NUM_THREADS=2 "$LMP" -sf omp -pk omp 2 "${args[@]}" -log "$OUT/l3.log" > /dev/null
    echo "dpd@$skin $n 2 lammps-omp $(lammps_mps "$OUT/l3.log")" >> "$results"
    "$DPDEM" --box "$box" --threads 2 --steps "$nrun" --equilibrate "$neq" --skin "$skin" \
      | python3 -c "import json,sys; d=json.load(sys.stdin); print('dpd@$skin', d['particles'], 2, 'dpdem', round(d['mps'], 4), round(d['bytes_per_particle'], 1))" >> "$results"
  done
  # The granular chute: LAMMPS's bench/in.chute from its data.chute (benches/compare/in.chute
  # adds only the run lengths) against benches/compare/chute.rs from the same file. The last
  # fields are the kinetic and rotational energies at the end, a check that both ran one flow.
  cargs=(-in "$ROOT/benches/compare/in.chute" -var data "$CHUTE/data.chute" -var neq 10 -var nrun 1000 -screen none)
  OMP_NUM_THREADS=1 "$LMP" "${cargs[@]}" -log "$OUT/c1.log" > /dev/null
  echo "chute 32000 1 lammps $(lammps_mps "$OUT/c1.log") $(lammps_energies "$OUT/c1.log")" >> "$results"
  OMP_NUM_THREADS=1 "$LMP" -sf omp -pk omp 1 "${cargs[@]}" -log "$OUT/c4.log" > /dev/null
  echo "chute 32000 1 lammps-omp $(lammps_mps "$OUT/c4.log") $(lammps_energies "$OUT/c4.log")" >> "$results"
  mpirun --allow-run-as-root --oversubscribe -np 2 "$LMP" "${cargs[@]}" -log "$OUT/c2.log" > /dev/null < /dev/null
  echo "chute 32000 2 lammps-mpi $(lammps_mps "$OUT/c2.log") $(lammps_energies "$OUT/c2.log")" >> "$results"
  OMP_NUM_THREADS=2 "$LMP" -sf omp -pk omp 2 "${cargs[@]}" -log "$OUT/c3.log" > /dev/null
  echo "chute 32000 2 lammps-omp $(lammps_mps "$OUT/c3.log") $(lammps_energies "$OUT/c3.log")" >> "$results"
  for threads in 1 2; do
    "$CHUTE_DPDEM" --data "$CHUTE/data.chute" --threads "$threads" --equilibrate 10 --steps 1000 \
      | python3 -c "import json,sys; d=json.load(sys.stdin); print('chute', d['particles'], $threads, 'dpdem', round(d['mps'], 4), d['kinetic_energy'], d['rotational_energy'])" >> "$results"
  done
done

python3 - "$results" <<'PY'
import statistics, sys
from collections import defaultdict
runs = defaultdict(list)
memory = {}
energies = {}
for line in open(sys.argv[1]):
    f = line.split()
    case, n, threads, code, mps = f[0], int(f[1]), int(f[2]), f[3], float(f[4])
    runs[(case, n, threads, code)].append(mps)
    if case == "chute" and len(f) > 6:
        energies[(threads, code)] = (float(f[5]), float(f[6]))
    elif len(f) > 5:
        memory[(case, n, threads)] = float(f[5])
med = {k: statistics.median(v) for k, v in runs.items()}


def paired(case, n, threads):
    """Median over the repeats of dpdem's speed over LAMMPS's best form in the same repeat (the
    k-th run of each code belongs to repeat k; runs of one repeat are minutes apart, so a
    machine whose speed drifts over the session moves both sides of each ratio alike)."""
    ours = runs.get((case, n, threads, "dpdem"), [])
    forms = [v for (c, nn, t, code), v in runs.items() if (c, nn, t) == (case, n, threads) and code.startswith("lammps")]
    ratios = [x / max(f[k] for f in forms if len(f) > k) for k, x in enumerate(ours) if any(len(f) > k for f in forms)]
    return ratios


print("| case (@skin) | N | threads | LAMMPS Mparticle-steps/s | dpdem Mparticle-steps/s | ratio | ratio within repeats: median (each) | runs |")
print("|---|---|---|---|---|---|---|---|")
for (case, n, threads) in sorted({k[:3] for k in med}, key=lambda k: (not k[0].startswith("dpd"), k[1], k[0], k[2])):
    lammps = [(code, v) for (c, nn, t, code), v in med.items() if (c, nn, t) == (case, n, threads) and code.startswith("lammps")]
    code, best = max(lammps, key=lambda cv: cv[1])
    ours = med.get((case, n, threads, "dpdem"))
    ratio = f"{ours / best:.2f}x" if ours else "n/a"
    label = f"{best:.3f} ({code.replace('lammps-', '') if '-' in code else ('dpd/omp' if case.startswith('dpd') else 'serial')})"
    count = len(runs[(case, n, threads, code)])
    within = paired(case, n, threads)
    within = f"{statistics.median(within):.2f}x ({' / '.join(f'{r:.2f}' for r in within)})" if within else "n/a"
    print(f"| {case} | {n} | {threads} | {label} | {ours:.3f} |" if ours else f"| {case} | {n} | {threads} | {label} | no run |", ratio, f"| {within} | {count} |")
print()
print("Each code at its best skin:")
print()
print("| N | threads | LAMMPS best | dpdem best | ratio |")
print("|---|---|---|---|---|")
for n, threads in sorted({(k[1], k[2]) for k in med if k[0].startswith("dpd")}):
    pick = lambda want: max((v, k) for k, v in med.items() if k[0].startswith("dpd") and (k[1], k[2]) == (n, threads) and want(k[3]))
    lv, lk = pick(lambda code: code.startswith("lammps"))
    dv, dk = pick(lambda code: code == "dpdem")
    print(f"| {n} | {threads} | {lv:.3f} ({lk[0]}, {lk[3]}) | {dv:.3f} ({dk[0]}) | {dv / lv:.2f}x |")
print()
for (threads, code), (ke, erot) in sorted(energies.items()):
    print(f"chute after 1,010 steps, {code} on {threads}: kinetic energy {ke:.2f}, rotational energy {erot:.4f}")
for (case, n, threads), b in sorted(memory.items()):
    print(f"dpdem heap bytes per particle, {case} N = {n}, {threads} thread(s): {b:.0f}")
PY
