"""Time-optimal timing of a blended path (:mod:`msv_planner.planning.blends`) by TOPP-RA.

Each rest-to-rest :class:`~msv_planner.planning.blends.Section` is a C^1 path ``q(s)`` (``s`` its
arc length in tangent coordinates). What the limits bound is the body velocity ``V = a(s) s_dot``
(joint rates for arms; the body twist for free bodies) and its time derivative ``a(s) s_ddot +
b(s) s_dot^2`` with ``b = da/ds``: a canonical linear constraint of TOPP-RA (``u = s_ddot``,
``x = s_dot^2``), given to toppra directly (:class:`TwistLimits`), so that the speed of a free
body's origin and its rotation rate are bounded as norms (velocity exactly; acceleration by an
inscribed polytope of the norm ball, within 2 % in the plane, 6 % in space) and an arm's joints
box by box.

``a`` and ``b``: arms (``integrate`` is addition) ``a = beta'``, ``b = beta''`` of the piece;
free bodies on a straight piece ``a = u`` (a one-parameter subgroup: its body twist is constant),
``b = 0``; on an arc ``a = J_r(beta) beta'`` (the right Jacobian of the exponential), taken as
the body twist between nearby points of the arc (central differences in ``sigma``, steps of
``1e-4`` of its length: relative errors about 1e-8).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from msv_planner.planning.blends import Section
from msv_planner.systems import KinematicSystem

DIFFERENCE_STEP = 1e-4  # of an arc's length: the step of the central differences on free-body arcs


class SectionMotion:
    """A section through the configurations ``corners`` (its frames' origins): configurations
    ``q(s)``, ``a(s)`` and ``b(s)`` (see the module docstring); a toppra geometric path."""

    def __init__(self, system: KinematicSystem, corners: np.ndarray, section: Section) -> None:
        self.system, self.corners, self.section = system, corners, section
        self.vector_space = system.space.twist_parts is None

    def configurations(self, s) -> np.ndarray:
        """``q(s)`` for arc lengths ``s``, ``(N, nq)``."""
        k, _ = self.section.locate(s)
        beta = self.section.local(s, 0)
        return self.system.integrate_many(self.corners[self.section.frames[k]], beta)

    def rates(self, s, side: str = "right") -> tuple[np.ndarray, np.ndarray]:
        """``(a(s), b(s))``, each ``(N, nv)``; at a boundary between two pieces those of the piece
        that starts there or (``side="left"``) of the one that ends there."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        a, b = self.section.local(s, 1, side), self.section.local(s, 2, side)
        if self.vector_space:
            return a, b
        k, sigma = self.section.locate(s, side)
        arc = np.isfinite(self.section.radius[k])
        if arc.any():  # the body twist along the arc: central differences within the piece
            pieces, length = k[arc], self.section.lengths[k[arc]]
            h = DIFFERENCE_STEP * length
            lo = np.maximum(sigma[arc] - h, 0.0)  # arc length within the piece
            hi = np.minimum(sigma[arc] + h, length)
            mid = (lo + hi) / 2

            def twist(x, y):
                ends = self._at(x, pieces), self._at(y, pieces)
                return self.system.difference_many(*ends) / (y - x)[:, None]

            a[arc] = twist(lo, hi)
            b[arc] = (twist(mid, hi) - twist(lo, mid)) / ((hi - lo) / 2)[:, None]
        return a, b

    def _at(self, sigma: np.ndarray, pieces: np.ndarray) -> np.ndarray:
        """Configurations at arc lengths ``sigma`` within the given (arc) pieces."""
        sec = self.section
        sigma = sigma[:, None]
        r = sec.radius[pieces][:, None]
        beta = sec.origin[pieces] + r * (
            sec.u[pieces] * np.cos(sigma / r) + sec.v[pieces] * np.sin(sigma / r)
        )
        return self.system.integrate_many(self.corners[sec.frames[pieces]], beta)

    # toppra's geometric path interface (its algorithm reads the interval; TwistLimits the rest)
    def __call__(self, s, order: int = 0) -> np.ndarray:
        return self.section.local(s, order)

    @property
    def dof(self) -> int:
        return self.system.nv

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self.section.length])

    @property
    def waypoints(self):
        return None


@lru_cache(maxsize=4)
def norm_polytope(dimension: int, count: int) -> tuple[np.ndarray, float]:
    """``(directions (K, dimension), factor)``: ``|n . v| <= factor g`` for every direction
    implies ``|v| <= g`` (``factor`` = the inradius of the polytope of the directions over its
    circumradius, measured on 20,000 unit vectors, minus a margin)."""
    if dimension == 1:
        return np.ones((1, 1)), 1.0
    if dimension == 2:
        angles = np.pi * np.arange(count) / count
        directions = np.column_stack([np.cos(angles), np.sin(angles)])
    else:  # a Fibonacci half-sphere
        i = np.arange(count) + 0.5
        z = i / count
        phi = np.pi * (1 + 5**0.5) * i
        rho = np.sqrt(1 - z**2)
        directions = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])
    probe = np.random.default_rng(0).normal(size=(20000, dimension))
    probe /= np.linalg.norm(probe, axis=1, keepdims=True)
    factor = float(np.min(np.max(np.abs(probe @ directions.T), axis=1))) * (1 - 1e-3)
    return directions, factor


def _polytope(system: KinematicSystem, limits) -> tuple[np.ndarray, np.ndarray]:
    """``(F, g)``: ``|F v| <= g`` rows bounding the limited quantities of a tangent ``v``."""
    parts = system.space.twist_parts
    if parts is None:  # arms: each joint
        eye = np.eye(system.nv)
        return np.vstack([eye, -eye]), np.r_[limits.acceleration, limits.acceleration]
    rows, bounds = [], []
    for part, bound in zip(parts, limits.acceleration):
        size = part.stop - part.start
        directions, factor = norm_polytope(size, 8 if size == 2 else 24)
        block = np.zeros((len(directions), system.nv))
        block[:, part] = directions
        rows += [block, -block]
        bounds += [np.full(2 * len(directions), factor * bound)]
    return np.vstack(rows), np.concatenate(bounds)


def twist_limits(motion: SectionMotion, limits):
    """The toppra constraint of the limits along ``motion`` (see the module docstring)."""
    from toppra.constraint import LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    from msv_planner.planning.trajectory import limited_quantities

    system = motion.system
    F, g = _polytope(system, limits)
    F2 = np.block([[F, np.zeros_like(F)], [np.zeros_like(F), F]])  # both sides of a grid point
    g2 = np.r_[g, g]

    class TwistLimits(LinearConstraint):
        def __init__(self) -> None:
            super().__init__()
            self.identical = True
            self.n_extra_vars = 0

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            # both sides of every grid point: where an arc meets a straight piece the rates
            # jump, and the arc's own (its curvature) must hold up to its end too
            sides = [motion.rates(gridpoints, side) for side in ("right", "left")]
            a = np.hstack([rates[0] for rates in sides])
            b = np.hstack([rates[1] for rates in sides])
            top = np.full(len(gridpoints), 1e12)
            for rate, _ in sides:
                speed = limited_quantities(system, rate)
                with np.errstate(divide="ignore"):
                    bound = np.where(speed > 0, (limits.velocity / speed) ** 2, np.inf)
                top = np.minimum(top, np.min(bound, axis=1))
            xbound = np.column_stack([np.zeros(len(gridpoints)), top])
            # the interpolation scheme of toppra's own joint acceleration constraint (with plain
            # collocation the samples had to be slowed down: ur5_boxes 3.74 s instead of 3.24)
            a_, b_, c_, F_, g_, _, _ = canlinear_colloc_to_interpolate(
                a, b, np.zeros_like(a), F2, g2, None, None, gridpoints, identical=True
            )
            return a_, b_, c_, F_, g_, None, xbound

    return TwistLimits()
