"""First and second PRM query on the same scene: the second reuses the roadmap.

``python -m msv_planner.experiments.prm_reuse [--scenes narrow_passage arm_tight] [--metric msv]``
prints, per scene, the first query's time (the roadmap is built), the same query again, and the
reversed query (goal to start: only the ends are looked up, the path's edges are already built)
and a query between two new random valid configurations (joined to the roadmap, a few edges
built), with the edges built by each. Acceptance (issue 17): second <= first / 10.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from msv_planner.planning import PRM, load_scene, planning_metric

SCENES = ("narrow_passage", "arm_tight")


def measure(name: str, metric_name: str, seed: int, time_limit: float) -> list[tuple]:
    scene = load_scene(name)
    space = scene.space(planning_metric(scene.system, metric_name))
    prm = PRM(space, scene.checker())
    rows, checker, rng, fresh = [], scene.checker(), np.random.default_rng(seed + 1), []
    while len(fresh) < 2:  # a new pair of valid ends: they must be joined to the roadmap
        q = space.sample(rng)
        if checker.explain(q) is None:
            fresh.append(q)
    for label, start, goal in (
        ("first", scene.start, scene.goal),
        ("second", scene.start, scene.goal),
        ("reversed", scene.goal, scene.start),
        ("new ends", fresh[0], fresh[1]),
    ):
        began = time.perf_counter()
        report = prm.solve(start, goal, seed=seed, time_limit=time_limit)
        elapsed = time.perf_counter() - began
        rows.append((label, elapsed, report, dict(prm.query_stats)))
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--metric", default="msv")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=300.0)
    args = parser.parse_args(argv)
    print(
        f"{'scene':16} {'query':9} {'time s':>9} {'ratio':>7} {'status':7} {'vertices':>8} "
        f"{'built':>6} {'swept':>8}"
    )
    for name in args.scenes:
        rows = measure(name, args.metric, args.seed, args.time_limit)
        first = rows[0][1]
        for label, elapsed, report, stats in rows:
            print(
                f"{name:16} {label:9} {elapsed:9.4f} {elapsed / first:7.4f} "
                f"{report.status.value:7} {report.nodes:8d} {stats['edges built']:6d} "
                f"{report.swept_volume:8.3f}"
            )
        ok = rows[1][1] <= first / 10
        print(f"{name:16} second <= first / 10: {'yes' if ok else 'NO'}")


if __name__ == "__main__":
    main()
