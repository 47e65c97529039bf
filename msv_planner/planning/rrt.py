"""RRT and RRT-Connect over a :class:`~msv_planner.planning.space.MotionSpace`.

The planner only calls the space (``sample``, ``steer``, ``edge``, ``split``, nearest
neighbours), the validity checker for states (``explain(q)``) and a
:class:`~msv_planner.planning.validator.MotionValidator` for edges, so the same code plans with the
MSV metric or with the Riemannian one. The validator owns edge checking, near-miss repair of
tabulated edges included.
As OMPL's ``solve(ptc)``, :meth:`RRT.solve` returns a report whose status says how it ended; only
misuse (a bad start or goal) raises ``ValueError``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from msv_planner.metric import path_swept_volume
from msv_planner.planning.query import Planner, PlanQuery
from msv_planner.planning.space import MotionSpace
from msv_planner.planning.validator import MotionValidator, ValidityChecker


class PlanStatus(StrEnum):
    """How a planning query ended."""

    EXACT = "exact"  # a path from start to goal was found
    TIMEOUT = "timeout"  # time limit reached, no path found
    NODE_LIMIT = "node_limit"  # node limit reached, no path found
    CANCELLED = "cancelled"  # should_stop() returned True


@dataclass
class Tree:
    """An explored tree, for plotting: ``edges[i]`` is the motion ``nodes[parents[i]] -> nodes[i]``."""

    nodes: np.ndarray
    parents: np.ndarray
    edges: list[np.ndarray]


@dataclass
class PlanReport:
    """Outcome of :meth:`RRT.solve`.

    Attributes
    ----------
    status : PlanStatus
    nodes : int
        Nodes in the tree(s), start and goal included.
    iterations : int
        Samples drawn.
    planning_time : float
        Wall time (s).
    path : ndarray, shape (N, nq), or None
        The motion from start to goal (user coordinates, continuous; it ends at the goal up to
        2 pi on circular coordinates), None when no path was found.
    swept_volume : float
        ``path_swept_volume`` of the path (m^2 for planar systems), NaN without a path.
    best_distance_to_goal : float
        Estimated metric distance from the closest start-tree node to the goal.
    trees : list of Tree
        The start tree (and the goal tree for RRT-Connect).
    raw_swept_volume : float
        ``path_swept_volume`` of the path as the planner found it, before a
        :class:`~msv_planner.planning.simplify.PathSimplifier` shortened it (equal to
        ``swept_volume`` when none did), NaN without a path.
    shortcuts : int
        Shortcuts the simplifier took (see :func:`msv_planner.planning.simplify.shortcut`).
    shortcut_time : float
        Wall time (s) spent shortcutting, included in ``planning_time``.
    motions : list of ndarray, or None
        The path as the edge motions it joins (each ends where the next starts), None without a
        path: what a simplifier shortens.
    history : list of (float, float)
        Anytime planners (RRT*): ``(elapsed s, length of the best path)`` at each improvement,
        metric units (under MSV the swept volume); empty for the others.
    """

    status: PlanStatus
    nodes: int
    iterations: int
    planning_time: float
    path: np.ndarray | None
    swept_volume: float
    best_distance_to_goal: float
    trees: list[Tree] = field(default_factory=list)
    metric: str = ""
    raw_swept_volume: float = float("nan")
    shortcuts: int = 0
    shortcut_time: float = 0.0
    motions: list[np.ndarray] | None = None
    history: list[tuple[float, float]] = field(default_factory=list)

    @property
    def solved(self) -> bool:
        """True when a path was found."""
        return self.status is PlanStatus.EXACT

    @property
    def message(self) -> str:
        """A one-line human summary."""
        if self.solved:
            return f"path found: {self.nodes} nodes, {self.planning_time:.2f} s"
        return f"no path found ({self.status.value}) after {self.nodes} nodes, {self.planning_time:.2f} s"


class _GrowingTree:
    """Nodes, parents and edge motions, with the space's nearest-neighbour index."""

    def __init__(self, space: MotionSpace, root: np.ndarray) -> None:
        self.index = space.nearest_neighbors()
        self.parents: list[int] = []
        self.edges: list[np.ndarray] = []
        self.goal_tried: list[bool] = []  # this node has stepped (or tried to) toward the goal
        self.add(root, -1, root[None])

    def add(self, q: np.ndarray, parent: int, path: np.ndarray) -> int:
        self.parents.append(parent)
        self.edges.append(path)
        self.goal_tried.append(False)
        return self.index.add(q)

    def node(self, i: int) -> np.ndarray:
        return self.index.nodes[i]

    def path_to(self, i: int) -> list[np.ndarray]:
        """Edge motions from the root to node ``i``, in order."""
        return edges_to(self.parents, self.edges, i)

    def frozen(self) -> Tree:
        return Tree(self.index.nodes.copy(), np.array(self.parents), list(self.edges))


def edges_to(parents: list[int], edges: list[np.ndarray], i: int) -> list[np.ndarray]:
    """The edge motions from the root (parent -1) of a tree to its node ``i``, in order."""
    out = []
    while parents[i] >= 0:
        out.append(edges[i])
        i = parents[i]
    return out[::-1]


def found_path_report(
    space: MotionSpace,
    motions: list[np.ndarray] | None,
    goal: np.ndarray,
    clock: _Clock,
    sizes: tuple[int, int],
    progress: float,
    status: PlanStatus,
    trees: list,
    **fields,
) -> PlanReport:
    """The :class:`PlanReport` of a search that found ``motions`` (None: no path), told to the
    clock's progress callback a last time as ``(nodes, progress)``: the joined path, its swept
    volume (also ``raw_swept_volume``), ``(nodes, iterations) = sizes``, how it ended
    (``status``), the searched ``trees``, the clock's elapsed time and ``best_distance_to_goal``
    0 (NaN without a path); ``fields`` give the rest (``history``, ...)."""
    path, swept = None, float("nan")
    if motions is not None:
        path = join_motions(space.system.circular, motions, goal)
        swept = float(path_swept_volume(space.system, path))
    fields.setdefault("best_distance_to_goal", 0.0 if path is not None else float("nan"))
    nodes, iterations = sizes
    report = PlanReport(
        path=path,
        swept_volume=swept,
        raw_swept_volume=swept,
        motions=motions,
        metric=space.metric_name,
        nodes=nodes,
        iterations=iterations,
        planning_time=clock.elapsed(),
        status=status,
        trees=trees,
        **fields,
    )
    clock.report(nodes, progress, force=True)
    return report


@dataclass(eq=False)
class TreePlanner(Planner):
    """What RRT and RRT* share: a space, a checker, its motion validator, and extensions of at most
    ``step_size`` (metric units) that aim at the goal with probability ``goal_bias``. A dataclass:
    each planner adds its options as fields, checked in ``__post_init__``."""

    space: MotionSpace
    checker: ValidityChecker
    step_size: float
    goal_bias: float = 0.05

    def __post_init__(self) -> None:
        if not self.step_size > 0:
            raise ValueError(f"step_size must be positive (metric units), got {self.step_size}")
        if not 0.0 <= self.goal_bias <= 1.0:
            raise ValueError(f"goal_bias must be in [0, 1], got {self.goal_bias}")
        self.step_size = float(self.step_size)
        self.goal_bias = float(self.goal_bias)
        self.validator = MotionValidator(self.space, self.checker)


@dataclass(eq=False)
class RRT(TreePlanner):
    """Rapidly-exploring random tree (optionally RRT-Connect) with metric-unit steps.

    Parameters
    ----------
    space : MotionSpace
    checker : ValidityChecker
        ``explain(q) -> str | None`` (why ``q`` is invalid), ``motion_valid(path) -> bool`` and
        ``motion_valid_within(path, tolerance) -> bool`` (obstacles shrunk by ``tolerance`` m).
    step_size : float
        Longest edge, in the metric's units (m^2 of swept area for MSV on planar systems).
    goal_bias : float
        Probability of sampling the goal (RRT only).
    connect : bool
        RRT-Connect: grow a tree from each end and greedily connect them.
    goal_memory : bool
        RRT only: steer each goal sample from the nearest node that has not stepped toward the
        goal yet. A node's step toward the goal is the same every time, so once taken or refused
        (it collided) a retry can only add a duplicate node or collide again. False is the textbook
        RRT, which always steers from the nearest node.
    """

    connect: bool = False
    goal_memory: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        self.connect = bool(self.connect)
        self.goal_memory = bool(self.goal_memory)

    def plan(self, query: PlanQuery) -> PlanReport:
        """Plan from ``query.start`` to ``query.goal``; ``max_nodes`` bounds the nodes of both
        trees, ``progress``'s third value is the best estimated distance to the goal."""
        start, goal = checked_endpoints(self.space.system, self.checker, query.start, query.goal)
        self.space.clear()  # a query never reuses edges solved for an earlier one
        self._clock = _Clock.of(query)
        self._rng = np.random.default_rng(query.seed)
        self._goal = goal
        trees = [_GrowingTree(self.space, start)]
        self._start_tree = trees[0]
        if self.connect:
            trees.append(_GrowingTree(self.space, goal))
        self._best = float(self.space.estimate(start[None], goal)[0])
        motions, status, iterations = None, None, 0
        while status is None:
            status = self._clock.check(self._size(trees), self._best)
            if status is not None:
                break
            iterations += 1
            if self.connect:
                motions, status = self._connect_iteration(trees, iterations)
            else:
                motions, status = self._rrt_iteration(trees[0])
        return self._report(status, trees, iterations, motions)

    # ------------------------------------------------------------------ iterations
    def _rrt_iteration(self, tree: _GrowingTree):
        to_goal = self._rng.random() < self.goal_bias
        tried = np.array(tree.goal_tried) if to_goal and self.goal_memory else None
        if tried is not None and tried.all():
            to_goal, tried = False, None  # every node has stepped toward the goal: explore instead
        target = self._goal if to_goal else self.space.sample(self._rng)
        new, reached = self._extend(tree, target, tried)
        if new is not None and to_goal and reached:
            return tree.path_to(new), PlanStatus.EXACT
        return None, None

    def _connect_iteration(self, trees: list[_GrowingTree], iterations: int):
        grow, other = (trees[0], trees[1]) if iterations % 2 else (trees[1], trees[0])
        new, _ = self._extend(grow, self.space.sample(self._rng))
        if new is None:
            return None, None
        target = grow.node(new)
        i, _ = other.index.nearest(target)
        pieces = self.space.split(self.space.edge(other.node(i), target), self.step_size)
        solved = False  # a colliding tabulated connection is solved once, from where it stopped
        while pieces:
            piece = pieces.pop(0)
            status = self._clock.check(self._size(trees), self._best)
            if status is not None:
                return None, status
            if not self.validator.valid(piece):
                edge = None if solved else self.validator.repaired(other.node(i), target, piece)
                if edge is None:
                    return None, None
                pieces, solved = self.space.split(edge, self.step_size), True
                continue
            i = other.add(piece.path[-1], i, piece.path)
            self._track(other, i)
        # Connected: node `new` of `grow` and node `i` of `other` are the same configuration.
        a, b = (new, i) if grow is trees[0] else (i, new)
        backward = [motion[::-1] for motion in trees[1].path_to(b)[::-1]]
        return trees[0].path_to(a) + backward, PlanStatus.EXACT

    def _extend(
        self, tree: _GrowingTree, target: np.ndarray, tried: np.ndarray | None = None
    ) -> tuple[int | None, bool]:
        """Steer from the nearest node toward ``target``: (new node index or None, reached).

        With a ``tried`` mask (goal memory; ``target`` is the goal) the nearest node not in it
        is used and marked as tried."""
        i, _ = tree.index.nearest(target, tried)
        if tried is not None:
            tree.goal_tried[i] = True
        step = self.space.steer(tree.node(i), target, self.step_size)
        if len(step.path) < 2:
            return None, step.reached
        valid = self.validator.valid_step(tree.node(i), target, step, self.step_size)
        if valid is None:
            return None, step.reached
        step = valid
        new = tree.add(step.path[-1], i, step.path)
        self._track(tree, new)
        return new, step.reached

    def _track(self, tree: _GrowingTree, new: int) -> None:
        """Keep the best estimated distance from the start tree to the goal."""
        if tree is self._start_tree:
            distance = float(self.space.estimate(tree.node(new)[None], self._goal)[0])
            self._best = min(self._best, distance)

    # ------------------------------------------------------------------ bookkeeping
    @staticmethod
    def _size(trees: list[_GrowingTree]) -> int:
        return sum(len(t.index) for t in trees)

    def _report(self, status, trees, iterations, motions) -> PlanReport:
        if motions is not None:
            self._best = 0.0
        return found_path_report(
            self.space,
            motions,
            self._goal,
            self._clock,
            (self._size(trees), iterations),
            self._best,
            status,
            [t.frozen() for t in trees],
            best_distance_to_goal=self._best,
        )


def checked_endpoints(system, checker, start, goal) -> tuple[np.ndarray, np.ndarray]:
    """``start`` and ``goal`` as validated configurations; ValueError naming the end and why the
    checker refuses it (every planner's misuse check)."""
    ends = []
    for name, q in (("start", start), ("goal", goal)):
        q = system.validate_configuration(q, name)
        reason = checker.explain(q)
        if reason is not None:
            raise ValueError(f"{name} {q.tolist()} {reason}")
        ends.append(q)
    return ends[0], ends[1]


def join_motions(circular: np.ndarray, motions: list[np.ndarray], goal: np.ndarray) -> np.ndarray:
    """Concatenate edge motions into one path (``goal`` alone when there are none); circular
    coordinates of each motion are shifted by multiples of 2 pi so that it starts where the
    previous one ended."""
    if not motions:
        return np.asarray(goal, dtype=float)[None].copy()
    out = [motions[0]]
    for motion in motions[1:]:
        shift = np.where(circular, out[-1][-1] - motion[0], 0.0)
        out.append(motion[1:] + 2 * np.pi * np.round(shift / (2 * np.pi)))
    return np.vstack(out)


class _Clock:
    """Limits, cancellation and throttled progress callbacks of one query."""

    def __init__(self, time_limit, max_nodes, should_stop, progress, period) -> None:
        if not time_limit > 0 or int(max_nodes) < 1:
            raise ValueError(
                f"time_limit and max_nodes must be positive: {time_limit}, {max_nodes}"
            )
        self.started = time.perf_counter()
        self.time_limit, self.max_nodes = float(time_limit), int(max_nodes)
        self.should_stop, self.progress, self.period = should_stop, progress, period
        self.last_report = -np.inf

    @classmethod
    def of(cls, query: PlanQuery, max_nodes: int | None = None) -> _Clock:
        """The clock of ``query`` (started now); ``max_nodes`` overrides the query's."""
        nodes = query.max_nodes if max_nodes is None else max_nodes
        return cls(
            query.time_limit, nodes, query.should_stop, query.progress, query.progress_period
        )

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def expired(self) -> bool:
        """True once cancelled or past the time limit."""
        cancelled = self.should_stop is not None and self.should_stop()
        return cancelled or self.elapsed() >= self.time_limit

    def check(self, nodes: int, best: float) -> PlanStatus | None:
        self.report(nodes, best)
        if self.should_stop is not None and self.should_stop():
            return PlanStatus.CANCELLED
        if self.elapsed() >= self.time_limit:
            return PlanStatus.TIMEOUT
        if nodes >= self.max_nodes:
            return PlanStatus.NODE_LIMIT
        return None

    def report(self, nodes: int, best: float, force: bool = False) -> None:
        now = self.elapsed()
        if self.progress is not None and (force or now - self.last_report >= self.period):
            self.last_report = now
            self.progress(nodes, now, best)
