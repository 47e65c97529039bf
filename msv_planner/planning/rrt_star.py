"""RRT*: asymptotically optimal planning with the metric's edge length as the cost.

Karaman and Frazzoli's RRT* (k-nearest form, as OMPL's ``RRTstar`` by default): each new node
is connected to the neighbour that reaches it most cheaply and then offered as a cheaper parent to
its neighbours (rewiring). The cost of a node is the length, *in the metric's units*, of the
tree's path to it, the sum of its edges' lengths: under the MSV metric the swept volume of that
path, so RRT* looks for the path that sweeps least. ``k = ceil(k_rrt log n)`` with ``k_rrt =
rewire_factor * e (1 + 1/d)`` and ``d`` the dimension of the configuration space, enough for
asymptotic optimality.

Anytime: the search runs to the time or node limit even after the goal is reached and returns
the best path found so far; the progress callback's third value is the best path's cost once
there is one (the estimated distance to the goal before).

Warm start (``warm_start=True``, the default): RRT* alone needs many nodes before its first
solution, each node costing ``k`` edge evaluations, so the query first runs RRT-Connect (and its
shortcutting) for a feasible path, inserts that path's waypoints into the tree as a chain, and
spends the rest of the budget rewiring and growing around it. The result is never worse than the
warm start's path: the chain stays in the tree until cheaper parents replace its edges. As every
planner it returns the tree's path as found; the caller shortens it
(:class:`~msv_planner.planning.simplify.SimplifiedPlanner`, what ``Scene.planner(...,
shortcut_attempts=n)`` builds, keeps the last tenth of the time for that, as OMPL's simplifier
runs after RRT*). As :class:`~msv_planner.planning.rrt.RRT`
it only calls the space, the state checker and a
:class:`~msv_planner.planning.validator.MotionValidator`, so it never knows which metric it uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from msv_planner.planning.query import PlanQuery
from msv_planner.planning.rrt import (
    RRT,
    PlanReport,
    PlanStatus,
    Tree,
    TreePlanner,
    _Clock,
    checked_endpoints,
    edges_to,
    found_path_report,
)
from msv_planner.planning.simplify import PathSimplifier, SimplifiedPlanner
from msv_planner.planning.space import MotionSpace


@dataclass(eq=False, kw_only=True)
class RRTStar(TreePlanner):
    """RRT* over a :class:`~msv_planner.planning.space.MotionSpace`.

    Parameters
    ----------
    space, checker : MotionSpace, ValidityChecker
        As for :class:`~msv_planner.planning.rrt.RRT`.
    step_size : float
        Longest extension, in the metric's units.
    goal_bias : float
        Probability of steering toward the goal.
    rewire_factor : float
        Scales ``k_rrt`` (OMPL's ``rewire_factor``, default 1.1).
    warm_start : bool
        Start from an RRT-Connect solution (see the module docstring).
    shortcut_attempts : int
        Shortcut attempts on the warm start's RRT-Connect path (0: the tree's path as found).

    The report's ``history`` is the anytime curve: ``(elapsed s, cost of the best path)`` at each
    improvement (metric units; under MSV the swept volume).
    """

    anytime = True
    rewire_factor: float = 1.1
    warm_start: bool = True
    shortcut_attempts: int = 100

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.rewire_factor >= 1.0:
            raise ValueError(f"rewire_factor must be >= 1, got {self.rewire_factor}")
        self.warm_start = bool(self.warm_start)
        self.warm_simplifier = PathSimplifier(self.space, self.checker, self.shortcut_attempts)
        dimension = self.space.system.nv
        self.k_rrt = self.rewire_factor * math.e * (1.0 + 1.0 / dimension)

    def plan(self, query: PlanQuery) -> PlanReport:
        """Grow the tree until a limit and return the cheapest path to the goal found (anytime).

        The status is ``exact`` when a path was found, else how the search ended.
        """
        system = self.space.system
        start, goal = checked_endpoints(system, self.checker, query.start, query.goal)
        clock = _Clock.of(query)
        rng = np.random.default_rng(query.seed)
        self.space.clear()  # a query never reuses edges solved for an earlier one
        initial = self._warm_path(query, clock) if self.warm_start else None
        tree = _CostTree(self.space, start)
        history: list[tuple[float, float]] = []  # (elapsed s, best path cost) improvements
        if initial:
            tree.add_chain(initial, self.space)
            history.append((clock.elapsed(), tree.best_goal_cost()))
        best_estimate = float(self.space.estimate(start[None], goal)[0])
        iterations, status = 0, None
        while status is None:
            best = tree.best_goal_cost()
            status = clock.check(len(tree), best if np.isfinite(best) else best_estimate)
            if status is not None:
                break
            iterations += 1
            target = goal if rng.random() < self.goal_bias else self.space.sample(rng)
            new = self._extend(tree, target, goal)
            if tree.best_goal_cost() < (history[-1][1] if history else np.inf):
                history.append((clock.elapsed(), tree.best_goal_cost()))
            if new is not None and not tree.reaches_goal[new]:
                estimate = float(self.space.estimate(tree.nodes[new][None], goal)[0])
                best_estimate = min(best_estimate, estimate)
        if tree.goal_nodes:
            status = PlanStatus.EXACT
        return self._report(tree, status, iterations, clock, goal, history)

    def _warm_path(self, query: PlanQuery, clock: _Clock) -> list[np.ndarray] | None:
        """RRT-Connect's shortcut path for ``query`` in what is left of its time (its motions),
        or None when it found none. It reports progress as RRT does (distance to the goal)."""
        connect = RRT(self.space, self.checker, self.step_size, connect=True)
        remaining = clock.time_limit - clock.elapsed()
        if remaining <= 0:
            return None
        warm = SimplifiedPlanner(connect, self.warm_simplifier)
        report = warm.plan(replace(query, time_limit=remaining))
        return report.motions if report.solved else None

    # ------------------------------------------------------------------ one iteration
    def _extend(self, tree: _CostTree, target: np.ndarray, goal: np.ndarray) -> int | None:
        """Steer from the nearest node toward ``target``; connect the new node through its cheapest
        valid neighbour and rewire the neighbours through it. Returns its index or None."""
        nearest, _ = tree.index.nearest(target)
        step = self.space.steer(tree.nodes[nearest], target, self.step_size)
        if len(step.path) < 2:
            return None
        step = self.validator.valid_step(tree.nodes[nearest], target, step, self.step_size)
        if step is None:
            return None
        q = step.path[-1]
        neighbours, estimates = tree.neighbours(q, self._k(len(tree)))
        # the estimate bounds an edge's length within its relative error: edges that cannot beat
        # the current choice are never built nor checked (the lazy part of the search)
        slack = 1.0 - min(self.space.estimator.relative_error, 0.9)
        parent, edge, cost = nearest, step, tree.cost[nearest] + step.length
        candidates = sorted(
            (tree.cost[i] + estimate, i, estimate)
            for i, estimate in zip(neighbours, estimates)
            if i != nearest
        )
        for _, i, estimate in candidates:  # in order of estimated cost through them
            if tree.cost[i] + slack * estimate >= cost:
                continue  # cannot beat the current choice
            candidate = self.space.edge(tree.nodes[i], q)
            total = tree.cost[i] + candidate.length
            if len(candidate.path) >= 2 and total < cost and self.validator.valid(candidate):
                parent, edge, cost = i, candidate, total
        reached = bool(step.reached and np.array_equal(target, goal))
        new = tree.add(q, parent, edge.path, cost, reached)
        for i, estimate in zip(neighbours, estimates):  # rewire through the new node
            if i == parent or cost + slack * estimate >= tree.cost[i]:
                continue
            candidate = self.space.edge(q, tree.nodes[i])
            if len(candidate.path) < 2 or cost + candidate.length >= tree.cost[i] - 1e-12:
                continue
            if self.validator.valid(candidate):
                tree.reparent(i, new, candidate.path, cost + candidate.length)
        return new

    def _k(self, size: int) -> int:
        return max(1, math.ceil(self.k_rrt * math.log(size + 1)))

    # ------------------------------------------------------------------ bookkeeping
    def _report(self, tree, status, iterations, clock, goal, history) -> PlanReport:
        motions, best_cost = None, tree.best_goal_cost()
        if tree.goal_nodes:
            motions = tree.path_to(min(tree.goal_nodes, key=lambda i: tree.cost[i]))
        cost = best_cost if status is PlanStatus.EXACT else np.nan  # the progress told last
        sizes, trees = (len(tree), iterations), [tree.frozen()]
        report = found_path_report(self.space, motions, goal, clock, sizes, cost, status, trees)
        report.history = history
        return report


class _CostTree:
    """Nodes with parents, children, edge motions and path costs (metric units)."""

    def __init__(self, space: MotionSpace, root: np.ndarray) -> None:
        self.space = space
        self.index = space.nearest_neighbors()
        self.parents: list[int] = []
        self.children: list[list[int]] = []
        self.edges: list[np.ndarray] = []
        self.cost: list[float] = []
        self.reaches_goal: list[bool] = []
        self.goal_nodes: list[int] = []
        self.add(root, -1, root[None], 0.0, False)

    def __len__(self) -> int:
        return len(self.index)

    @property
    def nodes(self) -> np.ndarray:
        return self.index.nodes

    def add(self, q: np.ndarray, parent: int, path: np.ndarray, cost: float, goal: bool) -> int:
        self.parents.append(parent)
        self.children.append([])
        self.edges.append(path)
        self.cost.append(float(cost))
        self.reaches_goal.append(goal)
        new = self.index.add(q)
        if parent >= 0:
            self.children[parent].append(new)
        if goal:
            self.goal_nodes.append(new)
        return new

    def add_chain(self, motions: list[np.ndarray], space: MotionSpace) -> None:
        """Append a path from the root (its motions, the last ending at the goal) as a chain of
        nodes, each motion the edge to its end, costs accumulated in the metric's units."""
        parent = 0
        for k, motion in enumerate(motions):
            cost = self.cost[parent] + float(space.cumulative_length(motion)[-1])
            parent = self.add(motion[-1], parent, motion, cost, k == len(motions) - 1)

    def neighbours(self, q: np.ndarray, k: int) -> tuple[list[int], list[float]]:
        """The ``k`` nodes nearest to ``q`` by the space's estimate, nearest first, and their
        estimates (metric units)."""
        estimates = self.space.estimate(self.nodes, q)
        k = min(k, len(estimates))
        nearest = np.argpartition(estimates, k - 1)[:k]
        nearest = nearest[np.argsort(estimates[nearest], kind="stable")]
        return [int(i) for i in nearest], [float(estimates[i]) for i in nearest]

    def reparent(self, node: int, parent: int, path: np.ndarray, cost: float) -> None:
        """Make ``parent`` the parent of ``node`` (through ``path``) and update the costs below."""
        self.children[self.parents[node]].remove(node)
        self.parents[node] = parent
        self.children[parent].append(node)
        self.edges[node] = path
        change = cost - self.cost[node]
        stack = [node]
        while stack:
            i = stack.pop()
            self.cost[i] += change
            stack.extend(self.children[i])

    def best_goal_cost(self) -> float:
        return min((self.cost[i] for i in self.goal_nodes), default=float("inf"))

    def path_to(self, i: int) -> list[np.ndarray]:
        return edges_to(self.parents, self.edges, i)

    def frozen(self) -> Tree:
        return Tree(self.nodes.copy(), np.array(self.parents), list(self.edges))
