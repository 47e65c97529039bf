"""Benchmark: geodesic solve time of msv_planner against the straightforward paper-style solve.

The baseline is eq. (EM) as written: unknowns ``q_0..q_M`` and ``w_0..w_{M-1}``, constraints
``q_{k+1} = Exp_{q_k}(w_k)`` and the endpoint constraints, ``F`` at the left node, a fresh CasADi
``Opti`` problem (and IPOPT instance) per pair, the same M, the same lifts, the same initial guesses
(straight line plus the same perturbations) and the same smoothing continuation. Both sides are
measured in the same run, on the same pairs; d' of each is the exact action of its returned path.
The d' excess (ours / baseline - 1, negative = ours shorter) is averaged over the pairs where the
baseline converged for at least one guess; the others are counted as "baseline failed".

    python -m msv_planner.experiments.bench_geodesic --pairs 50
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
    start, goal = metric._chart_endpoints(a, b)
    rng = np.random.default_rng(metric.seed)
    best = (np.inf, None)
    for lifted in metric._lifts(start, goal):
        line = straight_line(system, start, lifted - start, steps)
        scale = metric._reference_speed(line)
        for _, guess in metric._guesses(line, rng):
            opti = ca.Opti()
            q = opti.variable(system.nv, steps + 1)
            w = opti.variable(system.nv, steps)
            eps, reg = opti.parameter(), opti.parameter()
            cost = 0
            for k in range(steps):
                step = _se2_exp(q[:, k], w[:, k]) if system.kind == "se2" else q[:, k] + w[:, k]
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


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--systems", nargs="+", default=["rod", "double_pendulum", "triple_pendulum"]
    )
    parser.add_argument("--pairs", type=int, default=50)
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args(argv)
    print(
        f"M = {args.steps}, {args.pairs} random pairs per system, medians; both measured in this run"
    )
    print(
        f"{'system':16s} {'ours ms':>9s} {'paper-style ms':>15s} {'speed-up':>9s} "
        f"{'d-prime excess':>15s} {'baseline failed':>16s}"
    )
    for name in args.systems:
        system = load_system(name)
        metric = SweptVolumeMetric(system, steps=args.steps)
        metric.geodesic(system.neutral(), system.neutral() + 0.1)  # build the NLPs before timing
        rng = np.random.default_rng(42)
        ours, theirs, excess = [], [], []
        for _ in range(args.pairs):
            a, b = system.random_configuration(rng), system.random_configuration(rng)
            started = time.perf_counter()
            result = metric.geodesic(a, b)
            ours.append(time.perf_counter() - started)
            started = time.perf_counter()
            baseline, _ = paper_style_geodesic(metric, a, b)
            theirs.append(time.perf_counter() - started)
            excess.append(result.length / baseline - 1)  # -1 when the baseline failed (inf)
        ratio = np.median(theirs) / np.median(ours)
        converged = np.array(excess) > -1
        print(
            f"{name:16s} {1000 * np.median(ours):9.1f} {1000 * np.median(theirs):15.1f} "
            f"{ratio:8.1f}x {100 * np.mean(np.array(excess)[converged]):+14.3f}% "
            f"{int((~converged).sum()):9d} of {args.pairs}"
        )


if __name__ == "__main__":
    main()
