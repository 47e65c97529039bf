"""Mean RRT nodes vs tunnel width, MSV vs Riemannian, arrowhead (the paper's narrow-passage plot).

Usage::

    python -m msv_planner.experiments.narrow_passage --seeds 5 --out results/narrow_passage
    python -m msv_planner.experiments.narrow_passage --seeds 50 --out results/narrow_passage_full

The arrowhead is 0.66 m wide edge-on and 0.70 m along its axis, so the default widths start just
above the infeasible limit. Writes ``runs.csv``, ``summary.csv`` and ``nodes_vs_width.png``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from msv_planner.experiments.fanout import write_rows
from msv_planner.experiments.planning import (
    METRICS,
    CsvLog,
    TrialRunner,
    draw_nodes_vs,
    print_table,
    summarise,
)
from msv_planner.planning import load_scene

DEFAULT_WIDTHS = (0.68, 0.7, 0.75, 0.8, 0.9, 1.0, 1.2)  # m


def plot(path: Path, summary: list[dict]) -> None:
    """Mean nodes (log scale) vs tunnel width, one line per metric; failures marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    draw_nodes_vs(ax, summary, "width")
    ax.set_xlabel("tunnel width (m)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--widths", type=float, nargs="+", default=list(DEFAULT_WIDTHS))
    parser.add_argument("--metrics", nargs="+", default=list(METRICS), choices=METRICS)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--connect", action="store_true", help="RRT-Connect instead of RRT")
    parser.add_argument("--solve-edges", action="store_true", help="no tabulated MSV edges")
    parser.add_argument("--length", type=float, default=None, help="wall thickness (m)")
    parser.add_argument("--time-limit", type=float, default=None, help="s, default per scene")
    parser.add_argument("--max-nodes", type=int, default=None)
    parser.add_argument("--out", type=Path, default=Path("results/narrow_passage"))
    args = parser.parse_args(argv)

    runner = TrialRunner(args.time_limit, args.max_nodes, args.solve_edges, shortcut_attempts=0)
    extra = {} if args.length is None else {"tunnel_length": args.length}
    scenes = {w: load_scene("narrow_passage", tunnel_width=w, **extra) for w in args.widths}
    jobs = [(w, m, s) for w in args.widths for m in args.metrics for s in range(args.seeds)]
    rows, trials = [], []
    with CsvLog(args.out / "runs.csv") as log:
        for width, metric, seed in tqdm(jobs, desc="narrow passage", unit="run"):
            trial = runner.run(scenes[width], metric, seed, args.connect)
            trial.scene = f"width={width:g}"
            trials.append(trial)
            rows.append({"width": width, **trial.row()})
            log.write(rows[-1])
    summary = summarise(trials)
    for row in summary:
        row["width"] = float(row.pop("scene").split("=")[1])
    summary.sort(key=lambda r: (r["width"], r["metric"]))
    write_rows(args.out / "summary.csv", summary)
    plot(args.out / "nodes_vs_width.png", summary)
    columns = [
        "width",
        "metric",
        "runs",
        "success_rate",
        "mean_nodes",
        "median_nodes",
        "mean_time_s",
    ]
    print_table(summary, columns)
    by = {(r["width"], r["metric"]): r["mean_nodes"] for r in summary}
    for width in args.widths:
        if (width, "msv") in by and (width, "riemannian") in by:
            ratio = by[(width, "riemannian")] / max(by[(width, "msv")], 1.0)
            print(f"width {width:g} m: Riemannian / MSV mean nodes = {ratio:.2f}")
    print(f"wrote {args.out}/runs.csv, summary.csv, nodes_vs_width.png ({np.sum(len(rows))} runs)")


if __name__ == "__main__":
    main()
