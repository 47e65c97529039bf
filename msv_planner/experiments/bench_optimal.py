"""Benchmark: paths that sweep least. Our RRT* (MSV) against RRT-Connect + shortcut and OMPL.

    python -m msv_planner.experiments.bench_optimal --scenes narrow_passage arm_tight \
        --seeds 10 --time-limit 40 --out results/bench_optimal

Per scene and seed, in one process, the same validity checker for every planner and the same
measure of every returned path (:func:`msv_planner.metric.path_swept_volume` of the path, OMPL's
straight segments subdivided into ``SUBSTEPS`` steps):

- ``msv rrt_connect + shortcut``: ours, RRT-Connect under MSV with 100 shortcut attempts;
- ``msv rrt_star``: ours, RRT* under MSV (warm-started, anytime), the whole budget;
- ``ompl RRTConnect + simplify``: what a MoveIt user gets by default (RRTConnect, then OMPL's
  ``PathSimplifier`` through ``SimpleSetup.simplifySolution``);
- ``ompl RRTstar`` and ``ompl BITstar``: OMPL's optimal planners with its path-length objective.

OMPL plans in its own state space (SE(2), or a bounded real vector of the joints) with its own
distance; its motions are checked with ``checker.motion_valid`` on the straight chart segment.
The anytime planners are sampled every ``--interval`` s (OMPL: ``solve`` called again continues
the same tree); the curves go to ``curves.csv`` and ``anytime.png``, the final paths to
``runs.csv`` and the medians to ``summary.csv``. OMPL's random generator is seeded once per
process (``--ompl-seed``): its trials are a deterministic sequence, not per-seed reproducible.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from msv_planner.experiments.fanout import write_rows
from msv_planner.metric import RiemannianMetric, path_swept_volume
from msv_planner.planning import Scene, load_scene

SUBSTEPS = 16  # straight sub-steps per OMPL path segment for the swept-volume measure
PLANNERS = (
    "msv rrt_connect + shortcut",
    "msv rrt_star",
    "ompl RRTConnect + simplify",
    "ompl RRTstar",
    "ompl BITstar",
)


def _ompl_space(scene: Scene):
    """OMPL's state space for the scene's system (SE(2), or a bounded real vector of joints), and
    ``(state -> q, q -> state setter)``."""
    from ompl import base as ob

    system = scene.system
    lower, upper = scene.sampling_box()
    if system.is_rigid_body and system.planar:  # SE(2)
        space = ob.SE2StateSpace()
        bounds = ob.RealVectorBounds(2)
        for axis in range(2):
            bounds.setLow(axis, float(lower[axis]))
            bounds.setHigh(axis, float(upper[axis]))
        space.setBounds(bounds)

        def to_q(state) -> np.ndarray:
            return np.array([state.getX(), state.getY(), state.getYaw()])

        def set_q(state, q) -> None:
            state.setX(float(q[0]))
            state.setY(float(q[1]))
            state.setYaw(float(q[2]))

        return space, to_q, set_q
    if system.is_rigid_body:
        raise ValueError(f"bench_optimal handles SE(2) bodies and arms, not {system.name!r}")
    # one bounded real axis per joint (OMPL's informed samplers, BIT*'s included, need a
    # RealVector space): continuous joints do not wrap at +-pi for OMPL, a restriction of its
    # paths only (the arm scenes sample joints in [-pi, pi] for every planner)
    lower = np.minimum(lower, np.minimum(scene.start, scene.goal))
    upper = np.maximum(upper, np.maximum(scene.start, scene.goal))
    space = ob.RealVectorStateSpace(system.nq)
    bounds = ob.RealVectorBounds(system.nq)
    for i in range(system.nq):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)

    def to_q(state) -> np.ndarray:
        return np.array([state[i] for i in range(system.nq)])

    def set_q(state, q) -> None:
        for i in range(system.nq):
            state[i] = float(q[i])

    return space, to_q, set_q


def ompl_setup(scene: Scene):
    """OMPL's ``SimpleSetup`` of a scene's query: its state space, the scene's checker as the state
    validity checker, ``checker.motion_valid`` on the straight chart segment as the motion
    validator, start and goal; returns ``(setup, space information, state -> q, the motion
    validator)`` (hold the validator while the setup is used: OMPL keeps only a pointer to it)."""
    from ompl import base as ob
    from ompl import geometric as og

    checker = scene.checker()
    line = RiemannianMetric(scene.system, steps=2)
    space, to_q, set_q = _ompl_space(scene)
    info = ob.SpaceInformation(space)

    class Motions(ob.MotionValidator):
        def checkMotion(self, a, b) -> bool:  # noqa: N802 (OMPL's name)
            return checker.motion_valid(line.geodesic(to_q(a), to_q(b)).path)

    info.setStateValidityChecker(lambda state: checker.is_valid(to_q(state)))
    validator = Motions(info)
    info.setMotionValidator(validator)
    info.setup()
    start, goal = info.allocState(), info.allocState()
    set_q(start, scene.start)
    set_q(goal, scene.goal)
    setup = og.SimpleSetup(info)
    setup.setStartAndGoalStates(start, goal)
    return setup, info, to_q, validator


def ompl_run(scene: Scene, name: str, budget: float, interval: float) -> tuple[dict, list]:
    """One OMPL query: the final row and the anytime curve ``[(t, swept volume)]``."""
    from ompl import base as ob
    from ompl import geometric as og

    setup, info, to_q, _validator = ompl_setup(scene)
    setup.setOptimizationObjective(ob.PathLengthOptimizationObjective(info))
    planner = {
        "ompl RRTConnect + simplify": og.RRTConnect,
        "ompl RRTstar": og.RRTstar,
        "ompl BITstar": og.BITstar,
    }[name](info)
    setup.setPlanner(planner)
    started = time.perf_counter()
    curve = []
    if name == "ompl RRTConnect + simplify":
        setup.solve(budget)
        remaining = budget - (time.perf_counter() - started)
        if setup.haveExactSolutionPath() and remaining > 0:  # simplifySolution(0): no limit
            setup.simplifySolution(remaining)
    else:
        while time.perf_counter() - started < budget:
            setup.solve(min(interval, budget - (time.perf_counter() - started)))
            swept = _ompl_swept(scene, setup, to_q) if setup.haveExactSolutionPath() else np.nan
            curve.append((time.perf_counter() - started, swept))
    elapsed = time.perf_counter() - started
    swept = _ompl_swept(scene, setup, to_q) if setup.haveExactSolutionPath() else np.nan
    return {"time_s": round(elapsed, 3), "swept_volume": swept}, curve


def _ompl_swept(scene: Scene, setup, to_q) -> float:
    """Swept volume of OMPL's solution path, each straight segment in SUBSTEPS steps."""
    states = setup.getSolutionPath().getStates()
    waypoints = [to_q(s) for s in states]
    line = RiemannianMetric(scene.system, steps=SUBSTEPS)
    pieces = [line.geodesic(a, b).path for a, b in zip(waypoints[:-1], waypoints[1:])]
    path = np.vstack([pieces[0]] + [p[1:] for p in pieces[1:]])
    return float(path_swept_volume(scene.system, path))


def ours_run(scene: Scene, name: str, seed: int, budget: float, spaces: dict):
    """One query of our planners under MSV (one motion space per scene, tables reused)."""
    key = scene.name
    if key not in spaces:
        spaces[key] = scene.space("msv")
    space = spaces[key]
    curve: list[tuple[float, float]] = []
    if name == "msv rrt_star":
        planner = scene.planner("msv", algorithm="rrt_star", space=space)
        report = planner.solve(
            scene.start, scene.goal, seed=seed, time_limit=budget, max_nodes=10**7
        )
        curve = list(planner.history)
    else:
        planner = scene.planner("msv", connect=True, shortcut_attempts=100, space=space)
        report = planner.solve(scene.start, scene.goal, seed=seed, time_limit=budget)
    swept = report.swept_volume if report.solved else np.nan
    return {"time_s": round(report.planning_time, 3), "swept_volume": swept}, curve


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["narrow_passage", "arm_tight"])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--time-limit", type=float, default=40.0, help="s per query")
    parser.add_argument("--interval", type=float, default=5.0, help="s between curve samples")
    parser.add_argument("--planners", nargs="+", default=list(PLANNERS), choices=PLANNERS)
    parser.add_argument("--ompl-seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("results/bench_optimal"))
    args = parser.parse_args(argv)

    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    ou.RNG.setSeed(args.ompl_seed)
    rows, curves, spaces = [], [], {}
    for scene_name in args.scenes:
        scene = load_scene(scene_name)
        for seed in range(args.seeds):
            for name in args.planners:
                if name.startswith("msv"):
                    row, curve = ours_run(scene, name, seed, args.time_limit, spaces)
                else:
                    row, curve = ompl_run(scene, name, args.time_limit, args.interval)
                rows.append({"scene": scene_name, "planner": name, "seed": seed, **row})
                curves.extend(
                    {"scene": scene_name, "planner": name, "seed": seed, "t": t, "swept": v}
                    for t, v in curve
                )
                print(
                    f"{scene_name:15s} seed {seed:2d}  {name:28s} swept "
                    f"{row['swept_volume']:.4g} in {row['time_s']:.1f} s",
                    flush=True,
                )
    args.out.mkdir(parents=True, exist_ok=True)
    write_rows(args.out / "runs.csv", rows)
    write_rows(args.out / "curves.csv", curves)
    summary = _summary(rows)
    write_rows(args.out / "summary.csv", summary)
    print(f"\nmedian swept volume of the returned path (NaN: unsolved), {args.time_limit:g} s")
    for row in summary:
        print(
            f"{row['scene']:15s} {row['planner']:28s} solved {row['solved']:>5s}  median "
            f"{row['median_swept_volume']:.4g}"
        )
    _plot(curves, rows, args.out / "anytime.png", args.time_limit)
    print(f"wrote {args.out}/runs.csv, curves.csv, summary.csv, anytime.png")


def _summary(rows: list[dict]) -> list[dict]:
    out = []
    keys = sorted({(r["scene"], r["planner"]) for r in rows}, key=lambda k: (k[0], k[1]))
    for scene, planner in keys:
        values = np.array(
            [r["swept_volume"] for r in rows if (r["scene"], r["planner"]) == (scene, planner)]
        )
        solved = np.isfinite(values)
        median = float(np.median(np.where(solved, values, np.inf))) if len(values) else np.nan
        out.append(
            {
                "scene": scene,
                "planner": planner,
                "solved": f"{int(solved.sum())}/{len(values)}",
                "median_swept_volume": median,
            }
        )
    return out


def _plot(curves: list[dict], rows: list[dict], path: Path, budget: float) -> None:
    """Median best swept volume against time per scene (anytime planners as curves, the others
    as a point at their planning time)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenes = sorted({r["scene"] for r in rows})
    fig, axes = plt.subplots(1, len(scenes), figsize=(5 * len(scenes), 3.8), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        for planner in PLANNERS:
            points = [c for c in curves if c["scene"] == scene and c["planner"] == planner]
            if points:
                times = np.linspace(0, budget, 41)
                seeds = sorted({c["seed"] for c in points})
                grid = []
                for seed in seeds:
                    mine = sorted((c["t"], c["swept"]) for c in points if c["seed"] == seed)
                    values = [
                        min([v for t, v in mine if t <= s and np.isfinite(v)], default=np.inf)
                        for s in times
                    ]
                    grid.append(values)
                median = np.median(np.array(grid), axis=0)
                ax.plot(times, np.where(np.isfinite(median), median, np.nan), label=planner)
            else:
                done = [r for r in rows if r["scene"] == scene and r["planner"] == planner]
                if done:
                    t = np.median([r["time_s"] for r in done])
                    v = np.median([r["swept_volume"] for r in done])
                    ax.plot([t], [v], "o", label=planner)
        ax.set_title(scene)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("swept volume of the best path (median)")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
