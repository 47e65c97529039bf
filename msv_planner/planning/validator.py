"""Edge validation for planners, in one place (as OMPL's ``MotionValidator``).

A planner proposes an edge of the :class:`~msv_planner.planning.space.MotionSpace`; the validator
says whether its motion is valid, and repairs near misses: a *tabulated* edge (a blend of the d'
table's geodesics, which strays from the true geodesic by up to a few centimetres) that collides,
but passes once every obstacle is shrunk by the space's ``edge_deviation``, is solved by the metric
(warm-started from the blend) and checked again. Untabulated edges are never repaired: they are
already the metric's own geodesics or segments.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from msv_planner.planning.space import Edge, MotionSpace


class ValidityChecker(Protocol):
    """What the planner needs from a checker (see :mod:`msv_planner.planning.collision`)."""

    def explain(self, q: np.ndarray) -> str | None:
        """Why ``q`` is invalid, or None when it is valid."""

    def motion_valid(self, path: np.ndarray) -> bool:
        """True when the motion along ``path`` ``(K, nq)`` is valid."""

    def motion_valid_within(self, path: np.ndarray, tolerance: float) -> bool:
        """Whether the motion is valid once obstacles are shrunk by ``tolerance`` (m)."""


class MotionValidator:
    """Validity of a space's edges under a :class:`ValidityChecker`."""

    def __init__(self, space: MotionSpace, checker: ValidityChecker) -> None:
        self.space = space
        self.checker = checker

    def valid(self, edge: Edge) -> bool:
        """True when the motion along ``edge`` is valid."""
        return bool(self.checker.motion_valid(edge.path))

    def repaired(self, a: np.ndarray, b: np.ndarray, failed: Edge) -> Edge | None:
        """The solved geodesic ``a -> b`` in place of the tabulated edge ``failed`` (a piece of
        ``a -> b`` that collided), when it collided by less than the space's ``edge_deviation``
        (the solved path may then pass; it is not checked here); None otherwise, when ``failed``
        is not tabulated, or when the deviation is 0."""
        deviation = self.space.edge_deviation
        if not failed.tabulated or deviation <= 0:
            return None
        if not self.checker.motion_valid_within(failed.path, deviation):
            return None
        return self.space.solve_edge(a, b)

    def valid_step(self, a: np.ndarray, b: np.ndarray, step: Edge, length: float) -> Edge | None:
        """``step`` (the first ``length`` of ``a -> b``) when valid; else its repair cut to
        ``length`` when that is valid; else None."""
        if self.valid(step):
            return step
        solved = self.repaired(a, b, step)
        if solved is None:
            return None
        step = self.space.truncate(solved, length)
        return step if self.valid(step) else None
