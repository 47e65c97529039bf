"""Fast estimates of a metric's distance from many tree nodes to one configuration.

Nearest-neighbour queries need ``d(node, q)`` for every node of the tree; one MSV geodesic costs tens
of milliseconds, so d' is read from a table of solved geodesics instead:

- free bodies in SE(2): d' is left invariant, ``d'(a, b) = d'(e, a^-1 b)``; the table is over the
  relative pose ``a^-1 b`` in polar form ``(r, phi, theta)`` (m, rad, rad), with ``r`` on an uneven
  radial grid and linear extrapolation past the last radius;
- planar arms: F does not depend on the base angle, so d' depends on ``(q1_b - q1_a, q_a[1:],
  q_b[1:])`` only (a 3-D periodic table for two links);
- spatial arms (UR5): :class:`LineSweepEstimator`, the exact swept volume of the straight chart
  segment (an upper bound of d'; no table: a 6-D table is out of reach and one UR5 geodesic costs
  seconds), with the space steering along those same segments (``steering = "line"``);
- anything else: the Riemannian chart distance, marked inexact (relative error ``inf``), so the
  nearest-neighbour index refines its few best candidates with true solves.

Tables are built once per (body, grid, metric settings) with the metric's own solver, using the
symmetries ``d'(a, b) = d'(b, a)`` and, when the bodies have one, a mirror symmetry, and cached to
disk (:func:`msv_planner.planning.table.cache_dir`). Each table stores its relative error measured
against fresh solves at random pairs (median and 90th percentile), and the geodesic of every node,
from which :meth:`TableEstimator.edge_path` blends approximate geodesics for steering.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from msv_planner.metric.riemannian import coordinate_differences
from msv_planner.planning.relative import (
    chart_circular,
    chart_line,
    leading_coordinate,
    relative_coordinates,
    table_pair,
    to_world,
)
from msv_planner.planning.symmetry import orbits
from msv_planner.planning.table import (
    GridTable,
    cache_dir,
    cache_key,
    evaluate_points,
    periodic_axis,
)
from msv_planner.systems import KinematicSystem

_LOG = logging.getLogger(__name__)

LINE_ESTIMATE_STEPS = 2  # midpoint-rule steps of the straight-segment estimate (LineSweepEstimator)
TABLE_FORMAT = 3  # bump when the stored arrays or metadata change (part of the cache key)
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
        if not system.space.closed_form:
            raise ValueError("ChartDistance handles SE(2) and arms (SE(3) is not vectorised)")
        self.system = system

    def __call__(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Chart distance from each row of ``nodes`` ``(N, nq)`` to ``q`` ``(nq,)``, shape (N,)."""
        return np.linalg.norm(coordinate_differences(self.system, nodes, q), axis=1)


class TableEstimator:
    """d' read from a :class:`GridTable` over the system's relative coordinates."""

    def __init__(self, system: KinematicSystem, table: GridTable) -> None:
        self.system = system
        self.table = table
        self.relative_error = float(table.info.get("p90_relative_error", np.inf))

    def __call__(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Estimated ``d'(node, q)`` for each row of ``nodes`` ``(N, nq)``, shape (N,)."""
        return self.table(relative_coordinates(self.system, nodes, q))

    def lower_bounds(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """A lower bound ``(N,)`` of :meth:`__call__` from the first table coordinate alone
        (:meth:`GridTable.lower_bounds`; SE(2): the distance of the positions, no trig)."""
        return self.table.lower_bounds(leading_coordinate(self.system, nodes, q))

    def edge_path(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float] | None:
        """An approximate geodesic ``(M+1, nq)`` from ``a`` to ``b`` and the estimated d'.

        The tabulated geodesics of the cell's corners are blended: the lift (winding of the
        angles) of the heaviest corners is kept, their deviations from the straight chart line
        are averaged with the interpolation weights, and the result is laid on the straight
        chart line of the query, so the path ends exactly at ``b`` (up to 2 pi). None when the
        table holds no paths.
        """
        if "deviation" not in self.table.arrays:
            return None
        point = relative_coordinates(self.system, a[None], b)
        indices, weights, corners = self.table.cells(point)
        indices, weights, corners = indices[0], weights[0], corners[0]
        _, nominal = chart_line(self.system, corners)
        circular = chart_circular(self.system)
        shift = self.table.arrays["displacement"][indices] - nominal
        lifts = np.where(circular, np.rint(shift / (2 * np.pi)), 0.0)
        keys = [tuple(lift) for lift in lifts]
        positive = np.clip(weights, 0.0, None)  # extrapolated cells have negative weights
        totals: dict[tuple, float] = {}
        for key, weight in zip(keys, positive):
            totals[key] = totals.get(key, 0.0) + weight
        lift = max(totals, key=totals.get)
        chosen = np.array([key == lift for key in keys]) & (positive > 0)
        blend = positive[chosen] / positive[chosen].sum()
        deviation = np.tensordot(blend, self.table.arrays["deviation"][indices[chosen]], axes=1)
        start, displacement = chart_line(self.system, point)
        fraction = np.linspace(0.0, 1.0, len(deviation))[:, None]
        chart = start + fraction * (displacement + 2 * np.pi * np.array(lift)) + deviation
        estimate = float(np.dot(weights, self.table.values.ravel()[indices]))
        return to_world(self.system, np.asarray(a, dtype=float), chart), estimate


class LineSweepEstimator:
    """Swept volume of the straight chart segment from each node to ``q`` (spatial arms).

    ``estimate(a, b) = sum_k F(a + (k + 1/2) delta / K, delta / K)`` with ``delta`` the joint
    difference (:func:`~msv_planner.metric.riemannian.coordinate_differences`: the direct way on
    bounded joints, the short way on continuous ones) and ``K`` = :data:`LINE_ESTIMATE_STEPS`: the midpoint rule
    of the swept volume of the segment, evaluated for all nodes at once with the vectorised
    kinematics of :mod:`msv_planner.systems.batched`.

    Why it is principled: the segment is a path from ``a`` to ``b``, so its swept volume (which
    this estimate approximates, up to the quadrature error below) is an upper bound of d'; and for
    short segments it is nearly tight, because in a fixed normed space straight lines are
    shortest (the triangle inequality of the norm ``F(q, .)``) and F varies slowly with ``q``
    (its excess over d' on the UR5, by segment length: docs/measurements.md).

    The space that uses this estimator steers along the same segments (``steering = "line"``), so
    the estimate is the length of the edge it ranks, up to quadrature: ``relative_error`` is the
    90th percentile of ``|estimate / fine - 1|`` against the same segment with 64 steps, measured
    on ``validation_pairs`` uniform random pairs at construction.
    """

    steering = "line"

    def __init__(
        self,
        system: KinematicSystem,
        steps: int = LINE_ESTIMATE_STEPS,
        validation_pairs: int = 32,
    ) -> None:
        if system.is_rigid_body:
            raise ValueError(f"LineSweepEstimator needs an arm, {system.name!r} is a free body")
        errors = _validated_segments(self, system, steps, validation_pairs)
        self.info = {"median_relative_error": float(np.median(errors)) if errors else np.nan}

    def __call__(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Estimated ``d'(node, q)`` (m^3) for each row of ``nodes`` ``(N, nq)``, shape (N,)."""
        return self.segment_sweep(nodes, q, self.steps)

    def segment_sweep(self, nodes: np.ndarray, q: np.ndarray, steps: int) -> np.ndarray:
        """Midpoint-rule swept volume of the segments ``node -> q`` with ``steps`` steps, (N,)."""
        nodes = np.atleast_2d(np.asarray(nodes, dtype=float))
        delta = coordinate_differences(self.system, nodes, q)
        fractions = (np.arange(steps) + 0.5) / steps
        midpoints = nodes[:, None, :] + fractions[None, :, None] * delta[:, None, :]
        rates = np.repeat(delta / steps, steps, axis=0)
        values = self.system.swept_volume_rates(midpoints.reshape(-1, nodes.shape[1]), rates)
        return values.reshape(len(nodes), steps).sum(axis=1)


def _rotations(quaternions: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(N, 3, 3)`` of unit quaternions ``(N, 4)`` in ``[x, y, z, w]`` order."""
    q = quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def _relative_rotation_vectors(nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``log3(R_node^T R_q)`` for each node (the rotation in the node's frame), ``(N, 3)``."""
    a, b = nodes[:, 3:7], np.asarray(q, dtype=float)[3:7]
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b)
    # conj(a) * b in [x, y, z, w] order
    w = a[:, 3] * b[3] + np.sum(a[:, :3] * b[:3], axis=1)
    v = a[:, 3:4] * b[:3] - b[3] * a[:, :3] - np.cross(a[:, :3], b[:3])
    sign = np.where(w < 0, -1.0, 1.0)  # the short way round
    w, v = w * sign, v * sign[:, None]
    norm = np.linalg.norm(v, axis=1)
    angle = 2.0 * np.arctan2(norm, w)
    scale = np.where(norm > 1e-12, angle / np.maximum(norm, 1e-300), 2.0)
    return v * scale[:, None]


class SE3ChartDistance:
    """The Riemannian chart distance of SE(3) bodies, vectorised (exact: relative error 0):
    ``sqrt(|p_b - p_a|^2 + angle(R_a^T R_b)^2)``, as :func:`coordinate_difference`."""

    relative_error = 0.0

    def __init__(self, system: KinematicSystem) -> None:
        if not _spatial_body(system):
            raise ValueError(f"SE3ChartDistance needs an SE(3) body, {system.name!r} is not")
        self.system = system

    def __call__(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        nodes = np.atleast_2d(np.asarray(nodes, dtype=float))
        translation = np.asarray(q, dtype=float)[:3] - nodes[:, :3]
        rotation = _relative_rotation_vectors(nodes, q)
        return np.sqrt(np.sum(translation**2, axis=1) + np.sum(rotation**2, axis=1))


class SE3LineSweepEstimator:
    """Swept volume of the straight chart segment from each node to ``q`` (SE(3) bodies).

    The segment is the Riemannian geodesic (:func:`~msv_planner.metric.riemannian.straight_line`:
    position linear, rotation ``exp3(t w) R_a`` with ``w = R_a log3(R_a^T R_b)``), along which the
    body twist is ``[R(t)^T (p_b - p_a), log3(R_a^T R_b)]``; its swept volume is integrated with
    the midpoint rule in ``steps`` steps, for all nodes at once. As :class:`LineSweepEstimator`
    for spatial arms it is an upper bound of d' (the segment is a path) and the space steers along
    the same segments (``steering = "line"``); ``relative_error`` is the 90th percentile of
    ``|estimate / fine - 1|`` against 64 steps on ``validation_pairs`` random pairs.
    """

    steering = "line"

    def __init__(self, system: KinematicSystem, steps: int = 4, validation_pairs: int = 32) -> None:
        if not _spatial_body(system) or len(system.bodies) != 1:
            raise ValueError(f"SE3LineSweepEstimator needs an SE(3) body, {system.name!r} is not")
        _validated_segments(self, system, steps, validation_pairs)

    def __call__(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Estimated ``d'(node, q)`` (m^3) for each row of ``nodes`` ``(N, 7)``, shape (N,)."""
        return self.segment_sweep(nodes, q, self.steps)

    def segment_sweep(self, nodes: np.ndarray, q: np.ndarray, steps: int) -> np.ndarray:
        """Midpoint-rule swept volume of the segments ``node -> q`` in ``steps`` steps, (N,)."""
        nodes = np.atleast_2d(np.asarray(nodes, dtype=float))
        translation = np.asarray(q, dtype=float)[:3] - nodes[:, :3]
        rotations = _rotations(nodes[:, 3:7])
        body_rotation = _relative_rotation_vectors(nodes, q)  # log3(R_a^T R_b)
        world_rotation = np.einsum("nij,nj->ni", rotations, body_rotation)
        angle = np.linalg.norm(world_rotation, axis=1)
        axis = world_rotation / np.maximum(angle, 1e-300)[:, None]
        shape = self.system.bodies[0].shape
        total = np.zeros(len(nodes))
        for k in range(steps):
            t = (k + 0.5) / steps
            # exp3(-t w) d by Rodrigues, then into the node's frame: R(t)^T d = R_a^T exp3(-t w) d
            c, s = np.cos(-t * angle)[:, None], np.sin(-t * angle)[:, None]
            along = np.sum(axis * translation, axis=1, keepdims=True) * axis
            turned = c * translation + s * np.cross(axis, translation) + (1 - c) * along
            linear = np.einsum("nji,nj->ni", rotations, turned)
            twists = np.concatenate([linear, body_rotation], axis=1)
            total += shape.swept_volume_rate(twists) / steps
        return total


def _validated_segments(estimator, system: KinematicSystem, steps, pairs: int) -> list[float]:
    """Set up a segment-sweep estimator (``system``, ``steps``) and its ``relative_error``: the 90th
    percentile of :func:`_segment_errors` on ``pairs`` random pairs (inf without any); returns them."""
    if int(steps) < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    estimator.system = system
    estimator.steps = int(steps)
    errors = _segment_errors(estimator, pairs)
    estimator.relative_error = float(np.quantile(errors, 0.9)) if errors else float("inf")
    return errors


def _segment_errors(estimator, pairs: int) -> list[float]:
    """``|estimate / fine - 1|`` of a line-sweep estimator against 64 steps on ``pairs`` random
    pairs (seeded): the quadrature error of its segment sweeps."""
    rng = np.random.default_rng(12345)
    errors = []
    for _ in range(pairs):
        a, b = random_pair(estimator.system, rng)
        fine = estimator.segment_sweep(a[None], b, 64)[0]
        errors.append(abs(estimator(a[None], b)[0] / fine - 1.0) if fine > 0 else 0.0)
    return errors


def supports_table(system: KinematicSystem) -> bool:
    """True when d' of the system reduces to a 3-D table (SE(2) bodies, planar 2-joint arms)."""
    if system.is_rigid_body:  # left invariant: a table over a^-1 b, in the plane
        return system.planar
    return system.planar and system.nq == 2 and bool(system.circular[0])


def _spatial_body(system: KinematicSystem) -> bool:
    """True for a free body in space (SE(3))."""
    return system.is_rigid_body and not system.planar


class TableNotBuilt(LookupError):  # noqa: N818 - reads as "the table is not built"
    """No cached d' table, and the caller asked not to build one (``build=False``)."""


class InvalidTable(ValueError):  # noqa: N818 - reads as "the table is invalid"
    """A cached table that cannot be used: unreadable, truncated, or built for something else."""


def make_estimator(
    system: KinematicSystem,
    metric,
    grid: TableGrid | None = None,
    directory: str | Path | None = None,
    workers: int = 2,
    progress: bool = True,
    on_invalid: Callable[[str], None] | None = None,
    build: bool = True,
):
    """The fastest good estimator of ``metric`` on ``system`` (see the module docstring).

    Riemannian metrics get :class:`ChartDistance` (:class:`SE3ChartDistance` on SE(3)); MSV on
    SE(2) bodies and planar two-joint arms a :class:`TableEstimator` (loaded from the cache or
    built, which takes about a minute per system on 2 cores with the default grid); MSV on other
    arms (spatial, planar with three or more joints, or with a bounded base joint) a
    :class:`LineSweepEstimator`, on SE(3) bodies an :class:`SE3LineSweepEstimator`. A cached
    table that fails :func:`load_table` is rebuilt (and overwritten); ``on_invalid(reason)`` is
    told why, once. A table that must be built is announced with a warning first (up to a minute with
    the default grid); with ``build=False`` a missing table raises :class:`TableNotBuilt`
    instead (the ROS node builds tables in its own processes and never waits in a constructor).
    """
    if metric.name != "msv":
        return SE3ChartDistance(system) if _spatial_body(system) else ChartDistance(system)
    if not system.is_rigid_body and not supports_table(system):  # spatial arms, planar 3+ joints
        return LineSweepEstimator(system)
    if _spatial_body(system):
        return SE3LineSweepEstimator(system)
    grid = grid or TableGrid()
    path = table_path(system, metric, grid, directory)
    if path.is_file():
        try:
            return TableEstimator(system, load_table(path, system, metric, grid))
        except InvalidTable as error:
            if on_invalid is not None:
                on_invalid(str(error))
    if not build:
        raise TableNotBuilt(
            f"no d' table of {system.name!r} for this metric and grid in {path.parent}: build it "
            f"with make_estimator(system, metric) (minutes once, then cached)"
        )
    _LOG.warning(
        "building the d' table of %s on %d workers (up to a minute with the default grid, once: "
        "cached as %s)",
        system.name,
        workers,
        path,
    )
    table = build_table(system, metric, grid, workers=workers, progress=progress)
    table.save(path)
    return TableEstimator(system, table)


def table_metadata(system: KinematicSystem, metric, grid: TableGrid) -> dict:
    """What a table is built for (stored in ``info["built_for"]`` and checked on load)."""
    return {
        "format": TABLE_FORMAT,
        "system": system.name,
        "kind": system.kind,
        "nq": system.nq,
        "grid": json.loads(json.dumps(dataclasses.asdict(grid))),
        "metric": _metric_settings(metric),
        "key": table_path(system, metric, grid, directory=".").stem,
    }


def _metric_settings(metric) -> list:
    """What a table's values depend on besides the system and grid (its cache key's metric part)."""
    keys = ("name", "steps", "perturbations", "refine", "seed", "solver", "polish")
    return [getattr(metric, k, None) for k in keys]


def table_shape(system: KinematicSystem, grid: TableGrid) -> tuple[int, ...]:
    """Shape of the values of a table of ``system`` on ``grid`` (its space's table axes: radial or
    angles)."""
    return tuple(grid.angles if periodic else len(grid.radii) for periodic in _periodic(system))


def _periodic(system: KinematicSystem) -> tuple[bool, ...]:
    """Per table axis, whether it is an angle (else the radial axis, m)."""
    periodic = system.space.table_periodic
    if periodic is None:
        raise ValueError(f"system {system.name!r} has no d' table chart")
    return periodic


def load_table(path: Path, system: KinematicSystem, metric, grid: TableGrid) -> GridTable:
    """The cached table at ``path``, checked against what it must be built for.

    Raises
    ------
    InvalidTable
        Naming the problem: unreadable or truncated file, no or other metadata (another model,
        grid, metric setting or format version), values of the wrong shape.
    """
    try:
        table = GridTable.load(path)
    except (OSError, EOFError, KeyError, ValueError, zipfile.BadZipFile) as error:
        raise InvalidTable(f"{path} is unreadable ({type(error).__name__}: {error})") from error
    expected = table_metadata(system, metric, grid)
    found = table.info.get("built_for")
    if found != expected:
        if not isinstance(found, dict):
            raise InvalidTable(f"{path} records no metadata (an older or foreign table)")
        differ = sorted(k for k in expected if k != "key" and found.get(k) != expected[k])
        differ = differ or ["key"]  # the key follows from the rest: name it only when alone
        raise InvalidTable(
            f"{path} was built for another {', '.join(differ)} "
            f"({', '.join(f'{k}={found.get(k)!r}' for k in differ)})"
        )
    if table.values.shape != table_shape(system, grid):
        raise InvalidTable(f"{path} holds values of shape {table.values.shape}")
    if not np.all(np.isfinite(table.values)):
        raise InvalidTable(f"{path} holds non-finite values")
    for name in ("displacement", "deviation"):
        if name not in table.arrays or len(table.arrays[name]) != table.values.size:
            raise InvalidTable(f"{path} lacks the per-node array {name!r}")
    return table


def table_path(
    system: KinematicSystem, metric, grid: TableGrid, directory: str | Path | None = None
) -> Path:
    """Cache file of the table of ``(system bodies, joint placements, grid, metric settings)``."""
    settings = _metric_settings(metric)
    placements = [system.model.jointPlacements[j].homogeneous for j in range(system.model.njoints)]
    key = cache_key(
        system.kind,
        *[b.shape.vertices for b in system.bodies],
        *[np.asarray(p) for p in placements],
        grid,
        settings,
        TABLE_FORMAT,
    )
    return cache_dir(directory) / "estimators" / f"{system.name}-{key}.npz"


def build_table(
    system: KinematicSystem,
    metric,
    grid: TableGrid,
    workers: int = 2,
    progress: bool = True,
    on_progress: Callable[[int, int], None] | None = None,
) -> GridTable:
    """Solve the geodesic of one node per symmetry orbit of the grid; fill lengths and paths.

    The table's ``arrays["displacement"]`` ``(nodes, nq)`` and ``arrays["deviation"]`` ``(nodes,
    M+1, nq)`` hold each node's geodesic in chart form (see :mod:`msv_planner.planning.relative`);
    ``info["built_for"]`` is :func:`table_metadata`. ``on_progress(done, total)`` is called as the
    solves finish (grid nodes, then the validation pairs).
    """
    started = time.perf_counter()
    angles, radii = periodic_axis(grid.angles), np.asarray(grid.radii, dtype=float)
    periodic = _periodic(system)
    axes = tuple(angles if p else radii for p in periodic)
    shape = tuple(len(a) for a in axes)
    roots, steps, copies = orbits(system, shape)
    table = GridTable(axes, periodic, np.zeros(shape))
    solve = _Solver(system, metric)
    bar = tqdm(total=len(roots), desc=f"d' table {system.name}", disable=not progress, leave=False)
    total = len(roots) + grid.validation_pairs
    done = [0]

    def advance(count: int) -> None:
        bar.update(count)
        done[0] += count
        if on_progress is not None:
            on_progress(done[0], total)

    solved = evaluate_points(
        solve,
        table.grid_points()[roots],
        workers=workers,
        progress=advance,
        chunk=16,
        batched=hasattr(metric, "geodesics"),
    )
    bar.close()
    values = np.zeros(table.values.size)
    paths = np.zeros((table.values.size, (solved.shape[1] - 1) // system.nq, system.nq))
    values[roots] = solved[:, 0]
    paths[roots] = solved[:, 1:].reshape(len(roots), -1, system.nq)
    for node, parent, path_map in steps:
        values[node], paths[node] = values[parent], path_map(paths[parent])
    for node, source in copies:
        values[node], paths[node] = values[source], paths[source]
    table.values = values.reshape(shape)
    displacement = paths[:, -1] - paths[:, 0]
    fraction = np.linspace(0.0, 1.0, paths.shape[1])[None, :, None]
    table.arrays = {
        "displacement": displacement,
        "deviation": paths - paths[:, :1] - fraction * displacement[:, None, :],
    }
    table.info = {"solves": len(roots), "build_time": time.perf_counter() - started}
    table.info.update(
        measure_error(system, metric, TableEstimator(system, table), grid, lambda: advance(1))
    )
    table.info["built_for"] = table_metadata(system, metric, grid)
    return table


class _Solver:
    """Grid points -> rows ``[d', geodesic path (chart) flattened]`` (inherited by forked workers):
    one point, or a chunk ``(k, dim)`` solved as one batch by metrics that have ``geodesics``."""

    def __init__(self, system: KinematicSystem, metric) -> None:
        self.system, self.metric = system, metric

    def __call__(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        if points.ndim == 1:
            return self(points[None])[0]
        pairs = [table_pair(self.system, point) for point in points]
        starts, goals = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
        if hasattr(self.metric, "geodesics"):
            results = self.metric.geodesics(starts, goals)
        else:
            results = [self.metric.geodesic(a, b) for a, b in zip(starts, goals)]
        return np.array([np.r_[r.length, r.path.ravel()] for r in results])


def measure_error(
    system: KinematicSystem, metric, estimator, grid: TableGrid, each: Callable[[], None] = None
) -> dict:
    """Median / 90th percentile of ``|estimate / d' - 1|`` over random pairs inside the grid."""
    rng = np.random.default_rng(12345)
    errors = []
    for _ in range(grid.validation_pairs):
        a, b = random_pair(system, rng, max(grid.radii))
        true = metric.geodesic(a, b).length
        errors.append(abs(float(estimator(a[None], b)[0]) / true - 1.0))
        if each is not None:
            each()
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
    if system.is_rigid_body and system.planar:  # SE(2): within the radial grid
        a[:2] = rng.uniform(-5, 5, size=2)
        r, phi = radius * np.sqrt(rng.uniform()), rng.uniform(-np.pi, np.pi)
        b[:2] = a[:2] + r * np.array([np.cos(phi), np.sin(phi)])
    return a, b
