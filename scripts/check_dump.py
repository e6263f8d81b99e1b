#!/usr/bin/env python3
"""Opens a sedimentation run's dumps in MDAnalysis and checks them against its summary.

    python3 -m pip install MDAnalysis          # once (opt-in: not needed by the Rust build or CI)
    python3 scripts/check_dump.py sedimentation-out/default

For trajectory.dump and bed.dump: every frame holds the grains of the summary's mixing report,
the box is the run's, every grain has a radius inside its species' radius range, and every
position lies inside the box. Exits non-zero with the reason when a check fails.
"""
import json
import sys
import warnings
from pathlib import Path

import MDAnalysis as mda


def check(path, summary):
    plan = summary["plan"]
    species = plan["solids"]
    per_species = summary["mixing"]["grains"]
    grains = sum(per_species)
    edges = plan["edges"]
    # The dump carries no masses or time step; MDAnalysis says so and guesses them.
    warnings.filterwarnings("ignore", message="Guessed all Masses")
    warnings.filterwarnings("ignore", message="Reader has no dt")
    u = mda.Universe(str(path), format="LAMMPSDUMP", atom_style="id type x y z",
                     additional_columns=["radius"])
    if len(u.atoms) != grains:
        sys.exit(f"{path}: {len(u.atoms)} atoms, the run has {grains} grains")
    for k, count in enumerate(per_species):
        found = int((u.atoms.types == str(k + 2)).sum())
        if found != count:
            sys.exit(f"{path}: {found} grains of type {k + 2}, the run has {count}")
    frames = 0
    for ts in u.trajectory:
        frames += 1
        if any(abs(a - b) > 1e-6 for a, b in zip(ts.dimensions[:3], edges)):
            sys.exit(f"{path} frame {ts.frame}: box {ts.dimensions[:3]} differs from {edges}")
        radius = ts.data["radius"]
        for k, (kind, r) in enumerate(zip(u.atoms.types, radius)):
            lo, hi = species[int(kind) - 2]["radius_range"]
            if not lo - 1e-6 <= r <= hi + 1e-6:
                sys.exit(f"{path} frame {ts.frame} atom {k}: radius {r} outside [{lo}, {hi}]")
        pos = u.atoms.positions
        if (pos < -1e-3).any() or (pos > [e + 1e-3 for e in edges]).any():
            sys.exit(f"{path} frame {ts.frame}: a grain outside the box")
    print(f"{path}: {frames} frames of {len(u.atoms)} grains, radii {radius.min():.3f}-{radius.max():.3f}, box {edges}: ok")


def main():
    run = Path(sys.argv[1] if len(sys.argv) > 1 else "sedimentation-out/default")
    summary = json.loads((run / "summary.json").read_text())
    for name in ["trajectory.dump", "bed.dump"]:
        check(run / name, summary)


if __name__ == "__main__":
    main()
