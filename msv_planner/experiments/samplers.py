"""Uniform vs metric-volume sampling in MSV RRT: nodes, success and time per scene.

``python -m msv_planner.experiments.samplers --seeds 50 [--scenes ...] [--widths 0.7 0.8 1.0]``
runs RRT under the MSV metric with ``MotionSpace(sampler="uniform")`` and
``sampler="metric_volume"`` (:mod:`msv_planner.planning.sampling`) on each scene and on the
narrow passage at each tunnel width, the same seeds for both, and prints the median nodes, the
success rate and the median time (and writes them to ``--out``, a CSV). On free bodies the two
samplers draw the very same configurations (the metric-volume density is constant there, which
the sampler detects): there the metric-volume row *is* the uniform one, planned once and marked
``same draws``.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np
from scipy.stats import mannwhitneyu

from msv_planner.planning import load_scene, planning_metric
from msv_planner.planning.sampling import make_sampler

SCENES = ("random_boxes", "narrow_passage", "crossroad", "arm_cluttered", "arm_tight")
WIDTHS = (0.7, 0.8, 1.0)
SAMPLER_NAMES = ("uniform", "metric_volume")


def run(scene, sampler: str, seeds: int, time_limit: float, max_nodes: int) -> dict:
    metric = planning_metric(scene.system, "msv")
    space = scene.space(metric, sampler=sampler)
    planner = scene.planner(metric, space=space)
    nodes, times, solved = [], [], 0
    for seed in range(seeds):
        began = time.perf_counter()
        report = planner.solve(
            scene.start, scene.goal, seed=seed, time_limit=time_limit, max_nodes=max_nodes
        )
        times.append(time.perf_counter() - began)
        nodes.append(report.nodes)
        solved += report.solved
    return {
        "per_seed_nodes": nodes,
        "nodes": float(np.median(nodes)),
        "mean_nodes": float(np.mean(nodes)),
        "success": solved / seeds,
        "time": float(np.median(times)),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--scenes", nargs="*", default=list(SCENES))
    parser.add_argument("--widths", nargs="*", type=float, default=list(WIDTHS))
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--max-nodes", type=int, default=20_000)
    parser.add_argument("--out", type=Path, default=Path("results/samplers.csv"))
    args = parser.parse_args(argv)
    problems = [(name, {}) for name in args.scenes]
    problems += [("narrow_passage", {"tunnel_width": w}) for w in args.widths]
    print(f"# {args.seeds} seeds, time limit {args.time_limit} s, max nodes {args.max_nodes}")
    print(
        f"{'problem':24} {'sampler':14} {'median nodes':>12} {'mean nodes':>10} "
        f"{'success':>7} {'median s':>8}"
    )
    rows = []
    for name, overrides in problems:
        scene = load_scene(name, **overrides)
        label = name + (f" w={overrides['tunnel_width']}" if overrides else "")
        uniform = run(scene, "uniform", args.seeds, args.time_limit, args.max_nodes)
        metric = planning_metric(scene.system, "msv")
        same = make_sampler("metric_volume", scene.system, metric, *scene.sampling_box())
        if same.constant:  # the very same draws: planning again would repeat every run
            volume = dict(uniform, note="same draws")
        else:
            volume = run(scene, "metric_volume", args.seeds, args.time_limit, args.max_nodes)
            if args.seeds > 1:  # two-sided Mann-Whitney U on the node counts
                test = mannwhitneyu(uniform["per_seed_nodes"], volume["per_seed_nodes"])
                volume["note"] = f"Mann-Whitney p = {test.pvalue:.2g}"
        for sampler, row in zip(SAMPLER_NAMES, (uniform, volume)):
            print(
                f"{label:24} {sampler:14} {row['nodes']:12.0f} {row['mean_nodes']:10.1f} "
                f"{row['success']:7.2f} {row['time']:8.2f} {row.get('note', '')}",
                flush=True,
            )
            rows.append({"problem": label, "sampler": sampler, "seeds": args.seeds, **row})
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with open(args.out, "w", newline="") as f:  # after every problem: a killed run keeps it
            writer = csv.DictWriter(f, fieldnames=[*rows[0], "note"], extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)


if __name__ == "__main__":
    main()
