"""The minimum swept-volume metric: geodesics and the distance d' (section III-A of the paper).

``d'(a, b)`` is the least flux-based swept volume of a path from ``a`` to ``b``. It is computed as the
minimum, over *lifts* of the goal (winding choices of each circular coordinate) and over initial
guesses, of the exact action of a solution of the eliminated multiple-shooting problem.

Two solvers (``solver=``):

- ``"newton"`` (default): the batched damped-Newton solver of :mod:`msv_planner.metric.newton`
  (block-tridiagonal Hessian, compiled C), with the structured guesses of
  :mod:`msv_planner.metric.guesses` (heading bumps, turnpikes, folded arms) besides the straight line
  and random perturbations. Every (lift, guess) candidate of every pair of a batch is screened on
  a coarse problem (``NEWTON_SCREENING_STEPS``, planar arms ``NEWTON_ARM_SCREENING_STEPS``)
  with the first, strongly smoothed continuation stage (3D systems: the first two), in two calls:
  each pair's most promising lift first, then the lifts whose lower bound its best action does not
  rule out; then
  the best candidate *of each lift* and the ``refine`` best overall are resampled to M and solved
  through the continuation down to ``eps = 1e-3 s_ref``, and those within ``REFINE_MARGIN`` of
  their pair's best on down to ``eps = 1e-6 s_ref`` (no smoothing floor), each of those sharp
  stages started from the two before it extrapolated in eps (the driver's predictor).
- ``"ipopt"``: the reference backend (``shooting.py``, ``shooting_se3.py``), described below.

Defaults and why:
- ``steps = 20``: a few milliseconds per rigid geodesic; rigid d' settles by M = 20, arm path
  actions converge like O(h^1.5) (docs/measurements.md), so
  ``steps="auto"`` doubles M until d' moves by less than 0.1 %.
- continuation (IPOPT: ``eps = (1e-1, 1e-2, 1e-3) x s_ref``, ``reg = (1e-2, 1e-4, 0)``; Newton:
  down to ``1e-6 s_ref``, :data:`NEWTON_REFINE`): G is piecewise linear on large cones of twists,
  so the smoothed problem is solved first with a strong smoothing and a small Riemannian
  regulariser and then sharpened; ``s_ref`` is the mean normal speed of the boundary along the
  straight line, so the smoothing is relative to the problem's own scale.
- lifts: for each circular coordinate (SE(2) theta, continuous joints) the short way and the long
  way round, 2^k lifts for k circular coordinates; bounded revolute joints (UR5: +-2 pi) are
  intervals with a single lift, since q + 2 pi is another joint state. Newton, planar systems:
  a lift whose turning lower bound (:func:`bounds.turning_rates`) exceeds the pair's best
  straight-line action is not screened, and one that exceeds its best screened action is not
  refined (exact: such a lift cannot hold the geodesic). IPOPT: every (lift, guess)
  pair is screened by the first continuation stage on a coarse problem (``SCREENING_STEPS``); only
  the ``refine`` best are resampled to M and solved in full. With more than ``MAX_SCREENED_LIFTS``
  lifts (an arm of 4+ continuous joints) only those whose straight line sweeps least are
  screened: a heuristic, unlike the exhaustive search of the planar systems here.
- rigid bodies use left invariance: the problem solved is always ``e -> a^-1 b``. SE(3) bodies use
  the chart ``[p, rotation vector]`` of ``shooting_se3.py``; their two lifts are the rotation turned
  the short way and the long way (``|r| -> 2 pi - |r|`` about the opposite axis).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from msv_planner.metric import shooting_se3
from msv_planner.metric.action import GeodesicResult, path_swept_volume, step_swept_volumes
from msv_planner.metric.bounds import lower_bound, turning_rates
from msv_planner.metric.charts import shooting_chart
from msv_planner.metric.guesses import initial_guesses
from msv_planner.metric.riemannian import (
    _check_steps,
    _pairs,
    coordinate_difference,
    end_at_goal,
    straight_line,
)
from msv_planner.metric.shooting import CONVERGED, ShootingProblem
from msv_planner.systems import KinematicSystem

SMOOTHING_SCHEDULE = ((1e-1, 1e-2), (1e-2, 1e-4), (1e-3, 0.0))  # (eps / s_ref, reg)
MAX_SCREENED_LIFTS = 8  # more lifts than this are pre-ranked by their straight line's sweep
SCREENING_STEPS = 6  # M of the coarse problem on which every (lift, guess) pair is screened
WARM_START_STAGES = 2  # continuation stages run from a supplied guess (the sharper ones)
SOLVERS = ("newton", "ipopt")
# Newton continuation stages: (eps / s_ref, reg, max iterations, tolerance on the Newton decrement / J)
# screening ranks candidates: for planar systems one strongly smoothed stage is enough (a second
# one changed no d' on the bench pairs and cost a third of the time); 3D systems keep two (with
# one, 3 of 12 rod3d pairs ended 0.3-3.7 % higher; docs/measurements.md)
NEWTON_SCREEN = ((1e-1, 1e-2, 15, 1e-5),)
NEWTON_SPATIAL_SCREEN = ((1e-1, 1e-2, 30, 1e-6), (1e-2, 1e-4, 30, 1e-6))
NEWTON_REFINE = (
    (1e-2, 1e-4, 60, 1e-6),
    (1e-3, 0.0, 150, 1e-7),  # long valleys of the nearly non-smooth problem (rod3d)
    # the sharp stages may need hundreds of iterations in a long valley; a converged problem stops
    # long before (with 60 and 80, 4 of 150 rod translations and 5 of 20 rod3d pairs stopped
    # 0.1-0.3 % above their optimum, flagged not converged; with these 2 and 0, same mean time)
    (1e-4, 0.0, 200, 1e-8),
    # 1e-4 -> 1e-5 -> 1e-6 in two steps: 7.6 + 7.8 iterations against 19.2 in one (rod; triple
    # pendulum 11.0 against 12.6; rod3d 46 against 44), the same actions (docs/measurements.md)
    (1e-5, 0.0, 300, 1e-9),
    (1e-6, 0.0, 400, 1e-10),
)
NEWTON_WARM = NEWTON_REFINE[1:]
# the action minimised from each pair's best energy minimiser (its smoothing the sharpest stage's;
# slow: the action hardly changes as nodes slide along the path, which is what it adjusts)
NEWTON_POLISH = ((1e-6, 0.0, 300, 1e-10),)  # (polish=True; 40 iterations at the median)
# after the first REFINE_SPLIT refinement stages (smoothing down to 1e-3 s_ref, actions within a
# fraction of a per cent of their final values) only candidates within REFINE_MARGIN of their
# pair's best go on through the sharper stages
# (measured: final / after-split actions >= 0.992 on rod3d, >= 0.9988 on the planar systems)
REFINE_SPLIT = 2
REFINE_MARGIN = 1.02  # from a supplied guess (or a coarser M of steps="auto")
NEWTON_SCREENING_STEPS = 8  # free bodies
NEWTON_ARM_SCREENING_STEPS = 12  # planar arms: at M = 8 a straight line can fall into another
# basin than at M = 20; 3D arms keep 8 (docs/measurements.md)
# refine a lift when its best screened action is within this factor of the best: every lift (a
# finite margin left translation triplets flagged not converged; docs/measurements.md)
LIFT_MARGIN = np.inf
# arms: a lift (the goal's joints turned by multiples of 2 pi) whose best screened action is over
# this factor of the pair's best is not refined; on 400 random triple-pendulum pairs no d' changed
# and geodesics were 1.2x faster (docs/measurements.md)
ARM_LIFT_MARGIN = 1.25
# a lift whose turning lower bound exceeds an action already found, times this, is skipped (the
# slack covers the Gauss-Legendre error of arm actions, well under 0.1 %)
LIFT_SLACK = 1.02
ACTION_FLOOR = 1e-100  # m^2 or m^3: below it a solver action is the smoothing of |.| (1e-150)
AUTO_STEPS = (10, 20, 40, 80, 160)  # M tried in turn by steps="auto"
AUTO_TOLERANCE = 1e-3  # steps="auto" stops when d' changes by less than this (relative)


class SweptVolumeMetric:
    """Minimum swept-volume (Finsler) metric of a system: ``norm``, ``dist``, ``geodesic``.

    Parameters
    ----------
    system : KinematicSystem
    steps : int
        Default number M of shooting steps.
    perturbations : int, optional
        Random perturbed initial guesses per lift, besides the straight line (and, for Newton, the
        structured guesses). Default: 0 for Newton (3D arms: 2), 2 for IPOPT.
    refine : int, optional
        How many of a pair's best screened candidates go through the full continuation (Newton:
        besides the best of each lift). Default: 1 for Newton, 2 for IPOPT.
    seed : int
        Seed of the perturbations (results are deterministic).
    solver : {"newton", "ipopt"}
        The batched Newton solver (default) or the IPOPT reference backend.
    polish : bool
        Newton: after the energy, minimise each geodesic's action itself at its M
        (:data:`NEWTON_POLISH`), so that d' at a fixed M is the least action of an M-step path, not
        that of the equally spaced energy minimiser (arms 0.07-0.13 % lower at the median, up to
        0.5 % at M = 20; rigid bodies 0.003 %; about 1.4x the time). Off by default.
    """

    name = "msv"

    def __init__(
        self,
        system: KinematicSystem,
        steps: int = 20,
        perturbations: int | None = None,
        refine: int | None = None,
        seed: int = 0,
        solver: str = "newton",
        polish: bool = False,
    ) -> None:
        if solver not in SOLVERS:
            raise ValueError(f"unknown solver {solver!r}: expected one of {', '.join(SOLVERS)}")
        self.solver = solver
        newton = solver == "newton"
        if polish and not newton:
            raise ValueError("polish=True needs solver='newton' (the IPOPT backend has no polish)")
        if perturbations is None:  # 3D arms: two random guesses (UR5: +0.70 % -> -0.005 % max
            # excess over IPOPT on 10 bench pairs, 1.1x the time; docs/measurements.md)
            spatial_arm = not system.planar and not system.is_rigid_body
            perturbations = 2 if (not newton or spatial_arm) else 0
        refine = (1 if newton else 2) if refine is None else refine
        self.system = system
        self.steps = _check_steps(steps)
        self.perturbations = int(perturbations)
        self.refine = max(1, int(refine))
        self.seed = seed
        self.polish = bool(polish)
        self.chart = shooting_chart(system)
        problem_class = ShootingProblem
        if system.is_rigid_body and not system.planar:
            problem_class = shooting_se3.SE3ShootingProblem
        elif not system.planar:  # 3D arms: the scaled problem (planar arms unchanged)
            problem_class = shooting_se3.SpatialArmShootingProblem
        self._problem = lru_cache(maxsize=8)(lambda m: problem_class(system, m))
        self._boundary = sum(_boundary_measure(b.shape) for b in system.bodies)

    def norm(self, q: np.ndarray, v: np.ndarray) -> float:
        """``F(q, v)``, the local swept-volume rate."""
        return self.system.swept_volume_rate(q, v)

    def step_lengths(self, path: np.ndarray) -> np.ndarray:
        """The swept volume of each step of a path ``(K, nq)`` (:func:`action.step_swept_volumes`)."""
        return step_swept_volumes(self.system, path)

    def length(self, path: np.ndarray) -> float:
        """The swept volume of a discrete path: its action (:func:`action.path_swept_volume`)."""
        return path_swept_volume(self.system, path)

    def dist(self, a: np.ndarray, b: np.ndarray) -> float:
        """``d'(a, b)``; raises RuntimeError when the solver converged for no initial guess."""
        result = self.geodesic(a, b)
        if not result.success:
            raise RuntimeError(f"geodesic solver did not converge: {result.status}")
        return result.length

    def dist_many(self, starts: np.ndarray, goals: np.ndarray, steps=None) -> np.ndarray:
        """``d'`` of each pair ``(starts[i], goals[i])`` ``(N, nq)``, ``(N,)``; NaN where the solver
        did not converge. One batched solve (Newton); a single row broadcasts."""
        results = self.geodesics(starts, goals, steps=steps)
        return np.array([r.length if r.success else np.nan for r in results])

    def geodesics(self, starts: np.ndarray, goals: np.ndarray, steps=None) -> list[GeodesicResult]:
        """:meth:`geodesic` of each pair ``(starts[i], goals[i])`` ``(N, nq)``, solved as one batch."""
        starts, goals = _pairs(self.system, starts, goals)
        if not self._newton_usable():
            return [self.geodesic(a, b, steps=steps) for a, b in zip(starts, goals)]
        if steps == "auto":
            return [self.geodesic(a, b, steps="auto") for a, b in zip(starts, goals)]
        steps = self.steps if steps is None else _check_steps(steps)
        return self._newton_geodesics(starts, goals, steps)

    def geodesic(
        self,
        a: np.ndarray,
        b: np.ndarray,
        steps: int | str | None = None,
        guess: np.ndarray | None = None,
    ) -> GeodesicResult:
        """The minimum swept-volume geodesic from ``a`` to ``b`` (see the module docstring).

        ``guess`` ``(K, nq)``, optional: a path from ``a`` to ``b`` (user coordinates, continuous,
        ending at ``b`` up to 2 pi; e.g. a tabulated geodesic). The screening of lifts and initial
        guesses is then skipped: the guess keeps its lift, is resampled to M steps and goes
        through the last :data:`WARM_START_STAGES` continuation stages only (planar systems and
        arms; a few milliseconds on the arrowhead against tens for a full solve).

        ``steps="auto"`` (Newton): M = 10, 20, 40, ... (:data:`AUTO_STEPS`), each warm-started
        from the previous path, until d' changes by less than :data:`AUTO_TOLERANCE` (relative).
        """
        if self._newton_usable():
            a = self.system.validate_configuration(a, "start")
            b = self.system.validate_configuration(b, "goal")
            if steps == "auto":
                return self._auto_steps(a, b, guess)
            steps = self.steps if steps is None else _check_steps(steps)
            if guess is not None:
                return self._newton_warm(a, b, steps, guess)
            return self._newton_geodesics(a[None], b[None], steps)[0]
        if steps == "auto":
            raise ValueError('steps="auto" needs the Newton solver')
        system = self.system
        a = system.validate_configuration(a, "start")
        b = system.validate_configuration(b, "goal")
        steps = self.steps if steps is None else _check_steps(steps)
        started = time.perf_counter()
        start_chart, goal_chart = self.chart.endpoints(a, b)
        problem = self._problem(steps)
        screen = self._problem(min(SCREENING_STEPS, steps))
        if guess is None:
            candidates = self._screened(start_chart, goal_chart, screen)
            schedule, refine = SMOOTHING_SCHEDULE, self.refine
        else:
            candidates = [self._warm_start(a, start_chart, goal_chart, guess, screen.steps)]
            schedule, refine = SMOOTHING_SCHEDULE[-WARM_START_STAGES:], 1
        for candidate in candidates[:refine]:
            path = _resample(candidate.path, steps)
            for eps, reg in schedule:
                path, candidate.status, more = problem.solve(
                    start_chart, candidate.goal, path, eps * candidate.scale, reg
                )
                candidate.iterations += more
            candidate.path, candidate.action = path, self._action(path)
        refined = [c for c in candidates[:refine] if c.status in CONVERGED]
        best = min(refined or candidates[:refine], key=lambda c: c.action)
        path = self.chart.to_configurations(a, best.path, b)
        lift = end_at_goal(system, path, b)
        length = path_swept_volume(system, path)
        return GeodesicResult(
            path=path,
            length=length,
            success=bool(refined),
            status=best.status,
            lift=lift,
            iterations=int(sum(c.iterations for c in candidates)),
            solve_time=time.perf_counter() - started,
            initial_guess=best.name,
            candidates=[(c.name, float(c.action)) for c in candidates],
            bounds=self._bounds(a, b, steps),
        )

    def _bounds(self, a: np.ndarray, b: np.ndarray, steps: int):
        """The lazy (lower, upper) bounds of a result: unions of placements, the straight line."""

        def compute() -> tuple[float, float]:
            line = straight_line(self.system, a, coordinate_difference(self.system, a, b), steps)
            return lower_bound(self.system, a, b), path_swept_volume(self.system, line)

        return compute

    # ------------------------------------------------------------------ the Newton solver
    def _newton_usable(self) -> bool:
        """True when the Newton solver is selected and compiled; if it cannot be compiled (no C
        compiler, an unwritable cache and temporary folder), the metric falls back to the IPOPT
        backend with one warning instead of failing every geodesic."""
        if self.solver != "newton":
            return False
        try:
            self._newton  # noqa: B018 - compiles or loads it once
        except RuntimeError as error:
            logging.getLogger(__name__).warning(
                "%s; using the IPOPT solver instead%s", error, " (no polish)" if self.polish else ""
            )
            self.solver = "ipopt"
            return False
        return True

    @cached_property
    def _newton(self):
        from msv_planner.metric.newton import NewtonSolver

        return NewtonSolver(self.system)

    def _newton_geodesics(
        self, starts: np.ndarray, goals: np.ndarray, steps: int
    ) -> list[GeodesicResult]:
        """Screen every (pair, lift, guess) at once, refine each lift's best at M, at once."""
        started = time.perf_counter()
        coarse = min(
            NEWTON_ARM_SCREENING_STEPS
            if self.system.planar and not self.system.is_rigid_body
            else NEWTON_SCREENING_STEPS,
            steps,
        )
        pairs, lifts = [], []
        for i, (a, b) in enumerate(zip(starts, goals)):
            start, goal = self.chart.endpoints(a, b)
            pairs.append((a, b, start))
            lifts.extend((i, li, lifted) for li, lifted in enumerate(self.chart.lifts(start, goal)))
        lines = self.chart.lines(
            np.array([pairs[i][2] for i, _, _ in lifts]), np.array([g for _, _, g in lifts]), coarse
        )
        line_actions = self._chart_actions(lines)
        floors = self._lift_floors(lifts, pairs)
        lifts, line_actions = self._hopeful_lifts(lifts, line_actions, floors)
        speeds = self._reference_speeds(line_actions, coarse)
        lifts, speeds = self._fewest_lifts(lifts, speeds)
        screen, owners = [], []  # owners: (pair, lift index, guess name, lifted goal, s_ref)
        previous, rng = -1, None  # rng: only with random perturbations (114 us to seed one)
        for (i, li, lifted), scale in zip(lifts, speeds):
            if i != previous and self.perturbations:  # the same random perturbations for every
                rng = np.random.default_rng(self.seed)  # pair (batch-invariant)
                previous = i
            for name, path in initial_guesses(
                self.system, pairs[i][2], lifted, coarse, self.perturbations, rng
            ):
                screen.append(path)
                owners.append((i, li, name, lifted, scale))
        lift_floors = np.array([floors[o[0], o[1]] for o in owners])
        first = _most_promising_lifts(lifts, speeds)  # s_ref is the line's action, scaled
        kept, paths, iters, actions = self._screen(
            np.array(screen), owners, lift_floors, [(o[0], o[1]) in first for o in owners]
        )
        owners, lift_floors = [owners[k] for k in kept], lift_floors[kept]
        scales = np.array([o[4] for o in owners])
        margin = LIFT_MARGIN if self.system.is_rigid_body else ARM_LIFT_MARGIN
        chosen = _refined_candidates(owners, actions, self.refine, margin, lift_floors)
        fine = _resample(paths[chosen], steps)
        refined_pairs = [owners[c][0] for c in chosen]
        fine, converged, more, fine_actions = self._refine(fine, scales[chosen], refined_pairs)
        if self.polish:
            fine, fine_actions, polished = self._polish(
                fine, scales[chosen], fine_actions, refined_pairs
            )
            more += polished
        elapsed = (time.perf_counter() - started) / len(pairs)
        screened_by_pair: list[list[int]] = [[] for _ in pairs]
        for k, owner in enumerate(owners):
            screened_by_pair[owner[0]].append(k)
        refined_by_pair: list[list[int]] = [[] for _ in pairs]
        for k, c in enumerate(chosen):
            refined_by_pair[owners[c][0]].append(k)
        results = []
        for i, (a, b, _) in enumerate(pairs):
            mine = refined_by_pair[i]
            # the least action of any refined candidate: every path is valid and its length
            # exact, so a better unconverged path beats a worse stationary one
            best = min(mine, key=lambda k: fine_actions[k])
            screened = screened_by_pair[i]
            results.append(
                self._newton_result(
                    a,
                    b,
                    fine[best],
                    float(fine_actions[best]),
                    any(converged[k] for k in mine),
                    owners[chosen[best]][2],
                    steps,
                    int(iters[screened].sum() + more[mine].sum()),
                    elapsed,
                    [(owners[k][2], float(actions[k])) for k in screened],
                )
            )
        return results

    def _screen(
        self, screen: np.ndarray, owners: list, floors: np.ndarray, first: list[bool]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Screen candidates ``screen (C, K, n)`` in two rounds: the ``first`` ones (every guess of
        each pair's most promising lift), then the others whose lift's lower bound (``floors``)
        does not exceed, up to :data:`LIFT_SLACK`, the least action of their pair's first round:
        a lift above it cannot hold the geodesic (exact pruning, as :meth:`_hopeful_lifts`, with a
        lower bar; each problem is solved on its own, so the kept ones come out bit for bit as in
        one round). Returns ``(kept, paths, iterations, actions)`` of the kept candidates, in
        their original order."""
        scales = np.array([o[4] for o in owners])
        stages = NEWTON_SCREEN if self.system.planar else NEWTON_SPATIAL_SCREEN
        first = np.asarray(first, dtype=bool)
        pair_of = np.array([o[0] for o in owners])
        if not floors.any():  # no lower bounds (3D): nothing to prune, one round
            first[:] = True
        paths = np.empty_like(screen)
        iters = np.zeros(len(screen), dtype=int)
        actions = np.full(len(screen), np.inf)

        def solve(chosen: np.ndarray) -> None:
            if len(chosen):
                solved, _, more, _ = self._newton.solve(
                    screen[chosen], scales[chosen], stages, screening=True
                )
                paths[chosen], iters[chosen] = solved, more
                actions[chosen] = self._chart_actions(solved)

        solve(np.flatnonzero(first))
        best = np.full(pair_of.max() + 1, np.inf)
        np.minimum.at(best, pair_of, actions)
        second = np.flatnonzero(~first & (floors <= LIFT_SLACK * best[pair_of]))
        solve(second)
        kept = np.sort(np.concatenate([np.flatnonzero(first), second]))
        return kept, paths[kept], iters[kept], actions[kept]

    def _refine(self, paths: np.ndarray, scales: np.ndarray, pair_of: list[int]):
        """The refinement continuation of candidates ``paths (R, M+1, n)`` of pairs ``pair_of``:
        every candidate through the first :data:`REFINE_SPLIT` stages, then only those within
        :data:`REFINE_MARGIN` of their pair's best action through the sharper ones (the others
        keep their paths and count as not converged). Returns ``(paths, converged, iterations,
        actions)``."""
        smooth = NEWTON_REFINE[:REFINE_SPLIT]
        paths, converged, iterations, _ = self._newton.solve(paths, scales, smooth)
        actions = self._chart_actions(paths)
        pair_of = np.asarray(pair_of)
        best = np.full(pair_of.max() + 1, np.inf)
        np.minimum.at(best, pair_of, actions)
        going = np.flatnonzero(actions <= REFINE_MARGIN * best[pair_of])
        sharp, done, more, _ = self._newton.solve(
            paths[going],
            scales[going],
            NEWTON_REFINE[REFINE_SPLIT:],
            prior=smooth[-1][:2] if smooth else None,  # the split's stage: the predictor's history
        )
        paths[going], iterations[going] = sharp, iterations[going] + more
        converged[:] = False
        converged[going] = done
        actions[going] = self._chart_actions(sharp)
        return paths, converged, iterations, actions

    def _polish(
        self, paths: np.ndarray, scales: np.ndarray, actions: np.ndarray, pair_of: list[int]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Lower each pair's best path's action at its M: the energy minimiser has equal step
        sweeps, and an M-step path that spaces them unequally (nodes gathered where the geodesic
        turns) can sweep less; :data:`NEWTON_POLISH` minimises the action itself from it (kept
        only where lower: the result's ``success`` stays that of the energy continuation, and its
        length is the exact action of the path returned). Returns ``(paths, actions,
        iterations)``."""
        iterations = np.zeros(len(paths), dtype=int)
        pair_of = np.asarray(pair_of)
        best: dict[int, int] = {}
        for k in np.argsort(actions, kind="stable"):
            best.setdefault(int(pair_of[k]), int(k))
        going = np.array(sorted(k for k in best.values() if actions[k] > 0), dtype=int)
        if len(going):
            solved, _, more, _ = self._newton.solve(
                paths[going], scales[going], NEWTON_POLISH, action=True
            )
            new = self._chart_actions(solved)
            iterations[going] = more
            better = new < actions[going]
            paths[going[better]] = solved[better]
            actions[going[better]] = new[better]
        return paths, actions, iterations

    def _newton_warm(self, a: np.ndarray, b: np.ndarray, steps: int, guess) -> GeodesicResult:
        """A geodesic from a supplied path (its lift kept): the sharper continuation stages only."""
        started = time.perf_counter()
        start, goal = self.chart.endpoints(a, b)
        candidate = self._warm_start(a, start, goal, guess, min(SCREENING_STEPS, steps))
        path, scale = _resample(candidate.path, steps), candidate.scale
        fine, converged, iters, _ = self._newton.solve(path[None], np.array([scale]), NEWTON_WARM)
        actions = self._chart_actions(fine)
        if self.polish:
            fine, actions, polished = self._polish(fine, np.array([scale]), actions, [0])
            iters += polished
        action = float(actions[0])
        return self._newton_result(
            a,
            b,
            fine[0],
            action,
            bool(converged[0]),
            "warm start",
            steps,
            int(iters[0]),
            time.perf_counter() - started,
            [("warm start", action)],
        )

    def _auto_steps(self, a: np.ndarray, b: np.ndarray, guess) -> GeodesicResult:
        """Double M until d' changes by less than AUTO_TOLERANCE (each M warm-started)."""
        started = time.perf_counter()
        result = (
            self._newton_warm(a, b, AUTO_STEPS[0], guess)
            if guess is not None
            else self._newton_geodesics(a[None], b[None], AUTO_STEPS[0])[0]
        )
        iterations = result.iterations
        for steps in AUTO_STEPS[1:]:
            previous = result
            result = self._newton_warm(a, b, steps, previous.path)
            iterations += result.iterations
            if abs(result.length - previous.length) <= AUTO_TOLERANCE * previous.length:
                break
        result.iterations = iterations
        result.solve_time = time.perf_counter() - started
        return result

    def _newton_result(
        self, a, b, chart_path, length, success, name, steps, iterations, elapsed, candidates
    ) -> GeodesicResult:
        """The result of a solved chart path; ``length`` is its action computed by the solver's
        own quadrature (:meth:`NewtonSolver.actions`: the same rule as
        :func:`action.path_swept_volume`, to about 1e-12 relative, without a second pass in
        numpy)."""
        system = self.system
        path = self.chart.to_configurations(a, chart_path, b)
        lift = end_at_goal(system, path, b)
        return GeodesicResult(
            path=path,
            length=length,
            success=success,
            status="converged" if success else "not converged",
            lift=lift,
            iterations=iterations,
            solve_time=elapsed,
            initial_guess=name,
            candidates=candidates,
            bounds=self._bounds(a, b, steps),
        )

    def _chart_actions(self, paths: np.ndarray) -> np.ndarray:
        """Action of each chart path of ``paths (B, K, n)``, ``(B,)`` (one call into the solver).

        The solver's |.| is smoothed at 1e-150, so a path that does not move comes out near 1e-149;
        values below :data:`ACTION_FLOOR` are that smoothing, not a motion, and are returned as 0."""
        actions = self._newton.actions(paths)
        actions[actions < ACTION_FLOOR] = 0.0
        return actions

    def _reference_speeds(self, line_actions: np.ndarray, steps: int) -> np.ndarray:
        """:meth:`_reference_speed` of straight lines of ``steps`` steps from their actions."""
        return np.maximum(2.0 * line_actions / (steps * self._boundary), 1e-9)

    @cached_property
    def _turning(self):
        return turning_rates(self.system)

    def _lift_floors(self, lifts: list, pairs: list) -> dict[tuple[int, int], float]:
        """A lower bound on d' within each (pair, lift): :func:`bounds.turning_rates` (planar), else 0."""
        if self._turning is None:
            return {(i, li): 0.0 for i, li, _ in lifts}
        return {
            (i, li): float(self._turning.lower_bounds(pairs[i][2], lifted)[0])
            for i, li, lifted in lifts
        }

    def _hopeful_lifts(
        self, lifts: list, line_actions: np.ndarray, floors: dict
    ) -> tuple[list, np.ndarray]:
        """The lifts whose lower bound does not exceed (up to :data:`LIFT_SLACK`) the action of the
        pair's best straight line: the others cannot hold the geodesic (exact pruning)."""
        best: dict[int, float] = {}
        for (i, _, _), action in zip(lifts, line_actions):
            best[i] = min(best.get(i, np.inf), action)
        keep = [k for k, (i, li, _) in enumerate(lifts) if floors[i, li] <= LIFT_SLACK * best[i]]
        return [lifts[k] for k in keep], line_actions[keep]

    def _fewest_lifts(self, lifts: list, speeds: np.ndarray) -> tuple[list, np.ndarray]:
        """Each pair's ``MAX_SCREENED_LIFTS`` lifts whose straight line sweeps least (many
        continuous joints: 2^k lifts); all of them when there are no more."""
        by_pair: dict[int, list[int]] = {}
        for k, lift in enumerate(lifts):
            by_pair.setdefault(lift[0], []).append(k)
        keep = sorted(
            k
            for members in by_pair.values()
            for k in sorted(members, key=lambda k: speeds[k])[:MAX_SCREENED_LIFTS]
        )
        return [lifts[k] for k in keep], speeds[keep]

    # ------------------------------------------------------------------ charts and guesses
    def _screened(
        self, start: np.ndarray, goal: np.ndarray, screen: ShootingProblem
    ) -> list[_Candidate]:
        """Every (lift, initial guess) pair after the first continuation stage on the coarse
        problem (IPOPT), best action first."""
        rng = np.random.default_rng(self.seed)
        candidates = []
        for lifted in self._ranked_lifts(start, goal, screen.steps):
            line = self.chart.line(start, lifted, screen.steps)
            scale = self._reference_speed(line)
            for name, guess in self._guesses(line, rng):
                eps, reg = SMOOTHING_SCHEDULE[0]
                path, status, iters = screen.solve(start, lifted, guess, eps * scale, reg)
                candidates.append(
                    _Candidate(self._action(path), path, status, iters, name, lifted, scale)
                )
        candidates.sort(key=lambda c: c.action)
        return candidates

    def _warm_start(
        self, a: np.ndarray, start: np.ndarray, goal: np.ndarray, guess, screen_steps: int
    ) -> _Candidate:
        """The candidate of a user-supplied path from ``a`` (chart form, its own lift)."""
        guess = np.array(guess, dtype=float)
        if guess.ndim != 2 or guess.shape[1] != self.system.nq or len(guess) < 2:
            raise ValueError(f"guess must be a path (K >= 2, {self.system.nq}), got {guess.shape}")
        circular = self.system.circular
        offset = guess[0] - a
        turns = np.where(circular, np.rint(offset / (2 * np.pi)), 0.0)
        if not np.allclose(offset - 2 * np.pi * turns, 0.0, atol=1e-9):
            raise ValueError(f"guess must start at the start {a} (up to 2 pi), not at {guess[0]}")
        guess -= 2 * np.pi * turns  # the same path, starting at a itself
        chart = self.chart.from_guess(a, guess)
        lifted = goal.copy()
        lifted[circular] += 2 * np.pi * np.rint((chart[-1] - goal)[circular] / (2 * np.pi))
        chart[0], chart[-1] = start, lifted
        scale = self._reference_speed(self.chart.line(start, lifted, screen_steps))
        # action: filled in once the candidate is solved (a single candidate is never ranked)
        return _Candidate(np.inf, chart, "warm start", 0, "warm start", lifted, scale)

    def _ranked_lifts(self, start: np.ndarray, goal: np.ndarray, steps: int) -> list[np.ndarray]:
        """The lifts to screen: all of them, or the ``MAX_SCREENED_LIFTS`` whose straight line
        sweeps least when there are more (a 6-joint arm of continuous joints has 64)."""
        lifts = list(self.chart.lifts(start, goal))
        if len(lifts) <= MAX_SCREENED_LIFTS:
            return lifts
        sweep = [self._action(self.chart.line(start, lifted, steps)) for lifted in lifts]
        return [lifts[i] for i in np.argsort(sweep)[:MAX_SCREENED_LIFTS]]

    def _guesses(self, line: np.ndarray, rng: np.random.Generator):
        yield "straight line", line
        steps = len(line) - 1
        bump = np.sin(np.pi * np.arange(steps + 1) / steps)[:, None]
        span = np.maximum(np.abs(line[-1] - line[0]), 0.25)
        for i in range(self.perturbations):
            yield (
                f"perturbation {i + 1}",
                line + bump * rng.normal(scale=0.5, size=line.shape[1]) * span,
            )

    def _reference_speed(self, line: np.ndarray) -> float:
        """Mean normal boundary speed per step along the straight line (scale of the smoothing)."""
        volume = self._action(line)
        return max(2.0 * volume / ((len(line) - 1) * self._boundary), 1e-9)

    def _action(self, chart_path: np.ndarray) -> float:
        """Exact action of a chart path (rigid bodies: relative to the identity, left invariance)."""
        return path_swept_volume(self.system, self.chart.configurations(chart_path))


@dataclass
class _Candidate:
    """A (lift, initial guess) candidate of the IPOPT backend: its path in the chart, the exact
    action of that path, the solver's status and iterations so far, the guess's name, the lifted
    goal it solves for and its smoothing reference speed ``s_ref``."""

    action: float
    path: np.ndarray
    status: str
    iterations: int
    name: str
    goal: np.ndarray
    scale: float


def _resample(path: np.ndarray, steps: int) -> np.ndarray:
    """Linear resampling of a chart path ``(K, n)`` (or a batch ``(B, K, n)``) to ``steps`` steps,
    equally spaced in the path parameter (warm start of the fine problem)."""
    return _resampling(path.shape[-2] - 1, steps) @ path


@lru_cache(maxsize=64)
def _resampling(old: int, new: int) -> np.ndarray:
    """The matrix ``(new + 1, old + 1)`` of linear interpolation from ``old`` to ``new`` equal
    steps of a path parameter (rows sum to 1; read-only)."""
    position = np.linspace(0.0, old, new + 1)
    left = np.minimum(np.floor(position).astype(int), old - 1)
    weight = position - left
    matrix = np.zeros((new + 1, old + 1))
    matrix[np.arange(new + 1), left] = 1.0 - weight
    matrix[np.arange(new + 1), left + 1] += weight
    matrix.flags.writeable = False
    return matrix


def _most_promising_lifts(lifts: list, sweeps: np.ndarray) -> set[tuple[int, int]]:
    """``(pair, lift)`` of each pair's lift whose straight line sweeps least (``sweeps``: per
    lift, anything increasing with its straight line's action)."""
    best: dict[int, tuple[float, int]] = {}
    for (i, li, _), action in zip(lifts, sweeps):
        if i not in best or action < best[i][0]:
            best[i] = (action, li)
    return {(i, li) for i, (_, li) in best.items()}


def _refined_candidates(
    owners: list,
    actions: np.ndarray,
    refine: int,
    margin: float | None = None,
    floors: np.ndarray | None = None,
) -> list[int]:
    """Indices of the screened candidates to refine: each pair's ``refine`` best overall, and the
    best of each (pair, lift) whose screened action is within ``margin`` (default
    :data:`LIFT_MARGIN`) of the pair's best: a lift that sweeps that much more on the coarse problem
    cannot win at M (refining changes an action by a few per cent), a close one can. A lift whose
    lower bound (``floors``, per candidate) exceeds the pair's best screened action (up to
    :data:`LIFT_SLACK`) is not refined: a path it cannot beat is already in hand."""
    margin = LIFT_MARGIN if margin is None else margin
    chosen: dict[int, None] = {}
    by_lift: dict[tuple[int, int], int] = {}
    by_pair: dict[int, list[int]] = {}
    for k, (pair, lift, *_rest) in enumerate(owners):
        if (pair, lift) not in by_lift or actions[k] < actions[by_lift[pair, lift]]:
            by_lift[pair, lift] = k
        by_pair.setdefault(pair, []).append(k)
    best = {}
    for pair, members in by_pair.items():
        ranked = sorted(members, key=lambda k: actions[k])
        best[pair] = actions[ranked[0]]
        for k in ranked[:refine]:
            chosen[k] = None
    for (pair, _), k in by_lift.items():
        if floors is not None and floors[k] > LIFT_SLACK * best[pair]:
            continue
        if margin == np.inf or actions[k] <= margin * best[pair]:  # (inf * 0 is NaN)
            chosen[k] = None
    return sorted(chosen)


def _boundary_measure(shape) -> float:
    """Perimeter (polygon, m) or surface area (polyhedron, m^2) of a body."""
    vertices = shape.vertices
    if vertices.shape[1] == 2:
        return float(np.linalg.norm(np.roll(vertices, -1, axis=0) - vertices, axis=1).sum())
    return float(shape.area)
