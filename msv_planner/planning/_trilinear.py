"""Trilinear interpolation of a 3-D :class:`~msv_planner.planning.table.GridTable`, compiled.

The d' tables of every tabulated model are 3-D (SE(2): ``(r, phi, theta)``; two-joint planar
arms: ``(q1_b - q1_a, q_a2, q_b2)``), and a nearest-neighbour query interpolates one at every tree
node. numpy's :meth:`GridTable.cells` builds ``(N, 8)`` index and weight arrays in about twenty
passes (130 ns per node); this loop reads the eight corners of each point in one pass (28 ns per
node; docs/measurements.md). The arithmetic is that of :meth:`GridTable.cells` (the same cells and
fractions), summed as nested linear interpolations, so values agree to round-off (1e-15).

Compiled by numba on first use (about 1 s, then cached on disk beside this module); imported
lazily, so ``import msv_planner`` does not load numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _cell(x: float, axis: np.ndarray, periodic: bool) -> tuple[int, int, float, bool]:
    """The cell ``(i, j, fraction, ok)`` of coordinate ``x`` on ``axis`` (as GridTable.cells:
    periodic axes wrap, others clamp below and extrapolate above); ok is False for inf / NaN."""
    n = axis.shape[0]
    if periodic:
        u = (x - axis[0]) / (axis[1] - axis[0])
        if not abs(u) < 1e15:  # inf, NaN, or too far for an exact floor
            return 0, 0, 0.0, False
        below = math.floor(u)
        i = int(below) % n
        return i, (i + 1) % n, u - below, True
    if not math.isfinite(x):
        return 0, 0, 0.0, False
    i = np.searchsorted(axis, x, side="right") - 1
    i = min(max(i, 0), n - 2)
    return i, i + 1, max((x - axis[i]) / (axis[i + 1] - axis[i]), 0.0), True


@numba.njit(cache=True)
def interpolate(
    points: np.ndarray,
    axis0: np.ndarray,
    axis1: np.ndarray,
    axis2: np.ndarray,
    periodic0: bool,
    periodic1: bool,
    periodic2: bool,
    values: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[p]`` = the table ``values`` (flat, C order over the three axes) interpolated at
    ``points[p]`` ``(N, 3)``; NaN where a coordinate is inf or NaN, or an angle beyond 1e15 cells."""
    stride0 = axis1.shape[0] * axis2.shape[0]
    stride1 = axis2.shape[0]
    for p in range(points.shape[0]):
        i0, j0, f0, ok0 = _cell(points[p, 0], axis0, periodic0)
        i1, j1, f1, ok1 = _cell(points[p, 1], axis1, periodic1)
        i2, j2, f2, ok2 = _cell(points[p, 2], axis2, periodic2)
        if not (ok0 and ok1 and ok2):
            out[p] = np.nan
            continue
        a, b = i0 * stride0, j0 * stride0
        c, d = i1 * stride1, j1 * stride1
        g2 = 1.0 - f2
        ac = g2 * values[a + c + i2] + f2 * values[a + c + j2]
        ad = g2 * values[a + d + i2] + f2 * values[a + d + j2]
        bc = g2 * values[b + c + i2] + f2 * values[b + c + j2]
        bd = g2 * values[b + d + i2] + f2 * values[b + d + j2]
        g1 = 1.0 - f1
        out[p] = (1.0 - f0) * (g1 * ac + f1 * ad) + f0 * (g1 * bc + f1 * bd)


@numba.njit(cache=True)
def lower_bounds(
    first: np.ndarray,
    axis0: np.ndarray,
    periodic0: bool,
    low: np.ndarray,
    high: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[p]`` = the bound of :meth:`GridTable.lower_bounds` at first coordinate
    ``first[p]``: the slices' least values ``low`` interpolated along the first axis (the
    largest, ``high``, where extrapolation makes the weight negative); NaN for inf / NaN."""
    for p in range(first.shape[0]):
        i, j, f, ok = _cell(first[p], axis0, periodic0)
        if not ok:
            out[p] = np.nan
            continue
        rest = 1.0 - f
        out[p] = rest * (low[i] if rest >= 0.0 else high[i]) + f * low[j]
