"""MSV RRT vs Riemannian RRT on the paper's planning scenes (success, nodes, time, swept volume).

Usage::

    python -m msv_planner.experiments.planning --seeds 5 --out results/planning
    python -m msv_planner.experiments.planning --seeds 50 --out results/planning_full   # full run

Writes ``runs.csv`` (one row per scene, metric and seed), ``summary.csv`` (per scene and metric),
and ``figure.png`` (the paper's planning figure: MSV top row, Riemannian bottom row, the median run).

``--calibrate`` instead prints each scene's step sizes as a *reach*: the mean largest vertex
displacement (m) of one full step toward a uniform sample, in free space. The scenes' steps are
chosen so that both metrics have the same reach.
"""

from __future__ import annotations

import argparse
import csv
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from msv_planner.experiments.fanout import write_rows
from msv_planner.metric import metric_names
from msv_planner.planning import (
    CollisionChecker,
    PlanReport,
    Scene,
    load_scene,
    planning_metric,
    scene_names,
)
from msv_planner.planning.motion import world_vertices
from msv_planner.planning.space import EDGE_DEVIATION, MotionSpace

METRICS = metric_names()
#: Shortcut attempts on each found path: nodes, RRT time (``time_s``) and the raw path's
#: ``swept_volume`` are those of the tree as found; ``shortcut_swept_volume`` is after them.
DEFAULT_SHORTCUTS = 100
RUN_FIELDS = (
    "scene",
    "metric",
    "planner",
    "seed",
    "status",
    "nodes",
    "iterations",
    "time_s",
    "swept_volume",
)


@dataclass
class Trial:
    """One planning query and its report."""

    scene: str
    metric: str
    seed: int
    connect: bool
    report: PlanReport
    edges: dict

    def row(self) -> dict:
        r = self.report
        return {
            "scene": self.scene,
            "metric": self.metric,
            "planner": "rrt_connect" if self.connect else "rrt",
            "seed": self.seed,
            "status": r.status.value,
            "nodes": r.nodes,
            "iterations": r.iterations,
            "time_s": round(r.planning_time - r.shortcut_time, 4),  # RRT only
            "swept_volume": round(r.raw_swept_volume, 5) if r.solved else "",
            "shortcut_swept_volume": round(r.swept_volume, 5) if r.solved else "",
            "shortcut_s": round(r.shortcut_time, 4),
            "edges_tabulated": self.edges.get("tabulated", 0),
            "edges_solved": self.edges.get("solved", 0),
            "edges_solved_from_table": self.edges.get("solved from table", 0),
            "edges_line": self.edges.get("line", 0),
        }


class TrialRunner:
    """Runs queries, reusing one metric / motion space (and its d' table) per scene and metric.

    ``solve_edges`` makes every MSV edge a solved geodesic (no tabulated edges); ``solved_edges``
    polishes every tabulated edge by a warm solve (:class:`MotionSpace` ``solved_edges``); ``goal_memory``
    False runs the textbook RRT (see :class:`~msv_planner.planning.rrt.RRT`); ``edge_deviation``
    (m) is the spaces' (see :class:`~msv_planner.planning.space.MotionSpace`; 0: a colliding
    tabulated edge is never solved).
    """

    def __init__(
        self,
        time_limit: float | None = None,
        max_nodes: int | None = None,
        solve_edges: bool = False,
        shortcut_attempts: int = DEFAULT_SHORTCUTS,
        goal_memory: bool = True,
        edge_deviation: float = EDGE_DEVIATION,
        solved_edges: bool = False,
    ) -> None:
        self.time_limit, self.max_nodes = time_limit, max_nodes
        self.solved_edges = solved_edges
        self.edge_deviation = edge_deviation
        self.solve_edges = solve_edges
        self.shortcut_attempts = shortcut_attempts
        self.goal_memory = goal_memory
        self._spaces: dict[tuple, MotionSpace] = {}

    def space(self, scene: Scene, metric_name: str, solve_edges: bool | None = None) -> MotionSpace:
        solve_edges = self.solve_edges if solve_edges is None else solve_edges
        key = (scene.system.name, metric_name, solve_edges)
        if key not in self._spaces:
            metric = planning_metric(scene.system, metric_name)
            self._spaces[key] = scene.space(
                metric,
                tabulated_edges=not solve_edges,
                edge_deviation=self.edge_deviation,
                solved_edges=self.solved_edges,
            )
        space = self._spaces[key]
        lower, upper = scene.sampling_box()  # same system, maybe another workspace
        space.lower, space.upper = lower, upper
        return space

    def run(
        self,
        scene: Scene,
        metric_name: str,
        seed: int,
        connect: bool = False,
        solve_edges: bool | None = None,
        step_scale: float = 1.0,
        observe: Callable[[MotionSpace, CollisionChecker], MotionSpace] | None = None,
    ) -> Trial:
        """One query; ``step_scale`` multiplies the scene's step size for this metric, and
        ``observe(space, checker)`` may return a stand-in for the space that records what the
        planner asks of it (see ``goal_extensions``)."""
        space = self.space(scene, metric_name, solve_edges)
        before = dict(space.stats)
        step = step_scale * scene.step_size(space.metric)
        checker = scene.checker()
        planner = scene.planner(
            space.metric,
            connect=connect,
            space=space if observe is None else observe(space, checker),
            checker=checker,
            step_size=step,
            shortcut_attempts=self.shortcut_attempts,
            goal_memory=self.goal_memory,
        )
        report = planner.solve(
            scene.start,
            scene.goal,
            seed=seed,
            time_limit=self.time_limit or scene.settings.time_limit,
            max_nodes=self.max_nodes or scene.settings.max_nodes,
        )
        edges = {k: v - before[k] for k, v in space.stats.items()}
        return Trial(scene.name, metric_name, seed, connect, report, edges)


def summarise(trials: list[Trial], keys=("scene", "metric", "planner")) -> list[dict]:
    """:func:`summarise_rows` of the trials' rows."""
    return summarise_rows([t.row() for t in trials], keys)


def summarise_rows(rows: list[dict], keys: tuple[str, ...]) -> list[dict]:
    """Per group of ``keys``: success rate, mean / median nodes and wall time, and the mean swept
    volume of the solved runs (when the rows have one). Failed runs count with their nodes and
    time at the limit."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in keys), []).append(row)
    out = []
    for key, group in groups.items():
        solved = [r for r in group if r["status"] == "exact"]  # rows of runs or of a runs.csv
        nodes = np.array([r["nodes"] for r in group], dtype=float)
        times = np.array([r["time_s"] for r in group], dtype=float)
        entry = {
            **dict(zip(keys, key)),
            "runs": len(group),
            "success_rate": round(len(solved) / len(group), 3),
            "mean_nodes": round(float(nodes.mean()), 1),
            "median_nodes": float(np.median(nodes)),
            "mean_time_s": round(float(times.mean()), 3),
            "median_time_s": round(float(np.median(times)), 3),
        }
        for column in ("swept_volume", "shortcut_swept_volume"):
            if column in group[0]:
                volumes = [float(r[column]) for r in solved if r[column] != ""]
                entry[f"mean_{column}"] = round(float(np.mean(volumes)), 4) if volumes else ""
        out.append(entry)
    return out


def compare_metrics(rows: list[dict]) -> list[dict]:
    """Per scene and planner run under both metrics: MSV and Riemannian mean (median) nodes, the
    ratio of the means, the two-sided Mann-Whitney U p-value of the node counts, and the mean
    swept volume of each metric's solved paths, raw and shortcut."""
    from scipy.stats import mannwhitneyu

    groups: dict[tuple, dict[str, list[dict]]] = {}
    for row in rows:
        groups.setdefault((row["scene"], row["planner"]), {}).setdefault(row["metric"], []).append(
            row
        )
    out = []
    for (scene, planner), by_metric in groups.items():
        if set(by_metric) != set(METRICS):
            continue
        nodes = {m: np.array([float(r["nodes"]) for r in by_metric[m]]) for m in METRICS}
        entry = {"scene": scene, "planner": planner}
        for m in METRICS:
            entry[f"{m}_nodes"] = f"{nodes[m].mean():.0f} ({np.median(nodes[m]):.0f})"
        entry["riemannian_over_msv"] = round(nodes["riemannian"].mean() / nodes["msv"].mean(), 2)
        entry["mann_whitney_p"] = float(
            f"{mannwhitneyu(nodes['msv'], nodes['riemannian']).pvalue:.2g}"
        )
        for column in ("swept_volume", "shortcut_swept_volume"):
            values = {m: [r.get(column, "") for r in by_metric[m]] for m in METRICS}  # "": unsolved
            volumes = [np.mean([float(v) for v in values[m] if v != ""] or np.nan) for m in METRICS]
            entry[column] = " / ".join(f"{v:.3g}" for v in volumes)
        out.append(entry)
    return out


class CsvLog:
    """A CSV file written row by row and flushed, so long runs can be inspected while they go."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._handle = path.open("w", newline="")
        self._writer: csv.DictWriter | None = None

    def write(self, row: dict) -> None:
        if self._writer is None:
            self._writer = csv.DictWriter(self._handle, fieldnames=list(row))
            self._writer.writeheader()
        self._writer.writerow(row)
        self._handle.flush()

    def __enter__(self) -> CsvLog:
        return self

    def __exit__(self, *exc) -> None:
        self._handle.close()


def print_table(rows: list[dict], columns: list[str]) -> None:
    """Print rows as an aligned text table."""
    widths = [max(len(c), *(len(str(r[c])) for r in rows)) for c in columns]
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths)))
    for row in rows:
        print("  ".join(str(row[c]).ljust(w) for c, w in zip(columns, widths)))


def draw_nodes_vs(ax, summary: list[dict], parameter: str) -> None:
    """Mean nodes (log scale) vs ``summary[i][parameter]``, one line per metric; success rates
    below 100 % are written beside their point."""
    for metric, style in zip(METRICS, ("o-", "s--")):
        rows = sorted((r for r in summary if r["metric"] == metric), key=lambda r: r[parameter])
        if not rows:
            continue
        ax.plot([r[parameter] for r in rows], [r["mean_nodes"] for r in rows], style, label=metric)
        for r in rows:
            if r["success_rate"] < 1:
                ax.annotate(f"{r['success_rate']:.0%}", (r[parameter], r["mean_nodes"]), fontsize=7)
    ax.set_ylabel("mean nodes (RRT)")
    ax.set_yscale("log")
    ax.legend()
    ax.grid(True, alpha=0.3)


def median_trial(trials: list[Trial]) -> Trial:
    """The trial whose node count is closest to the median (the first of ties)."""
    nodes = np.array([t.report.nodes for t in trials])
    return trials[int(np.argmin(np.abs(nodes - np.median(nodes))))]


def planning_figure(
    path: Path, scenes: list[Scene], trials: list[Trial], runs: dict | None = None
) -> bool:
    """The paper's figure: one column per scene, MSV on the top row, Riemannian on the bottom;
    each panel shows the run with the median node count of its scene and metric (``runs`` gives
    the size of each (scene, metric) group when ``trials`` holds only the median runs). Only
    planar scenes are drawn (``ur5_plan`` draws the spatial one); False when none was."""
    scenes = [scene for scene in scenes if scene.system.planar]
    if not scenes:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from msv_planner.planning.plotting import draw_report

    fig, axes = plt.subplots(2, len(scenes), figsize=(3.2 * len(scenes), 6.6), squeeze=False)
    for column, scene in enumerate(scenes):
        for row, metric in enumerate(METRICS):
            ax = axes[row, column]
            found = [t for t in trials if t.scene == scene.name and t.metric == metric]
            title = f"{scene.name}\n{metric}: no run"
            if found:
                shown = median_trial(found)
                draw_report(ax, scene, shown.report)
                count = (runs or {}).get((scene.name, metric), len(found))
                title = (
                    f"{scene.name}\n{metric}: {shown.report.nodes} nodes (median run of {count})"
                )
            ax.set_title(title, fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return True


def step_reach(space: MotionSpace, step: float, pairs: int = 60, seed: int = 0) -> float:
    """Mean largest vertex displacement (m) of a ``step``-long edge toward uniform samples."""
    rng = np.random.default_rng(seed)
    reach = []
    for _ in range(pairs):
        edge = space.steer(space.sample(rng), space.sample(rng), step)
        vertices = world_vertices(space.system, edge.path)
        reach.append(np.linalg.norm(vertices - vertices[0], axis=-1).max())
    return float(np.mean(reach))


def calibrate(scenes: list[Scene], runner: TrialRunner) -> None:
    """Print the reach of each scene's step sizes (one row per system and metric)."""
    rows, seen = [], set()
    for scene in scenes:
        for metric, step in scene.settings.step_size.items():
            if (scene.system.name, metric, step) in seen:
                continue
            seen.add((scene.system.name, metric, step))
            reach = step_reach(runner.space(scene, metric), step)
            rows.append(
                {
                    "system": scene.system.name,
                    "metric": metric,
                    "step": step,
                    "reach_m": round(reach, 3),
                }
            )
    print_table(rows, ["system", "metric", "step", "reach_m"])


def redraw(runs_csv: Path, scenes: list[Scene], runner: TrialRunner, path: Path) -> None:
    """Re-run the median seed of each scene and metric listed in ``runs_csv`` and draw them."""
    with runs_csv.open() as handle:
        rows = list(csv.DictReader(handle))
    trials, counts = [], {}
    for scene in scenes:
        for metric in METRICS:
            group = [r for r in rows if r["scene"] == scene.name and r["metric"] == metric]
            if not group:
                continue
            counts[(scene.name, metric)] = len(group)
            nodes = np.array([int(r["nodes"]) for r in group])
            row = group[int(np.argmin(np.abs(nodes - np.median(nodes))))]
            trial = runner.run(scene, metric, int(row["seed"]), row["planner"] == "rrt_connect")
            trials.append(trial)
            print(
                f"{scene.name} {metric}: seed {row['seed']}, {trial.report.nodes} nodes "
                f"(csv: {row['nodes']}), median of {len(group)}"
            )
    if planning_figure(path, scenes, trials, counts):
        print(f"wrote {path}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="+", default=scene_names())
    parser.add_argument("--metrics", nargs="+", default=list(METRICS), choices=METRICS)
    parser.add_argument("--seeds", type=int, default=5, help="seeds per scene and metric")
    parser.add_argument("--connect", action="store_true", help="RRT-Connect instead of RRT")
    parser.add_argument("--solve-edges", action="store_true", help="no tabulated MSV edges")
    parser.add_argument("--time-limit", type=float, default=None, help="s, default per scene")
    parser.add_argument("--max-nodes", type=int, default=None, help="default per scene")
    parser.add_argument(
        "--shortcuts", type=int, default=DEFAULT_SHORTCUTS, help="shortcut attempts per path"
    )
    parser.add_argument(
        "--no-goal-memory",
        action="store_true",
        help="textbook RRT: retry the goal from the nearest node even after its step collided",
    )
    parser.add_argument(
        "--edge-deviation",
        type=float,
        default=EDGE_DEVIATION,
        help="m: colliding tabulated MSV edges within this are solved (0: never)",
    )
    parser.add_argument("--out", type=Path, default=Path("results/planning"))
    parser.add_argument("--calibrate", action="store_true", help="print step reaches and exit")
    parser.add_argument(
        "--compare-from",
        type=Path,
        default=None,
        help="print and write comparison.csv (MSV vs Riemannian per scene) from a runs.csv",
    )
    parser.add_argument(
        "--figure-from",
        type=Path,
        default=None,
        help="redraw figure.png from a runs.csv: re-run each median seed (runs are deterministic)",
    )
    args = parser.parse_args(argv)

    scenes = [load_scene(name) for name in args.scenes]
    runner = TrialRunner(
        args.time_limit,
        args.max_nodes,
        args.solve_edges,
        args.shortcuts,
        goal_memory=not args.no_goal_memory,
        edge_deviation=args.edge_deviation,
    )
    if args.calibrate:
        calibrate(scenes, runner)
        return
    if args.figure_from is not None:
        redraw(args.figure_from, scenes, runner, args.out / "figure.png")
        return
    if args.compare_from is not None:
        with args.compare_from.open() as handle:
            report_comparison(list(csv.DictReader(handle)), args.out)
        return
    jobs = [(s, m, seed) for s in scenes for m in args.metrics for seed in range(args.seeds)]
    trials = []
    with CsvLog(args.out / "runs.csv") as log:
        for scene, metric, seed in tqdm(jobs, desc="planning", unit="run"):
            trials.append(runner.run(scene, metric, seed, args.connect))
            log.write(trials[-1].row())
    summary = summarise(trials)
    write_rows(args.out / "summary.csv", summary)
    drawn = planning_figure(args.out / "figure.png", scenes, trials)
    print_table(
        summary,
        [
            "scene",
            "metric",
            "planner",
            "runs",
            "success_rate",
            "mean_nodes",
            "median_nodes",
            "mean_time_s",
            "mean_swept_volume",
            "mean_shortcut_swept_volume",
        ],
    )
    report_comparison([t.row() for t in trials], args.out)
    print(f"wrote {args.out}/runs.csv, summary.csv" + (", figure.png" if drawn else ""))


def report_comparison(rows: list[dict], out: Path) -> None:
    """Print :func:`compare_metrics` of ``rows`` and write it to ``out/comparison.csv``."""
    comparison = compare_metrics(rows)
    if comparison:
        print("MSV vs Riemannian (nodes: mean (median); swept volume: MSV / Riemannian):")
        print_table(comparison, list(comparison[0]))
        write_rows(out / "comparison.csv", comparison)


if __name__ == "__main__":
    main()
