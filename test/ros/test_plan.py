"""The Plan action over DDS: results equal the planning layer, feedback, cancel, timeout, refusals."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile
from shape_msgs.msg import SolidPrimitive
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from msv_planner.metric.base import metric_types
from msv_planner.planning import PLANNING_METRIC_OPTIONS, TableGrid, load_scene, make_estimator
from msv_planner.planning.trajectory import corner_waypoints, path_deviation
from msv_planner.ros.conversions import (
    joint_trajectory_arrays,
    multi_dof_trajectory_arrays,
    multi_dof_trajectory_to_path,
    resting_positions,
)
from msv_planner.ros.parameters import NodeParameters
from msv_planner.systems import SE2Space, wrap_angle
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes

NODE_OVERRIDES = {"planner.estimator_grid": "coarse"}  # d' tables in seconds, not minutes
LIMITS = {"timeout": 120.0, "max_nodes": 20000}


def core_plan(scene_name: str, metric_name: str, seed: int, **overrides):
    """The planning layer called directly, as the node does."""
    scene = load_scene(scene_name, **overrides)
    metric = metric_types()[metric_name](scene.system, **PLANNING_METRIC_OPTIONS[metric_name])
    estimator = make_estimator(scene.system, metric, grid=TableGrid.coarse(), progress=False)
    defaults = NodeParameters.defaults()  # as the node, by default
    space = scene.space(metric, estimator=estimator, edge_deviation=defaults.planner_edge_deviation)
    planner = scene.planner(
        metric, space=space, shortcut_attempts=defaults.planner_shortcut_attempts
    )
    return planner.solve(scene.start, scene.goal, seed=seed, time_limit=120.0, max_nodes=20000)


def plan(client, feedback=None, **fields):
    return client.plan(Plan.Goal(**(LIMITS | fields)), feedback, timeout=300.0)


def test_free_body_plan_equals_core_and_feedback_arrives(client):
    feedback = []
    status, result = plan(client, feedback.append, scene="narrow_passage", metric="riemannian")
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert result.success and result.error_code == ErrorCodes.SUCCESS, result.message
    expected = core_plan("narrow_passage", "riemannian", seed=0)
    assert result.nodes == expected.nodes
    assert result.swept_volume == pytest.approx(expected.swept_volume, rel=1e-9)
    arrays = multi_dof_trajectory_arrays(result.multi_dof_joint_trajectory, SE2Space())
    system = load_scene("narrow_passage").system
    rests = resting_positions(arrays)  # the ends and the corners whose blend collided
    corners = corner_waypoints(system, expected.path)
    for got, want in ((rests[0], corners[0]), (rests[-1], corners[-1])):
        np.testing.assert_allclose(got[:2], want[:2], atol=1e-9)
        np.testing.assert_allclose(wrap_angle(got[2] - want[2]), 0, atol=1e-9)
    tolerance = NodeParameters.defaults().trajectory_blend_tolerance
    assert path_deviation(system, arrays["positions"], expected.path) <= tolerance + 1e-6
    assert not result.joint_trajectory.points
    assert len(feedback) >= 2
    nodes = [f.nodes for f in feedback]
    assert nodes == sorted(nodes) and nodes[-1] <= result.nodes  # the last may follow the result
    assert all(b.elapsed >= a.elapsed for a, b in zip(feedback, feedback[1:]))
    best = [f.best_distance_to_goal for f in feedback]
    assert best == sorted(best, reverse=True) and best[-1] < best[0]


def test_arm_plan_equals_core(client):
    status, result = plan(client, scene="arm_tight", metric="msv")
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    expected = core_plan("arm_tight", "msv", seed=0)
    assert result.nodes == expected.nodes
    assert result.swept_volume == pytest.approx(expected.swept_volume, rel=1e-9)
    assert list(result.joint_trajectory.joint_names) == ["joint1", "joint2"]
    arrays = joint_trajectory_arrays(result.joint_trajectory)
    system = load_scene("arm_tight").system
    corners = corner_waypoints(system, expected.path)
    rests = resting_positions(arrays)  # the ends and the corners whose blend collided
    np.testing.assert_allclose(rests[[0, -1]], corners[[0, -1]])
    assert all(np.min(np.abs(corners - q).max(axis=1)) < 1e-9 for q in rests)
    # blended corners: the trajectory stays within trajectory.blend_tolerance of the core's path
    tolerance = NodeParameters.defaults().trajectory_blend_tolerance
    assert path_deviation(system, arrays["positions"], expected.path) <= tolerance + 1e-9
    assert len(rests) < len(corners)  # the curved MSV path is not run stop-and-go
    assert not result.multi_dof_joint_trajectory.points


def latched(client, kind, topic: str, timeout: float = 10.0):
    """The latest message of a latched topic."""
    got = []
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    subscription = client.node.create_subscription(kind, topic, got.append, qos)
    deadline = time.monotonic() + timeout
    while not got and time.monotonic() < deadline:
        client.executor.spin_once(timeout_sec=0.1)
    client.node.destroy_subscription(subscription)
    assert got, f"nothing on {topic}"
    return got[-1]


def test_plans_are_published(client):
    # its own plans (a free body's, then an arm's), so that it holds whichever tests ran before
    for goal in (
        {"scene": "narrow_passage", "metric": "riemannian"},
        {"scene": "arm_tight", "metric": "riemannian"},  # the last: its markers show obstacles
    ):
        status, result = plan(client, **goal)
        assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    path = latched(client, Path, "/msv_planner/path")  # the free-body plan's
    assert path.header.frame_id == "map" and len(path.poses) > 2
    trajectory = latched(client, JointTrajectory, "/msv_planner/trajectory")  # the arm's
    assert trajectory.joint_names == ["joint1", "joint2"] and trajectory.points
    markers = latched(client, MarkerArray, "/msv_planner/markers")
    spaces = {m.ns for m in markers.markers}
    assert {"workspace", "obstacles", "tree", "path", "snapshots", "start", "goal"} <= spaces
    assert markers.markers[0].action == markers.markers[0].DELETEALL


def test_the_published_trajectory_is_the_results(client):
    # converted once: the topic carries the result's message, header (stamp) included
    status, result = plan(
        client,
        model="double_pendulum",
        metric="riemannian",
        start=[0.0, 0.0],
        goal=[1.0, -0.5],
        seed=5,
    )
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    deadline = time.monotonic() + 20
    while True:  # the topic follows the result (a background thread publishes it)
        published = latched(client, JointTrajectory, "/msv_planner/trajectory")
        if published.header.stamp == result.joint_trajectory.header.stamp:
            break
        assert time.monotonic() < deadline, "the result's trajectory was not published"
        time.sleep(0.2)
    assert published == result.joint_trajectory


def box(x: float, y: float, sx: float, sy: float, yaw: float = 0.0):
    primitive = SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[sx, sy, 1.0])
    pose = Pose()
    pose.position.x, pose.position.y = x, y
    pose.orientation.z, pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return primitive, pose


def test_scene_less_goal_with_obstacles(client):
    primitive, pose = box(1.0, 1.5, 0.4, 1.0, yaw=0.3)
    status, result = plan(
        client,
        model="rod",
        metric="riemannian",
        start=[0.0, 0.0, 0.0],
        goal=[2.0, 0.0, 0.5],
        obstacles=[primitive],
        obstacle_poses=[pose],
        seed=3,
    )
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    path = multi_dof_trajectory_to_path(result.multi_dof_joint_trajectory, SE2Space())
    np.testing.assert_allclose(path[0], [0.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(path[-1, :2], [2.0, 0.0], atol=1e-9)


def test_cancel_preempts_quickly(client):
    first = threading.Event()
    handle = client.send_plan(
        Plan.Goal(scene="narrow_passage", metric="msv", seed=5, timeout=120.0, max_nodes=200000),
        lambda f: first.set() if f.nodes > 3 else None,
    )
    assert handle.accepted
    deadline = time.monotonic() + 60
    while not first.is_set() and time.monotonic() < deadline:
        client.executor.spin_once(timeout_sec=0.05)
    assert first.is_set(), "no feedback before cancelling"
    sent = time.perf_counter()
    future = handle.get_result_async()
    client.cancel(handle)
    client.spin_until(future, 30.0)
    latency = time.perf_counter() - sent
    response = future.result()
    print(f"cancel latency {latency * 1e3:.0f} ms")
    assert response.status == GoalStatus.STATUS_CANCELED
    assert response.result.error_code == ErrorCodes.PREEMPTED
    assert not response.result.success
    # stopped by the cancel, not by a limit: far fewer nodes than max_nodes, long before timeout
    assert response.result.nodes < 200000 and response.result.planning_time < 120.0


def test_timeout_is_honoured(client):
    started = time.perf_counter()
    status, result = plan(
        client, scene="narrow_passage", metric="msv", seed=7, timeout=0.3, max_nodes=200000
    )
    elapsed = time.perf_counter() - started
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ErrorCodes.TIMED_OUT and not result.success
    assert result.status == "timeout"
    assert result.planning_time >= 0.3 and result.nodes < 200000  # the time limit, not the nodes
    print(f"timeout 0.3 s: planning_time {result.planning_time:.3f} s, answered in {elapsed:.2f} s")


def test_node_limit(client):
    status, result = plan(client, scene="narrow_passage", metric="riemannian", max_nodes=5)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ErrorCodes.PLANNING_FAILED and result.status == "node_limit"
    assert result.nodes == 5


def test_services_answer_during_a_plan(client):
    handle = client.send_plan(
        Plan.Goal(scene="crossroad", metric="msv", timeout=30.0, max_nodes=200000, seed=1)
    )
    future = handle.get_result_async()
    started = time.perf_counter()
    response = client.compute_distance(
        model="rod", metric="riemannian", start=[0.0, 0, 0], goal=[1.0, 0, 0]
    )
    assert response.success
    print(f"distance answered in {time.perf_counter() - started:.3f} s during a plan")
    client.cancel(handle)
    client.spin_until(future, 30.0)


NAN = float("nan")
GOOD = {"scene": "narrow_passage", "metric": "riemannian"}
BAD_GOALS = [
    ({"scene": "atlantis"}, ErrorCodes.INVALID_SCENE, "unknown scene"),
    ({"model": "double_pendulum"}, ErrorCodes.INVALID_GROUP_NAME, "plans for model"),
    ({"scene": "", "model": "no_such"}, ErrorCodes.INVALID_GROUP_NAME, "unknown model"),
    ({"metric": "manhattan"}, ErrorCodes.INVALID_METRIC, "unknown metric"),
    ({"start": [0.0, 0.0]}, ErrorCodes.INVALID_ROBOT_STATE, "start"),
    ({"start": [0.0, NAN, 0.0]}, ErrorCodes.INVALID_ROBOT_STATE, "NaN"),
    ({"goal": [0.0, 0.0, float("inf")]}, ErrorCodes.INVALID_GOAL_CONSTRAINTS, "inf"),
    ({"scene": "", "model": "rod"}, ErrorCodes.INVALID_ROBOT_STATE, "empty"),
    ({"start": [0.0, 1.5, 0.0]}, ErrorCodes.START_STATE_IN_COLLISION, "collision"),
    ({"goal": [0.0, 2.0, 0.0]}, ErrorCodes.GOAL_IN_COLLISION, "collision"),
    ({"start": [-3.9, 0.0, 0.0]}, ErrorCodes.START_STATE_VIOLATES_PATH_CONSTRAINTS, "bounds"),
    ({"goal": [9.0, 0.0, 0.0]}, ErrorCodes.GOAL_VIOLATES_PATH_CONSTRAINTS, "bounds"),
    ({"timeout": 0.0}, ErrorCodes.INVALID_PLANNER_LIMITS, "timeout"),
    ({"timeout": -1.0}, ErrorCodes.INVALID_PLANNER_LIMITS, "timeout"),
    ({"timeout": NAN}, ErrorCodes.INVALID_PLANNER_LIMITS, "timeout"),
    ({"timeout": 1e9}, ErrorCodes.INVALID_PLANNER_LIMITS, "timeout"),
    ({"max_nodes": 0}, ErrorCodes.INVALID_PLANNER_LIMITS, "max_nodes"),
    ({"max_nodes": 4_000_000_000}, ErrorCodes.INVALID_PLANNER_LIMITS, "max_nodes"),
]


def obstacle_case(kind: str):
    primitive, pose = box(0.0, -2.0, 0.3, 0.3)
    if kind == "cone":
        primitive = SolidPrimitive(type=SolidPrimitive.CONE, dimensions=[0.5, 0.2])
    elif kind == "sphere_two_dims":
        primitive = SolidPrimitive(type=SolidPrimitive.SPHERE, dimensions=[0.5, 0.2])
    elif kind == "flat_cylinder":
        primitive = SolidPrimitive(type=SolidPrimitive.CYLINDER, dimensions=[0.0, 0.2])
    elif kind == "negative":
        primitive.dimensions = [0.3, -0.3, 1.0]
    elif kind == "two_dims":
        primitive.dimensions = [0.3, 0.3]
    elif kind == "nan_pose":
        pose.position.x = NAN
    elif kind == "bad_quaternion":
        pose.orientation.w = 3.0
    elif kind == "tilted":
        pose.orientation.x, pose.orientation.w = math.sin(0.2), math.cos(0.2)
    if kind == "count":
        return {"obstacles": [primitive, primitive], "obstacle_poses": [pose]}
    return {"obstacles": [primitive], "obstacle_poses": [pose]}


OBSTACLE_KINDS = [
    "cone",
    "sphere_two_dims",
    "flat_cylinder",
    "negative",
    "two_dims",
    "nan_pose",
    "bad_quaternion",
    "tilted",
    "count",
]


@pytest.mark.parametrize(("fields", "code", "words"), BAD_GOALS)
def test_bad_goals_are_refused(client, fields, code, words):
    status, result = plan(client, **(GOOD | fields))
    assert status == GoalStatus.STATUS_ABORTED
    assert not result.success
    assert result.error_code == code, result.message
    assert words in result.message


@pytest.mark.parametrize("kind", OBSTACLE_KINDS)
def test_malformed_obstacles_are_refused(client, kind):
    status, result = plan(client, **(GOOD | obstacle_case(kind)))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ErrorCodes.INVALID_OBSTACLE, result.message
    assert "obstacle" in result.message


def test_extra_obstacle_blocking_the_goal(client):
    primitive, pose = box(2.5, 0.0, 0.5, 0.5)
    status, result = plan(client, **GOOD, obstacles=[primitive], obstacle_poses=[pose])
    assert result.error_code == ErrorCodes.GOAL_IN_COLLISION, result.message
