"""The paper's geodesic figure (section III, "Geodesics for different systems ..."): MSV vs Riemannian.

For each pair of configurations it solves the minimum swept-volume geodesic (top row) and the
canonical Riemannian one (bottom row, ``metric="riemannian"``) and draws both as body snapshots along
the path, coloured from the start (red) to the goal (green). Panels are titled with the swept volume
of the path (``GeodesicResult.length``, the exact discrete action), so the reader sees MSV <= Riemannian.

    python -m msv_planner.experiments.geodesic_figure --out results/geodesics [--steps 20]

Writes ``geodesics.png`` and ``geodesics.csv`` (system, pair, metric, swept_volume, solve_time_s) and
prints a table. ``solve_time_s`` is the wall time of the ``geodesic()`` call (it includes building the
shooting problem the first time a system is solved).

:func:`draw_configuration` draws one configuration of a planar system (free body or arm) and is meant
to be reused by other figures.
"""

from __future__ import annotations

import argparse
import csv
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from matplotlib.colors import LinearSegmentedColormap  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from msv_planner.metric import GeodesicResult, geodesic  # noqa: E402
from msv_planner.systems import KinematicSystem, load_system  # noqa: E402

COLUMNS = ("system", "pair", "metric", "swept_volume", "solve_time_s")
METRICS = ("msv", "riemannian")
METRIC_LABELS = {"msv": "MSV", "riemannian": "Riemannian"}
#: start (red) -> goal (green), through a dark yellow so that the middle snapshots stay visible.
START_GOAL_CMAP = LinearSegmentedColormap.from_list("start_goal", ["#d62728", "#e6a117", "#2ca02c"])
SNAPSHOTS = 10  # about this many body snapshots per path (every k-th configuration)


@dataclass(frozen=True)
class GeodesicPair:
    """A pair of configurations (user coordinates) of a built-in system shown in the figure."""

    system: str
    label: str
    start: tuple[float, ...]
    goal: tuple[float, ...]


PI = np.pi
#: The figure's columns, left to right as in the paper: rod (x2), arrowhead, bracket, arms.
FIGURE_PAIRS: tuple[GeodesicPair, ...] = (
    # a large rotation (144 deg) with a sideways translation: MSV turns, slides along the rod, turns
    GeodesicPair("rod", "rotate+shift", (0.0, 0.0, 0.0), (0.0, 1.0, 0.8 * PI)),
    # a translation across the rod: MSV turns it, slides lengthwise and turns back
    GeodesicPair("rod", "across", (0.0, 0.0, PI / 2), (1.5, 0.0, PI / 2)),
    # a sideways translation: the turnpike is a translation along the arrow's axis
    GeodesicPair("arrowhead", "sideways", (0.0, 0.0, PI / 2), (1.5, 0.0, PI / 2)),
    # a quarter turn with a shift: the turnpike is a rotation with the arms tangent to its circles
    GeodesicPair("bracket", "turn+shift", (0.0, 0.0, 0.0), (1.0, 0.0, PI / 2)),
    # a base rotation with the elbow bent at a right angle
    GeodesicPair("double_pendulum", "base, bent elbow", (0.0, PI / 2), (PI / 2, PI / 2)),
    GeodesicPair("triple_pendulum", "base, bent elbow", (0.0, PI / 2, 0.0), (PI / 2, PI / 2, 0.0)),
)


# ---------------------------------------------------------------------- drawing
def link_polygons(system: KinematicSystem, q: Sequence[float]) -> list[np.ndarray]:
    """World-frame vertices ``(n_i, 2)`` of each body of a planar system at configuration ``q``.

    Free bodies (SE(2), ``q = [x, y, theta]``) are rotated by ``theta`` about their frame origin and
    translated; arm links are placed by forward kinematics (``data.oMi[joint_id]``, xy plane).
    """
    if not system.planar:
        raise ValueError(f"system {system.name!r} is not planar: only planar systems can be drawn")
    q = system.validate_configuration(q)
    if system.is_rigid_body:  # planar: an SE(2) pose
        c, s = np.cos(q[2]), np.sin(q[2])
        rotation, translation = np.array([[c, -s], [s, c]]), q[:2]
        return [b.shape.vertices @ rotation.T + translation for b in system.bodies]
    data = system.model.createData()
    pin.forwardKinematics(system.model, data, system.to_pinocchio(q))
    polygons = []
    for body in system.bodies:
        placement = data.oMi[body.joint_id]
        rotation, translation = placement.rotation[:2, :2], placement.translation[:2]
        polygons.append(body.shape.vertices @ rotation.T + translation)
    return polygons


def draw_configuration(ax, system: KinematicSystem, q: Sequence[float], **style) -> list:
    """Draw ``system`` at ``q`` on matplotlib axes ``ax``; returns the added polygon patches.

    Planar free bodies are drawn as one polygon, arms as one polygon per link placed by forward
    kinematics. ``style`` goes to :class:`matplotlib.patches.Polygon` (``facecolor``, ``edgecolor``,
    ``alpha``, ``linewidth``, ``zorder``, ...); the default is a light grey fill with a black edge.
    The axes' data limits are updated; aspect and limits are left to the caller.
    """
    style = {"facecolor": "0.8", "edgecolor": "black", "linewidth": 0.8, **style}
    patches = []
    for vertices in link_polygons(system, q):
        patch = PolygonPatch(vertices, closed=True, **style)
        ax.add_patch(patch)
        patches.append(patch)
    ax.update_datalim(np.vstack([p.get_xy() for p in patches]))
    ax.autoscale_view()
    return patches


def snapshot_indices(n_configurations: int, snapshots: int = SNAPSHOTS) -> np.ndarray:
    """Every k-th index of a path with ``n_configurations`` configurations, always with the goal."""
    k = max(1, round((n_configurations - 1) / max(snapshots - 1, 1)))
    indices = list(range(0, n_configurations, k))
    if indices[-1] != n_configurations - 1:
        indices.append(n_configurations - 1)
    return np.array(indices)


def draw_path(ax, system: KinematicSystem, path: np.ndarray, snapshots: int = SNAPSHOTS) -> None:
    """Body snapshots along ``path`` (every k-th configuration), red at the start, green at the goal."""
    indices = snapshot_indices(len(path), snapshots)
    for rank, i in enumerate(indices):
        t = rank / max(len(indices) - 1, 1)
        end = rank in (0, len(indices) - 1)
        draw_configuration(
            ax,
            system,
            path[i],
            facecolor=START_GOAL_CMAP(t),
            edgecolor="black" if end else START_GOAL_CMAP(t),
            alpha=0.85 if end else 0.35,
            linewidth=1.0 if end else 0.6,
            zorder=3 if end else 2,
        )
    if not system.is_rigid_body:  # an arm's fixed base
        ax.plot(0.0, 0.0, marker="o", color="black", markersize=4, zorder=4)
    else:  # trace of the body frame origin
        ax.plot(path[:, 0], path[:, 1], color="0.3", linewidth=0.7, linestyle=":", zorder=1)


# ---------------------------------------------------------------------- experiment
def solve_pairs(
    pairs: Sequence[GeodesicPair] = FIGURE_PAIRS, steps: int = 20
) -> list[tuple[GeodesicPair, KinematicSystem, dict[str, GeodesicResult], dict[str, float]]]:
    """Solve the MSV and Riemannian geodesics of each pair: ``(pair, system, results, seconds)``."""
    systems: dict[str, KinematicSystem] = {}
    solved = []
    for pair in pairs:
        system = systems.setdefault(pair.system, load_system(pair.system))
        results, seconds = {}, {}
        for metric in METRICS:
            started = time.perf_counter()
            results[metric] = geodesic(
                system, np.array(pair.start), np.array(pair.goal), steps=steps, metric=metric
            )
            seconds[metric] = time.perf_counter() - started
        solved.append((pair, system, results, seconds))
    return solved


def plot_figure(solved, path: Path) -> None:
    """The two-row figure: MSV geodesics on top, Riemannian below, one column per pair."""
    columns = len(solved)
    fig, axes = plt.subplots(2, columns, figsize=(2.9 * columns, 6.4), squeeze=False)
    for column, (pair, system, results, _) in enumerate(solved):
        unit = "m²" if system.planar else "m³"
        for row, metric in enumerate(METRICS):
            ax = axes[row, column]
            result = results[metric]
            draw_path(ax, system, result.path)
            title = f"{METRIC_LABELS[metric]}: V = {result.swept_volume:.3f} {unit}"
            if row == 0:
                title = f"{pair.system} ({pair.label})\n{title}"
            if not result.success:
                title += " (not converged)"
            ax.set_title(title, fontsize=9)
        # the same window for both rows of a column, so the two paths compare at a glance
        boxes = np.array([axes[r, column].dataLim.extents for r in range(2)])
        lo, hi = boxes[:, :2].min(axis=0), boxes[:, 2:].max(axis=0)
        centre, half = (lo + hi) / 2, (hi - lo).max() / 2 + 0.15
        for row in range(2):
            ax = axes[row, column]
            ax.set_xlim(centre[0] - half, centre[0] + half)
            ax.set_ylim(centre[1] - half, centre[1] + half)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
            ax.grid(True, linewidth=0.3, alpha=0.5)
    for row, metric in enumerate(METRICS):
        axes[row, 0].set_ylabel(f"{METRIC_LABELS[metric]} geodesic", fontsize=10)
    fig.suptitle(
        "Geodesics: minimum swept volume (top) vs canonical Riemannian (bottom); "
        "start red, goal green, V = swept volume of the path",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def rows_of(solved) -> list[dict]:
    """CSV rows (``COLUMNS``) of the solved pairs."""
    return [
        {
            "system": pair.system,
            "pair": pair.label,
            "metric": metric,
            "swept_volume": results[metric].swept_volume,
            "solve_time_s": seconds[metric],
        }
        for pair, _, results, seconds in solved
        for metric in METRICS
    ]


def format_table(solved) -> str:
    """A small text table: swept volumes of both geodesics, their ratio and the solve times."""
    header = f"{'system':<16} {'pair':<17} {'MSV':>8} {'Riem.':>8} {'ratio':>6} {'t_MSV':>7} {'t_Riem':>7}"
    lines = [header, "-" * len(header)]
    for pair, _, results, seconds in solved:
        msv, riem = results["msv"].swept_volume, results["riemannian"].swept_volume
        flag = "" if results["msv"].success else "  (not converged)"
        lines.append(
            f"{pair.system:<16} {pair.label:<17} {msv:8.4f} {riem:8.4f} {msv / riem:6.3f} "
            f"{seconds['msv']:6.2f}s {seconds['riemannian']:6.3f}s{flag}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="MSV vs Riemannian geodesics of the paper's figure (PNG + CSV)."
    )
    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--steps", type=int, default=20, help="shooting steps M (default 20)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    solved = solve_pairs(FIGURE_PAIRS, steps=args.steps)
    with open(args.out / "geodesics.csv", "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows_of(solved):
            writer.writerow(
                {
                    **row,
                    "swept_volume": f"{row['swept_volume']:.10g}",
                    "solve_time_s": f"{row['solve_time_s']:.4f}",
                }
            )
    plot_figure(solved, args.out / "geodesics.png")
    print(format_table(solved))
    print(f"wrote {args.out / 'geodesics.png'} and {args.out / 'geodesics.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
