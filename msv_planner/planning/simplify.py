"""Shortcutting of a found path along the metric's own edges (as OMPL's ``PathSimplifier``).

RRT paths wander: each edge heads toward a random sample. :func:`shortcut` tries random pairs of
points on the path and replaces the motions between them by the space's edge (the metric's
geodesic, or its straight segment) when that edge is valid and shorter *in the metric's units*, so
under MSV a shortcut is taken only when it sweeps less area (volume) than what it replaces. Like the
planner, it never knows which metric it shortens.

Attempts alternate between two draws, as OMPL's simplifier runs ``reduceVertices`` and then
``shortcutPath``: between two waypoints (the ends of motions), and between two points *inside*
motions (rows of their paths), which cuts the corners a waypoint-to-waypoint shortcut cannot.

Shortcuts hug the obstacles they cut past; they are checked as tree edges are, and the checker's
clearance margin keeps them collision-free between checks (see
:mod:`msv_planner.planning.collision`).

The planners never shortcut their own paths: the caller does, as OMPL's ``SimpleSetup`` calls
``simplifySolution`` after ``solve``. :class:`PathSimplifier` shortens a
:class:`~msv_planner.planning.rrt.PlanReport` within what is left of its query's time, and
:class:`SimplifiedPlanner` is a planner followed by it (what ``Scene.planner(...,
shortcut_attempts=n)`` and the node build).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from msv_planner.metric import path_swept_volume
from msv_planner.planning.query import Planner, PlanQuery
from msv_planner.planning.rrt import PlanReport, join_motions
from msv_planner.planning.space import MotionSpace

RANGE_RATIO = 0.33  # a shortcut spans at most this share of the motions (OMPL's rangeRatio)
GAIN = 0.999  # a shortcut is taken when it is shorter than this share of what it replaces
ANYTIME_SHARE = 0.1  # of an anytime planner's time limit, kept for simplifying its path
# the same with geodesic shortcuts (each a solved geodesic, about 0.5 s on the UR5, where RRT*'s
# rewiring found nothing below its warm start in 36 s of 40: README, issue 17)
GEODESIC_ANYTIME_SHARE = 0.5
SEED_STREAM = 1  # the simplifier's draws: np.random.default_rng((query.seed, SEED_STREAM))


def motion_length(space: MotionSpace, motion: np.ndarray) -> float:
    """Metric length of a motion ``(K, nq)`` (m^2 of swept area for MSV on planar systems)."""
    return float(space.cumulative_length(motion)[-1])


def shortcut(
    space: MotionSpace,
    checker,
    motions: list[np.ndarray],
    rng: np.random.Generator,
    attempts: int,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[list[np.ndarray], int]:
    """Random shortcutting of consecutive ``motions`` (each ends where the next starts).

    Even attempts join the start of motion ``i`` to the end of motion ``j > i`` (OMPL's
    ``reduceVertices``); odd attempts join a row of motion ``i`` to a row of motion ``j > i``
    (OMPL's ``shortcutPath``), keeping the pieces of both motions outside the cut. Motions ``i``
    and ``j`` are at most ``RANGE_RATIO`` of the motions apart (short shortcuts are cheap and
    seldom collide). The edge between the two points is kept when the checker accepts it and it
    is shorter than what it replaces (by more than 0.1 %). Returns the new motions and the number
    of shortcuts taken; the first and last configurations are unchanged. ``should_stop`` is called
    before each attempt.
    """
    motions = [np.asarray(m, dtype=float) for m in motions]
    cumulative = [space.cumulative_length(m) for m in motions]
    taken = 0
    for attempt in range(int(attempts)):
        if len(motions) < 2 or (should_stop is not None and should_stop()):
            break
        span = max(1, int(np.ceil(RANGE_RATIO * len(motions))))
        i = int(rng.integers(0, len(motions) - 1))
        j = min(len(motions) - 1, i + int(rng.integers(1, span + 1)))
        if attempt % 2 == 0:  # waypoint to waypoint
            r, s = 0, len(motions[j]) - 1
        else:  # a row of motion i (not its end) to a row of motion j (not its start)
            r = int(rng.integers(0, len(motions[i]) - 1))
            s = int(rng.integers(1, len(motions[j])))
        replaced = (
            cumulative[i][-1]
            - cumulative[i][r]
            + sum(c[-1] for c in cumulative[i + 1 : j])
            + cumulative[j][s]
        )
        edge = space.edge(motions[i][r], motions[j][s])
        if edge.length >= GAIN * replaced:
            continue
        if len(edge.path) < 2 or not checker.motion_valid(edge.path):
            continue
        pieces = [(edge.path, edge.cumulative)]
        if r > 0:
            pieces.insert(0, (motions[i][: r + 1], cumulative[i][: r + 1]))
        if s < len(motions[j]) - 1:
            pieces.append((motions[j][s:], cumulative[j][s:] - cumulative[j][s]))
        motions[i : j + 1] = [p for p, _ in pieces]
        cumulative[i : j + 1] = [c for _, c in pieces]
        taken += 1
    return motions, taken


class PathSimplifier:
    """Shortcuts a planner's path (:func:`shortcut`, ``attempts`` random attempts).

    Parameters
    ----------
    space : MotionSpace
        The space the planner used (its edges and metric lengths).
    checker :
        The validity checker (``motion_valid(path)``).
    attempts : int
        Random shortcut attempts per path along the space's edges (0: none).
    geodesic_attempts : int
        Further attempts, after those, along *solved* geodesics of the space's metric (no table,
        no straight segments): for spaces that steer by straight segments (the UR5), whose
        geodesics are too slow to grow a tree with (about 0.6 s each) but sweep less. On
        ur5_boxes 20 of them took 9-10 s and cut the swept volume of RRT-Connect + 100 shortcuts
        by 9-14 % (README). 0: none (the default).
    """

    def __init__(
        self, space: MotionSpace, checker, attempts: int = 100, geodesic_attempts: int = 0
    ) -> None:
        for name, value in (
            ("shortcut_attempts", attempts),
            ("geodesic_attempts", geodesic_attempts),
        ):
            if int(value) != value or value < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {value}")
        self.space, self.checker, self.attempts = space, checker, int(attempts)
        self.geodesic_attempts = int(geodesic_attempts)
        self._geodesic_space: MotionSpace | None = None

    @property
    def active(self) -> bool:
        """Whether it shortcuts at all."""
        return self.attempts + self.geodesic_attempts > 0

    @property
    def geodesic_space(self) -> MotionSpace:
        """The space's metric and box with every edge a solved geodesic (built on first use)."""
        if self._geodesic_space is None:
            space = self.space
            self._geodesic_space = MotionSpace(
                space.system,
                space.metric,
                space.lower,
                space.upper,
                estimator=space.estimator,
                steering="geodesic",
                tabulated_edges=False,
            )
        return self._geodesic_space

    def simplify(
        self, report: PlanReport, query: PlanQuery, started: float | None = None
    ) -> PlanReport:
        """``report`` with its path shortcut, within ``query``'s time limit counted from
        ``started`` (``time.perf_counter()``; default: now) and its cancellation.

        Draws come from ``(query.seed, SEED_STREAM)``: the same query gives the same path. The
        result's ``raw_swept_volume`` is the path as found, ``shortcuts`` and ``shortcut_time`` say
        what was done, ``planning_time`` counts from ``started``; an anytime report's ``history``
        gains the shortened path's length and its progress callback hears it.
        """
        started = time.perf_counter() if started is None else started
        if report.motions is None or not self.active:
            return report

        def should_stop() -> bool:
            cancelled = query.should_stop is not None and query.should_stop()
            return cancelled or time.perf_counter() - started >= query.time_limit

        began = time.perf_counter()
        rng = np.random.default_rng((query.seed, SEED_STREAM))
        motions, taken = shortcut(
            self.space, self.checker, report.motions, rng, self.attempts, should_stop
        )
        if self.geodesic_attempts:
            geodesic_space = self.geodesic_space
            geodesic_space.clear()  # like a planner's space: no edges kept from an earlier query
            motions, more = shortcut(
                geodesic_space, self.checker, motions, rng, self.geodesic_attempts, should_stop
            )
            taken += more
        now = time.perf_counter()
        out = replace(
            report,
            raw_swept_volume=report.swept_volume,
            shortcuts=taken,
            shortcut_time=now - began,
            planning_time=now - started,
        )
        if not taken:
            return out
        system = self.space.system
        path = join_motions(system.circular, motions, np.asarray(query.goal, dtype=float))
        history = report.history
        if history:  # an anytime planner's curve: the shortened path is its last point
            length = float(self.space.cumulative_length(path)[-1])
            history = [*history, (now - started, length)]
            if query.progress is not None:
                query.progress(report.nodes, now - started, length)
        swept = float(path_swept_volume(system, path))
        return replace(out, path=path, motions=motions, swept_volume=swept, history=history)


class SimplifiedPlanner(Planner):
    """A planner whose paths a :class:`PathSimplifier` shortens (OMPL's ``SimpleSetup``).

    An anytime planner (``planner.anytime``, RRT*) searches for ``1 - ANYTIME_SHARE`` of the
    query's time (``1 - GEODESIC_ANYTIME_SHARE`` with geodesic shortcuts), so that the simplifier
    has the rest; the others stop when they find a path and
    the simplifier takes what is left.
    """

    def __init__(self, planner: Planner, simplifier: PathSimplifier) -> None:
        self.planner, self.simplifier = planner, simplifier
        self.anytime = planner.anytime

    @property
    def space(self) -> MotionSpace:
        """The planner's motion space."""
        return self.planner.space

    def plan(self, query: PlanQuery) -> PlanReport:
        started = time.perf_counter()
        search = query
        if self.anytime and self.simplifier.active:
            share = GEODESIC_ANYTIME_SHARE if self.simplifier.geodesic_attempts else ANYTIME_SHARE
            search = replace(query, time_limit=query.time_limit * (1.0 - share))
        report = self.planner.plan(search)
        return self.simplifier.simplify(report, query, started)
