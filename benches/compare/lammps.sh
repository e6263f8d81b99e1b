# Sourced by run.sh and chute_rounds.sh (from the repository root): the LAMMPS build both
# compare against, built on first use, and the reading of its logs. Sets ROOT, BUILD, LMP, OUT
# and CHUTE (LAMMPS's bench folder, with data.chute).
#
# Environment: LAMMPS_BUILD_DIR (default target/lammps), LAMMPS_RECIPE (default
# ../shared/lammps/build.sh, the rebuild of Debian's LAMMPS with DPD-BASIC, GRANULAR and OPENMP:
# about 6 minutes and 900 MB the first time, as root for apt).
ROOT=$(pwd)
BUILD=${LAMMPS_BUILD_DIR:-$ROOT/target/lammps}
RECIPE=${LAMMPS_RECIPE:-$ROOT/../shared/lammps/build.sh}
LMP=$BUILD/cmake-build/lmp
OUT=$ROOT/target/compare
mkdir -p "$OUT"

if [ ! -x "$LMP" ]; then
  [ -f "$RECIPE" ] || { echo "no LAMMPS at $LMP and no build recipe at $RECIPE (set LAMMPS_RECIPE)" >&2; exit 1; }
  echo "building LAMMPS with DPD-BASIC, GRANULAR and OPENMP into $BUILD ..." >&2
  LAMMPS_BUILD_DIR=$BUILD bash "$RECIPE" > "$OUT/lammps-build.log" 2>&1
fi
CHUTE=$(ls -d "$BUILD"/lammps-*/bench | head -1)

# Million particle-steps per second of the timed (last) run of a LAMMPS log.
lammps_mps() {
  awk '/^Loop time of/ { t = $4; steps = $9; n = $12 } END { printf "%.4f\n", n * steps / t / 1e6 }' "$1"
}
