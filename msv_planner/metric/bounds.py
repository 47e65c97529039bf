"""Certified bounds on d' for rigid bodies.

Lower: any path from ``a`` to ``b`` sweeps at least the union of the two placements, so
``d'(a, b) >= V(B_a ∪ B_b) - V(B)`` (planar bodies: exact polygon union with shapely).
3D bodies: the same bound ``V(B_a ∪ B_b) - V(B) = V(B_b minus B_a)`` estimated by Monte Carlo
(:func:`union_lower_bound_3d`), with its standard error and a conservative (3 sigma) bound.
Upper: the swept volume of any path, in particular the Riemannian straight line.

Per lift (planar systems): a link whose orientation turns by ``Phi_i`` sweeps at least
``c_i |Phi_i|`` (:func:`turning_rates`), which bounds d' within each winding class of the goal and
lets the solver skip lifts that cannot beat a path it already has.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin
import shapely
from scipy.optimize import minimize
from shapely import affinity

from msv_planner.systems import KinematicSystem


def placed_polygon(system: KinematicSystem, q: np.ndarray) -> shapely.Polygon:
    """The planar rigid body placed at ``q = [x, y, theta]`` as a shapely polygon (world frame)."""
    body = shapely.Polygon(system.bodies[0].shape.vertices)
    rotated = affinity.rotate(body, q[2], origin=(0.0, 0.0), use_radians=True)
    return affinity.translate(rotated, q[0], q[1])


def union_lower_bound(system: KinematicSystem, a: np.ndarray, b: np.ndarray) -> float:
    """``V(B_a ∪ B_b) - V(B)`` (m^2): a lower bound on ``d'(a, b)`` for planar rigid bodies."""
    if not (system.is_rigid_body and system.planar):
        raise ValueError(
            f"the union lower bound is implemented for SE(2) bodies, not {system.name!r}"
        )
    area = system.bodies[0].shape.area
    return max(placed_polygon(system, a).union(placed_polygon(system, b)).area - area, 0.0)


class TurningRates(NamedTuple):
    """``G_i(xi) >= rate[i] |omega_i|`` for every twist of link ``i``, and ``omega_i = turn[i] . v``.

    ``rate`` (n_links,) in m^2 per rad; ``turn`` (n_links, nv), constant (planar chains of revolute
    joints about z, and SE(2) bodies).
    """

    rate: np.ndarray
    turn: np.ndarray

    def lower_bounds(self, start: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """``sum_i rate_i |turn_i (goal - start)|`` (m^2) for chart goals ``(K, nv)``: any path from
        ``start`` to a lifted goal turns link ``i`` by ``turn_i (goal - start)`` in all, so it sweeps
        at least this much (``int |omega_i| dt >= |Phi_i|``)."""
        goals = np.atleast_2d(goals)
        return np.abs((goals - start) @ self.turn.T) @ self.rate


def turning_rates(system: KinematicSystem) -> TurningRates | None:
    """:class:`TurningRates` of a planar system; None in 3D or when a link's angular velocity
    depends on the configuration.

    ``G`` is convex and positively homogeneous in the twist ``(v, omega)`` and even, so
    ``G(v, omega) = |omega| G(v / omega, 1) >= |omega| min_u G(u, 1)``; the minimum over the centre
    of rotation ``u`` (a convex 2D problem) is found by Nelder-Mead and taken 0.1 % lower as a margin.
    """
    if not system.planar:
        return None
    if system.is_rigid_body:
        turn = np.array([[0.0, 0.0, 1.0]])
    else:
        rng = np.random.default_rng(0)
        samples = [system.neutral(), system.random_configuration(rng)]
        turns = [
            np.array([system.link_twists(q, e)[:, 5] for e in np.eye(system.nv)]).T for q in samples
        ]
        if not np.allclose(turns[0], turns[1], atol=1e-9):
            return None
        turn = np.round(turns[0], 12)
    rates = []
    for body in system.bodies:
        shape = body.shape
        result = minimize(
            lambda u, shape=shape: float(shape.swept_volume_rate(np.array([[u[0], u[1], 1.0]]))[0]),
            np.mean(shape.vertices, axis=0),
            method="Nelder-Mead",
            options={"xatol": 1e-10, "fatol": 1e-14, "maxiter": 4000},
        )
        rates.append(0.999 * result.fun)
    return TurningRates(np.array(rates), turn)


class UnionBound3D(NamedTuple):
    """Monte Carlo estimate of ``V(B_a ∪ B_b) - V(B)`` (m^3) and a conservative lower bound on it.

    ``estimate = V(B) * p`` with ``p`` the fraction of ``samples`` points drawn uniformly in ``B_b``
    that lie outside ``B_a`` (unbiased); ``standard_error = V(B) sqrt(p (1 - p) / samples)``;
    ``bound = V(B) * wilson(p, samples, z=3)``: the Wilson score lower limit at three standard
    deviations, about ``estimate - 3 standard_error`` away from ``p in {0, 1}`` and still conservative
    there (one-sided confidence about 99.87 %). Exact (zero error) when the bounding spheres of the
    two placements do not meet.
    """

    estimate: float
    standard_error: float
    bound: float
    samples: int


def union_lower_bound_3d(
    system: KinematicSystem,
    a: np.ndarray,
    b: np.ndarray,
    samples: int = 20000,
    seed: int = 0,
) -> UnionBound3D:
    """``V(B_a ∪ B_b) - V(B)`` for an SE(3) rigid body by Monte Carlo: a lower bound on ``d'(a, b)``.

    ``a``, ``b`` are configurations ``[x, y, z, qx, qy, qz, qw]``; ``samples`` points are drawn
    uniformly in the body (rejection from its bounding box, seeded by ``seed``) and tested against
    the other placement with the generalised winding number (any closed polyhedron, concave included).
    Cost: ``samples x triangles`` solid angles.
    """
    if not system.is_rigid_body or system.planar or len(system.bodies) != 1:
        raise ValueError(f"the 3D union bound needs an SE(3) rigid body, not {system.name!r}")
    if int(samples) != samples or samples < 1:
        raise ValueError(f"samples must be a positive integer, got {samples!r}")
    samples = int(samples)
    a = system.validate_configuration(a, "start")
    b = system.validate_configuration(b, "goal")
    relative = pin.XYZQUATToSE3(a).actInv(pin.XYZQUATToSE3(b))  # B_b in the frame of B_a
    return _polyhedron_union_bound(system.bodies[0].shape, relative, samples, seed)


def _polyhedron_union_bound(shape, relative: pin.SE3, samples: int, seed: int) -> UnionBound3D:
    """:func:`union_lower_bound_3d` of one polyhedron and the placement of its second copy."""
    volume = float(shape.volume)
    vertices = np.asarray(shape.vertices, dtype=float)
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    radius = float(np.linalg.norm(vertices - centre, axis=1).max())
    if np.linalg.norm(relative.act(centre) - centre) > 2 * radius:
        return UnionBound3D(volume, 0.0, volume, samples)
    rng = np.random.default_rng(seed)
    points = _uniform_in(shape, vertices, samples, rng)
    moved = points @ relative.rotation.T + relative.translation
    outside = float(np.mean(~_inside(moved, vertices, shape.faces)))
    error = volume * np.sqrt(outside * (1.0 - outside) / samples)
    bound = volume * _wilson_lower(outside, samples)
    return UnionBound3D(volume * outside, float(error), float(bound), samples)


def lower_bound(
    system: KinematicSystem, a: np.ndarray, b: np.ndarray, samples: int = 2000
) -> float:
    """A lower bound on ``d'(a, b)`` for any system: ``sum_i V(B_i(a) ∪ B_i(b)) - V(B_i)``.

    Every link must move from its placement at ``a`` to its placement at ``b``, so it sweeps at
    least the part of ``B_i(b)`` outside ``B_i(a)``, and F sums the links' rates (eq. fin).
    Planar systems: exact polygon unions (shapely). 3D: each link's Monte Carlo estimate with
    ``samples`` points and its 3-sigma Wilson lower limit (:func:`union_lower_bound_3d`).
    """
    a = system.validate_configuration(a, "start")
    b = system.validate_configuration(b, "goal")
    if system.is_rigid_body:
        if system.planar:
            return union_lower_bound(system, a, b)
        return union_lower_bound_3d(system, a, b, samples=samples).bound
    placements = []
    for q in (a, b):
        data = system.data()
        pin.forwardKinematics(system.model, data, system.to_pinocchio(q))
        placements.append([data.oMi[body.joint_id].copy() for body in system.bodies])
    total = 0.0
    for body, at_a, at_b in zip(system.bodies, *placements):
        if system.planar:
            polygons = [
                shapely.Polygon(body.shape.vertices @ m.rotation[:2, :2].T + m.translation[:2])
                for m in (at_a, at_b)
            ]
            total += max(polygons[0].union(polygons[1]).area - body.shape.area, 0.0)
        else:
            total += _polyhedron_union_bound(body.shape, at_a.actInv(at_b), samples, 0).bound
    return total


def _uniform_in(shape, vertices: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` points uniform in a polyhedron (rejection from its axis-aligned bounding box)."""
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    acceptance = max(shape.volume / float(np.prod(high - low)), 1e-3)
    kept: list[np.ndarray] = []
    total = 0
    while total < count:
        batch = rng.uniform(low, high, size=(int(1.2 * (count - total) / acceptance) + 16, 3))
        batch = batch[_inside(batch, vertices, shape.faces)]
        kept.append(batch)
        total += len(batch)
    return np.concatenate(kept)[:count]


def _inside(points: np.ndarray, vertices: np.ndarray, faces, chunk: int = 4096) -> np.ndarray:
    """Points strictly inside a closed outward-oriented polyhedron: winding number above 1/2."""
    triangles = np.array(
        [[face[0], face[i], face[i + 1]] for face in faces for i in range(1, len(face) - 1)]
    )
    corners = vertices[triangles]  # (T, 3, 3)
    winding = np.empty(len(points))
    for start in range(0, len(points), chunk):
        rel = corners[None] - points[start : start + chunk, None, None, :]  # (N, T, 3, 3)
        x, y, z = rel[..., 0, :], rel[..., 1, :], rel[..., 2, :]
        lx, ly, lz = (np.linalg.norm(v, axis=-1) for v in (x, y, z))
        numerator = np.einsum("ntk,ntk->nt", x, np.cross(y, z))
        denominator = (
            lx * ly * lz
            + np.einsum("ntk,ntk->nt", x, y) * lz
            + np.einsum("ntk,ntk->nt", x, z) * ly
            + np.einsum("ntk,ntk->nt", y, z) * lx
        )
        winding[start : start + chunk] = np.arctan2(numerator, denominator).sum(axis=1) / (
            2 * np.pi
        )
    return winding > 0.5


def _wilson_lower(fraction: float, count: int, z: float = 3.0) -> float:
    """Lower limit of the Wilson score interval of a binomial proportion."""
    centre = fraction + z * z / (2 * count)
    spread = z * np.sqrt(fraction * (1 - fraction) / count + z * z / (4 * count * count))
    return max(float((centre - spread) / (1 + z * z / count)), 0.0)
