"""Sampling configurations by the metric's own volume (the paper's future-work remark).

The paper proposes sampling with a density proportional to ``det(d^2 F^2 / dv^2)``, the volume
element of the Riemannian approximation ``g = d^2 F^2 / dv^2`` of the Finsler norm ``F(q, .)``.
That is not a density on configurations: ``F`` is not Riemannian, so its Hessian depends on the
direction ``v`` as well as on ``q`` (the density would need a choice of ``v``); and ``F`` is only
piecewise smooth in ``v`` (the swept-volume rate integrates ``|<v(y), n(y)>|``; where no part of
the boundary changes sign it is linear in ``v``, and there ``d^2 F^2 = 2 dF dF^T`` has rank 1 and
determinant 0). A Riemannian volume element is also ``sqrt(det g)``, not ``det g``.

This module uses the **Busemann-Hausdorff** volume instead: the density at ``q`` is
``omega_n / vol{v : F(q, v) <= 1}``, inversely proportional to the volume of F's unit ball. It
needs only values of ``F`` (no derivatives, defined for any norm, kinks included), it is intrinsic
(it transforms as a volume form under a change of coordinates), and it equals ``sqrt(det g)`` when
``F`` is Riemannian. Holmes-Thompson (the volume of the *dual* ball) would need the support
function of the unit ball, an optimisation per direction, for the same qualitative effect. Since
``F`` is 1-homogeneous, ``vol B_q = (1/n) integral over the unit sphere of F(q, u)^-n``; it is
computed on a fixed set of directions (equispaced on the half circle for ``nv = 2``, ``F`` being
even; fixed pseudo-random unit vectors otherwise), and that quadrature *defines* the sampled
density (a deterministic function of ``q``).

**Free bodies** (SE(2), SE(3)): ``F`` is left-invariant, ``F(q, v) = G_B(v)`` for a body twist
``v``, so the unit ball is the same at every ``q`` and the density is constant with respect to the
left-invariant measure, which is what uniform sampling draws (uniform positions, uniform angle or
Haar rotation; on SE(2) the map from body twists to coordinate rates is a rotation, of determinant
1). ``"metric_volume"`` is then uniform sampling, and this module detects it (a pilot of densities
that are all equal) and draws uniformly. Only arms differ: their ``F(q, qdot) = sum_i
G_Bi(J_i(q) qdot)`` depends on ``q`` through the link Jacobians (on a planar arm only the joints
after the first: rotating the whole arm about its base changes no link's body twist). On the
double pendulum the density depends on the elbow angle alone and varies by about 20 % (least
with the elbow at a right angle, most with the arm straight or folded).

Sampling is by rejection from the uniform sampler, with a bound estimated from a pilot of
``pilot`` uniform configurations (a fixed seed): ``bound = safety * max(pilot densities)``. A
candidate above the bound is counted in :attr:`MetricVolumeSampler.exceeded` and raises the bound
to ``safety`` times its density (the samples drawn before followed ``min(p, bound)``, not ``p``);
tests check that it stays 0.
"""

from __future__ import annotations

import numpy as np

from msv_planner.systems import KinematicSystem

SAMPLERS = ("uniform", "metric_volume")  # MotionSpace(sampler=...)
DIRECTIONS_2D = 24  # directions on the half circle for two-dimensional tangent spaces
DIRECTIONS_PER_DIMENSION = 64  # fixed pseudo-random directions per tangent dimension otherwise
PILOT = 1000  # uniform configurations whose densities estimate the rejection bound
SAFETY = 1.25  # the rejection bound is this times the pilot's largest density
BATCH = 64  # candidates drawn (and densities computed) at once


def sphere_directions(n: int, count: int | None = None) -> np.ndarray:
    """Fixed unit vectors ``(K, n)`` for the sphere quadrature (deterministic)."""
    if n < 1:
        raise ValueError(f"the tangent dimension must be >= 1, got {n}")
    if n == 1:
        return np.ones((1, 1))
    if n == 2:
        count = count or DIRECTIONS_2D
        angles = np.pi * (np.arange(count) + 0.5) / count
        return np.column_stack([np.cos(angles), np.sin(angles)])
    count = count or DIRECTIONS_PER_DIMENSION * n
    u = np.random.default_rng(0).normal(size=(count, n))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def norm_rates(system: KinematicSystem, metric):
    """``rates(q (N, nq), v (N, nv)) -> (N,)``: the metric's norm for a batch (the system's
    batched swept-volume rate F under MSV, the metric's own ``norm`` row by row otherwise)."""
    if getattr(metric, "name", "msv") == "msv":
        return system.swept_volume_rates

    def rates(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array([metric.norm(a, b) for a, b in zip(q, v)], dtype=float)

    return rates


class MetricVolumeSampler:
    """Configurations in a box with the Busemann-Hausdorff density of the metric (see above).

    Parameters
    ----------
    system : KinematicSystem
    metric :
        A metric of ``system`` (``name``, ``norm(q, v)``); MSV uses the batched F.
    lower, upper : array_like, shape (nq,)
        The sampling box (as :meth:`KinematicSystem.random_configuration`).
    pilot : int
        Uniform configurations used to estimate the rejection bound.
    safety : float
        The bound is ``safety`` times the pilot's largest density (>= 1).

    Attributes
    ----------
    constant : bool
        The pilot's densities were all equal (free bodies; Riemannian chart metrics): the sampler
        draws uniformly.
    bound : float
        The current rejection bound (unnormalised density units).
    pilot_max : float
        The pilot's largest density.
    exceeded : int
        Candidates whose density was above the bound (each raised it).
    drawn, accepted : int
        Candidates drawn and accepted so far (acceptance rate = accepted / drawn).
    """

    def __init__(
        self,
        system: KinematicSystem,
        metric,
        lower,
        upper,
        pilot: int = PILOT,
        safety: float = SAFETY,
    ) -> None:
        if isinstance(pilot, bool) or int(pilot) != pilot or pilot < 2:
            raise ValueError(f"pilot must be an integer >= 2 (configurations), got {pilot!r}")
        if not safety >= 1.0:
            raise ValueError(f"safety must be >= 1 (a factor on the pilot's maximum), got {safety}")
        self.system = system
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.safety = float(safety)
        self.directions = sphere_directions(system.nv)
        self._rates = norm_rates(system, metric)
        rng = np.random.default_rng(0)
        densities = self.density(np.array([self._uniform(rng) for _ in range(int(pilot))]))
        self.pilot_max = float(densities.max())
        self.constant = bool(np.ptp(densities) <= 1e-9 * self.pilot_max)
        self.bound = self.safety * self.pilot_max
        self.exceeded = self.drawn = self.accepted = 0
        self._rng = None
        self._buffer: list[np.ndarray] = []

    def _uniform(self, rng: np.random.Generator) -> np.ndarray:
        return self.system.random_configuration(rng, self.lower, self.upper)

    def density(self, q: np.ndarray) -> np.ndarray:
        """Unnormalised density ``1 / vol B_q`` (up to the constant ``n / |S^(n-1)|``) at each
        row of ``q`` ``(N, nq)``: ``1 / mean_k F(q, u_k)^-n`` over the fixed directions."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n, k = len(q), len(self.directions)
        rates = self._rates(np.repeat(q, k, axis=0), np.tile(self.directions, (n, 1)))
        rates = np.maximum(rates.reshape(n, k), 1e-300)
        return 1.0 / np.mean(rates ** (-float(self.system.nv)), axis=1)

    def __call__(self, rng: np.random.Generator) -> np.ndarray:
        """One configuration; deterministic for a given generator's stream (accepted candidates
        of a batch are kept for the next calls with the same generator object)."""
        if self.constant:
            return self._uniform(rng)
        if rng is not self._rng:
            self._rng, self._buffer = rng, []
        while not self._buffer:
            candidates = np.array([self._uniform(rng) for _ in range(BATCH)])
            densities = self.density(candidates)
            above = densities > self.bound
            if np.any(above):
                self.exceeded += int(above.sum())
                self.bound = self.safety * float(densities.max())
            keep = rng.random(BATCH) * self.bound < densities
            self.drawn += BATCH
            self.accepted += int(keep.sum())
            self._buffer = list(candidates[keep][::-1])
        return self._buffer.pop()


def make_sampler(name: str, system: KinematicSystem, metric, lower, upper):
    """``sampler(rng) -> q`` for ``name`` in :data:`SAMPLERS` (None for ``"uniform"``: the
    space draws uniformly itself)."""
    if name not in SAMPLERS:
        raise ValueError(f"unknown sampler {name!r}: expected one of {SAMPLERS}")
    if name == "uniform":
        return None
    return MetricVolumeSampler(system, metric, lower, upper)
