"""Benchmark: the default (batched Newton) geodesic solver against the IPOPT backend.

Both solvers of :class:`SweptVolumeMetric` run on the same random pairs in the same run (M = 20):
median time per geodesic, the ratio of the medians, and the d' excess of the default over IPOPT
(``newton / ipopt - 1`` on each pair where IPOPT converged; its maximum must stay below +0.1 %).
Then the batched API: ``distances`` of ``--batch`` random rigid planar pairs in one call (pairs per
second, one core) and the peak memory of that call.

    python -m msv_planner.experiments.bench_geodesic --pairs 20

``--paper-style`` also times the straightforward paper-style solve (slow). Its baseline is eq. (EM) as written: unknowns ``q_0..q_M`` and ``w_0..w_{M-1}``, constraints
``q_{k+1} = Exp_{q_k}(w_k)`` and the endpoint constraints, ``F`` at the left node, a fresh CasADi
``Opti`` problem (and IPOPT instance) per pair, the same M, the same lifts, the same initial guesses
(straight line plus the same perturbations) and the same smoothing continuation. Both sides are
measured in the same run, on the same pairs; d' of each is the exact action of its returned path.
The d' excess (ours / baseline - 1, negative = ours shorter) is averaged over the pairs where the
baseline converged for at least one guess; the others are counted as "baseline failed".

"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

from msv_planner.metric import SweptVolumeMetric, path_swept_volume
from msv_planner.metric.riemannian import straight_line
from msv_planner.metric.shooting import CONVERGED, IPOPT_OPTIONS
from msv_planner.metric.swept_volume import SMOOTHING_SCHEDULE
from msv_planner.systems import load_system
from msv_planner.systems.symbolic import symbolic_swept_volume_rate


def _se2_exp(q: ca.MX, w: ca.MX) -> ca.MX:
    """``q * exp(w)`` for the SE(2) chart ``[x, y, theta]`` and body twist ``w = [vx, vy, omega]``."""
    omega = w[2]
    small = ca.fabs(omega) < 1e-6
    safe = ca.if_else(small, 1e-6, omega)
    a = ca.if_else(small, 1 - omega**2 / 6, ca.sin(safe) / safe)
    b = ca.if_else(small, omega / 2, (1 - ca.cos(safe)) / safe)
    local = ca.vertcat(a * w[0] - b * w[1], b * w[0] + a * w[1])
    c, s = ca.cos(q[2]), ca.sin(q[2])
    return ca.vertcat(
        q[0] + c * local[0] - s * local[1], q[1] + s * local[0] + c * local[1], q[2] + omega
    )


def paper_style_geodesic(
    metric: SweptVolumeMetric, a: np.ndarray, b: np.ndarray
) -> tuple[float, np.ndarray]:
    """Solve eq. (EM) with a fresh constrained Opti problem per guess; returns (d', path)."""
    system, steps = metric.system, metric.steps
    rate = symbolic_swept_volume_rate(system)
    start, goal = metric.chart.endpoints(a, b)
    rng = np.random.default_rng(metric.seed)
    best = (np.inf, None)
    for lifted in metric.chart.lifts(start, goal):
        line = straight_line(system, start, lifted - start, steps)
        scale = metric._reference_speed(line)
        for _, guess in metric._guesses(line, rng):
            opti = ca.Opti()
            q = opti.variable(system.nv, steps + 1)
            w = opti.variable(system.nv, steps)
            eps, reg = opti.parameter(), opti.parameter()
            cost = 0
            for k in range(steps):
                step = _se2_exp(q[:, k], w[:, k]) if system.is_rigid_body else q[:, k] + w[:, k]
                opti.subject_to(q[:, k + 1] == step)
                cost += rate(q[:, k], w[:, k], eps) ** 2 + reg * ca.sumsqr(w[:, k])
            opti.subject_to(q[:, 0] == start)
            opti.subject_to(q[:, steps] == lifted)
            opti.minimize(steps * cost)
            opti.set_initial(q, guess.T)
            opti.set_initial(w, np.diff(guess, axis=0).T)
            opti.solver("ipopt", {k: v for k, v in IPOPT_OPTIONS.items()})
            path = guess
            for stage_eps, stage_reg in SMOOTHING_SCHEDULE:
                opti.set_value(eps, stage_eps * scale)
                opti.set_value(reg, stage_reg)
                try:
                    solution = opti.solve()
                except RuntimeError:  # IPOPT gave up: the guess counts as failed
                    status = "failed"
                    break
                path, status = np.asarray(solution.value(q)).T, opti.stats()["return_status"]
                opti.set_initial(q, solution.value(q))
                opti.set_initial(w, solution.value(w))
            # Arms: the chart is the joint space; free bodies: the action is left invariant.
            length = path_swept_volume(system, path)
            if status in CONVERGED and length < best[0]:
                best = (length, path)
    return best


def random_pair(system, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lower = np.where(np.isfinite(system.lower), system.lower, -np.pi)
    upper = np.where(np.isfinite(system.upper), system.upper, np.pi)
    if not system.is_rigid_body:  # bounded joints (UR5 +-2 pi): a pair within +-pi of each other
        lower, upper = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    return (
        system.random_configuration(rng, lower, upper),
        system.random_configuration(rng, lower, upper),
    )


def compare_solvers(name: str, pairs: int, steps: int, paper_style: bool) -> dict:
    """Time both solvers (and optionally the paper-style solve) on the same pairs of a system."""
    system = load_system(name)
    newton = SweptVolumeMetric(system, steps=steps)
    ipopt = SweptVolumeMetric(system, steps=steps, solver="ipopt")
    rng = np.random.default_rng(42)
    warm = random_pair(system, rng)
    newton.geodesic(*warm), ipopt.geodesic(*warm)  # compile / build before timing
    times = {"newton": [], "ipopt": [], "paper": []}
    excess, failed = [], 0
    for _ in range(pairs):
        a, b = random_pair(system, rng)
        started = time.perf_counter()
        ours = newton.geodesic(a, b)
        times["newton"].append(time.perf_counter() - started)
        started = time.perf_counter()
        reference = ipopt.geodesic(a, b)
        times["ipopt"].append(time.perf_counter() - started)
        if paper_style:
            started = time.perf_counter()
            paper_style_geodesic(ipopt, a, b)
            times["paper"].append(time.perf_counter() - started)
        failed += not ours.success
        if reference.success:
            excess.append(ours.length / reference.length - 1)
    excess = np.array(excess)
    return {
        "system": name,
        "newton_ms": 1000 * np.median(times["newton"]),
        "ipopt_ms": 1000 * np.median(times["ipopt"]),
        "paper_ms": 1000 * np.median(times["paper"]) if paper_style else np.nan,
        "speedup": np.median(times["ipopt"]) / np.median(times["newton"]),
        "excess_max": float(excess.max()) if len(excess) else np.nan,
        "excess_median": float(np.median(excess)) if len(excess) else np.nan,
        "above_0.1%": int((excess > 1e-3).sum()),
        "newton_failed": failed,
        "pairs": pairs,
    }


def batched_throughput(name: str, count: int) -> tuple[float, float]:
    """(pairs per second, peak MiB of Python allocations) of one ``distances`` call on ``count``
    random pairs: timed first, then run again under tracemalloc (which slows Python down)."""
    import tracemalloc

    from msv_planner.metric import distances

    system = load_system(name)
    rng = np.random.default_rng(7)
    pairs = [random_pair(system, rng) for _ in range(count)]
    starts, goals = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    distances(system, starts[:2], goals[:2])  # compile before timing
    started = time.perf_counter()
    values = distances(system, starts, goals)
    elapsed = time.perf_counter() - started
    tracemalloc.start()
    distances(system, starts, goals)
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    if np.isnan(values).any():
        print(f"  ({int(np.isnan(values).sum())} of {count} batched pairs did not converge)")
    return count / elapsed, peak


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--systems",
        nargs="+",
        default=["rod", "arrowhead", "double_pendulum", "triple_pendulum", "rod3d", "ur5"],
    )
    parser.add_argument("--pairs", type=int, default=20)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--batch", type=int, default=1000, help="pairs of the batched call (rod)")
    parser.add_argument(
        "--paper-style", action="store_true", help="also time the paper-style solve"
    )
    args = parser.parse_args(argv)
    print(f"M = {args.steps}, {args.pairs} random pairs per system, medians; all in this run")
    print(
        f"{'system':16s} {'newton ms':>10s} {'ipopt ms':>9s} {'speed-up':>9s} "
        f"{'excess max':>11s} {'> 0.1 %':>8s} {'failed':>7s}"
        + (f" {'paper-style ms':>15s}" if args.paper_style else "")
    )
    for name in args.systems:
        row = compare_solvers(name, args.pairs, args.steps, args.paper_style)
        print(
            f"{name:16s} {row['newton_ms']:10.1f} {row['ipopt_ms']:9.1f} {row['speedup']:8.1f}x "
            f"{100 * row['excess_max']:+10.3f}% {row['above_0.1%']:8d} {row['newton_failed']:7d}"
            + (f" {row['paper_ms']:15.1f}" if args.paper_style else ""),
            flush=True,
        )
    if args.batch:
        rate, peak = batched_throughput("rod", args.batch)
        print(
            f"batched distances, rod, {args.batch} pairs in one call: {rate:.0f} pairs/s, "
            f"peak {peak:.0f} MiB"
        )


if __name__ == "__main__":
    main()
