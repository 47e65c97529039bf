"""A UR5 plan around boxes, asked of the node through its Plan action, drawn in 3D.

Usage::

    python -m msv_planner.experiments.ur5_plan --out results/ur5_plan
    python -m msv_planner.experiments.ur5_plan --metrics msv --seed 3 --out results/ur5_seed3

Starts ``msv_planner_node`` in its own process (``config/msv_planner.yaml``, which loads the scene
``ur5_boxes``), sends one Plan goal per metric from this separate client, prints nodes, planning
time and swept volume of each result, re-checks each returned JointTrajectory for collisions at
5 mm of vertex motion with a fresh checker of the scene, and draws the returned plans with
matplotlib 3D: boxes as translucent cuboids, the arm's link segments (joint frame origins from
Pinocchio) at 8 snapshots, the end-effector trace, the start (red) and the goal (green). Writes
``runs.csv``, ``paths.npz`` (the returned paths) and ``figure.png`` to ``--out``; exit code 0 when every plan succeeded and was
collision-free.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from msv_planner.experiments.fanout import write_rows
from msv_planner.experiments.planning import print_table
from msv_planner.planning import Box3D, Scene, load_scene

SCENE = "ur5_boxes"
RECHECK_RESOLUTION = 0.005  # m of vertex motion between the re-check's configurations
COLORS = {"msv": "royalblue", "riemannian": "darkorange"}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--metrics", nargs="+", default=["msv", "riemannian"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=120.0, help="planning time limit (s)")
    parser.add_argument("--max-nodes", type=int, default=20000)
    parser.add_argument("--snapshots", type=int, default=8)
    parser.add_argument("--out", type=Path, default=Path("results/ur5_plan"))
    parser.add_argument("--params-file", type=Path, default=None)
    return parser.parse_args(argv)


def joint_origins(scene: Scene, path: np.ndarray) -> np.ndarray:
    """World positions of the base, every joint frame and tool0 along a path, ``(K, n, 3)``."""
    model = scene.system.model
    data = model.createData()
    tool = model.getFrameId("tool0") if model.existFrame("tool0") else None
    out = []
    for q in np.atleast_2d(path):
        pin.framesForwardKinematics(model, data, scene.system.to_pinocchio(q))
        points = [data.oMi[j].translation.copy() for j in range(model.njoints)]
        if tool is not None:
            points.append(data.oMf[tool].translation.copy())
        out.append(points)
    return np.array(out)


def dense(path: np.ndarray, per_step: int = 8) -> np.ndarray:
    """Joint-linear resampling of a path (for a smooth end-effector trace)."""
    t = np.linspace(0.0, 1.0, per_step + 1)[:-1, None]
    rows = [a + t * (b - a) for a, b in zip(path[:-1], path[1:])]
    return np.vstack([*rows, path[-1:]])


def draw_box(ax, box: Box3D, alpha: float) -> None:
    """A translucent cuboid."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    c = box.corners()  # index bits 0/1/2 = -/+ x, y, z
    faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    ax.add_collection3d(
        Poly3DCollection(
            [c[f] for f in faces], facecolor="0.6", edgecolor="0.35", linewidths=0.3, alpha=alpha
        )
    )


def draw_plan(ax, scene: Scene, path: np.ndarray, color: str, snapshots: int, title: str) -> None:
    """Boxes, arm snapshots, end-effector trace, start and goal on one 3D axis."""
    for box in scene.obstacles:
        floor = box.size[0] > 1.5 and box.size[1] > 1.5
        draw_box(ax, box, 0.06 if floor else 0.25)
    trace = joint_origins(scene, dense(path))[:, -1]
    ax.plot(*trace.T, color=color, lw=1.2, label="end effector")
    indices = np.linspace(0, len(path) - 1, snapshots + 2).round().astype(int)[1:-1]
    for k in indices:
        arm = joint_origins(scene, path[k])[0]
        ax.plot(*arm.T, "-", color=color, lw=1.5, alpha=0.45)
    for q, c, label in ((path[0], "red", "start"), (path[-1], "green", "goal")):
        arm = joint_origins(scene, q)[0]
        ax.plot(*arm.T, "-o", color=c, lw=2.5, ms=2.5, label=label)
    ax.set_xlim(-0.6, 1.0)
    ax.set_ylim(-0.8, 0.8)
    ax.set_zlim(-0.05, 1.1)
    ax.set_box_aspect((1.6, 1.6, 1.15))
    ax.view_init(elev=20, azim=20)  # from +x +y: the wall edge-on in front, start right
    ax.set_xlabel("x (m)", fontsize=7, labelpad=-8)
    ax.set_ylabel("y (m)", fontsize=7, labelpad=-8)
    ax.set_zlabel("z (m)", fontsize=7, labelpad=-8)
    ax.tick_params(labelsize=6, pad=-3)
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=6, loc="upper left")


def draw(png: Path, scene: Scene, plans: list[tuple[dict, np.ndarray]], snapshots: int) -> None:
    """One 3D panel per returned plan."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(4.2 * len(plans), 4.0))
    for i, (row, path) in enumerate(plans):
        ax = fig.add_subplot(1, len(plans), i + 1, projection="3d")
        title = (
            f"{row['metric']}: {row['nodes']} nodes, {row['planning_time_s']:.1f} s\n"
            f"swept volume {row['swept_volume_m3']:.3f} m$^3$"
        )
        draw_plan(ax, scene, path, COLORS.get(row["metric"], "royalblue"), snapshots, title)
    fig.suptitle(f"{scene.name}: plans returned by the node's Plan action", fontsize=9)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110, bbox_inches="tight")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the goals; exit code 0 when every plan succeeded and was collision-free."""
    args = parse_args(argv)
    from msv_planner.ros.conversions import joint_trajectory_to_path
    from msv_planner.ros.session import planner_session
    from msv_planner_msgs.action import Plan

    scene = load_scene(SCENE)
    recheck = scene.checker(resolution=RECHECK_RESOLUTION, margin=0.0)
    rows, plans, ok = [], [], True
    with planner_session(
        "msv_planner_ur5_plan", args.params_file, wait=120.0, tag="ur5_plan"
    ) as session:
        client = session.client
        for metric in args.metrics:
            goal = Plan.Goal(
                scene=SCENE,
                metric=metric,
                seed=args.seed,
                timeout=args.timeout,
                max_nodes=args.max_nodes,
            )
            _, result = client.plan(goal, timeout=args.timeout + 60.0)
            print(f"[ur5_plan] {metric}: {result.message}")
            if not result.success:
                ok = False
                continue
            path = joint_trajectory_to_path(result.joint_trajectory)
            free = recheck.motion_valid(path)
            ok &= free
            rows.append(
                {
                    "metric": metric,
                    "seed": args.seed,
                    "nodes": result.nodes,
                    "planning_time_s": round(result.planning_time, 3),
                    "swept_volume_m3": round(result.swept_volume, 4),
                    "waypoints": len(path),
                    "joint_names": " ".join(result.joint_trajectory.joint_names),
                    "collision_free_5mm": free,
                }
            )
            plans.append((rows[-1], path))
    if rows:
        print_table(rows, [c for c in rows[0] if c != "joint_names"])
        write_rows(args.out / "runs.csv", rows)
        np.savez(args.out / "paths.npz", **{row["metric"]: path for row, path in plans})
        draw(args.out / "figure.png", scene, plans, args.snapshots)
        print(f"[ur5_plan] wrote {args.out}/runs.csv, paths.npz, figure.png")
    return 0 if ok and session.exit_code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
