"""Where the bodies are: world vertices of every link, and fine subdivision of a discrete path.

A discrete path ``(K, nq)`` stands for the continuous motion that follows the Lie-group geodesic
``q_k -> q_{k+1}`` between consecutive rows (``system.interpolate``), the same convention as
``msv_planner.metric.action.path_swept_volume``. Collision checks are placed along that motion so
that no vertex of any body moves more than ``resolution`` metres between two checks.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from msv_planner.systems import KinematicSystem, SE2Space
from msv_planner.systems.batched import joint_placements_many

MAX_REFINEMENTS = 8  # passes of "split every step that still moves a vertex too far"


def world_vertices(system: KinematicSystem, configurations: np.ndarray) -> np.ndarray:
    """Vertices of all bodies in the world frame, ``(K, n_vertices, d)`` (m).

    Parameters
    ----------
    system : KinematicSystem
    configurations : ndarray, shape (K, nq) or (nq,)
        User coordinates.

    Returns
    -------
    ndarray, shape (K, n_vertices, d)
        ``d = 2`` for planar systems (the plane of motion), else 3; bodies are concatenated in the
        order of ``system.bodies``.
    """
    q = np.atleast_2d(np.asarray(configurations, dtype=float))
    if system.is_rigid_body and system.planar:  # SE(2): one body, placed in closed form
        return SE2Space.place(q, system.bodies[0].shape.vertices)
    dim = 2 if system.planar else 3
    local = _homogeneous_vertices(system)
    out = np.empty((len(q), sum(len(v) for _, v in local), dim))
    if not system.is_rigid_body:  # arms: every row at once (msv_planner.systems.batched)
        rotations, translations = joint_placements_many(system, q)
        start = 0
        for joint_id, vertices in local:
            world = np.einsum("nij,vj->nvi", rotations[:, joint_id], vertices[:, :3])
            world += translations[:, joint_id, None, :]
            out[:, start : start + len(vertices)] = world[..., :dim]
            start += len(vertices)
        return out
    data = system.model.createData()
    for k, row in enumerate(q):
        pin.forwardKinematics(system.model, data, system.to_pinocchio(row))
        start = 0
        for joint_id, vertices in local:
            world = vertices @ data.oMi[joint_id].homogeneous.T
            out[k, start : start + len(vertices)] = world[:, :dim]
            start += len(vertices)
    return out


_LOCAL_CACHE: dict[int, tuple[KinematicSystem, list[tuple[int, np.ndarray]]]] = {}


def _homogeneous_vertices(system: KinematicSystem) -> list[tuple[int, np.ndarray]]:
    """Per body: (joint id, vertices ``(n, 4)`` in homogeneous joint-frame coordinates), cached."""
    cached = _LOCAL_CACHE.get(id(system))
    if cached is None or cached[0] is not system:
        bodies = []
        for body in system.bodies:
            vertices = body.shape.vertices
            padded = np.zeros((len(vertices), 4))
            padded[:, : vertices.shape[1]] = vertices
            padded[:, 3] = 1.0
            bodies.append((body.joint_id, padded))
        cached = _LOCAL_CACHE[id(system)] = (system, bodies)
    return cached[1]


def interpolate_many(
    system: KinematicSystem, q0: np.ndarray, q1: np.ndarray, fractions: np.ndarray
) -> np.ndarray:
    """``Exp_{q0}(t Log_{q0}(q1))`` for each ``t`` in ``fractions``, shape ``(len(fractions), nq)``."""
    t = np.asarray(fractions, dtype=float)
    w = system.difference_many(q0, q1)
    starts = np.broadcast_to(np.asarray(q0, dtype=float), (len(t), system.nq))
    return system.integrate_many(starts, t[:, None] * w)


def max_vertex_steps(system: KinematicSystem, path: np.ndarray) -> np.ndarray:
    """Largest vertex displacement (m) of each step of a path ``(K, nq)``, shape ``(K-1,)``."""
    vertices = world_vertices(system, path)
    return np.linalg.norm(np.diff(vertices, axis=0), axis=-1).max(axis=-1)


def subdivide(system: KinematicSystem, path: np.ndarray, resolution: float) -> np.ndarray:
    """Insert configurations into a path until no vertex moves more than ``resolution`` (m) per step.

    Each step is split uniformly along its own Lie-group geodesic, so the motion is unchanged; steps
    are split again while their vertex displacement still exceeds the resolution (rotations move
    vertices along arcs, longer than the chord measured first).

    Returns
    -------
    ndarray, shape (K', nq)
        The refined path; its rows include all rows of ``path``.
    """
    if resolution <= 0:
        raise ValueError(f"resolution must be positive (m), got {resolution}")
    path = np.atleast_2d(np.asarray(path, dtype=float))
    for _ in range(MAX_REFINEMENTS):
        if len(path) < 2:
            return path
        steps = max_vertex_steps(system, path)
        splits = np.ceil(steps / resolution * (1.0 + 1e-9)).astype(int)
        if np.all(splits <= 1):
            return path
        splits = np.maximum(splits, 1)
        # Step k contributes its start and splits[k] - 1 inner points, at fractions j / splits[k].
        step = np.repeat(np.arange(len(splits)), splits)
        j = np.arange(len(step)) - np.repeat(np.cumsum(splits) - splits, splits)
        fractions = j / splits[step]
        twists = system.difference_many(path[:-1], path[1:])
        rows = system.integrate_many(path[step], fractions[:, None] * twists[step])
        rows[j == 0] = path[:-1]
        path = np.concatenate([rows, path[-1:]])
    return path
