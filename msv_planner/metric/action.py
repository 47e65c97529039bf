"""The flux-based swept volume V' of a discrete path, and the result type shared by both metrics."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from msv_planner.systems import KinematicSystem


def step_twists(system: KinematicSystem, path: np.ndarray) -> np.ndarray:
    """``w_k = Log(q_k^-1 q_{k+1})`` for each step of a path ``(M+1, nq)``, shape ``(M, nv)``.

    Steps must turn less than pi on each circular coordinate (the shortest lift is taken).
    """
    path = np.asarray(path, dtype=float)
    return system.difference_many(path[:-1], path[1:])


#: Gauss-Legendre points per arm step: F varies along a joint segment (free bodies: constant).
ARM_QUADRATURE = 4


@lru_cache(maxsize=8)
def gauss_legendre(points: int = ARM_QUADRATURE) -> tuple[np.ndarray, np.ndarray]:
    """Nodes in ``[0, 1]`` and weights (summing to 1) of the ``points``-point Gauss-Legendre rule
    (read-only arrays, computed once per rule)."""
    nodes, weights = np.polynomial.legendre.leggauss(points)
    nodes, weights = (nodes + 1.0) / 2.0, weights / 2.0
    nodes.flags.writeable = weights.flags.writeable = False
    return nodes, weights


def step_swept_volumes(system: KinematicSystem, path: np.ndarray) -> np.ndarray:
    """Swept volume ``int_0^1 F(q_k(t), w_k) dt`` of each step of a path ``(M+1, nq)``, ``(M,)``.

    A step is the geodesic of the chart between consecutive nodes: ``q_k(t) = Exp_{q_k}(t w_k)``.
    Free bodies: F is left invariant, so constant along the step and the value is exact. Arms: the
    joint segment is integrated with the :data:`ARM_QUADRATURE`-point Gauss-Legendre rule (the
    midpoint rule understates the action of arm paths and the optimiser exploits it;
    docs/measurements.md).
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or len(path) < 2:
        raise ValueError(f"a path needs shape (M+1, nq) with M >= 1, got {path.shape}")
    return segment_swept_volumes(system, path[:-1], path[1:])


def segment_swept_volumes(system: KinematicSystem, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """:func:`step_swept_volumes` of independent steps ``q0[i] -> q1[i]`` ``(N, nq)``, ``(N,)``."""
    twists = system.difference_many(q0, q1)
    q0 = np.broadcast_to(np.atleast_2d(np.asarray(q0, dtype=float)), (len(twists), system.nq))
    if system.is_rigid_body:
        return system.swept_volume_rates(q0, twists)
    nodes, weights = gauss_legendre()
    total = np.zeros(len(twists))
    for t, weight in zip(nodes, weights):
        total += weight * system.swept_volume_rates(system.integrate_many(q0, t * twists), twists)
    return total


def path_swept_volume(system: KinematicSystem, path: np.ndarray) -> float:
    """The action ``sum_k int F`` of a path ``(M+1, nq)`` (m^2 or m^3): its flux-based swept volume
    V' (section II-B), exact for free bodies; see :func:`step_swept_volumes`."""
    return float(step_swept_volumes(system, path).sum())


@dataclass
class GeodesicResult:
    """A geodesic between two configurations and its length.

    Attributes
    ----------
    path : ndarray, shape (M+1, nq)
        Configurations in user coordinates, continuous, inside the joint limits; ``path[0]`` is the start; ``path[-1]`` is the
        goal, with each circular coordinate shifted by ``2 pi * lift`` (the same configuration).
    length : float
        The length of ``path`` in its metric's units: the exact discrete action
        (``path_swept_volume``, d') for the MSV metric, the chart length for the Riemannian one.
    success : bool
        False when the solver did not converge for any initial guess.
    status : str
        Solver status ("Solve_Succeeded", "straight line", ...).
    lift : ndarray of int
        Winding number of each circular coordinate of the goal.
    iterations, solve_time : int, float
        Solver iterations over all candidates; wall time (s).
    initial_guess : str
        Name of the candidate (lift and guess) the path came from; ``candidates`` lists every
        candidate's name and action.
    swept_volume : float
        ``path_swept_volume(path)`` (m^2 or m^3) whatever the metric (equal to ``length`` under MSV).
    lower_bound, upper_bound : float or None
        Certified bounds on d' (computed on first access): the swept volume of each body's
        union of its two placements (:func:`msv_planner.metric.bounds.lower_bound`; Monte Carlo
        with a 3-sigma confidence limit in 3D) and the swept volume of the Riemannian straight line.
        ``None`` where a metric gives none.
    """

    path: np.ndarray
    length: float
    success: bool
    status: str
    lift: np.ndarray
    iterations: int = 0
    solve_time: float = 0.0
    initial_guess: str = "straight line"
    candidates: list[tuple[str, float]] = field(default_factory=list)
    bounds: Callable[[], tuple[float | None, float | None]] | None = field(
        default=None, repr=False, compare=False
    )
    swept_volume: float | None = None  # None: the same as length (the MSV metric)
    _bounds: tuple[float | None, float | None] | None = field(
        default=None, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        if self.swept_volume is None:
            self.swept_volume = self.length

    def _bound_values(self) -> tuple[float | None, float | None]:
        if self._bounds is None:
            self._bounds = self.bounds() if self.bounds is not None else (None, None)
        return self._bounds

    @property
    def lower_bound(self) -> float | None:
        """A lower bound on d' (m^2 or m^3), or None."""
        return self._bound_values()[0]

    @property
    def upper_bound(self) -> float | None:
        """An upper bound on d' (m^2 or m^3): the straight line's swept volume, or None."""
        return self._bound_values()[1]
