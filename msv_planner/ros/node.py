"""The ``msv_planner`` node: distance and geodesic services, the Plan action, plan topics.

A thin adapter: messages are converted (:mod:`~msv_planner.ros.conversions`), requests checked and
the core called (:mod:`~msv_planner.ros.backend`), and outcomes written back as messages
(:mod:`~msv_planner.ros.handlers`, :mod:`~msv_planner.ros.plan_action`). Callbacks run on one
ReentrantCallbackGroup under a MultiThreadedExecutor, so a running plan never blocks the services.
"""

from __future__ import annotations

import signal
import sys
import threading
import time

import rclpy
from nav_msgs.msg import Path
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from msv_planner.ros import handlers, plan_action
from msv_planner.ros.backend import Backend, one_line
from msv_planner.ros.parameters import (
    NodeParameters,
    ParameterError,
    as_declared_types,
    current_values,
    declare_parameters,
    make_validator,
    type_refusal,
    unknown_overrides,
)
from msv_planner_msgs.action import Plan
from msv_planner_msgs.srv import ComputeDistance, ComputeGeodesic, EditScene

DRAIN_TIME = 3.0  # s: on shutdown, how long running goals get to report PREEMPTED
RESULT_TIME = 0.5  # s: then, how long their result responses get to go out (if any ran)
SERVICE_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE
)


class MsvPlannerNode(Node):
    """Serves ``~/compute_distance``, ``~/compute_geodesic``, ``~/edit_scene`` and the ``~/plan``
    action."""

    def __init__(self, **kwargs) -> None:
        super().__init__("msv_planner", **kwargs)
        params = declare_parameters(self)  # ParameterError on a bad start-up value
        for warning in unknown_overrides(self):
            self.get_logger().warning(warning)
        self.backend = Backend(params, log=self._log)
        self.add_pre_set_parameters_callback(as_declared_types)  # 10 for a float: 10.0
        self.add_on_set_parameters_callback(make_validator(self, self.backend.check_parameters))
        self.add_post_set_parameters_callback(self._parameters_set)
        self.stopping = threading.Event()
        self._active_goals = 0
        self._goals_lock = threading.Lock()

        group = ReentrantCallbackGroup()
        self.create_service(
            ComputeDistance,
            "~/compute_distance",
            self._compute_distance,
            callback_group=group,
            qos_profile=SERVICE_QOS,
        )
        self.create_service(
            ComputeGeodesic,
            "~/compute_geodesic",
            self._compute_geodesic,
            callback_group=group,
            qos_profile=SERVICE_QOS,
        )
        self.create_service(
            EditScene,
            "~/edit_scene",
            self._edit_scene,
            callback_group=group,
            qos_profile=SERVICE_QOS,
        )
        self.trajectory_pub = self.create_publisher(JointTrajectory, "~/trajectory", LATCHED)
        self.multi_dof_pub = self.create_publisher(
            MultiDOFJointTrajectory, "~/multi_dof_trajectory", LATCHED
        )
        self.path_pub = self.create_publisher(Path, "~/path", LATCHED)
        self.markers_pub = self.create_publisher(MarkerArray, "~/markers", LATCHED)
        # scene edits publish their markers at once, plans from a background thread after their
        # result: a plan's markers are dropped when an edit came after its result (latest wins)
        self.markers_lock = threading.Lock()
        self.scene_edits = 0
        self._action = ActionServer(
            self,
            Plan,
            "~/plan",
            execute_callback=self._execute_plan,
            goal_callback=self._accept_goal,
            cancel_callback=lambda _goal: CancelResponse.ACCEPT,
            callback_group=group,
        )
        self.get_logger().info(
            f"ready: models {sorted(self.backend.models)}, scenes {sorted(self.backend.scenes)}"
        )
        if params.planner_prepare_tables:
            queued = self.backend.prepare_tables()
            if queued:
                self.get_logger().info(
                    f"preparing d' tables in the background ({params.planner_estimator_grid} "
                    f"grid, cache {self.backend.tables.directory}): {', '.join(queued)}"
                )

    def _log(self, level: str, message: str) -> None:
        # one call site per severity: rclpy refuses a call site whose severity changes
        if level == "warning":
            self.get_logger().warning(message)
        else:
            self.get_logger().info(message)

    @property
    def active_goals(self) -> int:
        """Plan goals executing now."""
        with self._goals_lock:
            return self._active_goals

    @property
    def params(self) -> NodeParameters:
        """The validated parameters in force."""
        return self.backend.params

    def header(self) -> Header:
        """A header in the configured frame, stamped now."""
        return Header(frame_id=self.params.frame_id, stamp=self.get_clock().now().to_msg())

    # ------------------------------------------------------------------ parameters
    def set_parameters(self, parameter_list: list) -> list:
        """rclpy's, each parameter through :meth:`set_parameters_atomically`."""
        return [self.set_parameters_atomically([parameter]) for parameter in parameter_list]

    def set_parameters_atomically(self, parameter_list: list):
        """rclpy's (the parameter services call it), after a refusal of wrongly typed values in
        our words (:func:`~msv_planner.ros.parameters.type_refusal`)."""
        refusal = type_refusal(parameter_list)
        return refusal if refusal is not None else super().set_parameters_atomically(parameter_list)

    # ------------------------------------------------------------------ callbacks
    def _parameters_set(self, _parameters: list) -> None:
        self.backend.update(NodeParameters.from_values(current_values(self)))

    def _compute_distance(self, request, response):
        return handlers.compute_distance(self.backend, request, response)

    def _compute_geodesic(self, request, response):
        return handlers.compute_geodesic(self.backend, request, response, self.header())

    def _edit_scene(self, request, response):
        response = handlers.edit_scene(self.backend, request, response)
        if response.success:
            try:
                markers = handlers.edited_scene_markers(self.backend, request.scene, self.header())
                with self.markers_lock:
                    self.scene_edits += 1
                    self.markers_pub.publish(markers)
            except Exception as error:  # noqa: BLE001 - the edit stands; say why none were sent
                self.get_logger().warning(f"scene markers not published: {error}")
        return response

    def _accept_goal(self, _goal_request) -> GoalResponse:
        with self._goals_lock:
            if (
                self.stopping.is_set()
                or self._active_goals >= self.params.planner_max_concurrent_goals
            ):
                self.get_logger().warning("Plan goal rejected: too many goals executing")
                return GoalResponse.REJECT
            self._active_goals += 1
        return GoalResponse.ACCEPT

    def _execute_plan(self, goal_handle) -> Plan.Result:
        try:
            return plan_action.execute(self, goal_handle)
        finally:
            with self._goals_lock:
                self._active_goals -= 1


def main(args: list[str] | None = None) -> int:
    """Console script ``msv_planner_node``: spin until SIGINT/SIGTERM, then stop cleanly.

    The node handles the signals itself (not rclpy's handler, which would invalidate the context
    at once): running plans are told to stop and their PREEMPTED results are sent before shutdown.
    """
    logger = rclpy.logging.get_logger("msv_planner")
    try:
        rclpy.init(
            args=args if args is not None else sys.argv,
            signal_handler_options=SignalHandlerOptions.NO,
        )
    except Exception as error:  # noqa: BLE001 - e.g. a missing --params-file: one line, exit 2
        print(f"[FATAL] [msv_planner]: cannot start: {one_line(error)}", file=sys.stderr)
        return 2
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    node = None
    executor = None
    try:
        try:
            node = MsvPlannerNode()
        except ParameterError as error:
            logger.fatal(f"invalid parameters: {one_line(error)}")
            return 2
        except Exception as error:  # noqa: BLE001 - every start-up failure: one line, exit 1
            logger.fatal(f"cannot start: {type(error).__name__}: {one_line(error)}")
            return 1
        executor = MultiThreadedExecutor(num_threads=node.params.threads)
        executor.add_node(node)
        # spin_once in a loop: executor.spin() sometimes ignores the first SIGINT (see notes).
        while rclpy.ok() and not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
        node.get_logger().info("stopping")
        node.stopping.set()
        deadline = time.monotonic() + DRAIN_TIME
        preempted = bool(node.active_goals)
        while rclpy.ok() and time.monotonic() < deadline and node.active_goals:
            executor.spin_once(timeout_sec=0.05)  # running goals stop and report PREEMPTED
        deadline = min(deadline, time.monotonic() + RESULT_TIME * preempted)
        while rclpy.ok() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)  # their result responses go out
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.stopping.set()
            node.backend.shutdown()  # table builds: their process groups are killed
        if executor is not None:
            executor.shutdown(timeout_sec=2.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
