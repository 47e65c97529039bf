"""Vectorised arm kinematics: link body twists for many ``(q, qdot)`` pairs at once.

The forward velocity recursion of :mod:`msv_planner.systems.recursion` (the one the symbolic
kinematics use) evaluated over NumPy columns of ``N`` rows, so that F at thousands of
configurations costs one pass over the joints instead of one Pinocchio call per row:
``KinematicSystem.swept_volume_rates`` uses it for arms (``link_twists``, one row, stays on
Pinocchio, and a test checks one against the other); the forward kinematics ``oMi = oMparent pMi``
of :func:`joint_placements_many` take each joint's ``pMi`` from the same module.
"""

from __future__ import annotations

import numpy as np

from msv_planner.systems.recursion import body_velocities, joint_transform, model_joints
from msv_planner.systems.system import KinematicSystem


def _stacked(components, n: int) -> np.ndarray:
    """Components (floats or ``(N,)`` arrays, in nested lists) as one array ``(N, ...)``."""
    flat, shape = [components], []
    while isinstance(flat[0], list):
        shape.append(len(flat[0]))
        flat = [c for group in flat for c in group]
    out = np.empty((len(flat), n))
    for row, component in zip(out, flat):
        row[:] = component
    return out.T.reshape(n, *shape)


def _joint_transform(model, j: int, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``pMi = M_j X_J(q_j)`` of joint ``j`` for each joint value: rotations ``(N, 3, 3)`` and
    translations ``(N, 3)`` (the joint's frame in its parent's)."""
    joint = model_joints(model)[j - 1]
    rotation, translation = joint_transform(joint, values, np.sin, np.cos)
    return _stacked(rotation, len(values)), _stacked(translation, len(values))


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
    velocity = body_velocities(system.model, list(q.T), list(v.T), np.sin, np.cos)
    twists = [velocity[b.joint_id][0] + velocity[b.joint_id][1] for b in system.bodies]
    return _stacked(twists, len(q))
