"""Function-style entry points: ``geodesic(system, start, goal)`` and ``distance(...)``."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from msv_planner.metric.action import GeodesicResult
from msv_planner.metric.base import Metric, check_metric, metric_names, metric_types
from msv_planner.systems import BUILTIN_SYSTEMS, KinematicSystem, load_system

SystemLike = KinematicSystem | str
"""A system, or the name of a built-in system or of a URDF file."""
MetricLike = str | Metric
"""A metric, or its name ("msv" or "riemannian")."""


def make_metric(system: SystemLike, metric: MetricLike = "msv", **options) -> Metric:
    """The metric named ``metric`` ("msv" or "riemannian") of a system or system name, built once
    per (system, name, options); a metric object of that system is returned as it is."""
    if isinstance(system, str):
        system = _builtin_system(system) if system in BUILTIN_SYSTEMS else load_system(system)
    if not isinstance(metric, str):
        if options:
            raise ValueError(f"options {sorted(options)} apply to a metric name, not an object")
        return check_metric(system, metric)
    if metric not in metric_names():
        raise ValueError(f"unknown metric {metric!r}: expected one of {', '.join(metric_names())}")
    return _cached_metric(system, metric, tuple(sorted(options.items())))


@lru_cache(maxsize=16)
def _builtin_system(name: str) -> KinematicSystem:
    """A built-in system by name, built once (its metric and compiled solver are then reused)."""
    return load_system(name)


@lru_cache(maxsize=32)
def _cached_metric(system: KinematicSystem, metric: str, options: tuple):
    return metric_types()[metric](system, **dict(options))


def geodesic(
    system: SystemLike, start: np.ndarray, goal: np.ndarray, steps: int = 20, **options
) -> GeodesicResult:
    """The geodesic from ``start`` to ``goal`` with ``steps`` shooting steps; ``metric=``
    ("msv" by default) and the metric's options go in ``options``."""
    return make_metric(system, **options).geodesic(start, goal, steps=steps)


def distance(system: SystemLike, start: np.ndarray, goal: np.ndarray, **options) -> float:
    """``d'(start, goal)`` (MSV) or the Riemannian distance; RuntimeError if the solver fails."""
    return make_metric(system, **options).dist(start, goal)


def geodesics(
    system: SystemLike, starts: np.ndarray, goals: np.ndarray, steps: int = 20, **options
) -> list[GeodesicResult]:
    """The geodesics of the pairs ``(starts[i], goals[i])`` ``(N, nq)``, solved as one batch."""
    return make_metric(system, **options).geodesics(starts, goals, steps=steps)


def distances(
    system: SystemLike, starts: np.ndarray, goals: np.ndarray, steps: int = 20, **options
) -> np.ndarray:
    """``d'`` of each pair ``(starts[i], goals[i])`` ``(N, nq)`` as an array ``(N,)``, NaN where the
    solver did not converge (one batched solve; a single row broadcasts)."""
    return make_metric(system, **options).dist_many(starts, goals, steps=steps)
