"""Certified bounds on d' for rigid bodies.

Lower: any path from ``a`` to ``b`` sweeps at least the union of the two placements, so
``d'(a, b) >= V(B_a ∪ B_b) - V(B)`` (planar bodies: exact polygon union with shapely).
Upper: the swept volume of any path, in particular the Riemannian straight line.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity

from msv_planner.systems import KinematicSystem


def placed_polygon(system: KinematicSystem, q: np.ndarray) -> shapely.Polygon:
    """The planar rigid body placed at ``q = [x, y, theta]`` as a shapely polygon (world frame)."""
    body = shapely.Polygon(system.bodies[0].shape.vertices)
    rotated = affinity.rotate(body, q[2], origin=(0.0, 0.0), use_radians=True)
    return affinity.translate(rotated, q[0], q[1])


def union_lower_bound(system: KinematicSystem, a: np.ndarray, b: np.ndarray) -> float:
    """``V(B_a ∪ B_b) - V(B)`` (m^2): a lower bound on ``d'(a, b)`` for planar rigid bodies."""
    if system.kind != "se2":
        raise ValueError(
            f"the union lower bound is implemented for SE(2) bodies, not {system.kind}"
        )
    area = system.bodies[0].shape.area
    return max(placed_polygon(system, a).union(placed_polygon(system, b)).area - area, 0.0)
