"""CasADi-symbolic kinematics and F, built from the Pinocchio model itself.

The PyPI ``pin`` wheel has no ``pinocchio.casadi``, so the body-velocity recursion of the joints
(:mod:`msv_planner.systems.recursion`, Featherstone's forward velocity pass over the model's own
``jointPlacements``, ``parents`` and joint axes) is evaluated here over CasADi ``SX`` scalars; the
batched NumPy kinematics run the same function over arrays. One kinematic description thus serves
the numeric path (Pinocchio) and the symbolic one (this module); a test checks they agree.
"""

from __future__ import annotations

import casadi as ca

from msv_planner.systems.recursion import body_velocities
from msv_planner.systems.system import KinematicSystem


def arm_link_twists(system: KinematicSystem, q: ca.SX, qdot: ca.SX) -> list[ca.SX]:
    """Symbolic body twists ``(6,)`` (linear first, joint frame) of each body of an arm.

    ``q`` are user coordinates (joint angles / prismatic offsets), ``qdot`` joint rates; the
    recursion is :func:`msv_planner.systems.recursion.body_velocities` over ``SX`` scalars.
    """
    n = system.nv  # one coordinate per joint (Pinocchio's nq counts 2 for unbounded ones)
    velocity = body_velocities(
        system.model, [q[i] for i in range(n)], [qdot[i] for i in range(n)], ca.sin, ca.cos
    )
    return [ca.vertcat(*velocity[b.joint_id][0], *velocity[b.joint_id][1]) for b in system.bodies]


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
