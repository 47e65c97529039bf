"""Shortcutting of a found path along the metric's own edges (as OMPL's ``PathSimplifier``).

RRT paths wander: each edge heads toward a random sample. :func:`shortcut` tries random pairs of
waypoints and replaces the motions between them by the space's edge (the metric's geodesic, or its
straight segment) when that edge is valid and shorter *in the metric's units*, so under MSV a
shortcut is taken only when it sweeps less area (volume) than the motions it replaces. Like the
planner, it never knows which metric it shortens.

Shortcuts hug the obstacles they cut past; they are checked as tree edges are, and the checker's
clearance margin keeps them collision-free between checks (see
:mod:`msv_planner.planning.collision`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from msv_planner.planning.space import MotionSpace

RANGE_RATIO = 0.33  # a shortcut spans at most this share of the waypoints (OMPL's rangeRatio)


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

    Each attempt draws waypoints ``i < j`` at most ``RANGE_RATIO`` of the waypoints apart (and
    at least 2: OMPL's ``reduceVertices``; short shortcuts are cheap and seldom collide), asks
    the space for the edge between them and keeps it when the checker accepts it and it is
    shorter than motions ``i..j-1`` (by more than 0.1 %). Returns the new motions and the number of shortcuts taken; the first
    and last configurations are unchanged. ``should_stop`` is called before each attempt.
    """
    motions = [np.asarray(m, dtype=float) for m in motions]
    lengths = [motion_length(space, m) for m in motions]
    taken = 0
    for _ in range(int(attempts)):
        if len(motions) < 2 or (should_stop is not None and should_stop()):
            break
        span = max(2, int(np.ceil(RANGE_RATIO * (len(motions) + 1))))
        i = int(rng.integers(0, len(motions) - 1))
        j = min(len(motions), i + int(rng.integers(2, span + 1)))
        edge = space.edge(motions[i][0], motions[j - 1][-1])
        if edge.length >= 0.999 * sum(lengths[i:j]):
            continue
        if len(edge.path) < 2 or not checker.motion_valid(edge.path):
            continue
        motions[i:j] = [edge.path]
        lengths[i:j] = [edge.length]
        taken += 1
    return motions, taken
