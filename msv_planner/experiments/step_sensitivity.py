"""Mean RRT nodes vs step size, MSV vs Riemannian: does a scene's verdict depend on the step?

Usage::

    python -m msv_planner.experiments.step_sensitivity --scenes crossroad arm_tight \\
        --scales 0.5 1 2 --seeds 20 --out results/step_sensitivity

Each scene's step sizes (``planner.step_size`` in its YAML, calibrated to the same mean vertex
reach for both metrics, see ``planning --calibrate``) are multiplied by each scale, for both
metrics alike. Writes ``runs.csv``, ``summary.csv`` and ``nodes_vs_step.png`` (one panel per
scene) and prints the Riemannian / MSV ratio of mean and of median nodes per scene and scale.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tqdm import tqdm

from msv_planner.experiments.fanout import write_rows
from msv_planner.experiments.planning import (
    METRICS,
    CsvLog,
    TrialRunner,
    draw_nodes_vs,
    print_table,
    summarise_rows,
)
from msv_planner.planning import load_scene

DEFAULT_SCALES = (0.5, 1.0, 2.0)


def plot(path: Path, summary: list[dict], scenes: list[str]) -> None:
    """One panel per scene: mean nodes vs step scale, one line per metric."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(scenes), figsize=(4 * len(scenes), 3.4), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        draw_nodes_vs(ax, [r for r in summary if r["scene"] == scene], "step_scale")
        ax.set_xscale("log", base=2)
        ax.set_xlabel("step size / calibrated step")
        ax.set_title(scene, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def ratios(summary: list[dict]) -> list[dict]:
    """Per scene and scale: Riemannian / MSV of the mean and of the median node counts."""
    by = {(r["scene"], r["step_scale"], r["metric"]): r for r in summary}
    out = []
    for (scene, scale, metric), msv in by.items():
        riemannian = by.get((scene, scale, "riemannian"))
        if metric != "msv" or riemannian is None:
            continue
        out.append(
            {
                "scene": scene,
                "step_scale": scale,
                "mean_ratio": round(riemannian["mean_nodes"] / max(msv["mean_nodes"], 1.0), 2),
                "median_ratio": round(
                    riemannian["median_nodes"] / max(msv["median_nodes"], 1.0), 2
                ),
            }
        )
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=["crossroad", "arm_tight"])
    parser.add_argument("--scales", type=float, nargs="+", default=list(DEFAULT_SCALES))
    parser.add_argument("--metrics", nargs="+", default=list(METRICS), choices=METRICS)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--time-limit", type=float, default=None, help="s, default per scene")
    parser.add_argument("--max-nodes", type=int, default=None)
    parser.add_argument("--out", type=Path, default=Path("results/step_sensitivity"))
    args = parser.parse_args(argv)
    if not all(scale > 0 for scale in args.scales):
        parser.error(f"--scales must be positive, got {args.scales}")

    runner = TrialRunner(args.time_limit, args.max_nodes, shortcut_attempts=0)
    scenes = {name: load_scene(name) for name in args.scenes}
    jobs = [
        (name, scale, metric, seed)
        for name in args.scenes
        for scale in args.scales
        for metric in args.metrics
        for seed in range(args.seeds)
    ]
    rows = []
    with CsvLog(args.out / "runs.csv") as log:
        for name, scale, metric, seed in tqdm(jobs, desc="step sensitivity", unit="run"):
            trial = runner.run(scenes[name], metric, seed, step_scale=scale)
            rows.append({"step_scale": scale, **trial.row()})
            log.write(rows[-1])
    summary = summarise_rows(rows, ("scene", "step_scale", "metric"))
    write_rows(args.out / "summary.csv", summary)
    plot(args.out / "nodes_vs_step.png", summary, args.scenes)
    columns = ["scene", "step_scale", "metric", "runs", "success_rate", "mean_nodes"]
    print_table(summary, [*columns, "median_nodes", "mean_time_s"])
    if found := ratios(summary):
        print("Riemannian / MSV nodes (> 1: MSV needs fewer):")
        print_table(found, ["scene", "step_scale", "mean_ratio", "median_ratio"])
    print(f"wrote {args.out}/runs.csv, summary.csv, nodes_vs_step.png ({len(rows)} runs)")


if __name__ == "__main__":
    main()
