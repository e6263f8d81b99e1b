#!/usr/bin/env bash
# The coarse-graining study of seed §2.3.2 (Table 1, Figs. 4-6) at a reduced scale: the
# coarse-graining-N presets (Al grains alone, n_ratio N = D_Al / L, g_DPD = 0.202 / N^3) cut to a
# column HEIGHT_D grain diameters tall (the presets: 200) and WINDOW_D diameters of Stokes fall
# (settling runs to that physical time: the settled criterion is disabled, so every run covers
# the same window), recording every RECORD steps; drying is
# cut to 1,000 DEM steps (the study reads the settling stage only). Then the
# coarse-graining-1-alPP presets (phi_Al = 5-20 % at n_ratio 1) the same way in a column
# PHI_HEIGHT_D tall over PHI_WINDOW_D diameters of fall. The table at the end reads each run's
# settling.csv:
#   - the fluid temperature's relative fluctuation (sd / mean over the records);
#   - the roughness of the Al centroid curve z(t), thinned to 100 evenly spaced records:
#     the rms residual about a least-squares quadratic, in grain diameters, and the path ratio
#     sum |dz| / |z_end - z_start| (1 for a monotone descent);
#   - the centroid's mean descent speed over the window against Stokes' speed, and the noise of
#     the Al grains' mean vertical velocity V_ave: its sd over its mean, and how often it
#     changes sign between records (oscillation).
#   scripts/coarse_graining.sh [n_ratio ...]      (default: 1 2 3 4 5; about 41 minutes on 2 cores)
# Environment: HEIGHT_D (10), WINDOW_D (2), PHI_HEIGHT_D (20), PHI_WINDOW_D (8), RECORD (100),
# PHI (1 to run the phi_Al series, the default; 0 to skip it).
set -euo pipefail
cd "$(dirname "$0")/.."
ratios=("$@")
[ ${#ratios[@]} -eq 0 ] && ratios=(1 2 3 4 5)
HEIGHT_D=${HEIGHT_D:-10}
WINDOW_D=${WINDOW_D:-2}
PHI_HEIGHT_D=${PHI_HEIGHT_D:-20}
PHI_WINDOW_D=${PHI_WINDOW_D:-8}
RECORD=${RECORD:-100}
PHI=${PHI:-1}
OUT=sedimentation-out/coarse-graining
cargo build --release --example sedimentation
BIN=target/release/examples/sedimentation
mkdir -p "$OUT"

# run PRESET NAME HEIGHT_D WINDOW_D: the preset cut to the height and the window, run into $OUT/NAME.
run() {
  local preset=$1 name=$2 height_d=$3 window_d=$4
  "$BIN" --preset "$preset" --print-config | python3 -c "
import re, sys
text = sys.stdin.read()
d = 41.5e-6          # the presets' Al diameter, m
stokes = 1.111e-2    # its physical Stokes speed in ethanol (the example prints it), m/s
text = re.sub(r'(?m)^name = .*$', 'name = \"$name\"', text, count=1)
text = re.sub(r'(?m)^height = .*$', f'height = {$height_d * d!r}', text)
text = re.sub(r'(?m)^max_time = .*$', f'max_time = {$window_d * d / stokes!r}', text)
text = re.sub(r'(?m)^record_every = .*$', 'record_every = $RECORD', text)
# Every run covers the whole window: the settled criterion is pushed out of reach.
text = re.sub(r'(?m)^settled_window = .*$', 'settled_window = 1e9', text)
text = re.sub(r'(?m)^dry_max_steps = .*$', 'dry_max_steps = 1000', text)
print(text)" > "$OUT/$name.toml"
  echo "== $name" >&2
  "$BIN" --config "$OUT/$name.toml" --out "$OUT/$name" --json > "$OUT/$name.json" \
    2> >(tr '\r' '\n' | grep -v '^\s*$' | grep -v '\[' > "$OUT/$name.log")
}

names=()
for n in "${ratios[@]}"; do
  run "coarse-graining-$n" "n$n" "$HEIGHT_D" "$WINDOW_D"
  names+=("n$n")
done
if [ "$PHI" = 1 ]; then
  for phi in 5 10 15 20; do
    preset=coarse-graining-1-al$phi
    [ "$phi" = 5 ] && preset=coarse-graining-1
    run "$preset" "n1-al$phi" "$PHI_HEIGHT_D" "$PHI_WINDOW_D"
    names+=("n1-al$phi")
  done
fi

python3 - "$OUT" "${names[@]}" <<'PY'
import csv, json, re, statistics, sys
out, names = sys.argv[1], sys.argv[2:]
print("| run | n_ratio | phi_Al | fluid particles | grains | records | DPD time | fluid T: mean / sd/mean | Al centroid: rms about quadratic (D) / path ratio | descent speed / Stokes | V_ave: sd / mean, sign changes per 100 records | wall time |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for name in names:
    rows = list(csv.DictReader(open(f"{out}/{name}/settling.csv")))
    # The same physical window at every n_ratio holds more records at finer resolution (more,
    # shorter steps): thin them to 100, evenly spaced, so the curves compare at one
    # sampling interval.
    last = len(rows) - 1
    rows = rows[:1] + [rows[1 + round(k * (last - 1) / 99)] for k in range(100)]
    summary = json.load(open(f"{out}/{name}.json"))
    log = open(f"{out}/{name}.log").read()
    radius = float(re.search(r"(?m)^Al\s+([0-9.]+)-", log).group(1))
    stokes = float(re.search(r"(?m)^Al\s+\S+\s+\S+\s+\S+\s+\S+\s+(\S+)", log).group(1))
    diameter = 2 * radius
    n_ratio = re.search(r"n(\d+)", name).group(1)
    phi = re.search(r"al(\d+)", name)
    t = [float(r["time"]) for r in rows][1:]
    temp = [float(r["fluid_temperature"]) for r in rows][1:]
    zkey = next(k for k in rows[0] if k.startswith("Al") and k.endswith("_z") and "centroid" in k)
    vkey = next(k for k in rows[0] if k.startswith("Al") and k.endswith("_vz"))
    z = [float(r[zkey]) for r in rows][1:]
    vz = [float(r[vkey]) for r in rows][1:]
    # Least-squares quadratic z ~ a + b t + c t^2 (normal equations).
    m = len(t)
    t0 = t[0]
    s = [sum((ti - t0) ** k for ti in t) for k in range(5)]
    y = [sum(zi * (ti - t0) ** k for ti, zi in zip(t, z)) for k in range(3)]
    a = [[s[0], s[1], s[2]], [s[1], s[2], s[3]], [s[2], s[3], s[4]]]
    def det(q):
        return (q[0][0] * (q[1][1] * q[2][2] - q[1][2] * q[2][1]) - q[0][1] * (q[1][0] * q[2][2] - q[1][2] * q[2][0])
                + q[0][2] * (q[1][0] * q[2][1] - q[1][1] * q[2][0]))
    dd = det(a)
    coef = []
    for col in range(3):
        q = [row[:] for row in a]
        for r_ in range(3):
            q[r_][col] = y[r_]
        coef.append(det(q) / dd)
    fit = [coef[0] + coef[1] * (ti - t0) + coef[2] * (ti - t0) ** 2 for ti in t]
    rms = (sum((zi - fi) ** 2 for zi, fi in zip(z, fit)) / m) ** 0.5 / diameter
    path = sum(abs(z[k + 1] - z[k]) for k in range(m - 1)) / max(abs(z[-1] - z[0]), 1e-12)
    speed = (z[0] - z[-1]) / (t[-1] - t[0]) / stokes
    flips = sum(1 for k in range(m - 1) if vz[k] * vz[k + 1] < 0) * 100 / max(m - 1, 1)
    noise = statistics.stdev(vz) / max(abs(statistics.mean(vz)), 1e-12)
    mix = summary["mixing"]
    print(f"| {name} | {n_ratio} | {phi.group(1) if phi else 5} % | {mix['fluid_particles']:,} | {sum(mix['grains'])} | {m} | "
          f"{t[-1]:.0f} | {statistics.mean(temp):.4f} / {statistics.stdev(temp) / statistics.mean(temp):.4f} | "
          f"{rms:.4f} / {path:.2f} | {speed:.3f} | {noise:.2f}, {flips:.0f} | {summary['elapsed_seconds']:.0f} s |")
PY
