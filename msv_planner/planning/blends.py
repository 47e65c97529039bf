"""Circular blends at the corners of a path, so that a trajectory need not stop there.

A path with a corner cannot be followed at non-zero speed with bounded acceleration, so the exact
trajectory (:func:`~msv_planner.planning.trajectory.time_parameterize` without blends) comes to
rest at every corner. A curved path (a solved geodesic, M rows) then stops and starts M times.

Near corner ``c_k`` the path is seen in the tangent space at ``c_k``: ``q = integrate(c_k, beta)``.
There the incoming segment (``integrate(c_{k-1}, u xi_{k-1})``: a straight joint segment, or a
one-parameter subgroup of a free body, which passes through ``c_k``) is the straight line
``-t xi_{k-1}`` and the outgoing one the line ``t xi_k``, so the corner is an ordinary corner of
two lines at the origin, directions ``y_in``, ``y_out`` at an angle ``alpha``. It is replaced by the
circular arc tangent to both that passes within ``tolerance`` of the origin (Kunz & Stilman 2012,
"Time-optimal trajectory generation for path following with bounded acceleration and velocity",
the scheme of MoveIt's TOTG):

    l = min(|xi_{k-1}| / 2, |xi_k| / 2, tolerance / tan(alpha / 4))
    r = l / tan(alpha / 2),   centre = (y_out - y_in) / |y_out - y_in| r / cos(alpha / 2)

The arc starts ``l`` before the corner on the incoming segment and ends ``l`` after it on the
outgoing one. Distances are those of the tangent coordinates: rad for joints, m and rad together
for a free body's twist. A blend is kept only if the caller's ``arc_valid`` accepts it (the
planner's collision checker); one it refuses is retried with half the tolerance, then dropped:
the motion comes to rest at that corner, exactly as without blends.

The result is a chain of :class:`Section` s from rest to rest (the ends and the corners left
sharp), each a C^1 path of straight pieces and arcs parameterised by arc length in the tangent
coordinates.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

RETRIES = 3  # halvings of the tolerance before a corner is left sharp
ARC_CHECK_STEP = 0.01  # arc length between the points of a blend handed to arc_valid
STRAIGHT = 1e-9  # rad: a turn below this is no corner
REVERSAL = 1e-6  # rad: a turn within this of pi cannot be blended (the arc would be a point)
MIN_REACH = 1e-6  # tangent coordinates: a blend that would start closer to its corner is dropped


@dataclass(frozen=True)
class Section:
    """A C^1 path from rest to rest, in pieces: piece ``k`` lives in the tangent space at corner
    ``frames[k]`` (``q = integrate(c, beta)``) and is a line (``radius == inf``: ``beta = origin +
    sigma u``) or an arc (``beta = origin + radius (u cos(sigma/r) + v sin(sigma/r))``, ``origin``
    its centre), ``sigma`` in ``[0, lengths[k]]``; ``starts`` the arc length at each piece's start."""

    starts: np.ndarray
    lengths: np.ndarray
    frames: np.ndarray
    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    radius: np.ndarray

    @property
    def length(self) -> float:
        """Arc length of the section (tangent coordinates)."""
        return float(self.starts[-1] + self.lengths[-1])

    @property
    def arcs(self) -> int:
        """Number of blended corners in the section."""
        return int(np.sum(np.isfinite(self.radius)))

    def locate(self, s, side: str = "right") -> tuple[np.ndarray, np.ndarray]:
        """Piece index and arc length within it of each ``s``; at a boundary between two pieces
        the one that starts there (``side="right"``) or the one that ends there (``"left"``)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k = np.clip(np.searchsorted(self.starts, s, side=side) - 1, 0, len(self.starts) - 1)
        return k, np.clip(s - self.starts[k], 0.0, self.lengths[k])

    def local(self, s, order: int = 0, side: str = "right") -> np.ndarray:
        """``beta`` (order 0), its unit tangent (1) or curvature vector (2) at arc lengths ``s``,
        each in its piece's frame (``side``: see :meth:`locate`)."""
        k, sigma = self.locate(s, side)
        sigma = sigma[:, None]
        r = self.radius[k][:, None]
        u, v, origin = self.u[k], self.v[k], self.origin[k]
        line = np.isinf(r)
        r_safe = np.where(line, 1.0, r)
        phase = sigma / r_safe
        cos, sin = np.cos(phase), np.sin(phase)
        if order == 0:
            return np.where(line, origin + sigma * u, origin + r_safe * (u * cos + v * sin))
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


def _arc(y_in, y_out, half_in, half_out, tolerance):
    """``(centre, u, v, radius, angle, l)`` of the blend of the corner of two lines through the
    origin (directions ``y_in`` then ``y_out``), or None."""
    # the half-angle form is accurate at small turns and near reversals (arccos of the dot
    # product reads 0 below about 1.5e-8 rad)
    alpha = 2.0 * float(np.arctan2(np.linalg.norm(y_out - y_in), np.linalg.norm(y_out + y_in)))
    if alpha <= STRAIGHT or alpha >= np.pi - REVERSAL or tolerance <= 0:
        return None
    reach = min(half_in, half_out, tolerance / np.tan(alpha / 4))  # sin h / (1 - cos h), h = a/2
    if reach < MIN_REACH:  # an arc this short is no smoother than the corner (and, on a free
        return None  # body, too short for the differences of its body twist)
    radius = reach / np.tan(alpha / 2)
    bisector = (y_out - y_in) / np.linalg.norm(y_out - y_in)
    centre = bisector * radius / np.cos(alpha / 2)
    start = -reach * y_in
    return centre, (start - centre) / radius, y_in, radius, alpha, reach


def arc_points(arc) -> np.ndarray:
    """Points of a blend (its frame's tangent coordinates) at most :data:`ARC_CHECK_STEP` apart,
    both ends included."""
    centre, u, v, radius, angle, _ = arc
    phases = np.linspace(0.0, angle, int(np.ceil(radius * angle / ARC_CHECK_STEP)) + 1)
    return centre + radius * (np.cos(phases)[:, None] * u + np.sin(phases)[:, None] * v)


def blended_sections(
    tangents: np.ndarray,
    tolerance: float,
    arc_valid: Callable[[int, np.ndarray], bool] | None = None,
) -> list[Section]:
    """The sections of the path whose segment ``k`` runs from corner ``k`` along ``tangents[k]``
    (``(m, n)``, none zero, no two consecutive ones in the same direction), every interior corner
    blended within ``tolerance`` (tangent coordinates) where ``arc_valid(k, points (J, n))`` (the
    arc's points in the tangent space at corner ``k``) accepts it (None: every blend accepted).
    Returns at least one section; ``tolerance = 0`` gives one section per segment."""
    tangents = np.atleast_2d(np.asarray(tangents, dtype=float))
    if not (np.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"blend tolerance must be >= 0, got {tolerance}")
    lengths = np.linalg.norm(tangents, axis=1)
    directions = tangents / lengths[:, None]
    blends = [None] * (len(tangents) + 1)  # per corner; the ends are never blended
    for k in range(1, len(tangents)):
        trial = tolerance
        for _ in range(RETRIES + 1):
            arc = _arc(directions[k - 1], directions[k], lengths[k - 1] / 2, lengths[k] / 2, trial)
            if arc is None:
                break
            if arc_valid is None or arc_valid(k, arc_points(arc)):
                blends[k] = arc
                break
            trial /= 2
    sections, pieces, position = [], [], 0.0
    for k in range(len(tangents)):  # segment k, from corner k to corner k + 1
        before = blends[k][5] if blends[k] is not None else 0.0
        after = blends[k + 1][5] if blends[k + 1] is not None else 0.0
        line = lengths[k] - before - after
        pieces.append(
            (position, line, k, before * directions[k], directions[k], directions[k], np.inf)
        )
        position += line
        if blends[k + 1] is not None:
            centre, u, v, radius, angle, _ = blends[k + 1]
            pieces.append((position, radius * angle, k + 1, centre, u, v, radius))
            position += radius * angle
        else:  # a rest (or the end): close the section
            sections.append(_section(pieces))
            pieces, position = [], 0.0
    return sections


def _section(pieces: list) -> Section:
    starts, lengths, frames, origin, u, v, radius = (np.array(column) for column in zip(*pieces))
    return Section(starts, lengths, frames.astype(int), origin, u, v, radius)
