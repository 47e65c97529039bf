"""Circular blends at the corners of a joint-space path, so that a trajectory need not stop there.

A path with a corner cannot be followed at non-zero speed with bounded acceleration, so the exact
trajectory (:func:`~msv_planner.planning.trajectory.time_parameterize` without blends) comes to
rest at every corner. A curved path (a solved geodesic, M rows) then stops and starts M times.
Blending replaces the corner ``q_k`` between unit directions ``y_in`` and ``y_out`` (angle
``alpha``) by the circular arc tangent to both segments that passes within ``tolerance`` of
``q_k`` (Kunz & Stilman 2012, "Time-optimal trajectory generation for path following with bounded
acceleration and velocity", the scheme of MoveIt's TOTG):

    l = min(|q_k - q_{k-1}| / 2, |q_{k+1} - q_k| / 2, tolerance / tan(alpha / 4))
    r = l / tan(alpha / 2),   centre = q_k + (y_out - y_in) / |y_out - y_in| r / cos(alpha / 2)

The arc starts ``l`` before the corner on the incoming segment and ends ``l`` after it on the
outgoing one, and lies in the triangle of those two points and the corner (inside the joint limits
when the corners are). A blend is kept only if the caller's ``motion_valid`` accepts the arc (the
planner's own collision checker); one it refuses is retried with half the tolerance, then dropped:
the motion comes to rest at that corner, exactly as without blends.

The result is a chain of *sections* from rest to rest (the ends and the corners left sharp), each
a C^1 path of straight pieces and arcs parameterised by arc length (rad; joint space, R^n).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

RETRIES = 3  # halvings of the tolerance before a corner is left sharp
ARC_CHECK_STEP = 0.01  # rad of arc between the configurations of a blend handed to motion_valid
STRAIGHT = 1e-9  # rad: a turn below this is no corner
REVERSAL = 1e-6  # rad: a turn within this of pi cannot be blended (the arc would be a point)


@dataclass(frozen=True)
class Section:
    """A C^1 path from rest to rest: pieces ``k`` are lines (``radius == inf``: ``origin +
    sigma u``) or arcs (``centre = origin``, ``origin + radius (u cos(sigma/r) + v sin(sigma/r))``),
    ``sigma`` in ``[0, lengths[k]]``; ``starts`` the arc length at each piece's start (rad)."""

    starts: np.ndarray
    lengths: np.ndarray
    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    radius: np.ndarray

    @property
    def length(self) -> float:
        """Arc length of the section (rad)."""
        return float(self.starts[-1] + self.lengths[-1])

    @property
    def arcs(self) -> int:
        """Number of blended corners in the section."""
        return int(np.sum(np.isfinite(self.radius)))

    def __call__(self, s, order: int = 0) -> np.ndarray:
        """Point (order 0), unit tangent (1) or curvature vector (2) at arc lengths ``s``."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k = np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, len(self.starts) - 1)
        sigma = np.clip(s - self.starts[k], 0.0, self.lengths[k])[:, None]
        r = self.radius[k][:, None]
        u, v, origin = self.u[k], self.v[k], self.origin[k]
        line = np.isinf(r)
        r_safe = np.where(line, 1.0, r)
        phase = sigma / r_safe
        cos, sin = np.cos(phase), np.sin(phase)
        if order == 0:
            arc = origin + r_safe * (u * cos + v * sin)
            return np.where(line, origin + sigma * u, arc)
        if order == 1:
            return np.where(line, u, -u * sin + v * cos)
        return np.where(line, 0.0, -(u * cos + v * sin) / r_safe)

    def grid(self, step: float, arc_intervals: int, line_intervals: int) -> np.ndarray:
        """Increasing arc lengths from 0 to :attr:`length`: the piece boundaries, and points at
        most ``step`` apart with at least ``arc_intervals`` intervals on each arc and
        ``line_intervals`` on each straight piece (the path parameter grid of TOPP-RA)."""
        points = [self.starts, [self.length]]
        for start, length, r in zip(self.starts, self.lengths, self.radius):
            least = arc_intervals if np.isfinite(r) else line_intervals
            count = max(least, int(np.ceil(length / step)))
            points.append(start + np.linspace(0.0, length, count + 1))
        grid = np.unique(np.concatenate(points))
        grid = grid[np.r_[True, np.diff(grid) > 1e-12 * max(self.length, 1.0)]]
        grid[-1] = self.length
        return grid


def _arc(corner, y_in, y_out, half_in, half_out, tolerance):
    """``(start, centre, u, v, radius, angle, l)`` of the blend of a corner, or None."""
    alpha = float(np.arccos(np.clip(np.dot(y_in, y_out), -1.0, 1.0)))
    if alpha <= STRAIGHT or alpha >= np.pi - REVERSAL or tolerance <= 0:
        return None
    half = alpha / 2
    reach = min(half_in, half_out, tolerance / np.tan(half / 2))  # sin h / (1 - cos h)
    radius = reach / np.tan(half)
    bisector = (y_out - y_in) / np.linalg.norm(y_out - y_in)
    centre = corner + bisector * radius / np.cos(half)
    start = corner - reach * y_in
    return start, centre, (start - centre) / radius, y_in, radius, alpha, reach


def blended_sections(
    corners: np.ndarray,
    tolerance: float,
    motion_valid: Callable[[np.ndarray], bool] | None = None,
) -> list[Section]:
    """The sections of the path through ``corners (K, n)`` (consecutive rows distinct, no two
    consecutive segments in the same direction) with every corner blended within ``tolerance``
    (rad, joint-space distance from the corner) where ``motion_valid(points (J, n))`` accepts the
    arc (None: every blend accepted). Returns at least one section; ``tolerance = 0`` gives one
    section per segment (rest at every corner)."""
    corners = np.asarray(corners, dtype=float)
    if not (np.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"blend tolerance must be >= 0 (rad), got {tolerance}")
    steps = np.diff(corners, axis=0)
    lengths = np.linalg.norm(steps, axis=1)
    directions = steps / lengths[:, None]
    blends = [None] * len(corners)
    for k in range(1, len(corners) - 1):
        trial = tolerance
        for _ in range(RETRIES + 1):
            arc = _arc(
                corners[k],
                directions[k - 1],
                directions[k],
                lengths[k - 1] / 2,
                lengths[k] / 2,
                trial,
            )
            if arc is None:
                break
            start, centre, u, v, radius, angle, _ = arc
            phases = np.linspace(0.0, angle, int(np.ceil(radius * angle / ARC_CHECK_STEP)) + 1)
            points = centre + radius * (np.cos(phases)[:, None] * u + np.sin(phases)[:, None] * v)
            if motion_valid is None or motion_valid(points):
                blends[k] = arc
                break
            trial /= 2
    sections, pieces, position = [], [], 0.0
    for k in range(len(corners) - 1):  # segment k, from corner k to corner k+1
        before = blends[k][6] if blends[k] is not None else 0.0
        after = blends[k + 1][6] if blends[k + 1] is not None else 0.0
        start = corners[k] + before * directions[k]
        line = lengths[k] - before - after
        pieces.append((position, line, start, directions[k], directions[k], np.inf))
        position += line
        if blends[k + 1] is not None:
            _, centre, u, v, radius, angle, _ = blends[k + 1]
            pieces.append((position, radius * angle, centre, u, v, radius))
            position += radius * angle
        else:  # a rest (or the end): close the section
            sections.append(_section(pieces))
            pieces, position = [], 0.0
    return sections


def _section(pieces: list) -> Section:
    starts, lengths, origin, u, v, radius = (np.array(column) for column in zip(*pieces))
    return Section(starts, lengths, origin, u, v, radius)
