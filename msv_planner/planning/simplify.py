"""Shortcutting of a found path along the metric's own edges (as OMPL's ``PathSimplifier``).

RRT paths wander: each edge heads toward a random sample. :func:`shortcut` tries random pairs of
waypoints and replaces the motions between them by the space's edge (the metric's geodesic, or its
straight segment) when that edge is valid and shorter *in the metric's units*, so under MSV a
shortcut is taken only when it sweeps less area (volume) than the motions it replaces. Like the
planner, it never knows which metric it shortens.

A shortcut hugs the obstacles it cuts past (tree edges head for random samples and rarely do), so
where the checker has a ``resolution`` a shortcut is checked :data:`SHORTCUT_REFINEMENT` times
finer than the tree's edges: with one check per 2 cm of vertex motion, shortcuts that passed
clipped a corner between two checks, seen by a 5 mm re-check.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from msv_planner.planning.motion import subdivide
from msv_planner.planning.space import MotionSpace

SHORTCUT_REFINEMENT = 8  # shortcuts are checked this many times finer than the checker's edges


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

    Each attempt draws waypoints ``i < j`` (not adjacent), asks the space for the edge between
    them and keeps it when the checker accepts it and it is shorter than motions ``i..j-1``
    (by more than 0.1 %), the edge checked finer than tree edges (see the module docstring). Returns the new motions and the number of shortcuts taken; the first
    and last configurations are unchanged. ``should_stop`` is called before each attempt.
    """
    motions = [np.asarray(m, dtype=float) for m in motions]
    lengths = [motion_length(space, m) for m in motions]
    taken = 0
    for _ in range(int(attempts)):
        if len(motions) < 2 or (should_stop is not None and should_stop()):
            break
        i, j = sorted(rng.choice(len(motions) + 1, size=2, replace=False))
        if j - i < 2:
            continue
        edge = space.edge(motions[i][0], motions[j - 1][-1])
        if not edge.reached or edge.length >= 0.999 * sum(lengths[i:j]):
            continue
        if len(edge.path) < 2 or not checker.motion_valid(_refined(space, checker, edge.path)):
            continue
        motions[i:j] = [edge.path]
        lengths[i:j] = [edge.length]
        taken += 1
    return motions, taken


def _refined(space: MotionSpace, checker, path: np.ndarray) -> np.ndarray:
    """``path`` with configurations inserted every ``checker.resolution / SHORTCUT_REFINEMENT``
    of vertex motion (the motion is unchanged), when the checker has a resolution."""
    resolution = getattr(checker, "resolution", None)
    if resolution is None:
        return path
    return subdivide(space.system, path, resolution / SHORTCUT_REFINEMENT)
