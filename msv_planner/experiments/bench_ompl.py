"""Benchmark: MSV RRT vs OMPL's RRT and RRTConnect (default SE(2) metric) on the narrow passage.

Usage::

    python -m msv_planner.experiments.bench_ompl --width 0.68 --seeds 5 --out results/bench_ompl

All planners run in the same process on the same scene with the same validity checker: OMPL gets
``checker.is_valid`` as its state validity function and a motion validator that calls
``checker.motion_valid`` on the straight SE(2) segment (the Riemannian edge, checked so that no
vertex moves more than the scene's resolution between checks). OMPL uses its own SE(2) distance
``|dp| + 0.5 |dtheta|`` and its default range (0.2 x the space's extent), and, as a second row,
a range equal to our Riemannian step. OMPL's random generator can be seeded once per process, so
its trials are a deterministic sequence rather than per-seed reproducible.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from tqdm import tqdm

from msv_planner.experiments.bench_optimal import ompl_setup
from msv_planner.experiments.fanout import write_rows
from msv_planner.experiments.planning import (
    CsvLog,
    TrialRunner,
    print_table,
    summarise_rows,
)
from msv_planner.planning import Scene, load_scene


def ompl_trial(scene: Scene, planner_name: str, time_limit: float, step: float | None) -> dict:
    """One OMPL query; returns status, nodes (planner data vertices) and wall time (s)."""
    from ompl import base as ob
    from ompl import geometric as og

    setup, info, _, _validator = ompl_setup(scene)  # SE(2), the scene's checker
    planner = og.RRT(info) if planner_name == "RRT" else og.RRTConnect(info)
    if step is not None:
        planner.setRange(step)
    setup.setPlanner(planner)
    started = time.perf_counter()
    status = setup.solve(time_limit)
    elapsed = time.perf_counter() - started
    data = ob.PlannerData(info)
    planner.getPlannerData(data)
    exact = setup.haveExactSolutionPath()
    return {
        "status": "exact" if exact else str(status).lower().replace(" ", "_"),
        "nodes": int(data.numVertices()),
        "time_s": round(elapsed, 4),
        "range": round(planner.getRange(), 3),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=float, default=0.68, help="tunnel width (m)")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--time-limit", type=float, default=120.0, help="s per query")
    parser.add_argument("--ompl-seed", type=int, default=1)
    parser.add_argument(
        "--solved-edges", action="store_true", help="also MSV RRT with every edge a solved geodesic"
    )
    parser.add_argument(
        "--planners", nargs="+", default=None, help="keep planners whose name contains one of these"
    )
    parser.add_argument("--out", type=Path, default=Path("results/bench_ompl"))
    args = parser.parse_args(argv)

    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    ou.RNG.setSeed(args.ompl_seed)
    scene = load_scene("narrow_passage", tunnel_width=args.width)
    ours_step = scene.settings.step_size["riemannian"]
    runner = TrialRunner(time_limit=args.time_limit, max_nodes=10**7, shortcut_attempts=0)
    configurations = [
        ("msv RRT", lambda s: runner.run(scene, "msv", s).report),
        ("msv RRT-Connect", lambda s: runner.run(scene, "msv", s, connect=True).report),
        ("riemannian RRT (ours)", lambda s: runner.run(scene, "riemannian", s).report),
        ("ompl RRT (default range)", lambda s: ompl_trial(scene, "RRT", args.time_limit, None)),
        (
            "ompl RRT (range = our step)",
            lambda s: ompl_trial(scene, "RRT", args.time_limit, ours_step),
        ),
        (
            "ompl RRTConnect (default range)",
            lambda s: ompl_trial(scene, "RRTConnect", args.time_limit, None),
        ),
    ]
    if args.solved_edges:
        configurations.insert(
            1,
            (
                "msv RRT, solved edges",
                lambda s: runner.run(scene, "msv", s, solve_edges=True).report,
            ),
        )
    if args.planners:
        configurations = [c for c in configurations if any(p in c[0] for p in args.planners)]
    rows = []
    jobs = [(name, fn, seed) for name, fn in configurations for seed in range(args.seeds)]
    with CsvLog(args.out / "runs.csv") as log:
        for name, fn, seed in tqdm(jobs, desc=f"bench width {args.width:g}", unit="run"):
            result = fn(seed)
            if not isinstance(result, dict):
                result = {
                    "status": result.status.value,
                    "nodes": result.nodes,
                    "time_s": round(result.planning_time, 4),
                    "range": scene.settings.step_size[result.metric],
                }
            rows.append({"planner": name, "seed": seed, "width": args.width, **result})
            log.write(rows[-1])
    summary = summarise_rows(rows, ("planner",))
    write_rows(args.out / "summary.csv", summary)
    print(f"narrow passage, tunnel width {args.width:g} m, time limit {args.time_limit:g} s")
    print_table(summary, list(summary[0]))
    print(f"wrote {args.out}/runs.csv, summary.csv")


if __name__ == "__main__":
    main()
