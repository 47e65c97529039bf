"""The metric interface every metric implements, and the registry that resolves a metric by name.

A metric (as geomstats' metric objects) belongs to one system and answers in its own units: the
MSV metric in m^2 (planar) or m^3 of swept volume, the Riemannian baseline in the chart's unit-weight
norm (m and rad mixed). Planning code takes any object with this interface; it never asks which
metric it has (the step size of a scene and the d' tables are looked up by :attr:`Metric.name`).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from msv_planner.metric.action import GeodesicResult
from msv_planner.systems import KinematicSystem


@runtime_checkable
class Metric(Protocol):
    """A length structure on a system's configuration space.

    Attributes: ``name`` (registry name), ``system``, ``steps`` (default M of a geodesic).
    """

    name: str
    system: KinematicSystem
    steps: int

    def norm(self, q: np.ndarray, v: np.ndarray) -> float:
        """The length rate of the tangent vector ``v`` at ``q``."""

    def dist(self, a: np.ndarray, b: np.ndarray) -> float:
        """The distance from ``a`` to ``b``; RuntimeError when it could not be computed."""

    def dist_many(self, starts: np.ndarray, goals: np.ndarray, steps=None) -> np.ndarray:
        """The distance of each pair ``(starts[i], goals[i])``, ``(N,)``; NaN where it failed."""

    def geodesic(
        self, a: np.ndarray, b: np.ndarray, steps=None, guess: np.ndarray | None = None
    ) -> GeodesicResult:
        """The geodesic from ``a`` to ``b`` (``guess``: a path to start from, where it matters)."""

    def geodesics(self, starts: np.ndarray, goals: np.ndarray, steps=None) -> list[GeodesicResult]:
        """:meth:`geodesic` of each pair."""

    def step_lengths(self, path: np.ndarray) -> np.ndarray:
        """The length of each step of a discrete path ``(K, nq)``, ``(K-1,)``."""

    def length(self, path: np.ndarray) -> float:
        """The length of a discrete path ``(K, nq)``: the sum of :meth:`step_lengths`."""


def metric_types() -> dict[str, type]:
    """The registry: metric name -> class (``"msv"``, ``"riemannian"``)."""
    from msv_planner.metric.riemannian import RiemannianMetric
    from msv_planner.metric.swept_volume import SweptVolumeMetric

    return {SweptVolumeMetric.name: SweptVolumeMetric, RiemannianMetric.name: RiemannianMetric}


def metric_names() -> tuple[str, ...]:
    """The names a metric can be asked for by."""
    return tuple(metric_types())


def check_metric(system: KinematicSystem, metric) -> Metric:
    """``metric`` itself when it is a metric object of ``system``; TypeError or ValueError naming
    the problem otherwise (a name must be resolved first, e.g. by :func:`make_metric`)."""
    if isinstance(metric, str):
        raise TypeError(
            f"metric {metric!r} is a name: resolve it with make_metric(system, {metric!r}) "
            "or pass the name where names are accepted"
        )
    if not isinstance(metric, Metric):
        missing = [
            name
            for name in ("norm", "dist", "dist_many", "geodesic", "geodesics", "step_lengths")
            if not callable(getattr(metric, name, None))
        ]
        raise TypeError(
            f"{type(metric).__name__} is not a metric: it lacks {', '.join(missing) or 'name'}"
        )
    other = metric.system
    if other is not system and (other.name, type(other.space), other.nq) != (
        system.name,
        type(system.space),
        system.nq,
    ):  # another instance of the same model is fine
        raise ValueError(
            f"the metric belongs to system {metric.system.name!r}, not to {system.name!r}"
        )
    return metric
