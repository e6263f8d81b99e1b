#!/usr/bin/env bash
# Resume after SIGKILL: runs a preset to the end, runs it again killed with SIGKILL after
# KILL_AFTER seconds (mid-settling, past the first checkpoint), resumes it, and compares
# summary.json (all but elapsed_seconds) and the final state hash, trajectory and bed.
#   scripts/kill_resume.sh [preset] [kill_after_seconds]     (default: default 200)
# WHOLE=dir reuses a finished uninterrupted run of the same preset and build.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-default}
kill_after=${2:-200}
bin=target/release/examples/sedimentation
cargo build --release --example sedimentation
killed=sedimentation-out/kill-test-killed
rm -rf "$killed"
if [ -n "${WHOLE:-}" ]; then
  whole=$WHOLE
else
  whole=sedimentation-out/kill-test-whole
  rm -rf "$whole"
  $bin --preset "$preset" --out "$whole" 2>/dev/null
fi
set +e
timeout -s KILL "$kill_after" $bin --preset "$preset" --out "$killed" 2>/dev/null
status=$?
set -e
[ $status -eq 137 ] || { echo "the run was not killed (exit $status): raise the run length or lower KILL_AFTER"; exit 1; }
[ -f "$killed/checkpoint.bin" ] || { echo "killed before the first checkpoint: raise KILL_AFTER"; exit 1; }
echo "killed with SIGKILL after ${kill_after} s; resuming"
$bin --resume "$killed" 2>/dev/null
python3 - "$whole" "$killed" <<'PY'
import json, sys, pathlib
a, b = (json.loads((pathlib.Path(d) / "summary.json").read_text()) for d in sys.argv[1:])
for s in (a, b):
    s.pop("elapsed_seconds")
same = a == b
print(f"summary.json identical (but elapsed_seconds): {same}; state hash {a['state_hash']} / {b['state_hash']}")
for name in ["trajectory.dump", "bed.dump", "settling.csv", "gradation.csv"]:
    x, y = ((pathlib.Path(d) / name).read_bytes() for d in sys.argv[1:])
    print(f"{name} identical: {x == y}")
    same = same and x == y
sys.exit(0 if same else 1)
PY
