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
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from msv_planner.planning.space import MotionSpace

RANGE_RATIO = 0.33  # a shortcut spans at most this share of the motions (OMPL's rangeRatio)
GAIN = 0.999  # a shortcut is taken when it is shorter than this share of what it replaces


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
