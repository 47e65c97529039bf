"""Pure message <-> NumPy conversions (no node): round trips and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import Pose
from std_msgs.msg import Header

from msv_planner.planning.trajectory import Trajectory, motion_limits, time_parameterize
from msv_planner.ros.backend import as_vector
from msv_planner.ros.conversions import (
    configuration_to_pose,
    duration_from_seconds,
    joint_trajectory_arrays,
    joint_trajectory_to_path,
    multi_dof_trajectory_arrays,
    multi_dof_trajectory_to_path,
    path_to_joint_trajectory,
    path_to_multi_dof_trajectory,
    path_to_nav_path,
    pose_to_matrix,
    resting_positions,
    seconds_from_duration,
    timed_joint_trajectory,
    timed_multi_dof_trajectory,
    trajectories,
)
from msv_planner.ros.process import format_value
from msv_planner.systems import SE2Space, SE3Space, load_system, wrap_angle

RNG = np.random.default_rng(0)


def test_joint_trajectory_round_trip():
    path = RNG.normal(size=(6, 2))
    msg = path_to_joint_trajectory(path, ["joint1", "joint2"], 0.25)
    np.testing.assert_array_equal(joint_trajectory_to_path(msg), path)
    assert [seconds_from_duration(p.time_from_start) for p in msg.points] == pytest.approx(
        [0.25 * k for k in range(6)]
    )
    with pytest.raises(ValueError, match="joints"):
        path_to_joint_trajectory(path, ["joint1"], 0.1)


def test_se2_multi_dof_round_trip_wraps_angles():
    path = np.c_[RNG.normal(size=(5, 2)), np.linspace(0, 7, 5)]
    msg = path_to_multi_dof_trajectory(path, SE2Space(), "rod", 0.1)
    back = multi_dof_trajectory_to_path(msg, SE2Space())
    np.testing.assert_allclose(back[:, :2], path[:, :2])
    np.testing.assert_allclose(wrap_angle(back[:, 2] - path[:, 2]), 0, atol=1e-12)
    assert msg.joint_names == ["rod"]
    assert all(p.transforms[0].translation.z == 0 for p in msg.points)


def test_se3_multi_dof_round_trip():
    quaternions = RNG.normal(size=(4, 4))
    quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True)
    path = np.c_[RNG.normal(size=(4, 3)), quaternions]
    msg = path_to_multi_dof_trajectory(path, SE3Space(), "rod3d", 0.1)
    np.testing.assert_allclose(multi_dof_trajectory_to_path(msg, SE3Space()), path)


def timed(name: str, path) -> Trajectory:
    system = load_system(name)
    return time_parameterize(system, np.array(path, float), motion_limits(system, [2.0]), 0.1)


def test_trajectories_fill_the_field_that_applies():
    header = Header(frame_id="world")
    arm = timed("double_pendulum", [[0, 0], [1, 0.5]])
    joint, multi = trajectories(
        arm, load_system("double_pendulum").space, ["a", "b"], "arm", header
    )
    assert len(joint.points) == len(arm.times) and not multi.points
    assert joint.header.frame_id == "world"
    body = timed("rod", [[0, 0, 0], [1, 0, 1]])
    joint, multi = trajectories(body, SE2Space(), ["root"], "rod", header)
    assert len(multi.points) == len(body.times) and not joint.points


@pytest.mark.parametrize(
    ("name", "path"),
    [
        ("double_pendulum", [[0, 0], [1, 0.5], [0.2, -1.0]]),
        ("rod", [[0, 0, 0], [1, 0.5, 1.0], [2, 0, 0]]),
        ("rod3d", [[0, 0, 0, 0, 0, 0, 1], [1, 0.5, 0.2, 0, 0, 0.6, 0.8]]),
    ],
)
def test_timed_trajectory_round_trip(name, path):
    system = load_system(name)
    trajectory = timed(name, path)
    if system.kind == "arm":
        arrays = joint_trajectory_arrays(
            trajectory_msg := timed_joint_trajectory(trajectory, system.joint_names)
        )
        assert trajectory_msg.joint_names == system.joint_names
    else:
        msg = timed_multi_dof_trajectory(trajectory, system.space, name)
        arrays = multi_dof_trajectory_arrays(msg, system.space)
    np.testing.assert_allclose(arrays["times"], trajectory.times, atol=1e-9)
    np.testing.assert_allclose(arrays["velocities"], trajectory.velocities, atol=1e-15)
    np.testing.assert_allclose(arrays["accelerations"], trajectory.accelerations, atol=1e-15)
    waypoints = resting_positions(arrays)
    np.testing.assert_allclose(waypoints[:, :2], np.array(path)[:, :2], atol=1e-12)


def test_nav_path():
    path = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, math.pi / 2]])
    msg = path_to_nav_path(path, SE2Space(), Header(frame_id="map"))
    assert [(p.pose.position.x, p.pose.position.y) for p in msg.poses] == [(0, 0), (1, 2)]
    assert msg.poses[1].pose.orientation.z == pytest.approx(math.sin(math.pi / 4))


@pytest.mark.parametrize("seconds", [0.0, 0.1, 1.5, 2.999999999, 1e5])
def test_duration_round_trip(seconds):
    assert seconds_from_duration(duration_from_seconds(seconds)) == pytest.approx(seconds)


@pytest.mark.parametrize("seconds", [-1.0, math.nan, math.inf])
def test_duration_refuses(seconds):
    with pytest.raises(ValueError):
        duration_from_seconds(seconds)


def test_pose_matrix():
    pose = configuration_to_pose([1.0, 2.0, 0.5], SE2Space())
    matrix = pose_to_matrix(pose)
    np.testing.assert_allclose(matrix[:3, 3], [1, 2, 0])
    np.testing.assert_allclose(
        matrix[:2, :2], [[math.cos(0.5), -math.sin(0.5)], [math.sin(0.5), math.cos(0.5)]]
    )
    bad = Pose()
    bad.orientation.w = 2.0
    with pytest.raises(ValueError, match="unit quaternion"):
        pose_to_matrix(bad)
    bad.orientation.w, bad.position.x = 1.0, math.nan
    with pytest.raises(ValueError, match="NaN"):
        pose_to_matrix(bad)


def test_as_vector():
    np.testing.assert_array_equal(as_vector([1, 2]), [1.0, 2.0])
    for values, words in (([], "empty"), ([1.0, math.nan], "NaN"), ([math.inf], "inf")):
        with pytest.raises(ValueError, match=words):
            as_vector(values)


def test_format_value_for_command_line():
    assert format_value(True) == "true"
    assert format_value([1.0, 2]) == "[1.0, 2]"
    assert format_value(["a", "b"]) == "[a, b]"
    assert format_value("coarse") == "coarse"


def box_message(center, dims, quaternion_xyzw, kind=None):
    from shape_msgs.msg import SolidPrimitive

    primitive = SolidPrimitive(type=kind or SolidPrimitive.BOX, dimensions=list(dims))
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = center
    o = pose.orientation
    o.x, o.y, o.z, o.w = quaternion_xyzw
    return primitive, pose


def test_box_and_full_pose_become_a_3d_box_for_spatial_models():
    from shape_msgs.msg import SolidPrimitive

    from msv_planner.planning import Box, Box3D
    from msv_planner.planning.obstacles import Disc, Sphere3D
    from msv_planner.ros.errors import RequestError
    from msv_planner.ros.obstacles import obstacles_from_messages

    half = 0.3  # a rotation of 0.6 rad about the unit axis (1, 2, 2) / 3
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    quaternion = [*(math.sin(half) * axis), math.cos(half)]
    primitive, pose = box_message((0.4, -0.2, 0.7), (0.1, 0.2, 0.3), quaternion)
    (box,) = obstacles_from_messages([primitive], [pose], spatial=True)
    assert isinstance(box, Box3D)
    assert box.center == (0.4, -0.2, 0.7) and box.size == (0.1, 0.2, 0.3)
    np.testing.assert_allclose(box.quaternion, quaternion, atol=1e-12)
    np.testing.assert_allclose(box.rotation(), pose_to_matrix(pose)[:3, :3], atol=1e-12)
    corners = box.corners()  # the pose's frame applied to the box's local corners
    local = (corners - [0.4, -0.2, 0.7]) @ pose_to_matrix(pose)[:3, :3]
    np.testing.assert_allclose(np.abs(local), np.tile([0.05, 0.1, 0.15], (8, 1)), atol=1e-12)
    # the planar path keeps refusing tilted poses, and takes the footprint of z rotations
    with pytest.raises(RequestError, match="only rotate about z"):
        obstacles_from_messages([primitive], [pose])
    flat, flat_pose = box_message(
        (1.0, 2.0, 0.5), (0.4, 0.2, 1.0), [0, 0, math.sin(0.2), math.cos(0.2)]
    )
    (footprint,) = obstacles_from_messages([flat], [flat_pose])
    assert isinstance(footprint, Box) and footprint.yaw == pytest.approx(0.4)
    # spheres and cylinders: coal shapes in 3D, discs in the plane; cones are refused
    sphere, sphere_pose = box_message((0, 0, 0.2), (0.5,), [0, 0, 0, 1], SolidPrimitive.SPHERE)
    (ball,) = obstacles_from_messages([sphere], [sphere_pose], spatial=True)
    assert ball == Sphere3D((0.0, 0.0, 0.2), 0.5)
    (disc,) = obstacles_from_messages([sphere], [sphere_pose])
    assert disc == Disc((0.0, 0.0), 0.5)
    tube, tube_pose = box_message((1, 0, 0), (0.4, 0.1), quaternion, SolidPrimitive.CYLINDER)
    (cylinder,) = obstacles_from_messages([tube], [tube_pose], spatial=True)
    assert (cylinder.radius, cylinder.height) == (0.1, 0.4)
    np.testing.assert_allclose(cylinder.quaternion, quaternion, atol=1e-12)
    with pytest.raises(RequestError, match="only rotate about z"):
        obstacles_from_messages([tube], [tube_pose])
    cone, cone_pose = box_message((0, 0, 0), (0.5, 0.2), [0, 0, 0, 1], SolidPrimitive.CONE)
    with pytest.raises(RequestError, match="supported primitives are BOX"):
        obstacles_from_messages([cone], [cone_pose], spatial=True)
    sphere.dimensions = [0.1, 0.2]
    with pytest.raises(RequestError, match=r"SPHERE needs 1 positive finite dimensions \[radius\]"):
        obstacles_from_messages([sphere], [sphere_pose], spatial=True)
    primitive.dimensions = [0.1, -0.2, 0.3]
    with pytest.raises(RequestError, match="3 positive finite dimensions"):
        obstacles_from_messages([primitive], [pose], spatial=True)
