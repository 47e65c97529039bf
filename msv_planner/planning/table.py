"""Tabulated functions on a grid: multilinear interpolation, a disk cache, a parallel build.

Used by the d' estimators (:mod:`msv_planner.planning.estimators`): the table holds solved geodesic
lengths on a grid of relative configurations and is interpolated for thousands of tree nodes at once.
"""

from __future__ import annotations

import bisect
import hashlib
import json
import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np

CACHE_ENV = "MSV_PLANNER_CACHE"


def cache_dir(directory: str | Path | None = None) -> Path:
    """The cache folder: ``directory``, else ``$MSV_PLANNER_CACHE``, else ``~/.cache/msv_planner``."""
    if directory is not None:
        return Path(directory)
    return Path(os.environ.get(CACHE_ENV, Path.home() / ".cache" / "msv_planner"))


def periodic_axis(count: int) -> np.ndarray:
    """``count`` uniform angles ``-pi + 2 pi k / count`` (rad), a periodic grid axis."""
    if count < 2 or count % 2:
        raise ValueError(f"a periodic axis needs an even count >= 2, got {count}")
    return -np.pi + 2 * np.pi * np.arange(count) / count


@lru_cache(maxsize=1)
def _trilinear():
    """The compiled interpolation module, imported on first use (it loads numba)."""
    from msv_planner.planning import _trilinear

    return _trilinear


@dataclass
class GridTable:
    """Values on a tensor grid, interpolated multilinearly.

    Attributes
    ----------
    axes : tuple of ndarray
        Increasing grid coordinates per dimension. Periodic axes are :func:`periodic_axis` grids
        (period 2 pi); on the others, points before the first node take its value and points after
        the last are extrapolated linearly with the last interval's slope.
    periodic : tuple of bool
    values : ndarray, shape ``tuple(len(a) for a in axes)``
    info : dict
        Free metadata (build time, measured errors, ...), JSON-serialisable.
    arrays : dict of ndarray
        Extra per-node data, first axis in the flat (C) order of the nodes (e.g. geodesic paths).
    """

    axes: tuple[np.ndarray, ...]
    periodic: tuple[bool, ...]
    values: np.ndarray
    info: dict = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        shape = tuple(len(a) for a in self.axes)
        if self.values.shape != shape or len(self.periodic) != len(shape):
            raise ValueError(f"table values {self.values.shape} do not match the axes {shape}")

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Interpolated values at ``points`` ``(N, dim)``, shape ``(N,)``. 3-D tables (every d'
        table) go through the compiled loop of :mod:`~msv_planner.planning._trilinear` (NaN where
        a coordinate is inf or NaN, or an angle beyond 1e15 cells), others through :meth:`cells`."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if points.shape[1] == 3 == len(self.axes):
            out = np.empty(len(points))
            _trilinear().interpolate(
                np.ascontiguousarray(points),
                *(np.ascontiguousarray(a, dtype=float) for a in self.axes),
                *(bool(p) for p in self.periodic),
                np.ascontiguousarray(self.values, dtype=float).ravel(),
                out,
            )
            return out
        indices, weights, _ = self.cells(points, coordinates=False)
        return np.sum(weights * self.values.ravel()[indices], axis=1)

    def lower_bounds(self, first: np.ndarray) -> np.ndarray:
        """A lower bound ``(N,)`` of the interpolated table at every point whose first
        coordinate is ``first`` ``(N,)``, whatever its others (all periodic).

        Interpolation is linear along the first axis between two slices, and within a slice a
        convex combination of its nodes (periodic axes: weights in [0, 1]), so it is at least
        ``(1 - f) min(slice i) + f min(slice i + 1)``; beyond the last node of a non-periodic
        first axis (``f > 1``, extrapolated) ``1 - f`` is negative and the slice's maximum
        takes its minimum's place. Raises ValueError when another axis is not periodic.
        """
        if not all(self.periodic[1:]):
            raise ValueError("lower_bounds needs every axis but the first to be periodic")
        low, high = self._slice_extremes
        first = np.ascontiguousarray(first, dtype=float).ravel()
        out = np.empty(len(first))
        axis = np.ascontiguousarray(self.axes[0], dtype=float)
        _trilinear().lower_bounds(first, axis, bool(self.periodic[0]), low, high, out)
        return out

    @property
    def _slice_extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """Per node of the first axis, the least and the largest value of its slice (kept until
        ``values`` is replaced, as the table build does once it has solved every node)."""
        kept = self.__dict__.get("_extremes")
        if kept is None or kept[0] is not self.values:
            flat = self.values.reshape(len(self.axes[0]), -1)
            kept = self.__dict__["_extremes"] = (self.values, flat.min(axis=1), flat.max(axis=1))
        return kept[1], kept[2]

    def cells(
        self, points: np.ndarray, coordinates: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """The ``2^dim`` grid nodes around each point and their multilinear weights.

        Returns
        -------
        indices : ndarray of int, shape (N, 2^dim)
            Flat indices of the corner nodes (C order).
        weights : ndarray, shape (N, 2^dim)
            Interpolation weights (sum 1; beyond the last node of a non-periodic axis the
            weights extrapolate linearly and may be negative).
        coordinates : ndarray, shape (N, 2^dim, dim), or None when not asked for
            Coordinates of each corner, periodic axes unwrapped to lie next to the point.
        """
        points = np.atleast_2d(points)
        if len(points) == 1:  # one point (an edge's blend): the same arithmetic in plain floats
            return self._cells_of_one(points[0], coordinates)
        lower, fractions, spacing = [], [], []
        for d, (axis, periodic) in enumerate(zip(self.axes, self.periodic)):
            x = points[:, d]
            if periodic:
                u = (x - axis[0]) / (axis[1] - axis[0])
                lower.append(np.floor(u).astype(int))
                fractions.append(u - np.floor(u))
                spacing.append(axis[1] - axis[0])
            else:
                i0 = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, len(axis) - 2)
                lower.append(i0)
                spacing.append(axis[i0 + 1] - axis[i0])
                fractions.append(np.maximum((x - axis[i0]) / spacing[-1], 0.0))
        shape = self.values.shape
        strides, bits = self._corner_layout
        indices = np.zeros((len(points), len(bits)), dtype=int)
        weights = np.ones((len(points), len(bits)))
        for d in range(len(shape)):
            i = lower[d][:, None] + bits[:, d]
            indices += strides[d] * (i % shape[d])
            weights *= np.where(bits[:, d], fractions[d][:, None], 1.0 - fractions[d][:, None])
        if not coordinates:
            return indices, weights, None
        corners = np.empty((len(points), len(bits), len(shape)))
        for d, (axis, periodic) in enumerate(zip(self.axes, self.periodic)):
            if periodic:
                offset = (bits[:, d] - fractions[d][:, None]) * spacing[d]
                corners[:, :, d] = points[:, d : d + 1] + offset
            else:
                corners[:, :, d] = axis[lower[d][:, None] + bits[:, d]]
        return indices, weights, corners

    def _cells_of_one(self, point: np.ndarray, coordinates: bool):
        """:meth:`cells` of a single point, operation for operation in Python floats (the same
        values bit for bit; numpy's fixed cost per call dominates for one point: 10x faster)."""
        axes, periodic, shape, strides = self._plain_layout
        lower, fractions, spacing = [], [], []
        for x, axis, cyclic in zip(point.tolist(), axes, periodic):
            if cyclic:
                step = axis[1] - axis[0]
                u = (x - axis[0]) / step
                lower.append(math.floor(u))
                fractions.append(u - math.floor(u))
                spacing.append(step)
            else:
                i0 = min(max(bisect.bisect_right(axis, x) - 1, 0), len(axis) - 2)
                lower.append(i0)
                spacing.append(axis[i0 + 1] - axis[i0])
                fractions.append(max((x - axis[i0]) / spacing[-1], 0.0))
        dim = len(shape)
        indices, weights, corners = [], [], []
        for corner in range(2**dim):
            bits = [(corner >> d) & 1 for d in range(dim)]
            index, weight = 0, 1.0
            for d in range(dim):
                index += strides[d] * ((lower[d] + bits[d]) % shape[d])
                weight *= fractions[d] if bits[d] else 1.0 - fractions[d]
            indices.append(index)
            weights.append(weight)
            if coordinates:
                corners.append(
                    [
                        x + (b - f) * h if cyclic else axis[i + b]
                        for x, b, f, h, cyclic, axis, i in zip(
                            point.tolist(), bits, fractions, spacing, periodic, axes, lower
                        )
                    ]
                )
        out = np.array([indices]), np.array([weights])
        return (*out, np.array([corners]) if coordinates else None)

    @cached_property
    def _corner_layout(self) -> tuple[np.ndarray, np.ndarray]:
        """C-order strides (flat = sum_d stride_d i_d) and the corner offsets ``(2^dim, dim)``."""
        shape = self.values.shape
        strides = np.cumprod((1,) + shape[:0:-1])[::-1]
        bits = (np.arange(2 ** len(shape))[:, None] >> np.arange(len(shape))) & 1
        return strides, bits

    @cached_property
    def _plain_layout(self):
        """The axes as lists, the periodic flags, the shape and the C-order strides (plain)."""
        strides = [int(v) for v in self._corner_layout[0]]
        return (
            [a.tolist() for a in self.axes],
            list(self.periodic),
            list(self.values.shape),
            strides,
        )

    def grid_points(self) -> np.ndarray:
        """All grid nodes, ``(prod(shape), dim)`` in C order (matching ``values.ravel()``)."""
        mesh = np.meshgrid(*self.axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    # ------------------------------------------------------------------ disk cache
    def save(self, path: Path) -> None:
        """Write the table to ``path`` (.npz), atomically."""
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f"axis{d}": a for d, a in enumerate(self.axes)}
        arrays.update({f"array_{k}": v for k, v in self.arrays.items()})
        tmp = path.with_suffix(".tmp.npz")
        np.savez(
            tmp,
            values=self.values,
            periodic=np.array(self.periodic),
            info=json.dumps(self.info),
            **arrays,
        )
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path) -> GridTable:
        """Read a table written by :meth:`save`."""
        with np.load(path) as data:
            periodic = tuple(bool(p) for p in data["periodic"])
            axes = tuple(data[f"axis{d}"] for d in range(len(periodic)))
            arrays = {k[6:]: data[k] for k in data.files if k.startswith("array_")}
            return cls(axes, periodic, data["values"], json.loads(str(data["info"])), arrays)


def cache_key(*parts: object) -> str:
    """A short stable hash of the arrays / values that determine a table."""
    digest = hashlib.sha1()
    for part in parts:
        if isinstance(part, np.ndarray):
            digest.update(np.ascontiguousarray(np.round(part, 12)).tobytes())
        else:
            digest.update(repr(part).encode())
    return digest.hexdigest()[:16]


# ---------------------------------------------------------------------- parallel evaluation
_WORKER_FN: Callable[[np.ndarray], float | np.ndarray] | None = None
_WORKER_BATCHED = False


def die_with_parent() -> None:
    """Linux: have the kernel kill this process (SIGKILL) when its parent exits, so that no
    worker of a table build outlives the process that started it (a no-op elsewhere)."""
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, 9, 0, 0, 0)  # PR_SET_PDEATHSIG = 1, SIGKILL = 9
    except (OSError, AttributeError):
        pass


def _init_worker(fn: Callable[[np.ndarray], float | np.ndarray], batched: bool) -> None:
    global _WORKER_FN, _WORKER_BATCHED
    die_with_parent()
    _WORKER_FN, _WORKER_BATCHED = fn, batched


def _run_chunk(points: np.ndarray) -> list:
    assert _WORKER_FN is not None
    return list(_WORKER_FN(points)) if _WORKER_BATCHED else [_WORKER_FN(p) for p in points]


def evaluate_points(
    fn: Callable[[np.ndarray], float | np.ndarray],
    points: Sequence[np.ndarray],
    workers: int = 2,
    progress: Callable[[int], None] | None = None,
    chunk: int = 8,
    batched: bool = False,
) -> np.ndarray:
    """``np.array([fn(p) for p in points])`` over ``workers`` forked processes (``fn`` inherited).

    ``batched``: ``fn`` takes a chunk of points ``(k, dim)`` and returns its ``k`` rows (one call
    per chunk, e.g. one batched geodesic solve). ``progress(k)`` is called with the number of
    points finished in each completed chunk.
    """
    points = np.asarray(points, dtype=float)
    chunks = [points[i : i + chunk] for i in range(0, len(points), chunk)]
    results: list = []
    if workers <= 1 or len(chunks) <= 1:
        for part in chunks:
            results.extend(fn(part) if batched else [fn(p) for p in part])
            if progress:
                progress(len(part))
        return np.array(results)
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(
        workers, context, initializer=_init_worker, initargs=(fn, batched)
    ) as pool:
        for part, values in zip(chunks, pool.map(_run_chunk, chunks)):
            results.extend(values)
            if progress:
                progress(len(part))
    return np.array(results)
