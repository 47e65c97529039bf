"""Pure conversions between ROS messages and NumPy arrays (no node, no rclpy context needed).

Configurations use the user coordinates of docs/design.md: SE(2) ``[x, y, theta]``, SE(3)
``[x, y, z, qx, qy, qz, qw]``, arms joint angles. Paths are arrays of shape ``(M+1, nq)``. The free
body's configuration space (``system.space``) says how its coordinates and twists read as poses
and 3-D twists (:meth:`~msv_planner.systems.SE2Space.pose`, ``spatial_twist``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Transform, Twist, Vector3
from nav_msgs.msg import Path
from std_msgs.msg import Header
from trajectory_msgs.msg import (
    JointTrajectory,
    JointTrajectoryPoint,
    MultiDOFJointTrajectory,
    MultiDOFJointTrajectoryPoint,
)

from msv_planner.planning.trajectory import Trajectory
from msv_planner.ros.primitives import pose_matrix
from msv_planner.systems import spaces
from msv_planner.systems.spaces import ConfigurationSpace


def duration_from_seconds(seconds: float) -> Duration:
    """A ``builtin_interfaces/Duration`` of ``seconds >= 0``."""
    if not math.isfinite(seconds) or seconds < 0:
        raise ValueError(f"duration must be finite and >= 0, got {seconds}")
    sec = int(seconds)
    nanosec = int(round((seconds - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Duration(sec=sec, nanosec=nanosec)


def seconds_from_duration(duration: Duration) -> float:
    """Seconds of a ``builtin_interfaces/Duration``."""
    return duration.sec + duration.nanosec * 1e-9


def yaw_quaternion(theta: float) -> Quaternion:
    """The quaternion of a rotation by ``theta`` (rad) about z."""
    x, y, z, w = spaces.yaw_quaternion(theta)
    return Quaternion(x=x, y=y, z=z, w=w)


def quaternion_yaw(q: Quaternion) -> float:
    """Rotation about z (rad, in (-pi, pi]) of a quaternion, assuming it rotates about z only."""
    return spaces.quaternion_yaw((q.x, q.y, q.z, q.w))


def _position_and_rotation(
    q: np.ndarray, space: ConfigurationSpace
) -> tuple[tuple[float, ...], Quaternion]:
    position, (qx, qy, qz, qw) = space.pose(q)
    return position, Quaternion(x=qx, y=qy, z=qz, w=qw)


def configuration_to_pose(q: Sequence[float], space: ConfigurationSpace) -> Pose:
    """The pose of a free-body configuration (SE(2): z = 0, rotation about z)."""
    (x, y, z), rotation = _position_and_rotation(np.asarray(q, dtype=float), space)
    return Pose(position=Point(x=x, y=y, z=z), orientation=rotation)


def configuration_to_transform(q: Sequence[float], space: ConfigurationSpace) -> Transform:
    """The transform of a free-body configuration (SE(2): z = 0, rotation about z)."""
    (x, y, z), rotation = _position_and_rotation(np.asarray(q, dtype=float), space)
    return Transform(translation=Vector3(x=x, y=y, z=z), rotation=rotation)


def transform_to_configuration(transform: Transform, space: ConfigurationSpace) -> np.ndarray:
    """Inverse of :func:`configuration_to_transform` (SE(2) angle in (-pi, pi])."""
    t, r = transform.translation, transform.rotation
    return space.from_pose((t.x, t.y, t.z), (r.x, r.y, r.z, r.w))


def pose_to_matrix(pose: Pose) -> np.ndarray:
    """The 4x4 homogeneous matrix of a pose; ValueError if not finite or not a unit quaternion."""
    p, o = pose.position, pose.orientation
    return pose_matrix((p.x, p.y, p.z, o.x, o.y, o.z, o.w))


def waypoint_times(count: int, time_step: float) -> list[Duration]:
    """``time_from_start`` of ``count`` waypoints spaced ``time_step`` s apart."""
    return [duration_from_seconds(k * time_step) for k in range(count)]


def path_to_joint_trajectory(
    path: np.ndarray, joint_names: Sequence[str], time_step: float, header: Header | None = None
) -> JointTrajectory:
    """An arm path ``(M+1, nq)`` as a JointTrajectory (positions only, uniform time step)."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if path.shape[1] != len(joint_names):
        raise ValueError(f"path has {path.shape[1]} coordinates for {len(joint_names)} joints")
    msg = JointTrajectory(header=header or Header(), joint_names=list(joint_names))
    msg.points = [
        JointTrajectoryPoint(positions=row.tolist(), time_from_start=t)
        for row, t in zip(path, waypoint_times(len(path), time_step), strict=True)
    ]
    return msg


def joint_trajectory_to_path(msg: JointTrajectory) -> np.ndarray:
    """Inverse of :func:`path_to_joint_trajectory`: ``(M+1, n_joints)``."""
    return np.array([list(p.positions) for p in msg.points], dtype=float).reshape(
        len(msg.points), len(msg.joint_names)
    )


def path_to_multi_dof_trajectory(
    path: np.ndarray,
    space: ConfigurationSpace,
    joint_name: str,
    time_step: float,
    header: Header | None = None,
) -> MultiDOFJointTrajectory:
    """A free-body path ``(M+1, nq)`` as a MultiDOFJointTrajectory with one joint."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    msg = MultiDOFJointTrajectory(header=header or Header(), joint_names=[joint_name])
    msg.points = [
        MultiDOFJointTrajectoryPoint(
            transforms=[configuration_to_transform(row, space)], time_from_start=t
        )
        for row, t in zip(path, waypoint_times(len(path), time_step), strict=True)
    ]
    return msg


def multi_dof_trajectory_to_path(
    msg: MultiDOFJointTrajectory, space: ConfigurationSpace
) -> np.ndarray:
    """Inverse of :func:`path_to_multi_dof_trajectory` (SE(2) angles wrapped to (-pi, pi])."""
    return np.array([transform_to_configuration(p.transforms[0], space) for p in msg.points])


def path_to_nav_path(path: np.ndarray, space: ConfigurationSpace, header: Header) -> Path:
    """A free-body path as ``nav_msgs/Path`` (one stamped pose per waypoint)."""
    msg = Path(header=header)
    msg.poses = [
        PoseStamped(header=header, pose=configuration_to_pose(row, space))
        for row in np.atleast_2d(path)
    ]
    return msg


def twist_message(tangent: np.ndarray, space: ConfigurationSpace) -> Twist:
    """A free body's body twist (SE(2) ``[vx, vy, omega]``, SE(3) ``[v, omega]``) as a Twist."""
    (vx, vy, vz), (wx, wy, wz) = space.spatial_twist(tangent)
    return Twist(linear=Vector3(x=vx, y=vy, z=vz), angular=Vector3(x=wx, y=wy, z=wz))


def twist_vector(twist: Twist, space: ConfigurationSpace) -> np.ndarray:
    """Inverse of :func:`twist_message`."""
    lin, ang = twist.linear, twist.angular
    return space.from_spatial_twist((lin.x, lin.y, lin.z), (ang.x, ang.y, ang.z))


def timed_joint_trajectory(
    trajectory: Trajectory, joint_names: Sequence[str], header: Header | None = None
) -> JointTrajectory:
    """A timed arm trajectory as a JointTrajectory: positions (rad), velocities (rad/s) and
    accelerations (rad/s^2) in every point."""
    if trajectory.positions.shape[1] != len(joint_names):
        raise ValueError(
            f"trajectory has {trajectory.positions.shape[1]} coordinates for "
            f"{len(joint_names)} joints"
        )
    msg = JointTrajectory(header=header or Header(), joint_names=list(joint_names))
    msg.points = [
        JointTrajectoryPoint(
            positions=q.tolist(),
            velocities=v.tolist(),
            accelerations=a.tolist(),
            time_from_start=duration_from_seconds(float(t)),
        )
        for t, q, v, a in zip(
            trajectory.times, trajectory.positions, trajectory.velocities, trajectory.accelerations
        )
    ]
    return msg


def timed_multi_dof_trajectory(
    trajectory: Trajectory, space: ConfigurationSpace, joint_name: str, header: Header | None = None
) -> MultiDOFJointTrajectory:
    """A timed free-body trajectory: world transforms, body twists (m/s, rad/s) and their time
    derivatives in every point, one joint named ``joint_name``."""
    msg = MultiDOFJointTrajectory(header=header or Header(), joint_names=[joint_name])
    msg.points = [
        MultiDOFJointTrajectoryPoint(
            transforms=[configuration_to_transform(q, space)],
            velocities=[twist_message(v, space)],
            accelerations=[twist_message(a, space)],
            time_from_start=duration_from_seconds(float(t)),
        )
        for t, q, v, a in zip(
            trajectory.times, trajectory.positions, trajectory.velocities, trajectory.accelerations
        )
    ]
    return msg


def joint_trajectory_arrays(msg: JointTrajectory) -> dict[str, np.ndarray]:
    """``times (K,)``, ``positions``, ``velocities``, ``accelerations`` ``(K, n_joints)``."""
    n = len(msg.joint_names)
    out = {"times": np.array([seconds_from_duration(p.time_from_start) for p in msg.points])}
    for field in ("positions", "velocities", "accelerations"):
        rows = [list(getattr(p, field)) for p in msg.points]
        out[field] = np.array(rows, dtype=float).reshape(len(msg.points), -1 if rows else n)
    return out


def multi_dof_trajectory_arrays(
    msg: MultiDOFJointTrajectory, space: ConfigurationSpace
) -> dict[str, np.ndarray]:
    """As :func:`joint_trajectory_arrays` for one free body: positions in user coordinates,
    velocities and accelerations as body twists."""
    points = msg.points
    return {
        "times": np.array([seconds_from_duration(p.time_from_start) for p in points]),
        "positions": multi_dof_trajectory_to_path(msg, space),
        "velocities": np.array([twist_vector(p.velocities[0], space) for p in points]),
        "accelerations": np.array([twist_vector(p.accelerations[0], space) for p in points]),
    }


def resting_positions(arrays: dict[str, np.ndarray]) -> np.ndarray:
    """The positions of the points at rest (every velocity exactly 0): the waypoints of the
    path a trajectory follows (:func:`joint_trajectory_arrays`, :func:`multi_dof_trajectory_arrays`)."""
    return arrays["positions"][np.all(arrays["velocities"] == 0, axis=1)]


def trajectories(
    trajectory: Trajectory,
    space: ConfigurationSpace,
    joint_names: Sequence[str],
    model_name: str,
    header: Header,
) -> tuple[JointTrajectory, MultiDOFJointTrajectory]:
    """The (joint, multi-DOF) trajectory pair of a result: the one that does not apply is empty."""
    if space.rigid_body:
        multi = timed_multi_dof_trajectory(trajectory, space, model_name, header)
        return JointTrajectory(header=header), multi
    joint = timed_joint_trajectory(trajectory, joint_names, header)
    return joint, MultiDOFJointTrajectory(header=header)
