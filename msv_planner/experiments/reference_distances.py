"""Fixed reference distances, to show that a restructuring changed no number.

    python -m msv_planner.experiments.reference_distances --out before.json   # at the old commit
    python -m msv_planner.experiments.reference_distances --out after.json
    python -m msv_planner.experiments.reference_distances --compare before.json after.json

d' and the Riemannian distance of 20 seeded random pairs per planar system (5 for rod3d), both
metrics with their default options, and d' by the IPOPT reference backend (``msv_ipopt``) on the
same pairs; ``--compare`` prints the largest relative difference per key (keys of both files).
Run an old commit from a git worktree with ``PYTHONPATH=<worktree>``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from msv_planner.metric import distance
from msv_planner.systems import load_system

SYSTEMS = {"rod": 20, "arrowhead": 20, "double_pendulum": 20, "triple_pendulum": 20, "rod3d": 5}


def reference_distances() -> dict[str, list[float]]:
    """``{"<system>/<metric>": [d(a_i, b_i)]}`` on seeded pairs (seed 5)."""
    out = {}
    for name, count in SYSTEMS.items():
        system = load_system(name)
        rng = np.random.default_rng(5)
        pairs = [
            (system.random_configuration(rng), system.random_configuration(rng))
            for _ in range(count)
        ]
        for metric in ("msv", "riemannian"):
            out[f"{name}/{metric}"] = [
                float(distance(system, a, b, metric=metric)) for a, b in pairs
            ]
        out[f"{name}/msv_ipopt"] = [float(distance(system, a, b, solver="ipopt")) for a, b in pairs]
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="write the distances to this JSON file")
    parser.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"))
    args = parser.parse_args(argv)
    if args.compare:
        before, after = (json.loads(Path(path).read_text()) for path in args.compare)
        worst = 0.0
        for key in sorted(before.keys() & after.keys()):
            old, new = np.array(before[key]), np.array(after[key])
            difference = float(np.max(np.abs(new - old) / np.maximum(np.abs(old), 1e-300)))
            worst = max(worst, difference)
            print(f"{key:28s} {len(old):3d} pairs  largest relative difference {difference:.1e}")
        print(f"largest over all: {worst:.1e}")
        return
    values = reference_distances()
    if args.out:
        Path(args.out).write_text(json.dumps(values, indent=1))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
