#!/usr/bin/env bash
# Instructions a step of the granular chute, counted by valgrind's cachegrind for one or more
# builds of `compare_chute`: each binary runs 20 and 40 timed steps (after 10 untimed ones) on
# one thread, and the difference over 20 is printed, so the set-up (reading data.chute, the
# start-up checks) drops out. The count does not depend on the machine's load, so it resolves
# changes of 1 % that timings on a shared VM cannot (the step is bound by its instructions more
# than by memory, except the integration pass). Not part of CI; needs valgrind (apt install
# valgrind) and LAMMPS's data.chute (built on first use, as for run.sh).
#
#   benches/compare/chute_instructions.sh [BINARY...]     (default: this tree's build)
#
# Copy target/release/examples/compare_chute away between builds to compare commits.
set -euo pipefail
cd "$(dirname "$0")/../.."
source benches/compare/lammps.sh
command -v valgrind > /dev/null || { echo "valgrind is needed (apt install valgrind)" >&2; exit 1; }
binaries=("$@")
if [ ${#binaries[@]} -eq 0 ]; then
  cargo build --release --example compare_chute >&2
  binaries=("$ROOT/target/release/examples/compare_chute")
fi
count() {
  valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null "$1" --data "$CHUTE/data.chute" \
    --threads 1 --equilibrate 10 --steps "$2" 2>&1 > /dev/null | awk '/I *refs/ { gsub(",", "", $NF); print $NF }'
}
for binary in "${binaries[@]}"; do
  short=$(count "$binary" 20)
  long=$(count "$binary" 40)
  python3 -c "import sys; print(f'{sys.argv[1]}: {(int(sys.argv[3]) - int(sys.argv[2])) / 20e6:.3f} M instructions a step')" \
    "$binary" "$short" "$long"
done
