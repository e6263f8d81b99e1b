#!/usr/bin/env bash
# The trend studies of seed §4 at the default preset's scale (150 or 170 um wide, 480 um tall
# columns, L = 12.5 um): solid fraction 10-50 % (Fig. 13) and Al size 28-50 um (Fig. 15).
# Each run writes sedimentation-out/<preset>/; the table at the end reads their summary.json.
#   scripts/trend_studies.sh [preset ...]      (default: all nine; 1-2 hours on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
presets=("$@")
if [ ${#presets[@]} -eq 0 ]; then
  presets=(solid-fraction-10 solid-fraction-20 solid-fraction-30 solid-fraction-40 solid-fraction-50
           al-size-28 al-size-36 al-size-42 al-size-50)
fi
cargo build --release --example sedimentation
mkdir -p sedimentation-out
for p in "${presets[@]}"; do
  echo "== $p"
  target/release/examples/sedimentation --preset "$p" --out "sedimentation-out/$p" --json \
    > "sedimentation-out/$p.json" 2> >(tr '\r' '\n' | grep -v '^\s*$' | grep -v '\[' >&2)
done
python3 - "${presets[@]}" <<'PY'
import json, sys
print("| preset | grains | fluid | Al fraction per layer, bottom to top | bottom − top | wall time |")
print("|---|---|---|---|---|---|")
for p in sys.argv[1:]:
    s = json.load(open(f"sedimentation-out/{p}.json"))
    layers = " / ".join(f"{l['al_fraction']:.3f}" for l in s["layers"])
    strength = s["layers"][0]["al_fraction"] - s["layers"][-1]["al_fraction"]
    print(f"| {p} | {sum(s['mixing']['grains'])} | {s['mixing']['fluid_particles']} | {layers} | "
          f"{strength:+.3f} | {s['elapsed_seconds']:.0f} s |")
PY
