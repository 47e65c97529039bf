"""Obstacle primitives as plain values, checked and made planning-layer obstacles (no ROS types).

A :class:`Primitive` is a ``shape_msgs/SolidPrimitive`` as values (its type code and dimensions),
a pose a tuple ``(x, y, z, qx, qy, qz, qw)``; :mod:`msv_planner.ros.obstacles` converts messages to
both. Anything malformed is INVALID_OBSTACLE with the reason.

Supported primitives: BOX ``[x, y, z]``, SPHERE ``[radius]``, CYLINDER ``[height, radius]``
(axis along the pose's z), all in m. Planar models take footprints in the x-y plane (a
:class:`~msv_planner.planning.Box` or a :class:`~msv_planner.planning.obstacles.Disc`; the pose
may only rotate about z, its z is ignored); spatial models take the shape at its full pose.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from msv_planner.planning import Box, Box3D
from msv_planner.planning.limits import MAX_POSITION, box_problem
from msv_planner.planning.obstacles import Cylinder3D, Disc, Sphere3D
from msv_planner.ros.errors import ErrorCode, RequestError

#: ``shape_msgs/SolidPrimitive`` type codes (test/ros/test_ros_free.py checks them)
BOX, SPHERE, CYLINDER, CONE = 1, 2, 3, 4
CHUNK = 500  # obstacles converted between two checks of cancel / time limit
#: primitive type -> (name, dimension names)
SUPPORTED = {
    BOX: ("BOX", "[x, y, z]"),
    SPHERE: ("SPHERE", "[radius]"),
    CYLINDER: ("CYLINDER", "[height, radius]"),
}
DIMENSIONS = {BOX: 3, SPHERE: 1, CYLINDER: 2}

Pose = tuple[float, float, float, float, float, float, float]  # x, y, z, qx, qy, qz, qw


@dataclass(frozen=True, slots=True)
class Primitive:
    """A solid primitive: its ``shape_msgs/SolidPrimitive`` type code and dimensions (m)."""

    type: int
    dimensions: tuple[float, ...]


class SetupStopped(Exception):  # noqa: N818 - an outcome, not an error
    """The goal was cancelled, or its time limit passed, while its problem was being set up."""


def pose_matrix(pose: Sequence[float]) -> np.ndarray:
    """The 4x4 homogeneous matrix of a pose ``(x, y, z, qx, qy, qz, qw)``; ValueError if not
    finite or not a unit quaternion."""
    values = np.asarray(pose, dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"pose contains NaN or inf: {values.tolist()}")
    norm = float(np.linalg.norm(values[3:]))
    if abs(norm - 1.0) > 1e-3:
        raise ValueError(f"pose orientation has norm {norm:.6g}, expected a unit quaternion")
    x, y, z, w = values[3:] / norm
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = values[:3]
    return matrix


def _refuse(what: str, reason: str) -> RequestError:
    return RequestError(ErrorCode.INVALID_OBSTACLE, f"{what}: {reason}")


def _dimensions(primitive: Primitive, what: str) -> np.ndarray:
    """The positive dimensions of a supported primitive; INVALID_OBSTACLE otherwise."""
    if primitive.type not in SUPPORTED:
        kinds = ", ".join(f"{name} ({kind})" for kind, (name, _) in SUPPORTED.items())
        raise _refuse(what, f"supported primitives are {kinds}, got type {primitive.type}")
    name, labels = SUPPORTED[primitive.type]
    dims = np.asarray(primitive.dimensions, dtype=float)
    count = DIMENSIONS[primitive.type]
    if dims.shape != (count,) or not np.all(np.isfinite(dims)) or np.any(dims <= 0):
        raise _refuse(
            what, f"a {name} needs {count} positive finite dimensions {labels}, got {dims.tolist()}"
        )
    return dims


def _extent(primitive_type: int, dims: np.ndarray) -> np.ndarray:
    """Full sides (m) of the primitive's bounding box in its own frame."""
    if primitive_type == SPHERE:
        return np.full(3, 2 * dims[0])
    if primitive_type == CYLINDER:
        return np.array([2 * dims[1], 2 * dims[1], dims[0]])
    return dims


def obstacle_from_primitive(primitive: Primitive, pose: Pose, index, spatial: bool):
    """One primitive at its pose as a planning-layer obstacle (``index`` names it in messages:
    an int or an object id)."""
    what = f"obstacle {index}" if isinstance(index, int) else str(index)
    dims = _dimensions(primitive, what)
    try:
        matrix = pose_matrix(pose)
    except ValueError as error:
        raise _refuse(what, str(error)) from error
    center = matrix[:3, 3]
    problem = box_problem(center, _extent(primitive.type, dims))
    if problem is not None:
        raise _refuse(what, problem)
    o = np.asarray(pose[3:], dtype=float)
    quaternion = tuple(float(c) for c in o / np.linalg.norm(o))
    if spatial:
        if primitive.type == SPHERE:
            return Sphere3D(tuple(map(float, center)), float(dims[0]))
        if primitive.type == CYLINDER:
            return Cylinder3D(tuple(map(float, center)), float(dims[1]), float(dims[0]), quaternion)
        return Box3D(tuple(map(float, center)), tuple(map(float, dims)), quaternion)
    if primitive.type != SPHERE and not np.allclose(matrix[2, :3], [0.0, 0.0, 1.0], atol=1e-6):
        raise _refuse(what, "the pose may only rotate about z (the plane)")
    xy = (float(center[0]), float(center[1]))
    if primitive.type == BOX:
        yaw = float(np.arctan2(matrix[1, 0], matrix[0, 0]))
        return Box(xy, (float(dims[0]), float(dims[1])), yaw)
    return Disc(xy, float(dims[0] if primitive.type == SPHERE else dims[1]))


def obstacles_from_values(
    primitives: Sequence[Primitive],
    poses: Sequence[Pose],
    spatial: bool = False,
    stop: Callable[[], bool] | None = None,
    names: Sequence | None = None,
) -> tuple:
    """The obstacles of a goal or a scene edit; INVALID_OBSTACLE when one is malformed or the two
    lists differ in length. ``names`` (default the indices) name them in messages; ``stop()``
    is checked every :data:`CHUNK` obstacles (SetupStopped when True)."""
    if len(primitives) != len(poses):
        raise RequestError(
            ErrorCode.INVALID_OBSTACLE,
            f"{len(primitives)} obstacles but {len(poses)} poses: one pose per obstacle",
        )
    names = list(range(len(primitives))) if names is None else list(names)
    out: list = []
    for first in range(0, len(primitives), CHUNK):
        if stop is not None and stop():
            raise SetupStopped(f"after {first} of {len(primitives)} obstacles")
        chunk = slice(first, first + CHUNK)
        boxes = _boxes_at_once(primitives[chunk], poses[chunk], spatial)
        if boxes is None:  # not all plain boxes: one by one, each with its precise reason
            boxes = [
                obstacle_from_primitive(p, q, name, spatial)
                for p, q, name in zip(primitives[chunk], poses[chunk], names[chunk])
            ]
        out += boxes
    return tuple(out)


def _boxes_at_once(primitives, poses, spatial: bool) -> list | None:
    """Well-formed BOX obstacles converted at once with NumPy (10^4 in milliseconds); None when
    any of them is not one."""
    count = len(primitives)
    types = np.array([p.type for p in primitives], dtype=int)
    sides = [p.dimensions for p in primitives]
    ok = (types == BOX) & np.array([len(d) == 3 for d in sides], dtype=bool)
    dims = np.array([tuple(d) if len(d) == 3 else (np.nan,) * 3 for d in sides], dtype=float)
    dims = dims.reshape(count, 3)
    values = np.array(poses, dtype=float).reshape(count, 7)
    positions, quaternions = values[:, :3], values[:, 3:]
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        ok &= np.all(np.isfinite(dims), axis=1) & np.all(dims > 0, axis=1)
        ok &= np.all(np.isfinite(positions), axis=1) & np.all(np.isfinite(quaternions), axis=1)
        norms = np.linalg.norm(quaternions, axis=1)
        ok &= np.abs(norms - 1.0) <= 1e-3
        ok &= np.all(np.abs(positions) <= MAX_POSITION, axis=1) & np.all(dims <= MAX_POSITION, 1)
        x, y, z, w = (quaternions / norms[:, None]).T
        if not spatial:  # the third row of the rotation must be [0, 0, 1]
            row = np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], 1)
            ok &= np.all(np.abs(row - [0.0, 0.0, 1.0]) <= 1e-6, axis=1)
    if not ok.all():
        return None
    if spatial:
        unit = np.stack([x, y, z, w], axis=1)
        return [
            Box3D(tuple(c), tuple(d), tuple(q))
            for c, d, q in zip(positions.tolist(), dims.tolist(), unit.tolist())
        ]
    yaw = np.arctan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z))
    return [
        Box((c[0], c[1]), (d[0], d[1]), a)
        for c, d, a in zip(positions.tolist(), dims.tolist(), yaw.tolist())
    ]
