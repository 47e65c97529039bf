"""Tabulated functions on a grid: multilinear interpolation, a disk cache, a parallel build.

Used by the d' estimators (:mod:`msv_planner.planning.estimators`): the table holds solved geodesic
lengths on a grid of relative configurations and is interpolated for thousands of tree nodes at once.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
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
    """

    axes: tuple[np.ndarray, ...]
    periodic: tuple[bool, ...]
    values: np.ndarray
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        shape = tuple(len(a) for a in self.axes)
        if self.values.shape != shape or len(self.periodic) != len(shape):
            raise ValueError(f"table values {self.values.shape} do not match the axes {shape}")

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Interpolated values at ``points`` ``(N, dim)``, shape ``(N,)``."""
        points = np.atleast_2d(points)
        lower_idx, upper_idx, fractions = [], [], []
        for d, (axis, periodic) in enumerate(zip(self.axes, self.periodic)):
            n = len(axis)
            x = points[:, d]
            if periodic:
                u = (x - axis[0]) / (axis[1] - axis[0])
                base = np.floor(u)
                i0 = base.astype(int) % n
                lower_idx.append(i0)
                upper_idx.append((i0 + 1) % n)
                fractions.append(u - base)
            else:
                i0 = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, n - 2)
                lower_idx.append(i0)
                upper_idx.append(i0 + 1)
                fractions.append(np.maximum((x - axis[i0]) / (axis[i0 + 1] - axis[i0]), 0.0))
        out = np.zeros(len(points))
        for corner in range(2 ** len(self.axes)):
            weight = np.ones(len(points))
            index = []
            for d in range(len(self.axes)):
                if corner >> d & 1:
                    weight = weight * fractions[d]
                    index.append(upper_idx[d])
                else:
                    weight = weight * (1.0 - fractions[d])
                    index.append(lower_idx[d])
            out += weight * self.values[tuple(index)]
        return out

    def grid_points(self) -> np.ndarray:
        """All grid nodes, ``(prod(shape), dim)`` in C order (matching ``values.ravel()``)."""
        mesh = np.meshgrid(*self.axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=1)

    # ------------------------------------------------------------------ disk cache
    def save(self, path: Path) -> None:
        """Write the table to ``path`` (.npz), atomically."""
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f"axis{d}": a for d, a in enumerate(self.axes)}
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
            return cls(axes, periodic, data["values"], json.loads(str(data["info"])))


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
_WORKER_FN: Callable[[np.ndarray], float] | None = None


def _init_worker(fn: Callable[[np.ndarray], float]) -> None:
    global _WORKER_FN
    _WORKER_FN = fn


def _run_chunk(points: np.ndarray) -> list[float]:
    assert _WORKER_FN is not None
    return [_WORKER_FN(p) for p in points]


def evaluate_points(
    fn: Callable[[np.ndarray], float],
    points: Sequence[np.ndarray],
    workers: int = 2,
    progress: Callable[[int], None] | None = None,
    chunk: int = 8,
) -> np.ndarray:
    """``[fn(p) for p in points]``, over ``workers`` forked processes (``fn`` is inherited).

    ``progress(k)`` is called with the number of points finished in each completed chunk.
    """
    points = np.asarray(points, dtype=float)
    chunks = [points[i : i + chunk] for i in range(0, len(points), chunk)]
    results: list[float] = []
    if workers <= 1 or len(chunks) <= 1:
        for part in chunks:
            results.extend(fn(p) for p in part)
            if progress:
                progress(len(part))
        return np.array(results)
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(workers, context, initializer=_init_worker, initargs=(fn,)) as pool:
        for part, values in zip(chunks, pool.map(_run_chunk, chunks)):
            results.extend(values)
            if progress:
                progress(len(part))
    return np.array(results)
