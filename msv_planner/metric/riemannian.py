"""The canonical Riemannian metric: per-degree-of-freedom linear (and spherical) interpolation.

Its geodesics interpolate each coordinate linearly (angles the short way; SE(3) orientation by
slerp) and its distance is the Euclidean norm of those coordinate differences (m and rad mixed with
unit weights, as in the paper's baseline). Its geodesic is also the MSV solver's first initial
guess, and its swept volume an upper bound on d'.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from msv_planner.metric.action import GeodesicResult, path_swept_volume
from msv_planner.systems import KinematicSystem, wrap_angle


def coordinate_difference(system: KinematicSystem, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-coordinate difference ``b - a`` (angles wrapped) in the Riemannian chart, shape (nv,).

    SE(3): ``[p_b - p_a, log3(R_a^T R_b) expressed in the world frame]``. Other systems: see
    :func:`coordinate_differences`.
    """
    if _spatial_body(system):
        rotation_a = pin.Quaternion(*_wxyz(a[3:7])).toRotationMatrix()
        rotation_b = pin.Quaternion(*_wxyz(b[3:7])).toRotationMatrix()
        return np.r_[b[:3] - a[:3], rotation_a @ pin.log3(rotation_a.T @ rotation_b)]
    return coordinate_differences(system, np.asarray(a, dtype=float)[None], b)[0]


def coordinate_differences(system: KinematicSystem, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``q - node`` for each row of ``nodes`` ``(N, nq)`` (SE(2) and arms), shape ``(N, nq)``.

    Circular coordinates (SE(2) theta, continuous joints) go the short way round (wrapped into
    ``[-pi, pi)``); every other coordinate, bounded revolute joints included (UR5: +-2 pi), is the
    direct ``q - node``, which stays inside the limits because both ends do.
    """
    nodes = np.atleast_2d(np.asarray(nodes, dtype=float))
    delta = np.asarray(q, dtype=float)[None, :] - nodes
    circular = system.circular
    delta[:, circular] = wrap_angle(delta[:, circular])
    return delta


def end_at_goal(system: KinematicSystem, path: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Set the last row of ``path`` (planar body or arm) to ``b`` exactly, its circular
    coordinates to the lift of ``b`` the path ended nearest (``a + (b - a)`` or a composed pose
    is not ``b`` in floating point); returns that lift (turns per circular coordinate)."""
    circular = system.circular
    lift = np.rint((path[-1] - b)[circular] / (2 * np.pi)).astype(int)
    path[-1] = b
    path[-1, circular] += 2 * np.pi * lift
    return lift


def _spatial_body(system: KinematicSystem) -> bool:
    """True for a free body in space (SE(3)): its chart difference and straight line rotate."""
    return system.is_rigid_body and not system.planar


def _wxyz(xyzw: np.ndarray) -> tuple[float, float, float, float]:
    return float(xyzw[3]), float(xyzw[0]), float(xyzw[1]), float(xyzw[2])


def straight_line(
    system: KinematicSystem, a: np.ndarray, delta: np.ndarray, steps: int
) -> np.ndarray:
    """The Riemannian geodesic from ``a`` along the chart difference ``delta``: ``(steps+1, nq)``."""
    t = np.linspace(0.0, 1.0, steps + 1)[:, None]
    if not _spatial_body(system):
        return np.asarray(a, dtype=float) + t * delta
    rotation_a = pin.Quaternion(*_wxyz(a[3:7])).toRotationMatrix()
    path = []
    for ti in t[:, 0]:
        quat = pin.Quaternion(pin.exp3(ti * delta[3:]) @ rotation_a).normalized()
        path.append(np.r_[a[:3] + ti * delta[:3], quat.x, quat.y, quat.z, quat.w])
    return np.array(path)


class RiemannianMetric:
    """The canonical Riemannian metric of a system, behind the same interface as the MSV metric."""

    name = "riemannian"

    def __init__(self, system: KinematicSystem, steps: int = 20) -> None:
        self.system = system
        self.steps = _check_steps(steps)

    def norm(self, q: np.ndarray, v: np.ndarray) -> float:
        """Euclidean norm of the chart velocity."""
        return float(np.linalg.norm(v))

    def dist(self, a: np.ndarray, b: np.ndarray) -> float:
        """Riemannian distance (unit weights on m and rad)."""
        a = self.system.validate_configuration(a, "start")
        b = self.system.validate_configuration(b, "goal")
        return float(np.linalg.norm(coordinate_difference(self.system, a, b)))

    def dist_many(self, starts: np.ndarray, goals: np.ndarray, steps=None) -> np.ndarray:
        """:meth:`dist` of each pair ``(starts[i], goals[i])`` ``(N, nq)``, ``(N,)`` (``steps``
        does not matter: the distance is exact)."""
        starts, goals = _pairs(self.system, starts, goals)
        return np.array([self.dist(a, b) for a, b in zip(starts, goals)])

    def geodesic(
        self,
        a: np.ndarray,
        b: np.ndarray,
        steps: int | None = None,
        guess: np.ndarray | None = None,
    ) -> GeodesicResult:
        """The straight line, its chart length (``length``) and its exact swept volume
        (``swept_volume``); ``guess`` is not needed (the geodesic is known) and is ignored."""
        a = self.system.validate_configuration(a, "start")
        b = self.system.validate_configuration(b, "goal")
        steps = self.steps if steps is None else _check_steps(steps)
        delta = coordinate_difference(self.system, a, b)
        path = straight_line(self.system, a, delta, steps)
        lift = np.zeros(int(self.system.circular.sum()), dtype=int)
        if not _spatial_body(self.system):
            lift = end_at_goal(self.system, path, b)
        return GeodesicResult(
            path,
            float(np.linalg.norm(delta)),
            True,
            "straight line",
            lift,
            swept_volume=path_swept_volume(self.system, path),
        )

    def geodesics(self, starts: np.ndarray, goals: np.ndarray, steps=None) -> list[GeodesicResult]:
        """:meth:`geodesic` of each pair ``(starts[i], goals[i])``."""
        starts, goals = _pairs(self.system, starts, goals)
        return [self.geodesic(a, b, steps=steps) for a, b in zip(starts, goals)]

    def step_lengths(self, path: np.ndarray) -> np.ndarray:
        """The chart distance of each step of ``path`` ``(K, nq)``, ``(K-1,)`` (angles the short
        way; SE(3): :meth:`dist` of consecutive rows)."""
        path = np.asarray(path, dtype=float)
        if _spatial_body(self.system):
            return np.array([self.dist(p, q) for p, q in zip(path[:-1], path[1:])])
        delta = np.diff(path, axis=0)
        circular = self.system.circular
        delta[:, circular] = wrap_angle(delta[:, circular])
        return np.linalg.norm(delta, axis=1)

    def length(self, path: np.ndarray) -> float:
        """The chart length of a discrete path (sum of :meth:`step_lengths`)."""
        return float(self.step_lengths(path).sum())


def _pairs(system: KinematicSystem, starts, goals) -> tuple[np.ndarray, np.ndarray]:
    """Validated ``(N, nq)`` starts and goals (a single row broadcasts); ValueError otherwise."""
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    goals = np.atleast_2d(np.asarray(goals, dtype=float))
    rows = max(len(starts), len(goals))
    if len(starts) not in (1, rows) or len(goals) not in (1, rows):
        raise ValueError(f"starts {starts.shape} and goals {goals.shape} do not pair up")
    starts = system.validate_configurations(np.broadcast_to(starts, (rows, starts.shape[1])))
    goals = system.validate_configurations(np.broadcast_to(goals, (rows, goals.shape[1])))
    return starts, goals


def _check_steps(steps: int) -> int:
    if int(steps) != steps or steps < 2:
        raise ValueError(f"steps must be an integer >= 2, got {steps!r}")
    return int(steps)
