"""One planning query and the planner interface (as OMPL's problem definition and ``Planner``).

A :class:`PlanQuery` holds what a query asks (its two ends) and how long it may take (seed,
limits, cancellation, progress callback). Every planner (:class:`~msv_planner.planning.rrt.RRT`,
:class:`~msv_planner.planning.rrt_star.RRTStar`, :class:`~msv_planner.planning.prm.PRM`) is a
:class:`Planner`: it implements ``plan(query)``, and ``solve(start, goal, ...)`` builds the query
from keywords, so the limits are written, checked and documented once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from msv_planner.planning.rrt import PlanReport

ProgressFn = Callable[[int, float, float], None]  # (nodes, elapsed s, best: see PlanQuery)


@dataclass(frozen=True)
class PlanQuery:
    """A query from ``start`` to ``goal`` (configurations, user coordinates).

    Attributes
    ----------
    seed : int
        Seeds the query's random draws: deterministic for a given seed, up to the limits.
    time_limit : float
        Seconds of wall time (positive).
    max_nodes : int
        Bound on the planner's nodes (trees or roadmap; see each planner).
    should_stop : callable, optional
        Called every iteration (and between the pieces of a connection): true cancels, so
        cancellation takes effect within one geodesic solve.
    progress : callable, optional
        ``progress(nodes, elapsed, best)``, at most every ``progress_period`` seconds; ``best`` is
        the estimated distance to the goal (metric units) until a path is found, then, for the
        anytime planners, the best path's length.
    """

    start: np.ndarray
    goal: np.ndarray
    seed: int = 0
    time_limit: float = 60.0
    max_nodes: int = 10_000
    should_stop: Callable[[], bool] | None = None
    progress: ProgressFn | None = None
    progress_period: float = 0.1


class Planner:
    """What every planner offers: ``plan(query)`` and its keyword form ``solve``.

    One query at a time per planner (the query's state lives on the planner while it runs).
    ``anytime`` planners (RRT*) use their whole time limit, improving the path they found.
    """

    anytime: bool = False

    def plan(self, query: PlanQuery) -> PlanReport:
        raise NotImplementedError

    def solve(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        seed: int = 0,
        time_limit: float = 60.0,
        max_nodes: int = 10_000,
        should_stop: Callable[[], bool] | None = None,
        progress: ProgressFn | None = None,
        progress_period: float = 0.1,
    ) -> PlanReport:
        """``plan`` of the :class:`PlanQuery` of these arguments."""
        query = PlanQuery(
            start, goal, seed, time_limit, max_nodes, should_stop, progress, progress_period
        )
        return self.plan(query)
