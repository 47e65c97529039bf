"""SIGINT / SIGTERM stop the node while a goal with 10^4 obstacles runs (issue 14, point 3).

In a module of its own: the node here must be the only ``/msv_planner`` on the test domain (a
module-scoped node of another test module would answer the client instead).
"""

from __future__ import annotations

import signal
import threading
import time

import pytest

from msv_planner.experiments.node_first_use import scattered
from msv_planner.ros.client import PlannerClient
from msv_planner.ros.process import NodeProcess
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signals_stop_the_node_during_a_goal_with_many_obstacles(ros_context, tmp_path, sig):
    process = NodeProcess(
        overrides={
            "models": ["double_pendulum"],
            "default_model": "double_pendulum",
            "planner.prepare_tables": False,
        },
        env={"MSV_PLANNER_CACHE": str(tmp_path / "cache")},
        log_path=tmp_path / "node.log",
    ).start()
    try:
        with PlannerClient(name="signal_obstacles_client") as client:
            client.wait_for_server(timeout=60)
            primitives, poses = scattered(10000, keep_out=2.2)
            started = threading.Event()
            handle = client.send_plan(
                Plan.Goal(
                    timeout=120.0,
                    max_nodes=200000,
                    metric="riemannian",
                    obstacles=primitives,
                    obstacle_poses=poses,
                    model="double_pendulum",
                    start=[0.0, 0.0],
                    goal=[3.0, 0.0],
                    seed=3,
                ),
                lambda f: started.set(),
                timeout=60.0,
            )
            future = handle.get_result_async()
            deadline = time.monotonic() + 60
            while not started.is_set() and time.monotonic() < deadline:
                client.executor.spin_once(timeout_sec=0.05)
            process.process.send_signal(sig)
            response = client.spin_until(future, 30.0)
            assert response.result.error_code in (ErrorCodes.PREEMPTED, ErrorCodes.SUCCESS)
            process.process.wait(timeout=30)  # it stops: no SIGKILL needed
    finally:
        code = process.stop()
    assert code == 0, process.output()
