"""Function-style entry points: ``geodesic(system, start, goal)`` and ``distance(...)``."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from msv_planner.metric.action import GeodesicResult
from msv_planner.metric.riemannian import RiemannianMetric
from msv_planner.metric.swept_volume import SweptVolumeMetric
from msv_planner.systems import BUILTIN_SYSTEMS, KinematicSystem, load_system

METRICS = {"msv": SweptVolumeMetric, "riemannian": RiemannianMetric}


def make_metric(system: KinematicSystem | str, metric: str = "msv", **options):
    """The metric object named ``metric`` ("msv" or "riemannian") of a system or system name."""
    if metric not in METRICS:
        raise ValueError(f"unknown metric {metric!r}: expected one of {', '.join(METRICS)}")
    if isinstance(system, str):
        system = _builtin_system(system) if system in BUILTIN_SYSTEMS else load_system(system)
    return _cached_metric(system, metric, tuple(sorted(options.items())))


@lru_cache(maxsize=16)
def _builtin_system(name: str) -> KinematicSystem:
    """A built-in system by name, built once (its metric and compiled solver are then reused)."""
    return load_system(name)


@lru_cache(maxsize=32)
def _cached_metric(system: KinematicSystem, metric: str, options: tuple):
    return METRICS[metric](system, **dict(options))


def geodesic(
    system: KinematicSystem | str,
    start: np.ndarray,
    goal: np.ndarray,
    steps: int = 20,
    metric: str = "msv",
    **options,
) -> GeodesicResult:
    """The geodesic of ``metric`` from ``start`` to ``goal`` with ``steps`` shooting steps."""
    return make_metric(system, metric, **options).geodesic(start, goal, steps=steps)


def distance(
    system: KinematicSystem | str,
    start: np.ndarray,
    goal: np.ndarray,
    metric: str = "msv",
    **options,
) -> float:
    """``d'(start, goal)`` (MSV) or the Riemannian distance; RuntimeError if the solver fails."""
    return make_metric(system, metric, **options).dist(start, goal)


def geodesics(
    system: KinematicSystem | str,
    starts: np.ndarray,
    goals: np.ndarray,
    steps: int = 20,
    metric: str = "msv",
    **options,
) -> list[GeodesicResult]:
    """The geodesics of the pairs ``(starts[i], goals[i])`` ``(N, nq)``, solved as one batch."""
    chosen = make_metric(system, metric, **options)
    if hasattr(chosen, "geodesics"):
        return chosen.geodesics(starts, goals, steps=steps)
    return [chosen.geodesic(a, b, steps=steps) for a, b in zip(starts, goals)]


def distances(
    system: KinematicSystem | str,
    starts: np.ndarray,
    goals: np.ndarray,
    steps: int = 20,
    metric: str = "msv",
    **options,
) -> np.ndarray:
    """``d'`` of each pair ``(starts[i], goals[i])`` ``(N, nq)`` as an array ``(N,)``, NaN where the
    solver did not converge (one batched solve; a single row broadcasts)."""
    chosen = make_metric(system, metric, **options)
    if hasattr(chosen, "dist_many"):
        return chosen.dist_many(starts, goals, steps=steps)
    starts, goals = np.broadcast_arrays(np.atleast_2d(starts), np.atleast_2d(goals))
    return np.array([chosen.dist(a, b) for a, b in zip(starts, goals)])
