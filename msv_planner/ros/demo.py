"""The main job: start the node, send one Plan goal from this separate client, show the result.

Usage::

    python -m msv_planner.ros.demo                       # narrow passage, msv metric
    python -m msv_planner.ros.demo --metric riemannian --png results/riemannian.png

Steps: (1) make sure the scene's d' table is cached (first run only: about 1-2 minutes), (2) start
``msv_planner_node`` as a child process with ``config/msv_planner.yaml``, (3) send a Plan goal for
the built-in scene and print feedback and the result, (4) draw the plan (scene, explored tree from
``~/markers``, path snapshots) to a PNG, (5) stop the node (SIGINT, then SIGTERM, then SIGKILL).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default="narrow_passage", help="a scene loaded by the node")
    parser.add_argument("--metric", default="msv", choices=["msv", "riemannian"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=120.0, help="planning time limit (s)")
    parser.add_argument("--max-nodes", type=int, default=20000)
    parser.add_argument(
        "--grid",
        default="default",
        choices=["default", "coarse"],
        help="d' table grid (coarse: seconds to build, less accurate)",
    )
    parser.add_argument("--png", type=Path, default=Path("results/demo_plan.png"))
    parser.add_argument("--params-file", type=Path, default=None)
    return parser.parse_args(argv)


def prepare_table(scene_name: str, metric: str, grid: str) -> None:
    """Build the scene system's d' table now (cached), so the goal's time limit is for planning."""
    from msv_planner.planning import load_scene
    from msv_planner.ros import tables

    system = load_scene(scene_name).system
    if tables.needs_build(system, metric, grid):
        print(f"[demo] building the {grid} d' table of {system.name} (first run only)...")
        started = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "msv_planner.ros.tables", system.name, grid], check=True
        )
        print(f"[demo] table ready in {time.perf_counter() - started:.0f} s")


def draw(path_png: Path, scene_name: str, result, markers) -> None:
    """Scene, explored tree (from the markers), path and snapshots, to ``path_png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from msv_planner.planning import PlanReport, PlanStatus, load_scene
    from msv_planner.planning.plotting import draw_report
    from msv_planner.ros.conversions import joint_trajectory_to_path, multi_dof_trajectory_to_path

    scene = load_scene(scene_name)
    if scene.system.is_rigid_body:
        path = multi_dof_trajectory_to_path(result.multi_dof_joint_trajectory, scene.system.space)
    else:
        path = joint_trajectory_to_path(result.joint_trajectory)
    report = PlanReport(
        PlanStatus(result.status),
        result.nodes,
        0,
        result.planning_time,
        path if len(path) else None,
        result.swept_volume,
        0.0,
    )
    report.metric = "plan"
    fig, ax = plt.subplots(figsize=(6, 4.5))
    draw_report(ax, scene, report)
    for marker in markers.markers if markers else []:
        if marker.ns == "tree" and marker.type == marker.POINTS:
            xy = np.array([[p.x, p.y] for p in marker.points])
            ax.plot(xy[:, 0], xy[:, 1], ".", color="darkgreen", ms=1.5, alpha=0.6)
    ax.set_title(
        f"{scene_name}: {result.message}\nswept volume {result.swept_volume:.3f} m^2", fontsize=8
    )
    path_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path_png, dpi=150, bbox_inches="tight")
    plt.close(fig)


def send_goal(client, args: argparse.Namespace) -> bool:
    """Send the Plan goal, print its feedback and result, draw the plan; True on success."""
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from visualization_msgs.msg import MarkerArray

    from msv_planner.ros.errors import code_name
    from msv_planner_msgs.action import Plan

    latest = {}
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    client.node.create_subscription(
        MarkerArray, "/msv_planner/markers", lambda m: latest.update(markers=m), qos
    )
    goal = Plan.Goal(
        scene=args.scene,
        metric=args.metric,
        seed=args.seed,
        timeout=args.timeout,
        max_nodes=args.max_nodes,
    )
    print(f"[demo] Plan goal: scene {args.scene}, metric {args.metric}, seed {args.seed}")
    last = [0.0]

    def feedback(message) -> None:
        if message.elapsed - last[0] >= 2.0:
            last[0] = message.elapsed
            if message.message and message.message != "planning":  # e.g. a d' table
                print(f"[demo]   {message.elapsed:5.1f} s: {message.message}")
                return
            print(
                f"[demo]   {message.elapsed:5.1f} s: {message.nodes} nodes, best "
                f"distance to goal {message.best_distance_to_goal:.3f}"
            )

    _, result = client.plan(goal, feedback, timeout=args.timeout + 60.0)
    print(
        f"[demo] result: success={result.success} "
        f"error_code={result.error_code} ({code_name(result.error_code)})"
    )
    print(f"[demo]   {result.message}; swept volume {result.swept_volume:.4f}")
    points = result.multi_dof_joint_trajectory.points or result.joint_trajectory.points
    duration = points[-1].time_from_start if points else None
    seconds = duration.sec + 1e-9 * duration.nanosec if duration else 0.0
    print(f"[demo]   trajectory of {len(points)} points, {seconds:.2f} s")
    deadline = time.monotonic() + 5.0
    while "markers" not in latest and time.monotonic() < deadline:
        client.executor.spin_once(timeout_sec=0.1)
    if result.success:
        draw(args.png, args.scene, result, latest.get("markers"))
        print(f"[demo] plan drawn to {args.png}")
    return bool(result.success)


def main(argv: list[str] | None = None) -> int:
    """Run the demo; exit code 0 when a plan was found and the node stopped cleanly."""
    args = parse_args(argv)
    from msv_planner.ros.session import planner_session

    prepare_table(args.scene, args.metric, args.grid)
    overrides = {"planner.estimator_grid": args.grid}
    with planner_session("msv_planner_demo", args.params_file, overrides, tag="demo") as session:
        ok = send_goal(session.client, args)
    return 0 if ok and session.exit_code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
