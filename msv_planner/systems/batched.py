"""Vectorised arm kinematics: link body twists for many ``(q, qdot)`` pairs at once.

The forward velocity recursion of :mod:`msv_planner.systems.symbolic` (the Pinocchio model's own
``jointPlacements``, ``parents`` and joint axes), written over NumPy arrays of ``N`` rows, so that F
at thousands of configurations costs one pass over the joints instead of one Pinocchio call per
row: ``KinematicSystem.swept_volume_rates`` uses it for arms (``link_twists``, one row, stays on
Pinocchio, and a test checks one against the other). With ``pMi = M_j X_J(q_j)
= (R, t)`` the joint's placement in its parent's frame::

    omega_i = R^T omega_p + S_omega qdot_j
    v_i     = R^T (v_p + omega_p x t) + S_v qdot_j
"""

from __future__ import annotations

import numpy as np

from msv_planner.systems.symbolic import joint_motion
from msv_planner.systems.system import KinematicSystem


def _rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rodrigues' rotations about a constant unit axis, ``(N, 3, 3)``."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def _joint_transform(model, j: int, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``pMi = M_j X_J(q_j)`` of joint ``j`` for each joint value: rotations ``(N, 3, 3)`` and
    translations ``(N, 3)`` (the joint's frame in its parent's)."""
    placement = model.jointPlacements[j]
    kind, axis = joint_motion(model.joints[j])
    n = len(values)
    translation = np.broadcast_to(placement.translation, (n, 3))
    if kind == "revolute":
        rotation = placement.rotation @ _rotations(axis, values)
    else:
        rotation = np.broadcast_to(placement.rotation, (n, 3, 3))
        translation = translation + np.outer(values, placement.rotation @ axis)
    return rotation, translation


def joint_placements_many(system: KinematicSystem, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World placements ``oMi`` of every joint of an arm for many configurations ``q (N, nq)``:
    rotations ``(N, njoints, 3, 3)`` and translations ``(N, njoints, 3)`` (m; joint 0, the
    universe, is the identity). The recursion ``oMi = oMparent pMi`` over all rows at once, as
    Pinocchio's ``forwardKinematics`` row by row (a test checks one against the other)."""
    if system.is_rigid_body:
        raise ValueError(f"joint_placements_many needs an arm, {system.name!r} is a free body")
    q = np.atleast_2d(np.asarray(q, dtype=float))
    model = system.model
    n = len(q)
    rotations = np.empty((n, model.njoints, 3, 3))
    translations = np.empty((n, model.njoints, 3))
    rotations[:, 0], translations[:, 0] = np.eye(3), 0.0
    for j in range(1, model.njoints):
        rotation, translation = _joint_transform(model, j, q[:, j - 1])
        parent = model.parents[j]
        rotations[:, j] = rotations[:, parent] @ rotation
        translations[:, j] = translations[:, parent] + np.einsum(
            "nij,nj->ni", rotations[:, parent], translation
        )
    return rotations, translations


def link_twists_many(system: KinematicSystem, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Body twists of every body of an arm, ``(N, n_bodies, 6)`` (linear first, joint frames).

    Parameters
    ----------
    system : KinematicSystem
        An arm (``kind == "arm"``).
    q : ndarray, shape (N, nq)
        Joint coordinates (rad, m).
    v : ndarray, shape (N, nv)
        Joint rates.
    """
    if system.is_rigid_body:
        raise ValueError(f"link_twists_many needs an arm, {system.name!r} is a free body")
    q, v = np.atleast_2d(np.asarray(q, dtype=float)), np.atleast_2d(np.asarray(v, dtype=float))
    if q.shape[1] != system.nq or v.shape != (len(q), system.nv):
        raise ValueError(
            f"expected q (N, {system.nq}) and v (N, {system.nv}), got {q.shape}, {v.shape}"
        )
    model = system.model
    n = len(q)
    zeros = np.zeros((n, 3))
    velocity: list[tuple[np.ndarray, np.ndarray]] = [(zeros, zeros)]
    for j in range(1, model.njoints):
        kind, axis = joint_motion(model.joints[j])
        rotation, translation = _joint_transform(model, j, q[:, j - 1])
        v_parent, w_parent = velocity[model.parents[j]]
        w = np.einsum("nji,nj->ni", rotation, w_parent)
        lin = np.einsum("nji,nj->ni", rotation, v_parent + np.cross(w_parent, translation))
        if kind == "revolute":
            w = w + np.outer(v[:, j - 1], axis)
        else:
            lin = lin + np.outer(v[:, j - 1], axis)
        velocity.append((lin, w))
    return np.stack([np.hstack(velocity[b.joint_id]) for b in system.bodies], axis=1)
