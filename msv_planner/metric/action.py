"""The flux-based swept volume V' of a discrete path, and the result type shared by both metrics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from msv_planner.systems import KinematicSystem


def step_twists(system: KinematicSystem, path: np.ndarray) -> np.ndarray:
    """``w_k = Log(q_k^-1 q_{k+1})`` for each step of a path ``(M+1, nq)``, shape ``(M, nv)``.

    Steps must turn less than pi on each circular coordinate (the shortest lift is taken).
    """
    path = np.asarray(path, dtype=float)
    return system.difference_many(path[:-1], path[1:])


def step_swept_volumes(system: KinematicSystem, path: np.ndarray) -> np.ndarray:
    """Exact swept volume ``F(q_{k+1/2}, w_k)`` of each step of a path ``(M+1, nq)``, ``(M,)``.

    ``F`` is the exact (non-smoothed) operator; it is evaluated at the step's midpoint
    ``q_{k+1/2} = Exp_{q_k}(w_k / 2)``, a second-order rule (the paper's left node is first order and
    under-estimates the swept volume of arms by up to ~2 % at M = 32). For free bodies F does not
    depend on the configuration and both rules coincide.
    """
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or len(path) < 2:
        raise ValueError(f"a path needs shape (M+1, nq) with M >= 1, got {path.shape}")
    twists = step_twists(system, path)
    midpoints = system.integrate_many(path[:-1], 0.5 * twists)
    return system.swept_volume_rates(midpoints, twists)


def path_swept_volume(system: KinematicSystem, path: np.ndarray) -> float:
    """Exact discrete action ``sum_k F(q_{k+1/2}, w_k)`` of a path ``(M+1, nq)`` (m^2 or m^3); see
    :func:`step_swept_volumes`."""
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
        The exact discrete action of ``path`` (``path_swept_volume``): d' for the MSV metric.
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
    lower_bound, upper_bound : float or None
        Rigid bodies: ``V(B_a ∪ B_b) - V(B)`` (SE(2), exact with shapely; ``None`` in SE(3), where
        :func:`msv_planner.metric.bounds.union_lower_bound_3d` gives a Monte Carlo bound with its
        error, about 0.2 s per pair) and the swept volume of the Riemannian straight line.
        ``None`` for arms.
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
    lower_bound: float | None = None
    upper_bound: float | None = None
