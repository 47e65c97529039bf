"""PRM: a multi-query roadmap under the space's metric, with lazy collision checking.

Kavraki et al.'s probabilistic roadmap, in Bohlin and Kavraki's *lazy* form: vertices are
sampled by the space (``space.sample``, so the space's sampler decides their density) and checked
when sampled; each new vertex is joined to its ``k`` nearest vertices by ``space.estimate``, but
these edges are neither built nor checked. A query joins its start and goal the same way and
searches the roadmap (Dijkstra); only the edges on the shortest path found are built
(``space.edge``) and collision-checked (through the
:class:`~msv_planner.planning.validator.MotionValidator`, near-miss repair of tabulated edges
included), alternately from both ends. An invalid edge is dropped and the search repeated; when
every edge of the shortest path is built and valid, that path is returned. When the start and the
goal are not connected, the roadmap grows by ``batch`` vertices and the search starts again.

Edge cost is the length of the built edge, ``space.edge(a, b).length``, in the metric's units
(the swept volume under MSV). An edge not yet built is weighed by ``(1 - e)`` times its estimate
(``e`` the estimator's relative error, at most 0.9; 0 for exact estimators), a lower bound of its
length whenever the estimator is within its error, so the returned path is the roadmap's shortest
under that condition. The estimate to the goal is not admissible in general (tables and line
sweeps can overestimate d'), hence Dijkstra and not A*.

The roadmap persists in the planner across queries: a second query on the same scene only joins
its start and goal (a few edges) and searches, reusing every edge already built and checked.
:meth:`PRM.invalidate` drops it; callers must call it when the scene changes (the planner cannot
see obstacles move). It is dropped automatically when ``space`` or ``checker`` is replaced by
another object.
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from msv_planner.planning.query import Planner, PlanQuery
from msv_planner.planning.rrt import (
    PlanReport,
    PlanStatus,
    Tree,
    _Clock,
    checked_endpoints,
    found_path_report,
)
from msv_planner.planning.space import Configurations, MotionSpace
from msv_planner.planning.validator import MotionValidator, ValidityChecker

UNKNOWN, VALID, INVALID = 0, 1, -1  # states of a roadmap edge
MIN_WEIGHT = 1e-12  # csgraph drops zero weights: a zero-length edge is weighed this much


class Roadmap:
    """Vertices (valid configurations) and undirected edges ``a -- b`` stored as the motion
    ``a -> b``; an edge is UNKNOWN (weighed by its scaled estimate, not built), VALID (built,
    checked, weighed by its length) or INVALID (dropped from searches)."""

    def __init__(self, nq: int) -> None:
        self.vertices = Configurations(nq, capacity=256)
        self.a: list[int] = []
        self.b: list[int] = []
        self.weight: list[float] = []
        self.state: list[int] = []
        self.motions: dict[int, np.ndarray] = {}  # edge id -> motion nodes[a] -> nodes[b]
        self._ids: dict[tuple[int, int], int] = {}

    def __len__(self) -> int:
        return len(self.vertices)

    @property
    def nodes(self) -> np.ndarray:
        """The vertices, ``(N, nq)`` (a view)."""
        return self.vertices.nodes

    @property
    def edge_count(self) -> int:
        """Edges not known to be invalid."""
        return sum(1 for s in self.state if s != INVALID)

    def find(self, q: np.ndarray) -> int | None:
        """Index of a vertex equal to ``q``, or None."""
        hits = np.flatnonzero(np.all(self.nodes == q, axis=1))
        return int(hits[0]) if len(hits) else None

    def add_vertex(self, q: np.ndarray) -> int:
        """Store vertex ``q``; returns its index."""
        return self.vertices.add(q)

    def add_edge(self, a: int, b: int, weight: float) -> None:
        key = (min(a, b), max(a, b))
        if a == b or key in self._ids:
            return
        self._ids[key] = len(self.a)
        self.a.append(a)
        self.b.append(b)
        self.weight.append(max(float(weight), MIN_WEIGHT))
        self.state.append(UNKNOWN)

    def edge_id(self, i: int, j: int) -> int:
        return self._ids[(min(i, j), max(i, j))]

    def shortest_path(self, source: int, target: int) -> tuple[list[int], np.ndarray] | None:
        """Vertices of the shortest path ``source -> target`` over edges not INVALID, and the
        predecessor array of the search; None when ``target`` is not reachable."""
        state = np.asarray(self.state, dtype=int)
        keep = state != INVALID
        a, b = np.asarray(self.a, dtype=int)[keep], np.asarray(self.b, dtype=int)[keep]
        w = np.asarray(self.weight, dtype=float)[keep]
        graph = coo_matrix((w, (a, b)), shape=(len(self), len(self))).tocsr()
        _, predecessors = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
        if target != source and predecessors[target] < 0:
            return None
        vertices = [target]
        while vertices[-1] != source:
            vertices.append(int(predecessors[vertices[-1]]))
        return vertices[::-1], predecessors

    def motion(self, i: int, j: int) -> np.ndarray:
        """The built motion from vertex ``i`` to vertex ``j`` (an edge that is VALID)."""
        e = self.edge_id(i, j)
        path = self.motions[e]
        return path if self.a[e] == i else path[::-1]


class PRM(Planner):
    """Lazy probabilistic roadmap over a :class:`~msv_planner.planning.space.MotionSpace`.

    Parameters
    ----------
    space, checker : MotionSpace, ValidityChecker
        As for :class:`~msv_planner.planning.rrt.RRT`; the checker's ``valid_many(qs)`` is used
        when present.
    k : int
        Nearest vertices (by ``space.estimate``) each new vertex is joined to (OMPL's PRM
        default: 10).
    batch : int
        Vertices sampled (valid ones kept) each time a query finds start and goal disconnected.
    max_edge : float, optional
        Neighbours whose estimated distance exceeds this (metric units) are not joined; default
        no bound.

    Attributes
    ----------
    stats : dict
        Cumulative counts since the roadmap was built: ``samples`` (drawn), ``vertices`` (valid
        samples kept, plus starts and goals), ``edges built`` (``space.edge`` calls, each followed by
        a collision check), ``edges invalid``, ``searches`` (Dijkstra runs).
    query_stats : dict
        The same counts for the last query alone.
    """

    def __init__(
        self,
        space: MotionSpace,
        checker: ValidityChecker,
        k: int = 10,
        batch: int = 100,
        max_edge: float | None = None,
    ) -> None:
        if isinstance(k, bool) or int(k) != k or k < 1:
            raise ValueError(f"k must be an integer >= 1 (neighbours per vertex), got {k!r}")
        if isinstance(batch, bool) or int(batch) != batch or batch < 1:
            raise ValueError(f"batch must be an integer >= 1 (samples per growth), got {batch!r}")
        if max_edge is not None and not max_edge > 0:
            raise ValueError(f"max_edge must be positive (metric units) or None, got {max_edge!r}")
        self.space = space
        self.checker = checker
        self.k = int(k)
        self.batch = int(batch)
        self.max_edge = None if max_edge is None else float(max_edge)
        self._roadmap: Roadmap | None = None
        self._built_for: tuple | None = None
        self.stats = _zero_stats()
        self.query_stats = _zero_stats()

    @property
    def roadmap(self) -> Roadmap | None:
        """The current roadmap, None before the first query or after :meth:`invalidate`."""
        built = self._built_for
        if built is not None and (built[0] is not self.space or built[1] is not self.checker):
            self.invalidate()
        return self._roadmap

    def invalidate(self) -> None:
        """Drop the roadmap (call it when the scene changes); the next query builds a new one."""
        self._roadmap, self._built_for = None, None
        self.stats = _zero_stats()

    def plan(self, query: PlanQuery) -> PlanReport:
        """Plan from ``query.start`` to ``query.goal`` on the roadmap, growing it when they are
        disconnected.

        ``max_nodes`` bounds the roadmap's vertices (start and goal included; a roadmap kept from
        earlier queries counts). ``seed`` seeds this query's samples (deterministic for a given
        roadmap and seed, up to the limits). ``progress``'s ``best`` is the estimated start-goal
        distance until a path is found, then its length. Returns a
        :class:`~msv_planner.planning.rrt.PlanReport` whose ``trees`` holds the search tree of the
        last Dijkstra run over the roadmap.
        """
        start, goal = checked_endpoints(self.space.system, self.checker, query.start, query.goal)
        max_nodes = query.max_nodes
        if isinstance(max_nodes, bool) or int(max_nodes) != max_nodes or max_nodes < 1:
            raise ValueError(f"max_nodes must be an integer >= 1, got {max_nodes!r}")
        clock = _Clock.of(query, max_nodes=sys.maxsize)  # the roadmap's size is checked here
        self.space.clear()
        self.validator = MotionValidator(self.space, self.checker)
        roadmap = self.roadmap
        if roadmap is None:
            roadmap = self._roadmap = Roadmap(self.space.system.nq)
            self._built_for = (self.space, self.checker)
        self.query_stats = _zero_stats()
        rng = np.random.default_rng(query.seed)
        best = float(self.space.estimate(start[None], goal)[0])
        s, g = self._insert(roadmap, start), self._insert(roadmap, goal)
        status, vertices, predecessors, iterations = None, None, None, 0
        while status is None:
            status = clock.check(len(roadmap), best)
            if status is not None:
                break
            found, status, predecessors = self._lazy_search(roadmap, s, g, clock, best)
            if found is not None:
                vertices, status = found, PlanStatus.EXACT
            elif status is None:
                if len(roadmap) >= max_nodes:
                    status = PlanStatus.NODE_LIMIT
                else:
                    status, drawn = self._grow(roadmap, rng, clock, max_nodes, best)
                    iterations += drawn
        return self._report(roadmap, status, iterations, clock, vertices, predecessors, s, goal)

    # ------------------------------------------------------------------ roadmap construction
    def _insert(self, roadmap: Roadmap, q: np.ndarray) -> int:
        """Add ``q`` (valid) as a vertex joined to its ``k`` nearest; an existing equal vertex
        is reused."""
        found = roadmap.find(q) if len(roadmap) else None
        if found is not None:
            return found
        n = len(roadmap)
        if n:
            estimates = self.space.estimate(roadmap.nodes, q)
        roadmap_index = roadmap.add_vertex(q)
        self._count("vertices")
        if n:
            self._join(roadmap, roadmap_index, estimates)
        return roadmap_index

    def _join(self, roadmap: Roadmap, new: int, estimates: np.ndarray) -> None:
        k = min(self.k, len(estimates))
        nearest = np.argpartition(estimates, k - 1)[:k]
        slack = 1.0 - min(float(getattr(self.space.estimator, "relative_error", 0.0)), 0.9)
        for i in nearest:
            estimate = float(estimates[i])
            if not np.isfinite(estimate) or (
                self.max_edge is not None and estimate > self.max_edge
            ):
                continue
            roadmap.add_edge(int(i), new, slack * estimate)

    def _grow(self, roadmap: Roadmap, rng, clock, max_nodes: int, best: float):
        """Sample up to ``batch`` configurations, keep the valid ones as vertices."""
        drawn = 0
        valid_many = getattr(self.checker, "valid_many", None)
        while drawn < self.batch and len(roadmap) < max_nodes:
            status = clock.check(len(roadmap), best)
            if status is not None:
                return status, drawn
            count = min(self.batch - drawn, 16)
            samples = np.array([self.space.sample(rng) for _ in range(count)])
            drawn += count
            self._count("samples", count)
            if valid_many is not None:
                ok = np.asarray(valid_many(samples), dtype=bool)
            else:
                ok = np.array([self.checker.explain(q) is None for q in samples])
            for q in samples[ok]:
                if len(roadmap) >= max_nodes:
                    break
                self._insert(roadmap, q)
        return None, drawn

    # ------------------------------------------------------------------ lazy search
    def _lazy_search(self, roadmap: Roadmap, s: int, g: int, clock, best: float):
        """(vertices of a checked shortest path or None, status or None, predecessors)."""
        predecessors = None
        while True:
            status = clock.check(len(roadmap), best)
            if status is not None:
                return None, status, predecessors
            self._count("searches")
            found = roadmap.shortest_path(s, g)
            if found is None:
                return None, None, predecessors
            vertices, predecessors = found
            ids = [roadmap.edge_id(i, j) for i, j in zip(vertices[:-1], vertices[1:])]
            unknown = [e for e in ids if roadmap.state[e] == UNKNOWN]
            if not unknown:
                return vertices, None, predecessors
            for e in _from_both_ends(unknown):
                status = clock.check(len(roadmap), best)
                if status is not None:
                    return None, status, predecessors
                if not self._evaluate(roadmap, e):
                    break  # search again without it

    def _evaluate(self, roadmap: Roadmap, e: int) -> bool:
        """Build and check edge ``e``; VALID with its length as weight, or INVALID."""
        a, b = roadmap.nodes[roadmap.a[e]], roadmap.nodes[roadmap.b[e]]
        edge = self.space.edge(a, b)
        self._count("edges built")
        valid = len(edge.path) >= 2 and self.validator.valid(edge)
        if not valid and len(edge.path) >= 2:
            repaired = self.validator.repaired(a, b, edge)
            if repaired is not None and self.validator.valid(repaired):
                edge, valid = repaired, True
        if not valid:
            roadmap.state[e] = INVALID
            self._count("edges invalid")
            return False
        roadmap.state[e] = VALID
        roadmap.weight[e] = max(edge.length, MIN_WEIGHT)
        roadmap.motions[e] = edge.path
        return True

    # ------------------------------------------------------------------ bookkeeping
    def _count(self, key: str, n: int = 1) -> None:
        self.stats[key] += n
        self.query_stats[key] += n

    def _report(self, roadmap, status, iterations, clock, vertices, predecessors, s, goal):
        motions = None
        if vertices is not None:
            motions = [roadmap.motion(i, j) for i, j in zip(vertices[:-1], vertices[1:])]
        length = sum(roadmap.weight[roadmap.edge_id(i, j)] for i, j in _pairs(vertices))
        cost = length if status is PlanStatus.EXACT else np.nan  # the progress told last
        sizes, trees = (len(roadmap), iterations), [_search_tree(roadmap, predecessors, s)]
        return found_path_report(self.space, motions, goal, clock, sizes, cost, status, trees)


def _zero_stats() -> dict[str, int]:
    return {"samples": 0, "vertices": 0, "edges built": 0, "edges invalid": 0, "searches": 0}


def _pairs(vertices):
    return [] if vertices is None else list(zip(vertices[:-1], vertices[1:]))


def _from_both_ends(items: list) -> list:
    """``[x0, x-1, x1, x-2, ...]``: Lazy PRM checks a path's edges from both ends inward."""
    out, lo, hi = [], 0, len(items) - 1
    while lo <= hi:
        out.append(items[lo])
        if hi != lo:
            out.append(items[hi])
        lo, hi = lo + 1, hi - 1
    return out


def _search_tree(roadmap: Roadmap, predecessors, root: int) -> Tree:
    """The roadmap's vertices with the last search's predecessors as parents (-1: the root and
    vertices it did not reach); built motions where known, else the bare segment."""
    nodes = roadmap.nodes.copy()
    parents = np.full(len(nodes), -1, dtype=int)
    if predecessors is not None:
        parents[: len(predecessors)] = np.where(predecessors < 0, -1, predecessors)
    parents[root] = -1
    edges = []
    for i, p in enumerate(parents):
        if p < 0:
            edges.append(nodes[i][None])
            continue
        e = roadmap.edge_id(int(p), i)
        edges.append(roadmap.motion(int(p), i) if e in roadmap.motions else nodes[[p, i]])
    return Tree(nodes, parents, edges)
