"""A UR5 plan's joint velocities and accelerations against their limits (README figure).

Usage::

    python -m msv_planner.experiments.trajectory_figure --out docs/figures/ur5_trajectory.png

Plans ``ur5_boxes`` under msv (seed 0, shortcut as the node does), time-parameterises the path as
the node does (URDF velocity limits, ``trajectory.max_acceleration`` = 3 rad/s^2, both scaled by
``--scaling``; corners blended within ``trajectory.blend_tolerance``, each blend re-checked with the
scene's checker) and draws each joint's velocity and acceleration with the limits dashed; the
points where the arm is at rest are marked. Prints the duration (and that of the exact trajectory,
at rest at every corner), the deviation from the path and each joint's peak as a fraction of its
limit.

``--table SCENE ...`` instead prints, for each scene's plan (msv, the same settings), the duration
at rest at every corner and blended, the points at rest and the deviation from the path::

    python -m msv_planner.experiments.trajectory_figure --table ur5_boxes arm_tight arm_cluttered
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from msv_planner.planning import load_scene, make_estimator, planning_metric
from msv_planner.planning.trajectory import (
    motion_limits,
    path_deviation,
    time_parameterize,
    trajectory_problems,
)
from msv_planner.ros.parameters import NodeParameters


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scaling", type=float, default=1.0, help="both scaling factors")
    parser.add_argument(
        "--blend-tolerance",
        type=float,
        default=None,
        help="rad (default: the node's trajectory.blend_tolerance; 0: rest at every corner)",
    )
    parser.add_argument("--out", type=Path, default=Path("docs/figures/ur5_trajectory.png"))
    parser.add_argument("--table", nargs="+", metavar="SCENE", help="print durations instead")
    return parser.parse_args(argv)


def planned_trajectories(name: str, args: argparse.Namespace, tolerance: float):
    """``(report, exact, blended, deviation, limits)`` of scene ``name``'s msv plan as the node
    makes it, or None (printed) when no plan is found."""
    defaults = NodeParameters.defaults()
    scene = load_scene(name)
    metric = planning_metric(scene.system, "msv")
    space = scene.space(metric, estimator=make_estimator(scene.system, metric, progress=False))
    planner = scene.planner(
        metric, space=space, shortcut_attempts=defaults.planner_shortcut_attempts
    )
    report = planner.solve(scene.start, scene.goal, seed=args.seed, time_limit=120.0)
    if not report.solved:
        print(f"[trajectory_figure] no plan on {name}: {report.message}")
        return None
    limits = motion_limits(
        scene.system,
        defaults.trajectory_max_acceleration,
        defaults.trajectory_default_max_velocity,
        (defaults.trajectory_max_linear_velocity, defaults.trajectory_max_linear_acceleration),
        (defaults.trajectory_max_angular_velocity, defaults.trajectory_max_angular_acceleration),
    ).scaled(args.scaling, args.scaling)
    step = defaults.trajectory_time_step
    exact = time_parameterize(scene.system, report.path, limits, step)
    checker = scene.checker()
    timed = time_parameterize(
        scene.system, report.path, limits, step, tolerance, checker.motion_valid
    )
    return report, exact, timed, path_deviation(scene.system, timed.positions, report.path), limits


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    defaults = NodeParameters.defaults()
    tolerance = (
        defaults.trajectory_blend_tolerance
        if args.blend_tolerance is None
        else args.blend_tolerance
    )
    if args.table:
        print("scene, rows, s at rest at every corner, s blended, points at rest, deviation (rad)")
        for name in args.table:
            planned = planned_trajectories(name, args, tolerance)
            if planned is None:
                return 1
            report, exact, timed, deviation, _ = planned
            print(
                f"{name}, {len(report.path)}, {exact.duration:.2f}, {timed.duration:.2f}, "
                f"{len(timed.waypoints)}, {deviation:.4f}"
            )
        return 0
    planned = planned_trajectories("ur5_boxes", args, tolerance)
    if planned is None:
        return 1
    report, exact, timed, deviation, limits = planned
    scene = load_scene("ur5_boxes")
    problems = trajectory_problems(
        scene.system, timed.times, timed.positions, timed.velocities, timed.accelerations, limits
    )
    peaks_v = np.max(np.abs(timed.velocities), axis=0) / limits.velocity
    peaks_a = np.max(np.abs(timed.accelerations), axis=0) / limits.acceleration
    print(
        f"[trajectory_figure] {report.message}; {len(report.path)} waypoints, "
        f"{len(timed.times)} points, duration {timed.duration:.2f} s (at rest at every corner: "
        f"{exact.duration:.2f} s), at rest at {len(timed.waypoints)} points, deviation from the "
        f"path {deviation:.4f} rad (blend tolerance {tolerance:g}); "
        f"peak |v| / limit {np.round(peaks_v, 3).tolist()}, "
        f"peak |a| / limit {np.round(peaks_a, 3).tolist()}; problems: {problems or 'none'}"
    )
    figure, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for row, (values, bound, unit) in enumerate(
        [
            (timed.velocities, limits.velocity, "velocity (rad/s)"),
            (timed.accelerations, limits.acceleration, "acceleration (rad/s$^2$)"),
        ]
    ):
        ax = axes[row]
        for j, name in enumerate(limits.names):
            (line,) = ax.plot(timed.times, values[:, j], lw=1.2, label=name.removesuffix("_joint"))
            ax.axhline(bound[j], color=line.get_color(), ls="--", lw=0.7)
            ax.axhline(-bound[j], color=line.get_color(), ls="--", lw=0.7)
        for t in timed.times[timed.waypoints]:
            ax.axvline(t, color="0.8", lw=0.6, zorder=0)
        ax.set_ylabel(unit)
    axes[0].legend(ncol=6, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, 1.22))
    axes[1].set_xlabel("time (s); grey: where the arm is at rest")
    figure.suptitle(
        f"UR5 on ur5_boxes (msv, seed {args.seed}): toppra along the path, corners blended "
        f"within {tolerance:g} rad, limits x {args.scaling:g} dashed",
        fontsize=9,
        y=0.995,
    )
    figure.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.out, dpi=120)
    print(f"[trajectory_figure] wrote {args.out}")
    return 0 if not problems else 1


if __name__ == "__main__":
    raise SystemExit(main())
