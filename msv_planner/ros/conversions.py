"""Pure conversions between ROS messages and NumPy arrays (no node, no rclpy context needed).

Configurations use the user coordinates of docs/design.md: SE(2) ``[x, y, theta]``, SE(3)
``[x, y, z, qx, qy, qz, qw]``, arms joint angles. Paths are arrays of shape ``(M+1, nq)``.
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

FREE_BODY_KINDS = ("se2", "se3")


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
    return Quaternion(x=0.0, y=0.0, z=math.sin(theta / 2.0), w=math.cos(theta / 2.0))


def quaternion_yaw(q: Quaternion) -> float:
    """Rotation about z (rad, in (-pi, pi]) of a quaternion, assuming it rotates about z only."""
    return 2.0 * math.atan2(q.z, q.w) if q.w >= 0 else 2.0 * math.atan2(-q.z, -q.w)


def _position_and_rotation(q: np.ndarray, kind: str) -> tuple[tuple[float, ...], Quaternion]:
    if kind == "se2":
        return (float(q[0]), float(q[1]), 0.0), yaw_quaternion(float(q[2]))
    if kind == "se3":
        qx, qy, qz, qw = (float(v) for v in q[3:7])
        return (float(q[0]), float(q[1]), float(q[2])), Quaternion(x=qx, y=qy, z=qz, w=qw)
    raise ValueError(f"kind {kind!r} is not a free body (expected 'se2' or 'se3')")


def configuration_to_pose(q: Sequence[float], kind: str) -> Pose:
    """The pose of a free-body configuration (SE(2): z = 0, rotation about z)."""
    (x, y, z), rotation = _position_and_rotation(np.asarray(q, dtype=float), kind)
    return Pose(position=Point(x=x, y=y, z=z), orientation=rotation)


def configuration_to_transform(q: Sequence[float], kind: str) -> Transform:
    """The transform of a free-body configuration (SE(2): z = 0, rotation about z)."""
    (x, y, z), rotation = _position_and_rotation(np.asarray(q, dtype=float), kind)
    return Transform(translation=Vector3(x=x, y=y, z=z), rotation=rotation)


def transform_to_configuration(transform: Transform, kind: str) -> np.ndarray:
    """Inverse of :func:`configuration_to_transform` (SE(2) angle in (-pi, pi])."""
    t, r = transform.translation, transform.rotation
    if kind == "se2":
        return np.array([t.x, t.y, quaternion_yaw(r)])
    if kind == "se3":
        return np.array([t.x, t.y, t.z, r.x, r.y, r.z, r.w])
    raise ValueError(f"kind {kind!r} is not a free body (expected 'se2' or 'se3')")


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
    kind: str,
    joint_name: str,
    time_step: float,
    header: Header | None = None,
) -> MultiDOFJointTrajectory:
    """A free-body path ``(M+1, nq)`` as a MultiDOFJointTrajectory with one joint."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    msg = MultiDOFJointTrajectory(header=header or Header(), joint_names=[joint_name])
    msg.points = [
        MultiDOFJointTrajectoryPoint(
            transforms=[configuration_to_transform(row, kind)], time_from_start=t
        )
        for row, t in zip(path, waypoint_times(len(path), time_step), strict=True)
    ]
    return msg


def multi_dof_trajectory_to_path(msg: MultiDOFJointTrajectory, kind: str) -> np.ndarray:
    """Inverse of :func:`path_to_multi_dof_trajectory` (SE(2) angles wrapped to (-pi, pi])."""
    return np.array([transform_to_configuration(p.transforms[0], kind) for p in msg.points])


def path_to_nav_path(path: np.ndarray, kind: str, header: Header) -> Path:
    """A free-body path as ``nav_msgs/Path`` (one stamped pose per waypoint)."""
    msg = Path(header=header)
    msg.poses = [
        PoseStamped(header=header, pose=configuration_to_pose(row, kind))
        for row in np.atleast_2d(path)
    ]
    return msg


def twist_message(tangent: np.ndarray, kind: str) -> Twist:
    """A free body's body twist (SE(2) ``[vx, vy, omega]``, SE(3) ``[v, omega]``) as a Twist."""
    if kind == "se2":
        vx, vy, omega = (float(v) for v in tangent)
        return Twist(linear=Vector3(x=vx, y=vy, z=0.0), angular=Vector3(x=0.0, y=0.0, z=omega))
    v = [float(x) for x in tangent]
    return Twist(linear=Vector3(x=v[0], y=v[1], z=v[2]), angular=Vector3(x=v[3], y=v[4], z=v[5]))


def twist_vector(twist: Twist, kind: str) -> np.ndarray:
    """Inverse of :func:`twist_message`."""
    lin, ang = twist.linear, twist.angular
    if kind == "se2":
        return np.array([lin.x, lin.y, ang.z])
    return np.array([lin.x, lin.y, lin.z, ang.x, ang.y, ang.z])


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
    trajectory: Trajectory, kind: str, joint_name: str, header: Header | None = None
) -> MultiDOFJointTrajectory:
    """A timed free-body trajectory: world transforms, body twists (m/s, rad/s) and their time
    derivatives in every point, one joint named ``joint_name``."""
    msg = MultiDOFJointTrajectory(header=header or Header(), joint_names=[joint_name])
    msg.points = [
        MultiDOFJointTrajectoryPoint(
            transforms=[configuration_to_transform(q, kind)],
            velocities=[twist_message(v, kind)],
            accelerations=[twist_message(a, kind)],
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


def multi_dof_trajectory_arrays(msg: MultiDOFJointTrajectory, kind: str) -> dict[str, np.ndarray]:
    """As :func:`joint_trajectory_arrays` for one free body: positions in user coordinates,
    velocities and accelerations as body twists."""
    points = msg.points
    return {
        "times": np.array([seconds_from_duration(p.time_from_start) for p in points]),
        "positions": multi_dof_trajectory_to_path(msg, kind),
        "velocities": np.array([twist_vector(p.velocities[0], kind) for p in points]),
        "accelerations": np.array([twist_vector(p.accelerations[0], kind) for p in points]),
    }


def resting_positions(arrays: dict[str, np.ndarray]) -> np.ndarray:
    """The positions of the points at rest (every velocity exactly 0): the waypoints of the
    path a trajectory follows (:func:`joint_trajectory_arrays`, :func:`multi_dof_trajectory_arrays`)."""
    return arrays["positions"][np.all(arrays["velocities"] == 0, axis=1)]


def trajectories(
    trajectory: Trajectory,
    kind: str,
    joint_names: Sequence[str],
    model_name: str,
    header: Header,
) -> tuple[JointTrajectory, MultiDOFJointTrajectory]:
    """The (joint, multi-DOF) trajectory pair of a result: the one that does not apply is empty."""
    if kind in FREE_BODY_KINDS:
        multi = timed_multi_dof_trajectory(trajectory, kind, model_name, header)
        return JointTrajectory(header=header), multi
    joint = timed_joint_trajectory(trajectory, joint_names, header)
    return joint, MultiDOFJointTrajectory(header=header)
