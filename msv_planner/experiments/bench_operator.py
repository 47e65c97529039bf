"""Benchmark of the 2D swept-area operator: twist-edge evaluations per second on one core.

Run ``python -m msv_planner.experiments.bench_operator [--twists 1000000]``. Compares the vectorised
closed form (``Polygon.swept_volume_rate``) on a regular 64-gon with a naive per-edge Python loop
over a small subset of the same twists, measured in the same run, and checks that they agree.

The process is pinned to one CPU (``os.sched_setaffinity``), so the figure is per core whatever
threads BLAS starts; BLAS is also limited to one thread (``threadpoolctl`` when installed, else
``OPENBLAS_NUM_THREADS`` etc., effective only if NumPy was not imported yet, which importing
``msv_planner`` does). NumPy's elementwise kernels are single-threaded anyway.
"""

from __future__ import annotations

import os
import sys

_NUMPY_PREIMPORTED = "numpy" in sys.modules  # then the thread variables below come too late
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from contextlib import nullcontext  # noqa: E402

import numpy as np  # noqa: E402

from msv_planner.geometry import Polygon, regular_polygon  # noqa: E402

TARGET = 2e7  # twist-edge evaluations per second per core


def pin_to_one_core() -> str:
    """Pin this process to one CPU and BLAS to one thread; describe what was done."""
    notes = []
    if hasattr(os, "sched_setaffinity"):
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        notes.append(f"pinned to CPU {cpu} (all threads share it)")
    else:
        notes.append("CPU affinity not available (not pinned)")
    notes.append(f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}")
    if _NUMPY_PREIMPORTED:
        notes.append("set after NumPy was imported, so BLAS may start threads on that CPU")
    return ", ".join(notes)


def blas_limit() -> tuple[object, str]:
    """``threadpoolctl.threadpool_limits(1)`` when installed, else a no-op context."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return nullcontext(), "threadpoolctl not installed (thread variables used instead)"
    return threadpool_limits(1), "threadpoolctl: BLAS limited to 1 thread"


def naive_rate(vertices: np.ndarray, twist: np.ndarray) -> float:
    """Per-edge Python loop with the same unified edge formula (the baseline)."""
    vx, vy, w = (float(c) for c in twist)
    n = len(vertices)
    total = 0.0
    for i in range(n):
        x0, y0 = vertices[i]
        x1, y1 = vertices[(i + 1) % n]
        nx, ny = y1 - y0, x0 - x1  # outward, length-scaled
        f0 = (vx - w * y0) * nx + (vy + w * x0) * ny
        f1 = (vx - w * y1) * nx + (vy + w * x1) * ny
        a, b = abs(f0), abs(f1)
        if a + b > 0:
            total += (a * a + b * b + a * b + f0 * f1) / (2 * (a + b))
    return 0.5 * total


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--twists", type=int, default=1_000_000)
    parser.add_argument("--naive-twists", type=int, default=5_000)
    parser.add_argument("--edges", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    pinning = pin_to_one_core()
    limit, limit_note = blas_limit()
    body: Polygon = regular_polygon(args.edges)
    rng = np.random.default_rng(args.seed)
    twists = rng.normal(size=(args.twists, 3))
    n_edges = len(body)

    with limit:
        body.swept_volume_rate(twists[:10_000])  # warm-up
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            fast = body.swept_volume_rate(twists)
            times.append(time.perf_counter() - t0)
        sub = twists[: args.naive_twists]
        verts = body.vertices.tolist()
        t0 = time.perf_counter()
        slow = np.array([naive_rate(verts, t) for t in sub])
        t_naive = time.perf_counter() - t0

    best = min(times)
    fast_rate = args.twists * n_edges / best
    naive = len(sub) * n_edges / t_naive
    err = float(np.max(np.abs(slow - fast[: len(sub)]) / fast[: len(sub)]))
    print(f"body: regular {n_edges}-gon, {args.twists:.3g} twists; {pinning}; {limit_note}")
    print(
        f"vectorised closed form: {best:.3f} s best of {args.repeats} "
        f"(all: {', '.join(f'{t:.3f}' for t in times)}) -> {fast_rate:.3g} twist-edge evals/s"
    )
    print(
        f"naive per-edge Python loop: {len(sub)} twists in {t_naive:.3f} s -> {naive:.3g} evals/s "
        f"(would take {args.twists * n_edges / naive:.0f} s for the full batch)"
    )
    print(f"speed-up: {fast_rate / naive:.0f}x; max relative difference {err:.1e}")
    verdict = "meets" if fast_rate >= TARGET else "MISSES"
    print(f"target {TARGET:.0e} evals/s per core: {verdict} ({fast_rate / TARGET:.2f}x)")
    if not math.isfinite(err) or err > 1e-12:
        raise SystemExit("vectorised and naive results disagree")


if __name__ == "__main__":
    main()
