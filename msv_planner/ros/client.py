"""A small rclpy client of the ``msv_planner`` node (used by the demo, the tests and the bench).

There is no ``ros2`` CLI on PyPI: this is the command-line side. One :class:`PlannerClient` owns a
node and a single-threaded executor; use one client per thread.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from msv_planner_msgs.action import Plan
from msv_planner_msgs.srv import ComputeDistance, ComputeGeodesic, EditScene

# Every client of a service receives every response of the server and keeps only its own, so a
# shallow history drops responses under concurrent load (seen with 8 clients): keep a deep one.
SERVICE_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
DISCOVERY_TIMEOUT = 30.0  # s; discovery is usually 0.25 s but sometimes 3 s or more


class ClientTimeoutError(TimeoutError):
    """A service or action call got no answer in time."""


class PlannerClient:
    """Calls ``<server>/compute_distance``, ``<server>/compute_geodesic``,
    ``<server>/edit_scene`` and ``<server>/plan``."""

    def __init__(self, name: str = "msv_planner_client", server: str = "/msv_planner") -> None:
        self.node = Node(name)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.distance_client = self.node.create_client(
            ComputeDistance, f"{server}/compute_distance", qos_profile=SERVICE_QOS
        )
        self.geodesic_client = self.node.create_client(
            ComputeGeodesic, f"{server}/compute_geodesic", qos_profile=SERVICE_QOS
        )
        self.edit_client = self.node.create_client(
            EditScene, f"{server}/edit_scene", qos_profile=SERVICE_QOS
        )
        self.plan_client = ActionClient(self.node, Plan, f"{server}/plan")

    def close(self) -> None:
        """Destroy the client's node and executor."""
        self.plan_client.destroy()
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()

    def __enter__(self) -> PlannerClient:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()

    # ------------------------------------------------------------------ waiting
    def wait_for_server(self, timeout: float = DISCOVERY_TIMEOUT) -> None:
        """Block until both services and the action server are discovered; ClientTimeoutError if not."""
        deadline = time.monotonic() + timeout
        for client in (self.distance_client, self.geodesic_client, self.edit_client):
            while not client.wait_for_service(timeout_sec=0.2):
                if time.monotonic() > deadline:
                    raise ClientTimeoutError(
                        f"service {client.srv_name} not available in {timeout} s"
                    )
        while not self.plan_client.wait_for_server(timeout_sec=0.2):
            if time.monotonic() > deadline:
                raise ClientTimeoutError(f"action server not available in {timeout} s")

    def spin_until(self, future, timeout: float) -> Any:
        """Spin until ``future`` is done and return its result; ClientTimeoutError after ``timeout`` s."""
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            future.cancel()
            raise ClientTimeoutError(f"no answer in {timeout} s")
        return future.result()

    # ------------------------------------------------------------------ services
    def compute_distance(self, timeout: float = 60.0, **fields) -> ComputeDistance.Response:
        """Call ``compute_distance`` with request ``fields`` (model, metric, start, goal)."""
        request = ComputeDistance.Request(**fields)
        return self.spin_until(self.distance_client.call_async(request), timeout)

    def compute_geodesic(self, timeout: float = 60.0, **fields) -> ComputeGeodesic.Response:
        """Call ``compute_geodesic`` with request ``fields`` (model, metric, start, goal, steps)."""
        request = ComputeGeodesic.Request(**fields)
        return self.spin_until(self.geodesic_client.call_async(request), timeout)

    def edit_scene(self, timeout: float = 30.0, **fields) -> EditScene.Response:
        """Call ``edit_scene`` with request ``fields`` (scene, operation, ids, primitives, poses)."""
        return self.spin_until(self.edit_client.call_async(EditScene.Request(**fields)), timeout)

    # ------------------------------------------------------------------ action
    def send_plan(
        self,
        goal: Plan.Goal,
        feedback: Callable[[Plan.Feedback], None] | None = None,
        timeout: float = 30.0,
    ):
        """Send a Plan goal and return its goal handle (``accepted`` tells if it was taken)."""
        callback = None if feedback is None else (lambda message: feedback(message.feedback))
        future = self.plan_client.send_goal_async(goal, feedback_callback=callback)
        return self.spin_until(future, timeout)

    def plan_result(self, goal_handle, timeout: float = 600.0) -> tuple[int, Plan.Result]:
        """Wait for a goal's result: (action status, Plan.Result)."""
        response = self.spin_until(goal_handle.get_result_async(), timeout)
        return response.status, response.result

    def cancel(self, goal_handle, timeout: float = 30.0):
        """Request cancellation of a goal; returns the CancelGoal response."""
        return self.spin_until(goal_handle.cancel_goal_async(), timeout)

    def plan(
        self,
        goal: Plan.Goal,
        feedback: Callable[[Plan.Feedback], None] | None = None,
        timeout: float = 600.0,
    ) -> tuple[int, Plan.Result]:
        """Send a goal and wait for its result: (action status, Plan.Result)."""
        handle = self.send_plan(goal, feedback)
        if not handle.accepted:
            raise RuntimeError("Plan goal rejected by the server")
        return self.plan_result(handle, timeout)


def ensure_init(args: list[str] | None = None) -> None:
    """``rclpy.init`` once per process."""
    if not rclpy.ok():
        rclpy.init(args=args)
