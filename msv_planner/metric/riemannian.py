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
    if system.kind == "se3":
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


def _wxyz(xyzw: np.ndarray) -> tuple[float, float, float, float]:
    return float(xyzw[3]), float(xyzw[0]), float(xyzw[1]), float(xyzw[2])


def straight_line(
    system: KinematicSystem, a: np.ndarray, delta: np.ndarray, steps: int
) -> np.ndarray:
    """The Riemannian geodesic from ``a`` along the chart difference ``delta``: ``(steps+1, nq)``."""
    t = np.linspace(0.0, 1.0, steps + 1)[:, None]
    if system.kind != "se3":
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

    def geodesic(self, a: np.ndarray, b: np.ndarray, steps: int | None = None) -> GeodesicResult:
        """Straight-line geodesic and its exact swept volume."""
        a = self.system.validate_configuration(a, "start")
        b = self.system.validate_configuration(b, "goal")
        steps = self.steps if steps is None else _check_steps(steps)
        delta = coordinate_difference(self.system, a, b)
        path = straight_line(self.system, a, delta, steps)
        lift = np.zeros(int(self.system.circular.sum()), dtype=int)
        if self.system.kind != "se3":
            lift = np.rint((path[-1] - b)[self.system.circular] / (2 * np.pi)).astype(int)
        return GeodesicResult(
            path, path_swept_volume(self.system, path), True, "straight line", lift
        )


def _check_steps(steps: int) -> int:
    if int(steps) != steps or steps < 2:
        raise ValueError(f"steps must be an integer >= 2, got {steps!r}")
    return int(steps)
