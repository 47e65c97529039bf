"""The node on first use and under many obstacles (issue 14), measured from a client process.

``python -m msv_planner.experiments.node_first_use first-plan [MODELS...]``: one node, a fresh d'
cache (a temporary folder), ``planner.prepare_tables: false``, the default grid; per model, the time
from sending its first scene-less msv Plan goal (timeout 300 s) to the result (table build
included), then a second goal's.

``python -m msv_planner.experiments.node_first_use obstacles [COUNTS...]``: scene-less goals (5 s
timeout, riemannian) for rod and double_pendulum among COUNTS small boxes scattered outside a 5 m
square around the start: time to acceptance, to the answer, and the reported planning time.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

Q = [0.0, 0.0, 0.0, 1.0]
FIRST_PLAN = {
    "rod": ([0, 0, 0], [2.0, 1.0, 1.0]),
    "arrowhead": ([0, 0, 0], [2.0, 1.0, 1.0]),
    "bracket": ([0, 0, 0], [2.0, 1.0, 1.0]),
    "polygon64": ([0, 0, 0], [2.0, 1.0, 1.0]),
    "double_pendulum": ([0, 0], [2.0, -1.0]),
    "triple_pendulum": ([0, 0, 0], [2.0, -1.0, 0.5]),
    "rod3d": ([0, 0, 0, *Q], [2.0, 1.0, 0.5, *Q]),
    "ur5": ([0.9, -1.0, 1.7, -2.27, -1.5708, 0.0], [-0.9, -1.0, 1.7, -2.27, -1.5708, 0.0]),
}
OBSTACLE_PROBLEMS = {
    "rod": ([0.0, 0.0, 0.0], [1.0, 0.5, 0.5]),
    "double_pendulum": ([0.0, 0.0], [1.0, -0.5]),
}


def scattered(count: int, keep_out: float = 2.5, seed: int = 0):
    """``count`` boxes of 2 cm in [-4.9, 4.9]^2, none within ``keep_out`` m (max norm) of 0."""
    from geometry_msgs.msg import Pose
    from shape_msgs.msg import SolidPrimitive

    rng = np.random.default_rng(seed)
    primitives, poses = [], []
    while len(primitives) < count:
        x, y = rng.uniform(-4.9, 4.9, 2)
        if max(abs(x), abs(y)) < keep_out:
            continue
        pose = Pose()
        pose.position.x, pose.position.y, pose.orientation.w = float(x), float(y), 1.0
        primitives.append(SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.02] * 3))
        poses.append(pose)
    return primitives, poses


def goal(model, start, target, **fields):
    from msv_planner_msgs.action import Plan

    return Plan.Goal(
        model=model,
        start=[float(x) for x in start],
        goal=[float(x) for x in target],
        **({"timeout": 300.0, "max_nodes": 50000, "metric": "msv"} | fields),
    )


def first_plan(client, models: list[str]) -> None:
    for model in models:
        start, target = FIRST_PLAN[model]
        sent = time.perf_counter()
        _, result = client.plan(goal(model, start, target), timeout=900)
        first = time.perf_counter() - sent
        sent = time.perf_counter()
        _, again = client.plan(goal(model, start, target, seed=1), timeout=900)
        print(
            f"{model:16s} first plan {first:6.1f} s ({result.message[:60]}); "
            f"again {time.perf_counter() - sent:5.1f} s ({again.message[:40]})",
            flush=True,
        )


def obstacles(client, counts: list[int]) -> None:
    for model, (start, target) in OBSTACLE_PROBLEMS.items():
        for count in counts:
            primitives, poses = scattered(count)
            plan_goal = goal(
                model, start, target, timeout=5.0, metric="riemannian",
                obstacles=primitives, obstacle_poses=poses,
            )  # fmt: skip
            sent = time.perf_counter()
            handle = client.send_plan(plan_goal, timeout=600)
            accepted = time.perf_counter() - sent
            _, result = client.plan_result(handle, timeout=600)
            print(
                f"{model:16s} {count:>6} obstacles: accepted after {accepted:.2f} s, answered "
                f"after {time.perf_counter() - sent:.2f} s, planning_time "
                f"{result.planning_time:.2f} s, code {result.error_code}: {result.message[:60]}",
                flush=True,
            )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["first-plan", "obstacles"])
    parser.add_argument("items", nargs="*", help="models (first-plan) or obstacle counts")
    args = parser.parse_args(argv)
    for name, value in (
        ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
        ("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4"),
    ):
        os.environ.setdefault(name, value)
    import rclpy

    from msv_planner.ros.client import PlannerClient
    from msv_planner.ros.process import NodeProcess

    if args.what == "first-plan":
        models = args.items or list(FIRST_PLAN)
        overrides = {"models": models, "default_model": models[0]}
    else:
        models = list(OBSTACLE_PROBLEMS)
        overrides = {"models": models, "planner.max_obstacles": 10**6}
    overrides |= {"scenes": ["narrow_passage"], "planner.prepare_tables": False}
    cache = tempfile.mkdtemp(prefix="msv_planner_first_use_")
    node = NodeProcess(overrides=overrides, env={"MSV_PLANNER_CACHE": cache}).start()
    print(f"node pid {node.process.pid}, log {node.log_path}, cache {cache}")
    rclpy.init()
    try:
        with PlannerClient("node_first_use") as client:
            client.wait_for_server(timeout=60)
            if args.what == "first-plan":
                first_plan(client, models)
            else:
                obstacles(client, [int(c) for c in args.items] or [1000, 3000, 10000])
    finally:
        rclpy.try_shutdown()
        print(f"node exit code {node.stop()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
