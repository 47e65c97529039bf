"""Magnitude bounds of user inputs: one rule for every model.

Floating-point configurations far from the origin lose the precision the planner and the solver
need (at 1e17 rad an angle is known to within 16 rad; at 1e308 m a body's vertices overflow), so
requests are refused before they reach the core. Positions (SE(2) and SE(3) translations, box
centres) must lie within :data:`MAX_POSITION` metres of the origin, angles and other joint
coordinates within :data:`MAX_ANGLE` (rad, or m for prismatic joints), box sides at most
:data:`MAX_POSITION`. Inside these bounds every computed vertex and swept volume is finite.
"""

from __future__ import annotations

import numpy as np

from msv_planner.systems import KinematicSystem

MAX_POSITION = 1e6  # m
MAX_ANGLE = 1e6  # rad


def position_coordinates(system: KinematicSystem) -> np.ndarray:
    """Boolean mask ``(nq,)`` of the coordinates that are positions (m) of a free body."""
    mask = np.zeros(system.nq, dtype=bool)
    mask[: system.space.position_dims] = True
    return mask


def configuration_problem(system: KinematicSystem, q: np.ndarray) -> str | None:
    """Why the finite configuration ``q`` is out of the magnitude bounds, or None."""
    q = np.asarray(q, dtype=float)
    positions = position_coordinates(system)
    bound = np.where(positions, MAX_POSITION, MAX_ANGLE)
    outside = np.abs(q) > bound
    if not np.any(outside):
        return None
    i = int(np.flatnonzero(outside)[0])
    unit = "m (a position)" if positions[i] else "rad (a joint or rotation coordinate)"
    return f"coordinate {i} = {q[i]:.6g} is beyond the +-{bound[i]:g} {unit} every model accepts"


def box_problem(center, size) -> str | None:
    """Why a box (centre and full sides, m) is out of the magnitude bounds, or None."""
    center, size = np.asarray(center, dtype=float), np.asarray(size, dtype=float)
    if np.any(np.abs(center) > MAX_POSITION):
        return f"centre {center.tolist()} is beyond +-{MAX_POSITION:g} m"
    if np.any(size > MAX_POSITION):
        return f"sides {size.tolist()} exceed {MAX_POSITION:g} m"
    return None
