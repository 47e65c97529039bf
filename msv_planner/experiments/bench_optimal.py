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
distance; its motions are checked with ``checker.motion_valid`` on the straight chart segment
(in ``SUBSTEPS`` steps, the motion that is then measured and re-checked).
The anytime planners are sampled every ``--interval`` s (OMPL: ``solve`` called again continues
the same tree); the curves go to ``curves.csv`` and ``anytime.png``, the final paths to
``runs.csv`` and the medians to ``summary.csv``. Every returned path is re-checked at 5 mm with
no clearance margin (``valid_5mm``) and compared with the obstacle-free d'(start, goal)
(``above_floor``); ``cpu_s`` is the CPU time of the run (the budgets are wall time). ``--merge``
combines the folders of runs split between processes. OMPL's random generator is seeded once per
process (``--ompl-seed``): its trials are a deterministic sequence, not per-seed reproducible.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from msv_planner.experiments.fanout import write_rows
from msv_planner.metric import RiemannianMetric, distance, path_swept_volume
from msv_planner.planning import Scene, load_scene

RECHECK_RESOLUTION = 0.005  # m: the independent re-check of every returned path
# the floor d'(start, goal) is solved at this M: d' at M steps is the action of an M-step path and
# falls toward the continuum value as M grows (0.2 % from M = 20 to 160 on the wide tunnel), so a
# returned path of hundreds of rows may sweep less than the M = 20 value
FLOOR_STEPS = 160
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
    # the straight chart segment in SUBSTEPS steps, exactly the motion _ompl_path measures and
    # re-checks: with 2 steps the checker's subdivision follows the group's geodesic between
    # them, which for SE(2) is not the straight (x, y, yaw) segment (paths then failed the re-check)
    line = RiemannianMetric(scene.system, steps=SUBSTEPS)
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
    path = _ompl_path(scene, setup, to_q) if setup.haveExactSolutionPath() else None
    swept = np.nan if path is None else float(path_swept_volume(scene.system, path))
    return {"time_s": round(elapsed, 3), "swept_volume": swept}, curve, path


def _ompl_path(scene: Scene, setup, to_q) -> np.ndarray:
    """OMPL's solution path in configurations, each straight segment in SUBSTEPS steps."""
    states = setup.getSolutionPath().getStates()
    waypoints = [to_q(s) for s in states]
    line = RiemannianMetric(scene.system, steps=SUBSTEPS)
    pieces = [line.geodesic(a, b).path for a, b in zip(waypoints[:-1], waypoints[1:])]
    return np.vstack([pieces[0]] + [p[1:] for p in pieces[1:]])


def _ompl_swept(scene: Scene, setup, to_q) -> float:
    """Swept volume of OMPL's solution path, each straight segment in SUBSTEPS steps."""
    return float(path_swept_volume(scene.system, _ompl_path(scene, setup, to_q)))


def ours_run(scene: Scene, name: str, seed: int, budget: float, spaces: dict, geodesic: int = 0):
    """One query of our planners under MSV (one motion space per scene, tables reused), with
    ``geodesic`` more shortcut attempts along solved geodesics after the straight ones."""
    key = scene.name
    if key not in spaces:
        spaces[key] = scene.space("msv")
    space = spaces[key]
    curve: list[tuple[float, float]] = []
    if name == "msv rrt_star":
        planner = scene.planner(
            "msv", algorithm="rrt_star", space=space, geodesic_shortcut_attempts=geodesic
        )
        report = planner.solve(
            scene.start, scene.goal, seed=seed, time_limit=budget, max_nodes=10**7
        )
        curve = list(report.history)
    else:
        planner = scene.planner(
            "msv",
            connect=True,
            shortcut_attempts=100,
            space=space,
            geodesic_shortcut_attempts=geodesic,
        )
        report = planner.solve(scene.start, scene.goal, seed=seed, time_limit=budget)
    swept = report.swept_volume if report.solved else np.nan
    path = report.path if report.solved else None
    return {"time_s": round(report.planning_time, 3), "swept_volume": swept}, curve, path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["narrow_passage", "arm_tight"])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--time-limit", type=float, default=40.0, help="s per query")
    parser.add_argument("--interval", type=float, default=5.0, help="s between curve samples")
    parser.add_argument("--planners", nargs="+", default=list(PLANNERS), choices=PLANNERS)
    parser.add_argument("--ompl-seed", type=int, default=1)
    parser.add_argument(
        "--geodesic-shortcuts",
        type=int,
        default=0,
        help="our planners: shortcut attempts along solved geodesics after the straight ones",
    )
    parser.add_argument("--out", type=Path, default=Path("results/bench_optimal"))
    parser.add_argument(
        "--merge",
        nargs="+",
        type=Path,
        metavar="DIR",
        help="plan nothing: concatenate the runs.csv and curves.csv of these earlier --out "
        "folders (e.g. scenes split between processes) and write them, the summary and the "
        "figure to --out",
    )
    args = parser.parse_args(argv)
    if args.merge:
        rows, curves = merge_results(args.merge)
        _report(rows, curves, args.out, args.time_limit)
        return

    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    ou.RNG.setSeed(args.ompl_seed)
    rows, curves, spaces = [], [], {}
    for scene_name in args.scenes:
        scene = load_scene(scene_name)
        # the independent re-check: every returned path at 5 mm with no clearance margin
        recheck = scene.checker(resolution=RECHECK_RESOLUTION, margin=0.0)
        # obstacle-free d'(start, goal)
        floor = distance(scene.system, scene.start, scene.goal, steps=FLOOR_STEPS)
        for seed in range(args.seeds):
            for name in args.planners:
                cpu = time.process_time()
                if name.startswith("msv"):
                    row, curve, path = ours_run(
                        scene, name, seed, args.time_limit, spaces, args.geodesic_shortcuts
                    )
                else:
                    row, curve, path = ompl_run(scene, name, args.time_limit, args.interval)
                # budgets are wall time: on a loaded machine a run gets less CPU than its budget
                row["cpu_s"] = round(time.process_time() - cpu, 3)
                row.update(_checks(recheck, floor, path, row["swept_volume"]))
                if row["valid_5mm"] is False:  # keep it for a look
                    tag = f"{scene_name}_{name.replace(' ', '_').replace('+', '')}_{seed}"
                    args.out.mkdir(parents=True, exist_ok=True)
                    np.save(args.out / f"invalid_{tag}.npy", path)
                rows.append({"scene": scene_name, "planner": name, "seed": seed, **row})
                curves.extend(
                    {"scene": scene_name, "planner": name, "seed": seed, "t": t, "swept": v}
                    for t, v in curve
                )
                print(
                    f"{scene_name:15s} seed {seed:2d}  {name:28s} swept "
                    f"{row['swept_volume']:.4g} in {row['time_s']:.1f} s ({row['cpu_s']:.1f} s CPU)",
                    flush=True,
                )
            _write_raw(rows, curves, args.out)  # after every seed: a killed run keeps its rows
    _report(rows, curves, args.out, args.time_limit)


def _checks(recheck, floor: float, path, swept: float) -> dict:
    """``valid_5mm``: the path passes the 5 mm re-check; ``above_floor``: its swept volume is not
    below the obstacle-free d'(start, goal) (both empty when unsolved)."""
    if path is None:
        return {"floor": floor, "valid_5mm": "", "above_floor": ""}
    return {
        "floor": floor,
        "valid_5mm": bool(recheck.is_valid(path[0]) and recheck.motion_valid(path)),
        "above_floor": bool(swept >= floor * (1 - 1e-4)),
    }


def _write_raw(rows: list[dict], curves: list[dict], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    write_rows(out / "runs.csv", rows)
    if curves:
        write_rows(out / "curves.csv", curves)


def merge_results(folders: list[Path]) -> tuple[list[dict], list[dict]]:
    """The rows of ``runs.csv`` and ``curves.csv`` of several ``--out`` folders, concatenated
    (numbers parsed back; a folder without ``curves.csv`` contributes no curve)."""
    import csv

    rows, curves = [], []
    for folder in folders:
        with (folder / "runs.csv").open(newline="") as handle:
            for r in csv.DictReader(handle):
                numbers = {"seed": int(r["seed"]), "time_s": float(r["time_s"])}
                if "cpu_s" in r:
                    numbers["cpu_s"] = float(r["cpu_s"])
                numbers["swept_volume"] = float(r["swept_volume"])
                rows.append({**r, **numbers})
        if (folder / "curves.csv").exists():
            with (folder / "curves.csv").open(newline="") as handle:
                for c in csv.DictReader(handle):
                    curves.append(
                        {
                            "scene": c["scene"],
                            "planner": c["planner"],
                            "seed": int(c["seed"]),
                            "t": float(c["t"]),
                            "swept": float(c["swept"]),
                        }
                    )
    return rows, curves


def _report(rows: list[dict], curves: list[dict], out: Path, budget: float) -> None:
    """Write runs, curves, summary and figure to ``out`` and print the medians."""
    _write_raw(rows, curves, out)
    summary = _summary(rows)
    write_rows(out / "summary.csv", summary)
    print(f"\nmedian swept volume of the returned path (NaN: unsolved), {budget:g} s")
    for row in summary:
        print(
            f"{row['scene']:15s} {row['planner']:28s} solved {row['solved']:>5s}  median "
            f"{row['median_swept_volume']:.4g}  valid at 5 mm {row['valid_5mm']}, "
            f"not below d' {row['above_floor']}"
        )
    _plot(curves, rows, out / "anytime.png", budget)
    print(f"wrote {out}/runs.csv, curves.csv, summary.csv, anytime.png")


def _summary(rows: list[dict]) -> list[dict]:
    out = []
    keys = sorted({(r["scene"], r["planner"]) for r in rows}, key=lambda k: (k[0], k[1]))
    for scene, planner in keys:
        values = np.array(
            [r["swept_volume"] for r in rows if (r["scene"], r["planner"]) == (scene, planner)]
        )
        mine = [r for r in rows if (r["scene"], r["planner"]) == (scene, planner)]
        solved = np.isfinite(values)
        median = float(np.median(np.where(solved, values, np.inf))) if len(values) else np.nan
        out.append(
            {
                "scene": scene,
                "planner": planner,
                "solved": f"{int(solved.sum())}/{len(values)}",
                "median_swept_volume": median,
                "median_cpu_s": float(np.median([float(r.get("cpu_s", np.nan)) for r in mine])),
                # of the solved runs (True, or "True" read back from a CSV)
                "valid_5mm": sum(str(r.get("valid_5mm")) == "True" for r in mine),
                "above_floor": sum(str(r.get("above_floor")) == "True" for r in mine),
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
    ncols = min(3, len(scenes))
    nrows = -(-len(scenes) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5 * ncols, 3.8 * nrows), squeeze=False)
    for ax in axes.flat[len(scenes) :]:
        ax.set_visible(False)
    for ax, scene in zip(axes.flat, scenes):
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
