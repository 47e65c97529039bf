"""MSV RRT steering along blended table edges (the default) or along solved geodesics.

Usage::

    python -m msv_planner.experiments.solved_edges --seeds 20 --out results/solved_edges

Per scene and seed, three RRTs in turn (so the three see the same minutes of the machine): MSV
with blended tabulated edges, MSV with every tabulated edge polished by a warm Newton solve
(:class:`~msv_planner.planning.MotionSpace` ``solved_edges=True``), and the Riemannian RRT.
Prints per scene the mean nodes, the ms per node (total RRT time over total nodes) and its ratio
to the Riemannian planner's, and the mean swept volume after 100 shortcut attempts. Writes
``runs.csv`` and ``summary.csv``. Issue 13 asked for solved edges by default if they cost at most
2x the Riemannian planner per node (README, Planning).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tqdm import tqdm

from msv_planner.experiments.fanout import write_rows
from msv_planner.experiments.planning import CsvLog, TrialRunner, print_table
from msv_planner.planning import load_scene

SCENES = ("random_boxes", "narrow_passage", "crossroad", "arm_cluttered", "arm_tight")
#: configuration name -> (metric, solved edges)
CONFIGURATIONS = {
    "msv blends": ("msv", False),
    "msv solved": ("msv", True),
    "riemannian": ("riemannian", False),
}


def summarise(rows: list[dict]) -> list[dict]:
    """Per scene and configuration: runs, solved, mean nodes, ms per node and its ratio to the
    Riemannian RRT's, mean shortcut swept volume of the solved runs."""
    out = []
    for scene in dict.fromkeys(r["scene"] for r in rows):
        groups = {
            c: [r for r in rows if r["scene"] == scene and r["configuration"] == c]
            for c in CONFIGURATIONS
        }
        per_node = {
            c: 1000 * sum(r["time_s"] for r in g) / max(sum(r["nodes"] for r in g), 1)
            for c, g in groups.items()
            if g
        }
        for configuration, group in groups.items():
            if not group:
                continue
            solved = [r for r in group if r["status"] == "exact"]
            out.append(
                {
                    "scene": scene,
                    "configuration": configuration,
                    "runs": len(group),
                    "solved": len(solved),
                    "mean_nodes": round(sum(r["nodes"] for r in group) / len(group), 1),
                    "ms_per_node": round(per_node[configuration], 2),
                    "over_riemannian": round(per_node[configuration] / per_node["riemannian"], 2)
                    if "riemannian" in per_node
                    else float("nan"),
                    "mean_shortcut_swept_volume": round(
                        sum(r["shortcut_swept_volume"] for r in solved) / max(len(solved), 1), 4
                    ),
                }
            )
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--out", type=Path, default=Path("results/solved_edges"))
    args = parser.parse_args(argv)
    if args.seeds < 1:
        parser.error(f"--seeds must be at least 1, got {args.seeds}")
    runners = {False: TrialRunner(), True: TrialRunner(solved_edges=True)}
    scenes = {name: load_scene(name) for name in args.scenes}
    jobs = [(n, s, c) for n in args.scenes for s in range(args.seeds) for c in CONFIGURATIONS]
    rows = []
    with CsvLog(args.out / "runs.csv") as log:
        for name, seed, configuration in tqdm(jobs, desc="solved edges", unit="run"):
            metric, solved = CONFIGURATIONS[configuration]
            trial = runners[solved].run(scenes[name], metric, seed)
            rows.append({"configuration": configuration, **trial.row()})
            log.write(rows[-1])
    summary = summarise(rows)
    write_rows(args.out / "summary.csv", summary)
    print_table(summary, list(summary[0]))
    print(f"wrote {args.out}/runs.csv, summary.csv ({len(rows)} runs)")


if __name__ == "__main__":
    main()
