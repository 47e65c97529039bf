"""Relative coordinates of configuration pairs, and the charts the d' tables live in.

d' of a free body in SE(2) depends on ``a^-1 b`` only (left invariance), written in polar form
``(r, phi, theta)`` (m, rad, rad); d' of a planar arm does not depend on the base angle and is a
function of ``(q1_b - q1_a, q_a[1:], q_b[1:])`` (rad). Tabulated geodesics are stored in a *chart*
where the pair is ``e -> a^-1 b`` (SE(2), chart ``[x, y, theta]``) or ``(0, q_a[1:]) -> (q1_b -
q1_a, q_b[1:])`` (arms, joint angles), and a stored path is kept as its *displacement* ``D`` (end
minus start, angles lifted) and its *deviation* from the straight chart line, which makes it
independent of 2 pi shifts of its ends. Each space with a table writes its chart
(:meth:`~msv_planner.systems.SE2Space.table_coordinates` and the methods beside it); these
functions read it off the system.
"""

from __future__ import annotations

import numpy as np

from msv_planner.systems import KinematicSystem


def relative_coordinates(system: KinematicSystem, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Table coordinates of the pairs ``(node, q)``, ``(N, 3)``.

    SE(2): ``(r, phi, theta)`` of ``a^-1 b`` (translation in a's frame, polar). Arms:
    ``(wrap(q1_b - q1_a), q_a[1:], q_b[1:])`` wrapped to ``[-pi, pi)``.
    """
    return system.space.table_coordinates(nodes, q)


def leading_coordinate(system: KinematicSystem, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The first column of :func:`relative_coordinates` ``(N,)`` alone (SE(2): ``r``, the
    distance of the positions; arms: ``wrap(q1_b - q1_a)``)."""
    return system.space.table_leading_coordinate(nodes, q)


def table_pair(system: KinematicSystem, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A configuration pair ``(a, b)`` whose table coordinates are ``point`` (``a`` is the chart's
    start: the identity for SE(2), base angle 0 for arms)."""
    start, displacement = chart_line(system, np.atleast_2d(point))
    return start[0], start[0] + displacement[0]


def chart_line(system: KinematicSystem, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chart start ``(N, nq)`` and nominal displacement ``(N, nq)`` (no 2 pi lift) of table points
    ``(N, 3)``; periodic coordinates are used as given (unwrapped is fine)."""
    return system.space.chart_line(points)


def chart_circular(system: KinematicSystem) -> np.ndarray:
    """Mask of the chart coordinates that are angles (2 pi lifts)."""
    return system.space.chart_circular


def to_world(system: KinematicSystem, a: np.ndarray, chart_path: np.ndarray) -> np.ndarray:
    """A chart path ``(K, nq)`` starting at the chart start of ``(a, .)`` as a path from ``a``.

    SE(2): ``a * g`` for each chart pose ``g`` (theta continued from ``a``). Arms: ``a`` plus the
    chart path's change since its start.
    """
    return system.space.from_chart(a, chart_path)
