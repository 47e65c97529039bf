"""The Plan action for the UR5 (loaded from its URDF path) among 3D boxes, from a separate client.

The node runs in its own process with ``models`` = the UR5's URDF path and the scene ``ur5_boxes``;
every returned JointTrajectory is re-checked in this process with a fresh coal checker at 5 mm of
vertex motion.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from shape_msgs.msg import SolidPrimitive

import msv_planner.systems
from msv_planner.metric.base import metric_types
from msv_planner.planning import (
    PLANNING_METRIC_OPTIONS,
    Box3D,
    Scene,
    load_scene,
    make_checker,
    make_estimator,
)
from msv_planner.planning.trajectory import path_deviation
from msv_planner.ros.conversions import joint_trajectory_arrays, resting_positions
from msv_planner.ros.parameters import NodeParameters
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes

UR5_URDF = Path(msv_planner.systems.__file__).parent / "data" / "ur5.urdf"
NODE_OVERRIDES = {"models": [str(UR5_URDF), "rod"], "scenes": ["ur5_boxes"]}
LIMITS = {"timeout": 60.0, "max_nodes": 20000}
FINE = 0.005  # m of vertex motion between re-checked configurations (the planner checks at 0.02)
UR5_JOINTS = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
]


@pytest.fixture(scope="module")
def scene() -> Scene:
    return load_scene("ur5_boxes")


def plan(client, **fields):
    return client.plan(Plan.Goal(**(LIMITS | fields)), timeout=180.0)


def returned_path(result, scene, start, goal) -> np.ndarray:
    """The positions the result's trajectory passes through (corners blended, so every sample,
    not only the points at rest); it must start at ``start`` and end exactly at ``goal``."""
    assert list(result.joint_trajectory.joint_names) == UR5_JOINTS
    assert not result.multi_dof_joint_trajectory.points
    arrays = joint_trajectory_arrays(result.joint_trajectory)
    path = arrays["positions"]
    np.testing.assert_array_equal(resting_positions(arrays)[[0, -1]], path[[0, -1]])
    assert path.shape[1] == 6 and len(path) >= 2
    np.testing.assert_allclose(path[0], start, atol=1e-9)
    np.testing.assert_array_equal(path[-1], goal)  # bounded joints: exactly, never goal + 2 pi
    assert np.all(np.abs(path) <= 2 * np.pi + 1e-12)  # inside the +-2 pi joint limits
    return path


def assert_collision_free(system, obstacles, bounds, path) -> int:
    """Fresh coal checker at FINE: every waypoint and every motion between them is valid."""
    checker = make_checker(system, obstacles, bounds, resolution=FINE, margin=0.0)
    for q in path:
        assert checker.explain(q) is None, checker.explain(q)
    points = checker.checkpoints(path)
    assert checker.valid_many(points).all()
    return len(points)


def box(center, size, rpy=(0.0, 0.0, 0.0), kind=SolidPrimitive.BOX):
    """A SolidPrimitive and its pose (rotation from roll, pitch, yaw, fixed axes x, y, z)."""
    r, p, y = (0.5 * a for a in rpy)
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = map(float, center)
    o = pose.orientation
    o.x = math.sin(r) * math.cos(p) * math.cos(y) - math.cos(r) * math.sin(p) * math.sin(y)
    o.y = math.cos(r) * math.sin(p) * math.cos(y) + math.sin(r) * math.cos(p) * math.sin(y)
    o.z = math.cos(r) * math.cos(p) * math.sin(y) - math.sin(r) * math.sin(p) * math.cos(y)
    o.w = math.cos(r) * math.cos(p) * math.cos(y) + math.sin(r) * math.sin(p) * math.sin(y)
    return SolidPrimitive(type=kind, dimensions=[float(s) for s in size]), pose


@pytest.mark.parametrize(
    ("metric", "seed"), [("msv", 0), pytest.param("riemannian", 6, marks=pytest.mark.slow)]
)
def test_ur5_plan_on_ur5_boxes_is_collision_free(client, scene, metric, seed):
    status, result = plan(client, scene="ur5_boxes", metric=metric, seed=seed)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert result.success and result.error_code == ErrorCodes.SUCCESS
    path = returned_path(result, scene, scene.start, scene.goal)
    checked = assert_collision_free(scene.system, scene.obstacles, scene.bounds, path)
    assert checked > 2 * len(path)  # subdivided at FINE between the trajectory's samples
    print(f"ur5_boxes {metric}: {result.message}, {result.swept_volume:.4f} m^3, {checked} checks")
    # the node plans exactly as the planning layer does
    core_metric = metric_types()[metric](scene.system, **PLANNING_METRIC_OPTIONS[metric])
    space = scene.space(core_metric, estimator=make_estimator(scene.system, core_metric))
    shortcuts = NodeParameters.defaults().planner_shortcut_attempts
    expected = scene.planner(core_metric, space=space, shortcut_attempts=shortcuts).solve(
        scene.start, scene.goal, seed=seed, time_limit=60.0, max_nodes=20000
    )
    assert result.nodes == expected.nodes
    tolerance = NodeParameters.defaults().trajectory_blend_tolerance
    assert path_deviation(scene.system, path, expected.path) <= tolerance + 1e-9
    assert result.swept_volume == pytest.approx(expected.swept_volume, rel=1e-9)


def test_scene_less_ur5_goal_with_3d_box_obstacles(client, scene):
    floor = ((0.0, 0.0, -0.06), (2.2, 2.2, 0.1))
    wall = ((0.6, 0.08, 0.225), (0.7, 0.06, 0.45), (0.08, 0.0, -0.05))  # tilted and turned
    primitives, poses = zip(box(*floor), box(*wall))
    status, result = plan(
        client,
        model="ur5",
        metric="msv",
        start=scene.start.tolist(),
        goal=scene.goal.tolist(),
        obstacles=list(primitives),
        obstacle_poses=list(poses),
        seed=0,
    )
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    path = returned_path(result, scene, scene.start, scene.goal)
    obstacles = [Box3D.from_rpy(*floor), Box3D.from_rpy(*wall)]
    bounds = np.array([[-5.0, -5.0, -5.0], [5.0, 5.0, 5.0]])  # planner.workspace(_z) defaults
    assert_collision_free(scene.system, obstacles, bounds, path)
    straight = np.array([scene.start, scene.goal])  # the wall is really in the way
    assert not make_checker(scene.system, obstacles, bounds, resolution=FINE).motion_valid(straight)


def test_markers_show_the_boxes_at_their_3d_pose(client, scene):
    import time

    from rclpy.qos import DurabilityPolicy, QoSProfile
    from visualization_msgs.msg import MarkerArray

    tilted = box((-1.1, -1.1, 1.2), (0.1, 0.2, 0.3), (0.4, -0.3, 0.9))  # out of the arm's reach
    status, _ = plan(
        client,
        scene="ur5_boxes",
        metric="msv",
        seed=2,
        obstacles=[tilted[0]],
        obstacle_poses=[tilted[1]],
    )
    assert status == GoalStatus.STATUS_SUCCEEDED
    got = []
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    subscription = client.node.create_subscription(
        MarkerArray, "/msv_planner/markers", got.append, qos
    )
    expected = [
        *scene.obstacles,
        Box3D.from_rpy((-1.1, -1.1, 1.2), (0.1, 0.2, 0.3), (0.4, -0.3, 0.9)),
    ]

    def boxes() -> list:
        return [m for m in got[-1].markers if m.ns == "obstacles"] if got else []

    # the markers are published from a background thread after the result, so the latched
    # message first received can still be the previous goal's: wait for this goal's
    deadline = time.monotonic() + 10.0
    while len(boxes()) != len(expected) and time.monotonic() < deadline:
        client.executor.spin_once(timeout_sec=0.1)
    client.node.destroy_subscription(subscription)
    assert got, "no markers"
    assert len(boxes()) == len(expected)
    for marker, obstacle in zip(boxes(), expected):
        p, s, o = marker.pose.position, marker.scale, marker.pose.orientation
        assert (p.x, p.y, p.z) == pytest.approx(obstacle.center)
        assert (s.x, s.y, s.z) == pytest.approx(obstacle.size)
        assert (o.x, o.y, o.z, o.w) == pytest.approx(obstacle.quaternion, abs=1e-9)  # x y z w
    assert got[-1].markers[0].header.frame_id  # a frame RViz can place them in
    (workspace,) = [m for m in got[-1].markers if m.ns == "workspace"]
    assert len(workspace.points) == 24  # the 12 edges of the 3D bounds
    assert sorted({pt.z for pt in workspace.points}) == pytest.approx(scene.bounds[:, 2])


def test_3d_obstacles_reach_the_collision_checks(client, scene):
    tool = np.array([0.303, 0.557, 0.194])  # the start's tool0 position (m)
    at_tool = box(tool, (0.1, 0.1, 0.1))
    above = box(tool + [0.0, 0.0, 0.5], (0.1, 0.1, 0.1))  # inside a planar extrusion, not in 3D
    common = {"scene": "ur5_boxes", "metric": "msv", "max_nodes": 2, "seed": 0}
    _, result = plan(client, **common, obstacles=[at_tool[0]], obstacle_poses=[at_tool[1]])
    assert result.error_code == ErrorCodes.START_STATE_IN_COLLISION, result.message
    assert "obstacle 4" in result.message  # after the scene's four boxes
    _, result = plan(client, **common, obstacles=[above[0]], obstacle_poses=[above[1]])
    assert result.error_code == ErrorCodes.PLANNING_FAILED, result.message  # node limit: planned
    cone = box(tool, (0.1, 0.1), kind=SolidPrimitive.CONE)
    _, result = plan(client, **common, obstacles=[cone[0]], obstacle_poses=[cone[1]])
    assert result.error_code == ErrorCodes.INVALID_OBSTACLE, result.message
    assert "supported primitives are BOX (1), SPHERE (2), CYLINDER (3)" in result.message
