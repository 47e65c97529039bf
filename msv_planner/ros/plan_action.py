"""The Plan action's execute callback: check the goal, run the planner, publish, report.

Cancellation and node shutdown reach the planner through ``should_stop`` (checked by the planner
every iteration); both end the goal with PREEMPTED. A time limit without a path is TIMED_OUT, a
node limit without a path PLANNING_FAILED.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from msv_planner.planning import PlanReport, PlanStatus
from msv_planner.ros import planning_job
from msv_planner.ros.backend import one_line
from msv_planner.ros.conversions import path_to_nav_path, trajectories
from msv_planner.ros.errors import RequestError
from msv_planner.ros.markers import plan_markers
from msv_planner.ros.obstacles import pose_values, primitive_values
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes

STATUS_CODES = {
    PlanStatus.EXACT: ErrorCodes.SUCCESS,
    PlanStatus.TIMEOUT: ErrorCodes.TIMED_OUT,
    PlanStatus.NODE_LIMIT: ErrorCodes.PLANNING_FAILED,
    PlanStatus.CANCELLED: ErrorCodes.PREEMPTED,
}


@dataclass(frozen=True)
class PlanMessages:
    """A solved goal's trajectory messages, converted once: the result carries them and the
    topics publish them (same header)."""

    header: Header
    joint: JointTrajectory
    multi_dof: MultiDOFJointTrajectory


def plan_request(goal: Plan.Goal) -> planning_job.PlanRequest:
    """A Plan goal message as the plain values of a :class:`~msv_planner.ros.planning_job.
    PlanRequest`."""
    plain = {field: getattr(goal, field) for field in _PLAIN_GOAL_FIELDS}
    return planning_job.PlanRequest(
        **plain,
        start=tuple(goal.start),
        goal=tuple(goal.goal),
        obstacles=primitive_values(goal.obstacles),
        obstacle_poses=pose_values(goal.obstacle_poses),
    )


#: The Plan goal's fields that :class:`~msv_planner.ros.planning_job.PlanRequest` takes as they are.
_PLAIN_GOAL_FIELDS = (
    "model",
    "scene",
    "metric",
    "planner_id",
    "timeout",
    "max_nodes",
    "seed",
    "max_velocity_scaling_factor",
    "max_acceleration_scaling_factor",
)


def execute(node, goal_handle) -> Plan.Result:
    """Run one Plan goal on ``node`` (an MsvPlannerNode) and return its result.

    The goal's time limit counts from here: set-up (obstacles, collision structure) and waiting
    for a d' table included."""
    result = Plan.Result()
    started = time.perf_counter()

    def should_stop() -> bool:
        return goal_handle.is_cancel_requested or node.stopping.is_set()

    def send(feedback: Plan.Feedback) -> None:
        if not node.stopping.is_set():  # the context may be going away
            goal_handle.publish_feedback(feedback)

    try:
        request = plan_request(goal_handle.request)
        job = planning_job.prepare(node.backend, request, should_stop, started)
    except RequestError as error:
        result.error_code, result.message = error.code, str(error)
        node.get_logger().info(f"Plan goal refused: {error}")
        goal_handle.abort()
        return result
    except planning_job.SetupStopped as stopped:
        elapsed = time.perf_counter() - started
        return stopped_result(node, goal_handle, result, f"during set-up ({stopped})", elapsed)

    def progress(nodes: int, elapsed: float, best: float) -> None:
        send(
            Plan.Feedback(
                nodes=int(nodes),
                elapsed=time.perf_counter() - started,
                best_distance_to_goal=best,
                message="planning",
            )
        )

    def preparing(text: str) -> None:
        elapsed = time.perf_counter() - started
        send(Plan.Feedback(nodes=0, elapsed=elapsed, best_distance_to_goal=math.nan, message=text))

    try:
        report = planning_job.run(node.backend, job, should_stop, progress, started, preparing)
    except RequestError as error:
        node.get_logger().error(f"Plan goal failed: {error}")
        result.error_code, result.message = error.code, str(error)
        goal_handle.abort()
        return result
    except Exception as error:  # noqa: BLE001 - a goal must never take the node down
        node.get_logger().error(f"Plan goal failed: {type(error).__name__}: {error}")
        result.error_code = ErrorCodes.FAILURE
        result.message = f"internal error: {type(error).__name__}: {one_line(error)}"
        goal_handle.abort()
        return result
    try:
        messages = fill_result(node, job, report, result)
    except RequestError as error:  # the path could not be time-parameterised
        node.get_logger().error(f"Plan goal failed: {error}")
        result.success, result.error_code, result.message = False, error.code, str(error)
        goal_handle.abort()
        return result
    if report.solved:
        # the topics follow the result (markers of 10^4 obstacles take about a second to build
        # and serialise): a background thread, so the client is answered first
        threading.Thread(
            target=publish_quietly,
            args=(node, job, report, messages, node.scene_edits),
            name="publish plan",
            daemon=True,
        ).start()
        goal_handle.succeed()
    elif report.status is PlanStatus.CANCELLED and goal_handle.is_cancel_requested:
        goal_handle.canceled()
    else:
        goal_handle.abort()
    node.get_logger().info(f"Plan {job.scene.name}/{job.model}/{job.metric}: {result.message}")
    return result


def stopped_result(node, goal_handle, result: Plan.Result, when: str, elapsed: float):
    """The result of a goal cancelled, stopped or timed out before it planned."""
    result.planning_time = elapsed
    result.swept_volume = math.nan
    if goal_handle.is_cancel_requested or node.stopping.is_set():
        why = "node shutting down" if node.stopping.is_set() else "cancelled"
        result.error_code, result.status = ErrorCodes.PREEMPTED, PlanStatus.CANCELLED.value
        result.message = f"preempted ({why}) {when}, {elapsed:.2f} s"
    else:
        result.error_code, result.status = ErrorCodes.TIMED_OUT, PlanStatus.TIMEOUT.value
        result.message = f"timed out {when}, {elapsed:.2f} s"
    node.get_logger().info(f"Plan goal: {result.message}")
    if goal_handle.is_cancel_requested and not node.stopping.is_set():
        goal_handle.canceled()
    else:
        goal_handle.abort()
    return result


def fill_result(
    node, job: planning_job.PlanJob, report: PlanReport, result: Plan.Result
) -> PlanMessages | None:
    """Copy a planning report into a Plan.Result (trajectories only when a path was found, time-
    parameterised under the goal's scaled limits); returns the trajectory messages, if any."""
    result.success = report.solved
    result.error_code = STATUS_CODES[report.status]
    result.status = report.status.value
    result.nodes = int(report.nodes)
    result.planning_time = float(report.planning_time)
    result.swept_volume = float(report.swept_volume)
    result.message = report.message
    if report.status is PlanStatus.CANCELLED:
        why = "node shutting down" if node.stopping.is_set() else "cancelled"
        result.message = (
            f"preempted ({why}) after {report.nodes} nodes, {report.planning_time:.2f} s"
        )
    if job.note and not report.solved:
        result.message += f" {job.note}"
    about = f"{job.planner_id}, {len(job.scene.obstacles)} obstacles"
    if job.reused:
        about += f", {job.reused}"
    if not report.solved:
        result.message += f" ({about})"
        return None
    system = job.scene.system
    timed = node.backend.timed(system, report.path, job.scaling, job.checker.motion_valid)
    header = node.header()
    joint, multi_dof = trajectories(timed, system.space, system.joint_names, job.model, header)
    result.joint_trajectory, result.multi_dof_joint_trajectory = joint, multi_dof
    result.message += f" ({about}; trajectory {timed.duration:.2f} s)"
    return PlanMessages(header, joint, multi_dof)


def publish_quietly(
    node, job: planning_job.PlanJob, report: PlanReport, messages: PlanMessages, edits: int
) -> None:
    """:func:`publish`, logging a failure (e.g. the node shutting down) instead of raising."""
    try:
        publish(node, job, report, messages, edits)
    except Exception as error:  # noqa: BLE001 - a background thread must not die loudly
        if not node.stopping.is_set():
            node.get_logger().warning(f"plan not published: {type(error).__name__}: {error}")


def publish(
    node, job: planning_job.PlanJob, report: PlanReport, messages: PlanMessages, edits: int
) -> None:
    """Latest plan on ``~/trajectory`` (arms) or ``~/path`` + ``~/multi_dof_trajectory``
    (free bodies), the result's time-parameterised messages, and its markers on ``~/markers``,
    all under the result's header. The markers are left out when a scene edit has published its
    own since the result (``node.scene_edits`` was ``edits`` then): the topic keeps the latest."""
    header = messages.header
    system = job.scene.system
    if system.is_rigid_body:
        node.path_pub.publish(path_to_nav_path(report.path, system.space, header))
        node.multi_dof_pub.publish(messages.multi_dof)
    else:
        node.trajectory_pub.publish(messages.joint)
    params = node.params
    markers = plan_markers(
        header,
        job.scene,
        report,
        job.start,
        job.goal,
        snapshots=params.markers_snapshots,
        tree=params.markers_tree,
    )
    with node.markers_lock:
        if node.scene_edits == edits:
            node.markers_pub.publish(markers)
