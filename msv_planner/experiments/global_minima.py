"""How far the default d' is from the best an exhaustive multi-start finds, on random pairs.

    python -m msv_planner.experiments.global_minima --systems rod triple_pendulum --pairs 100

For each random pair (the pairs of :mod:`bench_geodesic`, seeded by ``--seed``) it solves the
geodesic twice at M = ``--steps``: with the default metric, and with an exhaustive one, the same
engine with ``--perturbations`` random guesses per lift besides the structured ones and *every*
screened candidate refined (``refine`` larger than the candidates). The reference of a pair is
the lower of the two values; the command prints, per system, the default's excess over it (its
maximum, mean, how many pairs exceed 0.01 % and 0.1 %, the worst pairs with the guess that won),
and both median times. The exhaustive solve is not a proof of global optimality, only a much
wider search: a pair where both miss the global minimum is not counted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from msv_planner.experiments.bench_geodesic import random_pair
from msv_planner.metric import SweptVolumeMetric
from msv_planner.systems import load_system

EXHAUSTIVE_REFINE = 10_000  # more than any pair's candidates: every one is refined


def compare(name: str, pairs: int, steps: int, perturbations: int, seed: int) -> dict:
    """The default and the exhaustive d' of ``pairs`` random pairs of system ``name``."""
    system = load_system(name)
    default = SweptVolumeMetric(system, steps=steps)
    exhaustive = SweptVolumeMetric(
        system, steps=steps, perturbations=perturbations, refine=EXHAUSTIVE_REFINE
    )
    rng = np.random.default_rng(seed)
    ends = [random_pair(system, rng) for _ in range(pairs)]
    rows = []
    for a, b in ends:
        began = time.perf_counter()
        mine = default.geodesic(a, b)
        middle = time.perf_counter()
        wide = exhaustive.geodesic(a, b)
        rows.append(
            (
                mine.length,
                wide.length,
                middle - began,
                time.perf_counter() - middle,
                wide.initial_guess,
            )
        )
    values = np.array([r[:2] for r in rows])
    reference = values.min(axis=1)
    excess = np.divide(
        values[:, 0] - reference, reference, out=np.zeros(pairs), where=reference > 0
    )
    worst = np.argsort(excess)[::-1][:3]
    return {
        "system": name,
        "pairs": pairs,
        "max": float(excess.max()),
        "mean": float(excess.mean()),
        "above_1e-4": int((excess > 1e-4).sum()),
        "above_1e-3": int((excess > 1e-3).sum()),
        "exhaustive_below_default": int((values[:, 1] < values[:, 0]).sum()),
        "default_ms": 1e3 * float(np.median([r[2] for r in rows])),
        "exhaustive_ms": 1e3 * float(np.median([r[3] for r in rows])),
        "worst": [(int(i), float(excess[i]), rows[i][4]) for i in worst if excess[i] > 1e-6],
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", default=["rod", "double_pendulum"])
    parser.add_argument("--pairs", type=int, default=30)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--perturbations", type=int, default=6, help="per lift, exhaustive")
    parser.add_argument("--seed", type=int, default=12345)
    args = parser.parse_args(argv)
    if args.pairs < 1 or args.steps < 2 or args.perturbations < 0:
        parser.error("--pairs >= 1, --steps >= 2 and --perturbations >= 0")
    print(
        f"# M = {args.steps}, seed {args.seed}; exhaustive: {args.perturbations} random guesses "
        "per lift, every candidate refined; excess = default / min(default, exhaustive) - 1"
    )
    for name in args.systems:
        row = compare(name, args.pairs, args.steps, args.perturbations, args.seed)
        worst = ", ".join(f"pair {i} {e:+.3%} ({guess})" for i, e, guess in row["worst"])
        print(
            f"{name:16s} {row['pairs']} pairs: excess max {row['max']:+.3%}, mean "
            f"{row['mean']:+.4%}, > 0.01 %: {row['above_1e-4']}, > 0.1 %: {row['above_1e-3']}; "
            f"median {row['default_ms']:.1f} ms (exhaustive {row['exhaustive_ms']:.0f} ms)"
            + (f"; worst: {worst}" if worst else ""),
            flush=True,
        )


if __name__ == "__main__":
    main()
