"""Benchmark: 3D geodesics (rod3d in SE(3), the UR5 arm) against the Riemannian baseline.

For each system, ``--pairs`` random pairs (positions in [-1, 1] m, Haar rotations; joint angles in
[-pi, pi], as in the triangle experiment) are solved with the MSV metric (M = ``--steps``) and with
the Riemannian metric (lerp + slerp / joint-space straight line, its swept volume the exact action of
that path), both measured in this run on the same pairs. Building the NLPs (once per system and M)
is timed separately and excluded from the per-pair times.

    python -m msv_planner.experiments.bench_3d --pairs 20
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from msv_planner.metric import RiemannianMetric, SweptVolumeMetric
from msv_planner.systems import load_system


def random_pair(system, rng: np.random.Generator) -> list[np.ndarray]:
    """Two configurations sampled like ``experiments.triangle.triplet``."""
    lower = np.where(system.circular, -np.pi, -1.0)
    upper = np.where(system.circular, np.pi, 1.0)
    return [system.random_configuration(rng, lower, upper) for _ in range(2)]


def bench_system(name: str, pairs: int, steps: int, seed: int = 42) -> dict:
    """Median times (s) and swept volumes (m^3) of both metrics over ``pairs`` random pairs."""
    system = load_system(name)
    msv, riemannian = SweptVolumeMetric(system, steps=steps), RiemannianMetric(system, steps=steps)
    started = time.perf_counter()
    msv._problem(steps), msv._problem(min(6, steps))  # build the NLPs outside the timing
    build = time.perf_counter() - started
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(pairs):
        a, b = random_pair(system, rng)
        started = time.perf_counter()
        ours = msv.geodesic(a, b)
        ours_time = time.perf_counter() - started
        started = time.perf_counter()
        theirs = riemannian.geodesic(a, b)
        theirs_time = time.perf_counter() - started
        rows.append((ours_time, theirs_time, ours.length, theirs.length, ours.success))
    data = np.array(rows, dtype=float)
    return {
        "system": name,
        "pairs": pairs,
        "build_s": build,
        "msv_ms": 1000 * float(np.median(data[:, 0])),
        "riemannian_ms": 1000 * float(np.median(data[:, 1])),
        "msv_volume": float(np.median(data[:, 2])),
        "riemannian_volume": float(np.median(data[:, 3])),
        "ratio": float(np.median(data[:, 2] / data[:, 3])),
        "converged": int(data[:, 4].sum()),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--systems", nargs="+", default=["rod3d", "ur5"])
    parser.add_argument("--pairs", type=int, default=20)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--seed", type=int, default=42)
    args = parser.parse_args(argv)
    print(f"M = {args.steps}, {args.pairs} random pairs per system, medians; both in this run")
    print(
        f"{'system':8s} {'build s':>8s} {'msv ms':>9s} {'riem ms':>8s} {'msv m^3':>9s} "
        f"{'riem m^3':>9s} {'msv/riem':>9s} {'converged':>10s}"
    )
    for name in args.systems:
        r = bench_system(name, args.pairs, args.steps, args.seed)
        print(
            f"{r['system']:8s} {r['build_s']:8.2f} {r['msv_ms']:9.1f} {r['riemannian_ms']:8.2f} "
            f"{r['msv_volume']:9.5f} {r['riemannian_volume']:9.5f} {r['ratio']:9.3f} "
            f"{r['converged']:>5d}/{r['pairs']}",
            flush=True,
        )


if __name__ == "__main__":
    main()
