"""The motion space a planner works in: sampling, distance, edge paths, nearest neighbours.

:class:`MotionSpace` wraps a system and one metric (MSV or Riemannian) behind the few operations
RRT needs (OMPL's ``StateSpace`` role); the planner never sees the metric. Edges are the metric's
geodesics (straight lines for the Riemannian metric), and lengths along them are measured in the
metric's own units: m^2 of swept area (m^3 in 3D) for MSV, chart units (m and rad) for Riemannian.

Steering ``"line"`` (the default where the estimator says so: MSV on spatial arms and SE(3)
bodies, see :class:`~msv_planner.planning.estimators.LineSweepEstimator`) replaces the solved
geodesic by the straight chart segment, still measured in the metric's units: under MSV an RRT
step is then a straight joint-space step of ``step_size`` m^3 of swept volume, not a geodesic,
because a segment costs about a thousandth of a solved UR5 geodesic (docs/measurements.md). A path
is thus a chain of straight steps whose swept volume is an upper bound of the sum of their d'.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from msv_planner.metric import Metric, make_metric
from msv_planner.metric.riemannian import coordinate_difference, straight_line
from msv_planner.planning.estimators import make_estimator
from msv_planner.planning.motion import interpolate_many
from msv_planner.planning.sampling import SAMPLERS, make_sampler
from msv_planner.systems import KinematicSystem

MEMO_SIZE = 16  # geodesics kept for reuse between the nearest-neighbour refine and the steer
LINE_STEP = 0.1  # rad (m for prismatic joints): largest coordinate change per step of a line edge
STEERINGS = ("geodesic", "line")
EDGE_DEVIATION = 0.03  # m, typical vertex stray of a tabulated step (75th percentile: 3.0 cm)
# nearest-neighbour branch and bound (NearestNeighbors._nearest_by_bounds): trees of at least
# BOUND_MIN_NODES nodes (below, the full scan is as fast), the nodes of least lower bound whose
# estimates set the bar, the bar's relative slack (the bound and the estimate round differently)
BOUND_MIN_NODES = 2000
BOUND_SEEDS = 8
BOUND_SLACK = 1e-9


#: Metric options used for planning. One initial guess per lift and one refined candidate: on the
#: arrowhead and the two-link arm this gave the same d' as 3 guesses and 2 refined (the IPOPT
#: defaults) on every sampled pair, at a third of the cost; Newton's defaults are the same.
PLANNING_METRIC_OPTIONS = {"msv": {"steps": 12, "perturbations": 0, "refine": 1}, "riemannian": {}}


def planning_metric(system: KinematicSystem, name: str) -> Metric:
    """The metric ``name`` ("msv" or "riemannian") of ``system`` with the planning options."""
    if name not in PLANNING_METRIC_OPTIONS:
        raise ValueError(
            f"unknown metric {name!r}: expected one of {sorted(PLANNING_METRIC_OPTIONS)}"
        )
    return make_metric(system, name, **PLANNING_METRIC_OPTIONS[name])


@dataclass
class Edge:
    """A motion from ``path[0]`` to ``path[-1]``.

    Attributes
    ----------
    path : ndarray, shape (K, nq)
        Configurations (user coordinates), continuous in circular coordinates.
    cumulative : ndarray, shape (K,)
        Metric length from ``path[0]`` to each row (metric units).
    reached : bool
        True when the edge ends at the requested target (up to 2 pi on circular coordinates).
    success : bool
        False when the geodesic solver did not converge (the path is still a valid motion).
    tabulated : bool
        True when the path is blended from the estimator's table rather than solved;
        :meth:`MotionSpace.solve_edge` solves it, warm-started from the blend.
    """

    path: np.ndarray
    cumulative: np.ndarray
    reached: bool = True
    success: bool = True
    tabulated: bool = False

    @property
    def length(self) -> float:
        """Metric length of the edge."""
        return float(self.cumulative[-1])


class MotionSpace:
    """Configurations of a system under one metric, as seen by a sampling-based planner.

    Parameters
    ----------
    system : KinematicSystem
    metric : SweptVolumeMetric or RiemannianMetric
        Any object with ``name``, ``dist(a, b)`` and ``geodesic(a, b) -> GeodesicResult``.
    lower, upper : array_like, shape (nq,)
        Sampling box in user coordinates (m, rad); infinite angle bounds mean ``[-pi, pi]``.
    estimator : callable, optional
        ``estimator(nodes (N, nq), q) -> (N,)`` estimates of ``dist(node, q)`` with an attribute
        ``relative_error``; default :func:`msv_planner.planning.estimators.make_estimator`.
    refine : int, optional
        Nearest-neighbour candidates re-ranked with true distances; default 0 when the estimator
        has a measured error (a table, or exact) and 5 when its error is unknown.
    tabulated_edges : bool
        Use the estimator's tabulated geodesics (``estimator.edge_path``) as edges when their
        exact swept volume is within ``edge_tolerance`` of the tabulated d'; otherwise, or when
        False, every edge is a geodesic solved by the metric.
    edge_tolerance : float
        Relative excess over the tabulated d' accepted for a tabulated edge.
    steering : {"geodesic", "line"}, optional
        "geodesic": edges are the metric's geodesics (tabulated or solved); "line": straight chart
        segments (angles the short way), in steps of at most :data:`LINE_STEP`, lengths still in the
        metric's units. Default: the estimator's ``steering`` attribute, else "geodesic".

    edge_deviation : float
        How far (m) a vertex of a tabulated edge may stray from the solved geodesic (see
        :data:`EDGE_DEVIATION`); planners solve a colliding tabulated edge only when it collides
        by less than this.
    solved_edges : bool
        Replace every tabulated edge by the metric's geodesic warm-started from it (the table
        gives the lift and the basin, the solver the exact geodesic; a few milliseconds each).
    build_tables : bool
        Without an ``estimator``, whether a missing d' table may be built here (minutes, with a
        warning first); False raises :class:`~msv_planner.planning.estimators.TableNotBuilt`.
    sampler : {"uniform", "metric_volume"}
        How :meth:`sample` draws: uniformly in the box, or with the density of the metric's
        volume (:mod:`msv_planner.planning.sampling`; the same as uniform for free bodies).

    Attributes
    ----------
    stats : dict
        Counts of edges taken from the table ("tabulated"), solved by the metric ("solved") and
        solved from a tabulated edge ("solved from table"); with steering "line", of the
        straight segments laid ("line").
    """

    def __init__(
        self,
        system: KinematicSystem,
        metric,
        lower=None,
        upper=None,
        estimator=None,
        refine: int | None = None,
        tabulated_edges: bool = True,
        edge_tolerance: float = 0.03,
        steering: str | None = None,
        edge_deviation: float = EDGE_DEVIATION,
        solved_edges: bool = False,
        build_tables: bool = True,
        sampler: str = "uniform",
    ) -> None:
        if sampler not in SAMPLERS:
            raise ValueError(f"unknown sampler {sampler!r}: expected one of {SAMPLERS}")
        self.sampler = sampler
        self._sampler = None  # built on the first sample
        if not edge_deviation >= 0:
            raise ValueError(f"edge_deviation must be >= 0 (m), got {edge_deviation}")
        self.edge_deviation = float(edge_deviation)
        self.solved_edges = bool(solved_edges)
        self.system = system
        self.metric = planning_metric(system, metric) if isinstance(metric, str) else metric
        self.metric = make_metric(system, self.metric)  # a metric of this system, or an error
        self.lower = system.lower if lower is None else np.asarray(lower, dtype=float)
        self.upper = system.upper if upper is None else np.asarray(upper, dtype=float)
        if estimator is None:
            estimator = make_estimator(system, self.metric, build=build_tables)
        self.estimator = estimator
        error = float(getattr(self.estimator, "relative_error", np.inf))
        if refine is None:
            refine = 5 if np.isinf(error) else 0
        self.refine = 0 if error == 0.0 else int(refine)
        self._memo: OrderedDict[bytes, Edge] = OrderedDict()
        self.tabulated_edges = bool(tabulated_edges) and hasattr(self.estimator, "edge_path")
        self.edge_tolerance = float(edge_tolerance)
        self.steering = steering or getattr(self.estimator, "steering", "geodesic")
        if self.steering not in STEERINGS:
            raise ValueError(f"unknown steering {self.steering!r}: expected one of {STEERINGS}")
        self.stats = {"line": 0}
        if self.steering != "line":
            self.stats = {"tabulated": 0, "solved": 0, "solved from table": 0}

    @property
    def metric_name(self) -> str:
        """Name of the metric (for reports only; the planner does not use it)."""
        return self.metric.name

    # ------------------------------------------------------------------ sampling and distances
    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A random configuration in the sampling box, drawn by :attr:`sampler`."""
        if self.sampler == "uniform":
            return self.system.random_configuration(rng, self.lower, self.upper)
        if self._sampler is None:
            self._sampler = make_sampler(
                self.sampler, self.system, self.metric, self.lower, self.upper
            )
        return self._sampler(rng)

    def distance(self, a: np.ndarray, b: np.ndarray) -> float:
        """The length of :meth:`edge` (tabulated, solved or a segment): what the planner steers
        along, so ranking and steering agree (equal to ``metric.dist`` for exact edges)."""
        return self.edge(a, b).length

    def estimate(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Fast estimates of ``distance(node, q)`` for each row of ``nodes`` ``(N, nq)``."""
        return self.estimator(np.atleast_2d(nodes), np.asarray(q, dtype=float))

    def estimate_lower_bounds(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray | None:
        """Lower bounds ``(N,)`` of :meth:`estimate`, cheaper than it (d' tables: from the first
        table coordinate alone), or None when the estimator has none."""
        bounds = getattr(self.estimator, "lower_bounds", None)
        if bounds is None:
            return None
        return bounds(np.atleast_2d(nodes), np.asarray(q, dtype=float))

    # ------------------------------------------------------------------ edges
    def edge(self, a: np.ndarray, b: np.ndarray) -> Edge:
        """The metric's geodesic (or, steering "line", the straight segment) from ``a`` to ``b``."""
        key = _key(a, b)
        if key in self._memo:
            self._memo.move_to_end(key)
            return self._memo[key]
        if self.steering == "line":
            edge = self._line_edge(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
            self.stats["line"] += 1
        else:
            edge = self._tabulated_edge(a, b) if self.tabulated_edges else None
            if edge is None:
                edge = self._geodesic_edge(self.metric.geodesic(a, b))
                self.stats["solved"] += 1
            elif self.solved_edges:
                edge = self._geodesic_edge(self.metric.geodesic(a, b, guess=edge.path))
                self.stats["solved from table"] += 1
            else:
                self.stats["tabulated"] += 1
        self._remember(key, edge)
        return edge

    def _remember(self, key: bytes, edge: Edge) -> None:
        self._memo[key] = edge
        self._memo.move_to_end(key)
        if len(self._memo) > MEMO_SIZE:
            self._memo.popitem(last=False)

    def _line_edge(self, a: np.ndarray, b: np.ndarray) -> Edge:
        """The straight chart segment from ``a`` to ``b`` (angles the short way)."""
        delta = coordinate_difference(self.system, a, b)
        steps = max(2, int(np.ceil(np.max(np.abs(delta), initial=0.0) / LINE_STEP)))
        path = straight_line(self.system, a, delta, steps)
        direct = ~self.system.circular
        path[-1, direct] = np.asarray(b, dtype=float)[direct]  # exactly b, not a + (b - a)
        return Edge(path, self.cumulative_length(path))

    def _tabulated_edge(self, a: np.ndarray, b: np.ndarray) -> Edge | None:
        found = self.estimator.edge_path(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        if found is None:
            return None
        path, estimate = found
        cumulative = self.cumulative_length(path)
        if cumulative[-1] > (1.0 + self.edge_tolerance) * estimate + 1e-6:
            return None
        return Edge(path, cumulative, tabulated=True)

    def solve_edge(self, a: np.ndarray, b: np.ndarray) -> Edge:
        """The metric's geodesic from ``a`` to ``b``, warm-started from the tabulated
        ``edge(a, b)`` (a few milliseconds), which it then replaces in the memo; ``edge(a, b)``
        itself when that is not tabulated. Planners call it when a tabulated motion collides by
        less than :attr:`edge_deviation`: the blend strays from the geodesic by up to a few
        centimetres where the corners of its table cell disagree, more than the play of a tight
        passage."""
        edge = self.edge(a, b)
        if not edge.tabulated:
            return edge
        solved = self._geodesic_edge(self.metric.geodesic(a, b, guess=edge.path))
        self.stats["solved from table"] += 1
        self._remember(_key(a, b), solved)
        return solved

    def clear(self) -> None:
        """Forget the memoised edges (planners call it at the start of each query, so a query does
        not depend on the edges solved for the ones before)."""
        self._memo.clear()

    def _geodesic_edge(self, result) -> Edge:
        return Edge(result.path, self.cumulative_length(result.path), True, bool(result.success))

    def steer(self, a: np.ndarray, b: np.ndarray, step: float) -> Edge:
        """From ``a`` toward ``b`` along the geodesic, for at most ``step`` metric units."""
        return self.truncate(self.edge(a, b), step)

    def truncate(self, edge: Edge, length: float) -> Edge:
        """The first ``length`` (metric units) of ``edge``; the edge itself if it is shorter.

        The cut falls inside one step of the path, on that step's Lie-group geodesic, at the
        fraction of the step's length that remains.
        """
        if length >= edge.length:
            return edge
        k = int(np.searchsorted(edge.cumulative, length, side="right")) - 1
        span = edge.cumulative[k + 1] - edge.cumulative[k]
        fraction = (length - edge.cumulative[k]) / span if span > 0 else 0.0
        end = interpolate_many(self.system, edge.path[k], edge.path[k + 1], [fraction])
        return Edge(
            np.vstack([edge.path[: k + 1], end]),
            np.append(edge.cumulative[: k + 1], length),
            reached=False,
            success=edge.success,
            tabulated=edge.tabulated,
        )

    def split(self, edge: Edge, length: float) -> list[Edge]:
        """Consecutive sub-edges of at most ``length`` each; the last keeps ``edge.reached``."""
        out, rest = [], edge
        while rest.length > length:
            head = self.truncate(rest, length)
            out.append(head)
            k = len(head.path) - 2  # rest.path[k] -> head.path[-1] is the cut step
            tail = np.vstack([head.path[-1], rest.path[k + 1 :]])
            cumulative = np.concatenate(([length], rest.cumulative[k + 1 :])) - length
            rest = Edge(tail, cumulative, edge.reached, edge.success, edge.tabulated)
        out.append(rest)
        return out

    def cumulative_length(self, path: np.ndarray) -> np.ndarray:
        """Metric length from ``path[0]`` to each row, ``(K,)``.

        MSV: per step the exact swept volume ``F(q_{k+1/2}, w_k)`` (midpoint rule, as the metric's
        own ``length``); Riemannian: the distance between consecutive rows (the chart norm,
        computed here at once for SE(2) and arms).
        """
        if len(path) < 2:
            return np.zeros(len(path))
        return np.concatenate(([0.0], np.cumsum(self.metric.step_lengths(path))))

    def nearest_neighbors(self, capacity: int = 1024) -> NearestNeighbors:
        """An empty nearest-neighbour index over this space."""
        return NearestNeighbors(self, capacity)


class Configurations:
    """Configurations in a growing array (doubled when full): a tree's or a roadmap's nodes."""

    def __init__(self, nq: int, capacity: int = 1024) -> None:
        self._nodes = np.empty((capacity, nq))
        self._size = 0

    def __len__(self) -> int:
        return self._size

    @property
    def nodes(self) -> np.ndarray:
        """The stored configurations, ``(N, nq)`` (a view)."""
        return self._nodes[: self._size]

    def add(self, q: np.ndarray) -> int:
        """Store ``q``; returns its index."""
        if self._size == len(self._nodes):
            self._nodes = np.concatenate([self._nodes, np.empty_like(self._nodes)])
        self._nodes[self._size] = q
        self._size += 1
        return self._size - 1


class NearestNeighbors(Configurations):
    """Tree nodes in a growing array; nearest by the space's estimator, optionally refined.

    When the estimator is inexact (``space.refine > 0``), the ``refine`` best estimated nodes whose
    estimate is within ``(1 + e) / (1 - e)`` of the best (``e`` the estimator's relative error) are
    re-ranked with true distances; the geodesics solved for that are reused by the steer.
    """

    def __init__(self, space: MotionSpace, capacity: int = 1024) -> None:
        super().__init__(space.system.nq, capacity)
        self.space = space

    def nearest(self, q: np.ndarray, exclude: np.ndarray | None = None) -> tuple[int, float]:
        """Index of the node nearest to ``q`` and its (estimated or true) distance; nodes where
        the boolean mask ``exclude`` ``(N,)`` is True are passed over (not all may be)."""
        if exclude is not None:
            exclude = np.asarray(exclude, dtype=bool)
            if exclude.shape != (self._size,) or exclude.all():
                raise ValueError(
                    f"exclude must be a boolean mask of the {self._size} nodes, not all True; "
                    f"got shape {exclude.shape}"
                )
        k = min(self.space.refine, self._size)
        if k <= 1:
            found = self._nearest_by_bounds(q, exclude)
            if found is not None:
                return found
        estimates = self.space.estimate(self.nodes, q)
        if exclude is not None:
            estimates = np.where(exclude, np.inf, estimates)
        best = int(np.argmin(estimates))
        if k <= 1:
            return best, float(estimates[best])
        error = min(self.space.estimator.relative_error, 0.9)
        bound = estimates[best] * (1 + error) / (1 - error) if np.isfinite(error) else np.inf
        candidates = np.argpartition(estimates, k - 1)[:k]
        kept = estimates[candidates]
        candidates = candidates[(kept <= bound) & np.isfinite(kept)]  # excluded nodes are inf
        if len(candidates) <= 1:
            return best, float(estimates[best])
        true = [self.space.distance(self.nodes[i], q) for i in candidates]
        i = int(np.argmin(true))
        return int(candidates[i]), float(true[i])

    def _nearest_by_bounds(
        self, q: np.ndarray, exclude: np.ndarray | None
    ) -> tuple[int, float] | None:
        """The node of least estimate, with the estimate read only where the space's lower
        bound does not rule a node out (branch and bound): the :data:`BOUND_SEEDS` nodes of
        least bound give an estimate ``best``, and only nodes whose bound is at most ``best``
        can beat it. The same node as the full scan for finite estimates (the first of least
        estimate: it is among the survivors, which keep their order). None without bounds or a
        finite ``best``."""
        if self._size < BOUND_MIN_NODES:
            return None
        bounds = self.space.estimate_lower_bounds(self.nodes, q)
        if bounds is None:
            return None
        if exclude is not None:
            bounds = np.where(exclude, np.inf, bounds)
        seeds = np.argpartition(bounds, BOUND_SEEDS - 1)[:BOUND_SEEDS]
        seeds = seeds[np.isfinite(bounds[seeds])]  # excluded seeds out
        if not len(seeds):
            return None
        best = float(np.min(self.space.estimate(self.nodes[seeds], q)))
        if not np.isfinite(best):
            return None
        # the bound and the estimate round differently: a hair of slack keeps ties
        survivors = np.flatnonzero(bounds <= best + BOUND_SLACK * abs(best))
        estimates = self.space.estimate(self.nodes[survivors], q)
        i = int(np.argmin(estimates))
        return int(survivors[i]), float(estimates[i])


def _key(a: np.ndarray, b: np.ndarray) -> bytes:
    """Memo key of the edge ``a -> b`` (exact bytes: the same request, not a nearby one)."""
    return np.concatenate((np.asarray(a, dtype=float), np.asarray(b, dtype=float))).tobytes()
