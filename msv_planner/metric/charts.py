"""Shooting charts: the coordinates in which each space's geodesic problem is solved.

Free bodies are solved from the identity: F is left invariant, so ``d'(a, b) = d'(e, a^-1 b)``
and the problem is the same for every ``a``. SE(2) keeps ``[x, y, theta]`` with theta continuous
(its value at the goal is the lift); SE(3) uses ``[p, rotation vector]``
(:mod:`msv_planner.metric.shooting_se3`); arms are solved in joint coordinates. A chart maps the
endpoints in and a solved path out, draws the straight line (the first guess), lists the lifts of
the goal (winding choices), and gives the configurations whose action is a chart path's length.

:func:`shooting_chart` picks a system's chart from the type of its configuration space, the one
place where the metric layer asks which group it is on.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np

from msv_planner.metric import shooting_se3
from msv_planner.metric.riemannian import coordinate_difference, straight_line
from msv_planner.systems import KinematicSystem, SE2Space, SE3Space


class ShootingChart:
    """Arms: joint coordinates, the goal lifted by whole turns of the continuous joints."""

    def __init__(self, system: KinematicSystem) -> None:
        self.system = system

    def endpoints(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(start, goal)`` in the chart; the goal on the short way round each circular joint."""
        return a, a + coordinate_difference(self.system, a, b)

    def to_configurations(self, a: np.ndarray, path: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The user configurations ``(M+1, nq)`` of a chart path solved from ``a`` towards ``b``."""
        return np.array(path, dtype=float)

    def configurations(self, path: np.ndarray) -> np.ndarray:
        """Configurations with the same action as a chart path (rigid bodies: from the identity)."""
        return path

    def line(self, start: np.ndarray, goal: np.ndarray, steps: int) -> np.ndarray:
        """The straight line of ``steps`` steps in the chart (the Riemannian geodesic)."""
        return straight_line(self.system, start, goal - start, steps)

    def lines(self, starts: np.ndarray, goals: np.ndarray, steps: int) -> np.ndarray:
        """:meth:`line` of each row of ``starts, goals (B, n)``: ``(B, steps + 1, n)``. Every
        chart's line is the linear interpolation of its coordinates (SE(3): of ``[p, r]``)."""
        t = np.linspace(0.0, 1.0, steps + 1)[None, :, None]
        return starts[:, None, :] + t * (goals - starts)[:, None, :]

    def lifts(self, start: np.ndarray, goal: np.ndarray) -> Iterator[np.ndarray]:
        """Lifted goals: the short and the long way round each circular coordinate, inside the
        joint limits (bounded revolute joints, e.g. the UR5's +-2 pi, have a single lift)."""
        system = self.system
        circular = np.flatnonzero(system.circular)
        delta = goal - start
        for choice in itertools.product((False, True), repeat=len(circular)):
            lifted = goal.copy()
            for index, long_way in zip(circular, choice):
                if long_way:
                    lifted[index] -= 2 * np.pi * (np.sign(delta[index]) or -1.0)
            if np.all((lifted >= system.lower - 1e-12) & (lifted <= system.upper + 1e-12)):
                yield lifted

    def from_guess(self, a: np.ndarray, guess: np.ndarray) -> np.ndarray:
        """The chart path of a user path ``guess (K, nq)`` that starts at ``a`` itself."""
        return guess


class SE2Chart(ShootingChart):
    """SE(2) from the identity: nodes ``a^-1 q`` with theta continuous, so the last node's theta
    is the lift."""

    def endpoints(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(3), SE2Space.relative(a, b)  # a^-1 b, heading in [-pi, pi)

    def to_configurations(self, a: np.ndarray, path: np.ndarray, b: np.ndarray) -> np.ndarray:
        return SE2Space.compose(a, path)  # a * g for each node, theta continuous (the lift)

    def from_guess(self, a: np.ndarray, guess: np.ndarray) -> np.ndarray:
        chart = SE2Space.relative(a, guess)
        chart[:, 2] = guess[:, 2] - a[2]
        return chart


class SE3Chart(ShootingChart):
    """SE(3) from the identity in ``[p, rotation vector]``; two lifts, the rotation turned the
    short way and the long way (``|r| -> 2 pi - |r|`` about the opposite axis)."""

    def endpoints(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(6), shooting_se3.relative_chart(a, b)

    def to_configurations(self, a: np.ndarray, path: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = shooting_se3.configurations_from_chart(path, a)  # a * g for each node
        out[0], out[-1] = a, b  # the endpoints exactly a and b
        return out

    def configurations(self, path: np.ndarray) -> np.ndarray:
        return shooting_se3.configurations_from_chart(path)

    def line(self, start: np.ndarray, goal: np.ndarray, steps: int) -> np.ndarray:
        """Lerp of ``[p, r]`` from the identity: the Riemannian geodesic (lerp + slerp)."""
        return start + np.linspace(0.0, 1.0, steps + 1)[:, None] * (goal - start)

    def lifts(self, start: np.ndarray, goal: np.ndarray) -> Iterator[np.ndarray]:
        yield goal
        if (other := shooting_se3.long_way(goal)) is not None:
            yield other

    def from_guess(self, a: np.ndarray, guess: np.ndarray) -> np.ndarray:
        raise NotImplementedError("warm-started geodesics handle SE(2) and arms, not SE(3)")


_CHARTS: dict[type, type[ShootingChart]] = {SE2Space: SE2Chart, SE3Space: SE3Chart}


def shooting_chart(system: KinematicSystem) -> ShootingChart:
    """The shooting chart of ``system``'s configuration space (arms: :class:`ShootingChart`)."""
    return _CHARTS.get(type(system.space), ShootingChart)(system)
