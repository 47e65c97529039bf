"""The forward velocity recursion of an arm, written once for NumPy and for CasADi.

Featherstone's forward velocity pass over the Pinocchio model's own ``jointPlacements``,
``parents`` and joint axes, in each joint's LOCAL frame. With ``pMi = M_j X_J(q_j) = (R, t)`` the
joint's placement in its parent's frame::

    omega_i = R^T omega_p + S_omega qdot_j
    v_i     = R^T (v_p + omega_p x t) + S_v qdot_j

The recursion is written over *components*: a vector is a list of 3 scalars and a rotation a
3 x 3 nested list, where a scalar is a float (a constant of the model), a NumPy array ``(N,)``
(one value per row: :mod:`msv_planner.systems.batched`, N configurations in one pass) or a CasADi
``SX`` (:mod:`msv_planner.systems.symbolic`, the expression the solvers differentiate). The two
backends differ only in ``sin`` and ``cos``, so there is one algorithm, not two copies; terms with a
zero constant factor are never formed (the joint axes and placements are mostly zeros).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

Scalar = Any  # float | np.ndarray (N,) | casadi.SX
Vector = list  # 3 scalars
Rotation = list  # 3 x 3 scalars, rows first

_AXES = {"X": np.array([1.0, 0, 0]), "Y": np.array([0, 1.0, 0]), "Z": np.array([0, 0, 1.0])}


def joint_motion(joint: pin.JointModel) -> tuple[str, np.ndarray]:
    """('revolute' | 'prismatic', unit axis in the joint frame)."""
    name = joint.shortname()
    if name in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
        return "revolute", np.asarray(joint.extract().axis, dtype=float)
    if name == "JointModelPrismaticUnaligned":
        return "prismatic", np.asarray(joint.extract().axis, dtype=float)
    kind = "prismatic" if name.startswith("JointModelP") else "revolute"
    return kind, _AXES[name[-1]]


def _is_zero(x: Scalar) -> bool:
    return type(x) is float and x == 0.0  # model constants are Python floats


def _sum(terms: Sequence[tuple[float | Scalar, Scalar]]) -> Scalar:
    """``sum a * x`` over the pairs whose factors are not zero constants (0.0 when none is)."""
    total: Scalar = 0.0
    for a, x in terms:
        if (type(a) is float and a == 0.0) or (type(x) is float and x == 0.0):
            continue
        term = x if (type(a) is float and a == 1.0) else a * x
        total = term if (type(total) is float and total == 0.0) else total + term
    return total


def _add(a: Vector, b: Vector) -> Vector:
    return [_sum([(1.0, x), (1.0, y)]) for x, y in zip(a, b)]


def _cross(a: Vector, b: Vector) -> Vector:
    return [
        _sum([(a[1], b[2]), (-1.0, _sum([(a[2], b[1])]))]),
        _sum([(a[2], b[0]), (-1.0, _sum([(a[0], b[2])]))]),
        _sum([(a[0], b[1]), (-1.0, _sum([(a[1], b[0])]))]),
    ]


def _transpose_times(rotation: Rotation, x: Vector) -> Vector:
    """``R^T x``."""
    return [_sum([(rotation[k][i], x[k]) for k in range(3)]) for i in range(3)]


@dataclass(frozen=True)
class _Joint:
    """The constants of one joint, as Python floats (rows first)."""

    kind: str  # "revolute" | "prismatic"
    axis: tuple[float, ...]  # unit axis, joint frame
    skew: tuple[tuple[float, ...], ...]  # [axis]_x
    skew_sq: tuple[tuple[float, ...], ...]  # [axis]_x^2
    rotation: tuple[tuple[float, ...], ...]  # of the placement M_j in the parent's frame
    offset: tuple[float, ...]  # translation of M_j (m)
    slide: tuple[float, ...]  # M_j's rotation times the axis (prismatic joints)


def _rows(matrix: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in np.asarray(matrix, dtype=float))


_JOINTS: dict[int, tuple[pin.Model, list[_Joint]]] = {}


def model_joints(model: pin.Model) -> list[_Joint]:
    """The joints ``1 .. njoints - 1`` of ``model`` (computed once per model object)."""
    cached = _JOINTS.get(id(model))
    if cached is not None and cached[0] is model:
        return cached[1]
    joints = []
    for j in range(1, model.njoints):
        kind, axis = joint_motion(model.joints[j])
        placement = model.jointPlacements[j]
        skew = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        joints.append(
            _Joint(
                kind,
                tuple(float(x) for x in axis),
                _rows(skew),
                _rows(skew @ skew),
                _rows(placement.rotation),
                tuple(float(x) for x in placement.translation),
                tuple(float(x) for x in placement.rotation @ axis),
            )
        )
    _JOINTS[id(model)] = (model, joints)  # the model is kept, so its id is never reused
    return joints


_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def rodrigues(joint: _Joint, angle: Scalar, sin: Callable, cos: Callable) -> Rotation:
    """The rotation by ``angle`` (rad) about the joint's unit axis:
    ``I + sin(angle) K + (1 - cos(angle)) K^2`` with ``K = [axis]_x``."""
    s, versine = sin(angle), 1.0 - cos(angle)
    k, k2 = joint.skew, joint.skew_sq
    return [
        [_sum([(_IDENTITY[i][j], 1.0), (k[i][j], s), (k2[i][j], versine)]) for j in range(3)]
        for i in range(3)
    ]


def joint_transform(
    joint: _Joint, value: Scalar, sin: Callable, cos: Callable
) -> tuple[Rotation, Vector]:
    """``pMi = M_j X_J(q_j)`` of one joint at coordinate ``value``: the joint's frame in its
    parent's, as a rotation and a translation (m) of components."""
    placed = joint.rotation
    if joint.kind == "revolute":
        turn = rodrigues(joint, value, sin, cos)
        rotation = [
            [_sum([(placed[i][m], turn[m][j]) for m in range(3)]) for j in range(3)]
            for i in range(3)
        ]
        return rotation, list(joint.offset)
    translation = [_sum([(1.0, joint.offset[i]), (joint.slide[i], value)]) for i in range(3)]
    return [list(row) for row in placed], translation


def body_velocities(
    model: pin.Model, q: Sequence[Scalar], qdot: Sequence[Scalar], sin: Callable, cos: Callable
) -> list[tuple[Vector, Vector]]:
    """``(v, omega)`` of every joint frame (index = joint id; 0, the universe, is at rest), in
    the joint's own frame, for joint coordinates ``q[j - 1]`` and rates ``qdot[j - 1]`` (rad or m,
    per unit time)."""
    velocity: list[tuple[Vector, Vector]] = [([0.0] * 3, [0.0] * 3)]
    for j, joint in enumerate(model_joints(model), start=1):
        rotation, translation = joint_transform(joint, q[j - 1], sin, cos)
        v_parent, w_parent = velocity[model.parents[j]]
        w = _transpose_times(rotation, w_parent)
        v = _transpose_times(rotation, _add(v_parent, _cross(w_parent, translation)))
        driven = [_sum([(a, qdot[j - 1])]) for a in joint.axis]
        if joint.kind == "revolute":
            w = _add(w, driven)
        else:
            v = _add(v, driven)
        velocity.append((v, w))
    return velocity
