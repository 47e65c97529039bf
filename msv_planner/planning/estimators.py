"""Fast estimates of a metric's distance from many tree nodes to one configuration.

Nearest-neighbour queries need ``d(node, q)`` for every node of the tree; one MSV geodesic costs tens
of milliseconds, so d' is read from a table of solved geodesics instead:

- free bodies in SE(2): d' is left invariant, ``d'(a, b) = d'(e, a^-1 b)``; the table is over the
  relative pose ``a^-1 b`` in polar form ``(r, phi, theta)`` (m, rad, rad), with ``r`` on an uneven
  radial grid and linear extrapolation past the last radius;
- planar arms: F does not depend on the base angle, so d' depends on ``(q1_b - q1_a, q_a[1:],
  q_b[1:])`` only (a 3-D periodic table for two links);
- anything else: the Riemannian chart distance, marked inexact (relative error ``inf``), so the
  nearest-neighbour index refines its few best candidates with true solves.

Tables are built once per (body, grid, metric settings) with the metric's own solver, using the
symmetries ``d'(a, b) = d'(b, a)`` and, when the bodies have one, a mirror symmetry, and cached to
disk (:func:`msv_planner.planning.table.cache_dir`). Each table stores its relative error measured
against fresh solves at random pairs (median and 90th percentile).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from msv_planner.planning.table import (
    GridTable,
    cache_dir,
    cache_key,
    evaluate_points,
    periodic_axis,
)
from msv_planner.systems import KinematicSystem, wrap_angle

DEFAULT_RADII = (0.0, 0.05, 0.15, 0.3, 0.5, 0.75, 1.0, 1.4, 2.0, 3.0, 4.5, 6.5, 9.0)  # m


@dataclass(frozen=True)
class TableGrid:
    """Grid of an estimator table: radial nodes (m, SE(2) only) and the count of angle nodes."""

    radii: tuple[float, ...] = DEFAULT_RADII
    angles: int = 24
    validation_pairs: int = 40

    @classmethod
    def coarse(cls) -> TableGrid:
        """A small grid for tests (a few seconds to build)."""
        return cls(radii=(0.0, 0.4, 1.2, 3.0), angles=8, validation_pairs=8)


class ChartDistance:
    """The Riemannian distance itself, vectorised (exact: relative error 0)."""

    relative_error = 0.0

    def __init__(self, system: KinematicSystem) -> None:
        if system.kind == "se3":
            raise ValueError("ChartDistance handles SE(2) and arms (SE(3) is not vectorised)")
        self.circular = system.circular

    def __call__(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Chart distance from each row of ``nodes`` ``(N, nq)`` to ``q`` ``(nq,)``, shape (N,)."""
        delta = np.asarray(q)[None, :] - nodes
        delta[:, self.circular] = wrap_angle(delta[:, self.circular])
        return np.linalg.norm(delta, axis=1)


class PreselectEstimator(ChartDistance):
    """Chart distance used only to preselect candidates for true solves (error unknown)."""

    relative_error = float("inf")


class TableEstimator:
    """d' read from a :class:`GridTable` over the system's relative coordinates."""

    def __init__(self, system: KinematicSystem, table: GridTable) -> None:
        self.system = system
        self.table = table
        self.relative_error = float(table.info.get("p90_relative_error", np.inf))

    def __call__(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Estimated ``d'(node, q)`` for each row of ``nodes`` ``(N, nq)``, shape (N,)."""
        return self.table(relative_coordinates(self.system, nodes, q))


def relative_coordinates(system: KinematicSystem, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Table coordinates of the pairs ``(node, q)``, ``(N, 3)``.

    SE(2): ``(r, phi, theta)`` of ``a^-1 b`` (translation in a's frame, polar). Arms:
    ``(wrap(q1_b - q1_a), q_a[1:], q_b[1:])`` wrapped to ``[-pi, pi)``.
    """
    nodes = np.atleast_2d(nodes)
    q = np.asarray(q, dtype=float)
    if system.kind == "se2":
        dx, dy = q[0] - nodes[:, 0], q[1] - nodes[:, 1]
        c, s = np.cos(nodes[:, 2]), np.sin(nodes[:, 2])
        x, y = c * dx + s * dy, -s * dx + c * dy
        return np.c_[np.hypot(x, y), np.arctan2(y, x), wrap_angle(q[2] - nodes[:, 2])]
    rest = nodes[:, 1:]
    return np.c_[
        wrap_angle(q[0] - nodes[:, 0]),
        wrap_angle(rest),
        np.broadcast_to(wrap_angle(q[1:]), rest.shape),
    ]


def supports_table(system: KinematicSystem) -> bool:
    """True when d' of the system reduces to a 3-D table (SE(2) bodies, planar 2-joint arms)."""
    if system.kind == "se2":
        return True
    return system.kind == "arm" and system.planar and system.nq == 2 and bool(system.circular[0])


def make_estimator(
    system: KinematicSystem,
    metric,
    grid: TableGrid | None = None,
    directory=None,
    workers: int = 2,
    progress: bool = True,
):
    """The fastest good estimator of ``metric`` on ``system`` (see the module docstring).

    Riemannian metrics get :class:`ChartDistance`; MSV on SE(2) bodies and planar two-joint arms a
    :class:`TableEstimator` (loaded from the cache or built, which takes about a minute per system
    on 2 cores with the default grid); others a :class:`PreselectEstimator`.
    """
    if getattr(metric, "name", "") != "msv":
        return ChartDistance(system)
    if not supports_table(system):
        return PreselectEstimator(system)
    grid = grid or TableGrid()
    path = table_path(system, metric, grid, directory)
    if path.is_file():
        return TableEstimator(system, GridTable.load(path))
    table = build_table(system, metric, grid, workers=workers, progress=progress)
    table.save(path)
    return TableEstimator(system, table)


def table_path(system: KinematicSystem, metric, grid: TableGrid, directory=None):
    """Cache file of the table of ``(system bodies, joint placements, grid, metric settings)``."""
    settings = [
        getattr(metric, k, None) for k in ("name", "steps", "perturbations", "refine", "seed")
    ]
    placements = [system.model.jointPlacements[j].homogeneous for j in range(system.model.njoints)]
    key = cache_key(
        system.kind,
        *[b.shape.vertices for b in system.bodies],
        *[np.asarray(p) for p in placements],
        grid,
        settings,
    )
    return cache_dir(directory) / "estimators" / f"{system.name}-{key}.npz"


def build_table(
    system: KinematicSystem, metric, grid: TableGrid, workers: int = 2, progress: bool = True
) -> GridTable:
    """Solve d' at one representative of each symmetry orbit of the grid and fill the table."""
    started = time.perf_counter()
    angles = periodic_axis(grid.angles)
    if system.kind == "se2":
        axes = (np.asarray(grid.radii, dtype=float), angles, angles)
        periodic = (False, True, True)
    else:
        axes = (angles, angles, angles)
        periodic = (True, True, True)
    shape = tuple(len(a) for a in axes)
    orbit = _orbit_labels(system, shape)
    representatives = np.unique(orbit)
    empty = GridTable(axes, periodic, np.zeros(shape))
    points = empty.grid_points()[representatives]
    solve = _Solver(system, metric)
    bar = tqdm(total=len(points), desc=f"d' table {system.name}", disable=not progress, leave=False)
    values = evaluate_points(solve, points, workers=workers, progress=bar.update)
    bar.close()
    lookup = np.zeros(orbit.max() + 1)
    lookup[representatives] = values
    table = GridTable(axes, periodic, lookup[orbit].reshape(shape))
    table.info = {
        "solves": len(points),
        "build_time": time.perf_counter() - started,
        "workers": workers,
    }
    table.info.update(measure_error(system, metric, TableEstimator(system, table), grid))
    return table


class _Solver:
    """``grid point -> d'`` for the table (picklable-free: inherited by forked workers)."""

    def __init__(self, system: KinematicSystem, metric) -> None:
        self.system, self.metric = system, metric

    def __call__(self, point: np.ndarray) -> float:
        a, b = table_pair(self.system, point)
        return float(self.metric.geodesic(a, b).length)


def table_pair(system: KinematicSystem, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A configuration pair ``(a, b)`` whose table coordinates are ``point``."""
    if system.kind == "se2":
        r, phi, theta = point
        return np.zeros(3), np.array([r * np.cos(phi), r * np.sin(phi), theta])
    return np.array([0.0, point[1]]), np.array([point[0], point[2]])


def measure_error(system: KinematicSystem, metric, estimator, grid: TableGrid) -> dict:
    """Median / 90th percentile of ``|estimate / d' - 1|`` over random pairs inside the grid."""
    rng = np.random.default_rng(12345)
    errors = []
    for _ in range(grid.validation_pairs):
        a, b = random_pair(system, rng, max(grid.radii))
        true = metric.geodesic(a, b).length
        errors.append(abs(float(estimator(a[None], b)[0]) / true - 1.0))
    return {
        "median_relative_error": float(np.median(errors)),
        "p90_relative_error": float(np.quantile(errors, 0.9)),
        "validation_pairs": len(errors),
    }


def random_pair(
    system: KinematicSystem, rng: np.random.Generator, radius: float = 3.0
) -> tuple[np.ndarray, np.ndarray]:
    """Random configurations ``(a, b)``; SE(2) positions within ``radius`` (m) of each other."""
    a = system.random_configuration(rng)
    b = system.random_configuration(rng)
    if system.kind == "se2":
        a[:2] = rng.uniform(-5, 5, size=2)
        r, phi = radius * np.sqrt(rng.uniform()), rng.uniform(-np.pi, np.pi)
        b[:2] = a[:2] + r * np.array([np.cos(phi), np.sin(phi)])
    return a, b


# ---------------------------------------------------------------------- symmetries
def _orbit_labels(system: KinematicSystem, shape: tuple[int, ...]) -> np.ndarray:
    """Label of each flat grid index: the smallest flat index of its symmetry orbit."""
    index = np.indices(shape).reshape(len(shape), -1).T
    parent = np.arange(len(index))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for image in _symmetry_maps(system, shape):
        for k, target in enumerate(np.ravel_multi_index(tuple(image(index).T), shape)):
            a, b = root(k), root(int(target))
            parent[max(a, b)] = min(a, b)
    return np.array([root(k) for k in range(len(index))])


def _symmetry_maps(system: KinematicSystem, shape: tuple[int, ...]):
    """Index maps of the grid that leave d' unchanged."""
    n = shape[-1]
    maps = []
    if system.kind == "se2":
        # d'(e, g) = d'(e, g^-1): (r, phi, theta) -> (r, phi - theta + pi, -theta)
        maps.append(lambda i: np.c_[i[:, 0], (i[:, 1] - i[:, 2]) % n, (n - i[:, 2]) % n])
        # r = 0: phi is meaningless
        maps.append(lambda i: np.c_[i[:, 0], np.where(i[:, 0] == 0, 0, i[:, 1]), i[:, 2]])
        if _mirror_symmetric(system, axis=1):  # (x, y, theta) -> (x, -y, -theta)
            maps.append(lambda i: np.c_[i[:, 0], (n - i[:, 1]) % n, (n - i[:, 2]) % n])
        if _mirror_symmetric(system, axis=0):  # (x, y, theta) -> (-x, y, -theta)
            maps.append(lambda i: np.c_[i[:, 0], (n // 2 - i[:, 1]) % n, (n - i[:, 2]) % n])
        return maps
    # arms, (dq1, a2, b2): d'(a, b) = d'(b, a) -> (-dq1, b2, a2)
    maps.append(lambda i: np.c_[(n - i[:, 0]) % n, i[:, 2], i[:, 1]])
    if _mirror_symmetric(system, axis=1):  # q -> -q for the whole arm
        maps.append(lambda i: (n - i) % n)
    return maps


def _mirror_symmetric(system: KinematicSystem, axis: int) -> bool:
    """True when every body is symmetric under ``x_axis -> -x_axis`` in its frame (arms: axis 1,
    joints on the x axes of their parents)."""
    for body in system.bodies:
        vertices = body.shape.vertices
        flip = np.ones(vertices.shape[1])
        flip[axis] = -1.0
        mirrored = vertices * flip
        distance = np.linalg.norm(vertices[:, None, :] - mirrored[None, :, :], axis=-1)
        if not np.all(distance.min(axis=1) < 1e-9):
            return False
    if system.kind == "arm":
        for j in range(1, system.model.njoints):
            placement = system.model.jointPlacements[j]
            if abs(placement.translation[1]) > 1e-9 or not np.allclose(
                placement.rotation, np.eye(3)
            ):
                return False
    return True
