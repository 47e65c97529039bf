"""Relative coordinates of configuration pairs, and the charts the d' tables live in.

d' of a free body in SE(2) depends on ``a^-1 b`` only (left invariance), written in polar form
``(r, phi, theta)`` (m, rad, rad); d' of a planar arm does not depend on the base angle and is a
function of ``(q1_b - q1_a, q_a[1:], q_b[1:])`` (rad). Tabulated geodesics are stored in a *chart*
where the pair is ``e -> a^-1 b`` (SE(2), chart ``[x, y, theta]``) or ``(0, q_a[1:]) -> (q1_b -
q1_a, q_b[1:])`` (arms, joint angles), and a stored path is kept as its *displacement* ``D`` (end
minus start, angles lifted) and its *deviation* from the straight chart line, which makes it
independent of 2 pi shifts of its ends.
"""

from __future__ import annotations

import numpy as np

from msv_planner.systems import KinematicSystem, SE2Space, wrap_angle


def relative_coordinates(system: KinematicSystem, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Table coordinates of the pairs ``(node, q)``, ``(N, 3)``.

    SE(2): ``(r, phi, theta)`` of ``a^-1 b`` (translation in a's frame, polar). Arms:
    ``(wrap(q1_b - q1_a), q_a[1:], q_b[1:])`` wrapped to ``[-pi, pi)``.
    """
    nodes = np.atleast_2d(nodes)
    q = np.asarray(q, dtype=float)
    if system.kind == "se2":
        x, y, theta = SE2Space.relative(nodes, q).T
        return np.stack([np.hypot(x, y), np.arctan2(y, x), theta], axis=1)
    rest = nodes[:, 1:]
    return np.column_stack(
        [
            wrap_angle(q[0] - nodes[:, 0]),
            wrap_angle(rest),
            np.broadcast_to(wrap_angle(q[1:]), rest.shape),
        ]
    )


def table_pair(system: KinematicSystem, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A configuration pair ``(a, b)`` whose table coordinates are ``point`` (``a`` is the chart's
    start: the identity for SE(2), base angle 0 for arms)."""
    start, displacement = chart_line(system, np.atleast_2d(point))
    return start[0], start[0] + displacement[0]


def chart_line(system: KinematicSystem, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chart start ``(N, nq)`` and nominal displacement ``(N, nq)`` (no 2 pi lift) of table points
    ``(N, 3)``; periodic coordinates are used as given (unwrapped is fine)."""
    points = np.atleast_2d(points)
    if system.kind == "se2":
        r, phi, theta = points.T
        start = np.zeros((len(points), 3))
        return start, np.c_[r * np.cos(phi), r * np.sin(phi), theta]
    start = np.c_[np.zeros(len(points)), points[:, 1:2]]
    return start, np.c_[points[:, 0], points[:, 2] - points[:, 1]]


def chart_circular(system: KinematicSystem) -> np.ndarray:
    """Mask of the chart coordinates that are angles (2 pi lifts)."""
    return np.array([False, False, True]) if system.kind == "se2" else system.circular.copy()


def to_world(system: KinematicSystem, a: np.ndarray, chart_path: np.ndarray) -> np.ndarray:
    """A chart path ``(K, nq)`` starting at the chart start of ``(a, .)`` as a path from ``a``.

    SE(2): ``a * g`` for each chart pose ``g`` (theta continued from ``a``). Arms: ``a`` plus the
    chart path's change since its start.
    """
    if system.kind == "se2":
        return SE2Space.compose(a, chart_path)
    return a[None, :] + chart_path - chart_path[:1]
