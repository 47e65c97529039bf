"""SIGINT / SIGTERM: running plans report PREEMPTED, then the node exits with code 0."""

from __future__ import annotations

import signal
import threading
import time

import pytest
from action_msgs.msg import GoalStatus

from msv_planner.ros.client import PlannerClient
from msv_planner.ros.process import NodeProcess
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_preempts_running_plan_and_exits_cleanly(ros_context, tmp_path, sig):
    process = NodeProcess(
        overrides={"planner.estimator_grid": "coarse"}, log_path=tmp_path / "node.log"
    ).start()
    try:
        with PlannerClient(name="shutdown_client") as client:
            client.wait_for_server()
            started = threading.Event()
            goal = Plan.Goal(
                scene="narrow_passage", metric="msv", seed=2, timeout=120.0, max_nodes=200000
            )
            handle = client.send_plan(goal, lambda f: started.set() if f.nodes > 2 else None)
            deadline = time.monotonic() + 60
            while not started.is_set() and time.monotonic() < deadline:
                client.executor.spin_once(timeout_sec=0.05)
            result = handle.get_result_async()
            sent = time.perf_counter()
            process.process.send_signal(sig)
            response = client.spin_until(result, 10.0)
            assert response.status == GoalStatus.STATUS_ABORTED
            assert response.result.error_code == ErrorCodes.PREEMPTED
            assert "shutting down" in response.result.message
            process.process.wait(timeout=10)  # exits on its own after the signal
            print(f"stopped {time.perf_counter() - sent:.2f} s after the signal")
    finally:
        code = process.stop()
    assert code == 0, process.output()
