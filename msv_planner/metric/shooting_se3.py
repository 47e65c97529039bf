"""Eliminated multiple-shooting NLPs of eq. (EM) for 3D systems: SE(3) free bodies and 3D arms.

Same problem and interface as :class:`~msv_planner.metric.shooting.ShootingProblem` (both are a
:class:`~msv_planner.metric.shooting.ShootingNLP`: constructor ``(system, steps)``, ``.steps``,
``.dimension``, ``.solve(start, goal, guess, eps, reg)``, one NLP set-up and solve): the
unknowns are the interior nodes in a chart, each step's tangent vector is in closed form
(SE(3): ``w_k = log6(g_k^-1 g_{k+1})``, the body twist ``[v, omega]``; arms: ``q_{k+1} - q_k``), and
IPOPT minimises ``M * sum_k (F_eps(w_k) / s)^2 + reg * M * sum_k |w_k|^2`` with the volume scale
``s = (sum_i V(B_i))^(2/3)`` (see :class:`_ScaledShootingProblem`). For a free body F is left
invariant (it depends on the body twist only), so the midpoint rule is exact.

Chart ``[p, r]`` (6 numbers): ``p`` the position (m) and ``r`` a rotation vector (rad), placement
``g = (exp3(r), p)``, i.e. ``x_world = exp3(r) x_body + p``. The metric solves ``e -> a^-1 b`` (left
invariance), so the start is the chart origin and the goal is ``[p_rel, r]`` with ``|r| <= pi``
(the short way) or ``r (|r| - 2 pi) / |r|`` (the long way: the same rotation, turned ``2 pi - |r|``
about ``-r``). Rotation vectors up to ``|r| < 2 pi`` represent both homotopy classes of paths
(pi_1(SO(3)) = Z_2); the chart is singular only on the shell ``|r| = 2 pi``.

Closed forms, all written so that CasADi derivatives stay finite at zero rotation (series below a
threshold, safe arguments above it):

- ``quat(r) = [sin(|r|/2) r / |r|, cos(|r|/2)]``;
- the step rotation ``q_k^* q_{k+1}`` and ``omega_k = 2 atan2(|u|, w) u / |u|`` (quaternion log;
  continuous in the nodes, so a step never jumps between the two square roots of a rotation);
- ``v_k = V(omega_k)^-1 R_k^T (p_{k+1} - p_k)`` with
  ``V^-1 = I - [omega]/2 + (1 - (theta/2) cot(theta/2)) / theta^2 [omega]^2``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from msv_planner.metric.shooting import IPOPT_OPTIONS, ShootingNLP
from msv_planner.systems import KinematicSystem
from msv_planner.systems.symbolic import symbolic_swept_volume_rate

_SMALL_ANGLE_SQ = 1e-6  # rad^2: below it the series are used (truncation below 1e-18)


# ---------------------------------------------------------------------- CasADi closed forms
def _quaternion(r: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Unit quaternion ``(u (3,), w)`` of the rotation vector ``r`` (rad)."""
    theta_sq = ca.dot(r, r)
    small = theta_sq < _SMALL_ANGLE_SQ
    theta = ca.sqrt(ca.if_else(small, _SMALL_ANGLE_SQ, theta_sq))
    half_sinc = ca.if_else(
        small, 0.5 - theta_sq / 48 + theta_sq**2 / 3840, ca.sin(theta / 2) / theta
    )
    cos_half = ca.if_else(small, 1 - theta_sq / 8 + theta_sq**2 / 384, ca.cos(theta / 2))
    return half_sinc * r, cos_half


def _quaternion_product(a: tuple[ca.SX, ca.SX], b: tuple[ca.SX, ca.SX]) -> tuple[ca.SX, ca.SX]:
    (ua, wa), (ub, wb) = a, b
    return wa * ub + wb * ua + ca.cross(ua, ub), wa * wb - ca.dot(ua, ub)


def _rotate_inverse(q: tuple[ca.SX, ca.SX], x: ca.SX) -> ca.SX:
    """``R(q)^T x``: rotation by the conjugate quaternion."""
    u, w = -q[0], q[1]
    t = 2 * ca.cross(u, x)
    return x + w * t + ca.cross(u, t)


def _quaternion_log(q: tuple[ca.SX, ca.SX]) -> ca.SX:
    """Rotation vector ``omega`` (rad) of a unit quaternion with ``w > 0`` in practice (small steps)."""
    u, w = q
    s_sq = ca.dot(u, u)
    small = s_sq < _SMALL_ANGLE_SQ
    s = ca.sqrt(ca.if_else(small, _SMALL_ANGLE_SQ, s_sq))
    # 2 atan(s / w) / s = (2 / w) (1 - x / 3 + x^2 / 5), x = s^2 / w^2.
    x = s_sq / w**2
    factor = ca.if_else(small, 2 / w * (1 - x / 3 + x**2 / 5), 2 * ca.atan2(s, w) / s)
    return factor * u


def _skew(x: ca.SX) -> ca.SX:
    return ca.vertcat(
        ca.horzcat(0, -x[2], x[1]), ca.horzcat(x[2], 0, -x[0]), ca.horzcat(-x[1], x[0], 0)
    )


def _v_inverse(omega: ca.SX) -> ca.SX:
    """``V(omega)^-1`` of SE(3)'s exponential (``p = V(omega) v``)."""
    theta_sq = ca.dot(omega, omega)
    small = theta_sq < _SMALL_ANGLE_SQ
    theta = ca.sqrt(ca.if_else(small, _SMALL_ANGLE_SQ, theta_sq))
    half = theta / 2
    c = ca.if_else(
        small,
        1 / 12 + theta_sq / 720 + theta_sq**2 / 30240,
        (1 - half * ca.cos(half) / ca.sin(half)) / theta**2,
    )
    k = _skew(omega)
    return ca.SX.eye(3) - k / 2 + c * (k @ k)


def se3_log(ga: ca.SX, gb: ca.SX) -> ca.SX:
    """Body twist ``[v, omega] = log6(a^-1 b)`` for charts ``[p, rotation vector]`` (m, rad)."""
    qa, qb = _quaternion(ga[3:]), _quaternion(gb[3:])
    conj_a = (-qa[0], qa[1])
    omega = _quaternion_log(_quaternion_product(conj_a, qb))
    local = _rotate_inverse(qa, gb[:3] - ga[:3])
    return ca.vertcat(_v_inverse(omega) @ local, omega)


# ---------------------------------------------------------------------- the NLPs
class _ScaledShootingProblem(ShootingNLP):
    """Eliminated shooting NLP ``sum_k phi(z_k)`` over steps ``z_k = (node_k, node_{k+1})``.

    ``phi = M * ((F_eps(w) / s)^2 + reg * |w|^2)`` with ``s = (sum_i V(B_i))^(2/3)`` (m^2): dividing by
    ``s`` makes ``F / s`` a speed like ``|w|``, so ``reg`` weighs the Riemannian regulariser as in the
    planar problems (3D volume rates are about a thickness times smaller than planar area rates;
    unscaled, the regulariser dominates the first continuation stage and the last stage, ``reg = 0``,
    hits IPOPT's iteration limit on rod3d and UR5). Scaling does not move the minimisers.
    IPOPT gets the exact Hessian as a sum of per-step ``(2n, 2n)`` blocks (one mapped CasADi function).
    ``lower`` / ``upper`` bound every interior node (arms: the joint limits; ``inf`` where none).
    With finite bounds IPOPT starts its barrier at ``mu = 1e-6`` from the warm start (the guesses
    and the continuation's warm starts lie inside the limits, mostly far from them): from the default
    ``mu = 0.1`` the barrier pushed UR5's warm-started last stage away and it hit the iteration
    limit on 4 of 20 random pairs.
    """

    def __init__(
        self,
        system: KinematicSystem,
        steps: int,
        dimension: int,
        step_f: ca.Function,
        step_h: ca.Function,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> None:
        def objective(nodes: list, eps: ca.SX, reg: ca.SX) -> ca.SX:
            return sum(step_f(ca.vertcat(qa, qb), eps, reg) for qa, qb in zip(nodes, nodes[1:]))

        n_params = 2 * dimension + 2  # [start, goal, eps, reg]
        options = dict(
            IPOPT_OPTIONS, hess_lag=_hessian_of_lagrangian(step_h, steps, dimension, n_params)
        )
        if any(b is not None and np.isfinite(b).any() for b in (lower, upper)):
            options.update({"ipopt.mu_init": 1e-6, "ipopt.warm_start_init_point": "yes"})
        super().__init__(system, steps, dimension, objective, lower, upper, options)


class SE3ShootingProblem(_ScaledShootingProblem):
    """The eliminated multiple-shooting NLP for a free body in SE(3) and ``M = steps`` steps.

    Nodes are in the chart ``[p, r]`` (see the module docstring); ``dimension = 6``; the objective is
    that of :class:`_ScaledShootingProblem` with ``w_k = se3_log(g_k, g_{k+1})``. The Hessian block of a
    step is assembled by the chain rule, ``J^T (d^2 phi / dw^2) J + sum_i (d phi / dw_i) d^2 w_i / dz^2``
    with ``z = (g_k, g_{k+1})``: the same values at half the cost of CasADi's Hessian of the whole
    expression.
    """

    def __init__(self, system: KinematicSystem, steps: int) -> None:
        if not system.is_rigid_body or system.planar:
            raise ValueError(f"SE3ShootingProblem needs an SE(3) free body, not {system.name!r}")
        self.scale = _volume_scale(system)
        rate = symbolic_swept_volume_rate(system)
        eps, reg = ca.SX.sym("eps"), ca.SX.sym("reg")
        twist = ca.SX.sym("w", 6)
        unused = ca.SX.zeros(system.nq)  # F of a free body ignores the configuration
        phi = steps * ((rate(unused, twist, eps) / self.scale) ** 2 + reg * ca.sumsqr(twist))
        hess_w, grad_w = ca.hessian(phi, twist)
        in_twist = ca.Function("phi_w", [twist, eps, reg], [phi, grad_w, hess_w])
        z, weights = ca.SX.sym("z", 12), ca.SX.sym("lam", 6)
        w = se3_log(z[:6], z[6:])
        curvature = ca.Function("curvature", [z, weights], [ca.hessian(ca.dot(weights, w), z)[0]])
        value, gradient, hessian = in_twist(w, eps, reg)
        jacobian = ca.jacobian(w, z)
        step_f = ca.Function("step_f", [z, eps, reg], [value])
        step_h = ca.Function(
            "step_h", [z, eps, reg], [jacobian.T @ hessian @ jacobian + curvature(z, gradient)]
        )
        super().__init__(system, steps, 6, step_f, step_h)


class SpatialArmShootingProblem(_ScaledShootingProblem):
    """The arm problem of :class:`~msv_planner.metric.shooting.ShootingProblem` for 3D (non-planar) arms.

    Same chart (joint coordinates), steps ``w_k = q_{k+1} - q_k`` and midpoint rule; F is divided by
    ``s = (sum_i V(B_i))^(2/3)`` as for SE(3) bodies (unscaled, UR5's last continuation stage hit the
    iteration limit); the interior nodes are bounded by the joint limits and clipped into them after
    the solve (IPOPT relaxes bounds by ~1e-8, more than ``validate_configuration`` accepts near
    UR5's +-2 pi). Planar arms keep ``ShootingProblem``.
    """

    def __init__(self, system: KinematicSystem, steps: int) -> None:
        if system.is_rigid_body or system.planar:
            raise ValueError(
                f"SpatialArmShootingProblem needs a 3D arm, not system {system.name!r}"
            )
        self.scale = _volume_scale(system)
        rate = symbolic_swept_volume_rate(system)
        n = system.nv
        eps, reg = ca.SX.sym("eps"), ca.SX.sym("reg")
        z = ca.SX.sym("z", 2 * n)
        qa, qb = z[:n], z[n:]
        w = qb - qa
        phi = steps * ((rate((qa + qb) / 2, w, eps) / self.scale) ** 2 + reg * ca.sumsqr(w))
        step_f = ca.Function("step_f", [z, eps, reg], [phi])
        step_h = ca.Function("step_h", [z, eps, reg], [ca.hessian(phi, z)[0]])
        super().__init__(system, steps, n, step_f, step_h, system.lower, system.upper)


def _volume_scale(system: KinematicSystem) -> float:
    """``(sum_i V(B_i))^(2/3)`` (m^2), the scale of a 3D system's volume rates per unit speed."""
    return float(sum(body.shape.volume for body in system.bodies) ** (2 / 3))


def _hessian_of_lagrangian(step_h: ca.Function, steps: int, n: int, n_params: int) -> ca.Function:
    """IPOPT's ``hess_lag(x, p, lam_f, lam_g) -> triu(H)``: the step blocks summed (block tridiagonal).

    ``p = [start (n), goal (n), eps, reg]``; the endpoint rows and columns are dropped.
    """
    x, p = ca.MX.sym("x", n * (steps - 1)), ca.MX.sym("p", n_params)
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", 0)
    nodes = ca.vertcat(p[:n], x, p[n : 2 * n])
    pairs = ca.horzcat(*[nodes[k * n : (k + 2) * n] for k in range(steps)])
    blocks = step_h.map(steps)(pairs, p[2 * n], p[2 * n + 1])
    size = n * (steps + 1)
    total = ca.MX(size, size)
    for k in range(steps):
        rows = list(range(n * k, n * (k + 2)))
        place = ca.DM(ca.Sparsity.triplet(size, 2 * n, rows, list(range(2 * n))), 1.0)
        total += place @ blocks[:, 2 * n * k : 2 * n * (k + 1)] @ place.T
    hessian = lam_f * total[n : size - n, n : size - n]
    return ca.Function(
        "nlp_hess_l",
        [x, p, lam_f, lam_g],
        [ca.triu(hessian)],
        ["x", "p", "lam_f", "lam_g"],
        ["triu_hess_gamma_x_x"],
    )


# ---------------------------------------------------------------------- numeric chart helpers
def chart_of_placement(placement: pin.SE3) -> np.ndarray:
    """``[p, log3(R)]`` (m, rad; ``|r| <= pi``, the short way) of a placement."""
    return np.r_[placement.translation, pin.log3(placement.rotation)]


def placement_of_chart(g: np.ndarray) -> pin.SE3:
    """The placement ``(exp3(r), p)`` of a chart point ``[p, r]``."""
    g = np.asarray(g, dtype=float)
    return pin.SE3(pin.exp3(g[3:]), g[:3].copy())


def relative_chart(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Chart of ``a^-1 b`` for user configurations ``[x, y, z, qx, qy, qz, qw]``."""
    return chart_of_placement(_placement(a).actInv(_placement(b)))


def long_way(g: np.ndarray) -> np.ndarray | None:
    """The same placement with the rotation turned the other way round (``|r| -> 2 pi - |r|``).

    None when the rotation is (nearly) the identity: its long way is a full turn about any axis.
    """
    g = np.asarray(g, dtype=float)
    angle = float(np.linalg.norm(g[3:]))
    if angle < 1e-9:
        return None
    return np.r_[g[:3], g[3:] * (angle - 2 * np.pi) / angle]


def configurations_from_chart(path: np.ndarray, origin: np.ndarray | None = None) -> np.ndarray:
    """User configurations ``(M+1, 7)`` of a chart path ``(M+1, 6)`` taken relative to ``origin``.

    ``origin`` defaults to the identity. Quaternions are made sign-continuous along the path, starting
    from the origin's sign (the long way therefore ends at the goal's quaternion negated).
    """
    base = pin.SE3.Identity() if origin is None else _placement(origin)
    out = []
    previous = None if origin is None else np.asarray(origin, dtype=float)[3:7]
    for g in np.asarray(path, dtype=float):
        placement = base * placement_of_chart(g)
        quat = pin.Quaternion(placement.rotation).normalized().coeffs()  # [x, y, z, w]
        if previous is not None and np.dot(quat, previous) < 0:
            quat = -quat
        previous = quat
        out.append(np.r_[placement.translation, quat])
    return np.array(out)


def _placement(q: np.ndarray) -> pin.SE3:
    q = np.asarray(q, dtype=float)
    return pin.XYZQUATToSE3(q)
