"""CasADi-symbolic kinematics and F, built from the Pinocchio model itself.

The PyPI ``pin`` wheel has no ``pinocchio.casadi``, so the body-velocity recursion of the joints
(Featherstone's forward velocity pass, in each joint's LOCAL frame) is written here over CasADi
``SX`` using the model's own ``jointPlacements``, ``parents`` and joint axes. One kinematic
description thus serves the numeric path (Pinocchio) and the symbolic one (this module); a test
checks they agree. Recursion, with ``pMi = M_j * X_J(q_j) = (R, t)`` the joint's placement in its
parent's frame::

    omega_i = R^T omega_p + S_omega qdot_j
    v_i     = R^T (v_p + omega_p x t) + S_v qdot_j
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from msv_planner.systems.system import KinematicSystem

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


def _rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rodrigues' rotation matrix about a constant unit axis."""
    k = ca.SX(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]))
    return ca.SX.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def arm_link_twists(system: KinematicSystem, q: ca.SX, qdot: ca.SX) -> list[ca.SX]:
    """Symbolic body twists ``(6,)`` (linear first, joint frame) of each body of an arm.

    ``q`` are user coordinates (joint angles / prismatic offsets), ``qdot`` joint rates.
    """
    model = system.model
    velocity: list[tuple[ca.SX, ca.SX]] = [(ca.SX.zeros(3), ca.SX.zeros(3))]
    for j in range(1, model.njoints):
        placement = model.jointPlacements[j]
        kind, axis = joint_motion(model.joints[j])
        rotation = ca.SX(placement.rotation)
        translation = ca.SX(placement.translation)
        if kind == "revolute":
            rotation = rotation @ _rotation(axis, q[j - 1])
        else:
            translation = translation + ca.SX(placement.rotation @ axis) * q[j - 1]
        v_parent, w_parent = velocity[model.parents[j]]
        w = rotation.T @ w_parent
        v = rotation.T @ (v_parent + ca.cross(w_parent, translation))
        if kind == "revolute":
            w = w + ca.SX(axis) * qdot[j - 1]
        else:
            v = v + ca.SX(axis) * qdot[j - 1]
        velocity.append((v, w))
    return [ca.vertcat(*velocity[b.joint_id]) for b in system.bodies]


def symbolic_swept_volume_rate(system: KinematicSystem) -> ca.Function:
    """CasADi function ``F_eps(q, v, eps)`` with |.| smoothed as ``sqrt(x^2 + eps^2)``.

    For free bodies ``q`` is ignored (F is left invariant) and ``v`` is the body twist; for arms
    ``q`` are joint coordinates and ``v`` joint rates. ``eps`` is a normal velocity (m per unit time).
    """
    q = ca.SX.sym("q", system.nq)
    v = ca.SX.sym("v", system.nv)
    eps = ca.SX.sym("eps")
    twists = [v] if system.is_rigid_body else arm_link_twists(system, q, v)
    total = 0
    for body, twist in zip(system.bodies, twists):
        if system.planar and not system.is_rigid_body:
            twist = ca.vertcat(twist[0], twist[1], twist[5])
        total += body.shape.swept_volume_rate_symbolic(twist, eps)
    return ca.Function("F", [q, v, eps], [total], ["q", "v", "eps"], ["F"])


def symbolic_link_twists(system: KinematicSystem) -> ca.Function:
    """CasADi function ``(q, v) -> (6, n_bodies)`` of the arm's body twists (for checks)."""
    q = ca.SX.sym("q", system.nq)
    v = ca.SX.sym("v", system.nv)
    return ca.Function("twists", [q, v], [ca.horzcat(*arm_link_twists(system, q, v))])
