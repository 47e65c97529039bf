"""Obstacle messages (``shape_msgs/SolidPrimitive`` + ``geometry_msgs/Pose``) as the plain values
of :mod:`msv_planner.ros.primitives`, which checks them and makes planning-layer obstacles."""

from __future__ import annotations

from collections.abc import Sequence

from geometry_msgs.msg import Pose
from shape_msgs.msg import SolidPrimitive

from msv_planner.ros.primitives import Primitive, SetupStopped, obstacles_from_values

__all__ = ["SetupStopped", "obstacles_from_messages", "pose_values", "primitive_values"]


def primitive_values(primitives: Sequence[SolidPrimitive]) -> tuple[Primitive, ...]:
    """The plain values (type code, dimensions) of primitive messages."""
    return tuple(Primitive(int(p.type), tuple(float(d) for d in p.dimensions)) for p in primitives)


def pose_values(poses: Sequence[Pose]) -> tuple[tuple[float, ...], ...]:
    """Pose messages as ``(x, y, z, qx, qy, qz, qw)`` tuples."""
    return tuple(
        (
            q.position.x,
            q.position.y,
            q.position.z,
            q.orientation.x,
            q.orientation.y,
            q.orientation.z,
            q.orientation.w,
        )
        for q in poses
    )


def obstacles_from_messages(
    primitives: Sequence[SolidPrimitive], poses: Sequence[Pose], **options
) -> tuple:
    """:func:`~msv_planner.ros.primitives.obstacles_from_values` of messages (``options``:
    ``spatial``, ``stop``, ``names`` as there)."""
    return obstacles_from_values(primitive_values(primitives), pose_values(poses), **options)
