"""The multiple-shooting NLP of the paper's eq. (EM), built once per (system, M), solved by IPOPT.

Eq. (EM) minimises ``sum_k F(q_k, w_k)^2`` subject to ``q_{k+1} = Exp_{q_k}(w_k)``. Here the
constraints are eliminated exactly: the unknowns are the interior nodes ``q_1..q_{M-1}`` in a chart
and each step's tangent vector is ``w_k = Log(q_k^-1 q_{k+1})`` in closed form, so IPOPT solves an
unconstrained problem (the constrained form cycles in IPOPT's filter line search on SE(2); see the
notes). Charts: SE(2) ``[x, y, theta]`` with theta unwrapped (the lift is the goal's theta); arms:
joint coordinates, whose steps are differences. ``F`` is evaluated at the step's midpoint.

The objective is ``M * sum_k F_eps(q_{k+1/2}, w_k)^2 + reg * M * sum_k |w_k|^2`` with |.| smoothed as
``sqrt(x^2 + eps^2)``; ``eps`` and ``reg`` are parameters, so one compiled problem serves every pair
and every stage of the continuation (eps and reg shrink together, warm-started).
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from msv_planner.systems import KinematicSystem
from msv_planner.systems.symbolic import symbolic_swept_volume_rate

IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.max_iter": 150,
    "ipopt.tol": 1e-9,
    "ipopt.acceptable_tol": 1e-6,
    "ipopt.acceptable_iter": 5,
}
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def se2_log(qa: ca.SX, qb: ca.SX) -> ca.SX:
    """Body twist ``[vx, vy, omega] = log(a^-1 b)`` for SE(2) charts ``[x, y, theta]`` (theta unwrapped)."""
    dtheta = qb[2] - qa[2]
    c, s = ca.cos(qa[2]), ca.sin(qa[2])
    dx, dy = qb[0] - qa[0], qb[1] - qa[1]
    local_x, local_y = c * dx + s * dy, -s * dx + c * dy
    half = dtheta / 2
    safe = ca.if_else(ca.fabs(half) < 1e-4, 1e-4, half)
    # half * cot(half): V(theta)^-1 of SE(2)'s exponential; series near 0.
    a = ca.if_else(ca.fabs(half) < 1e-4, 1 - half**2 / 3, safe * ca.cos(safe) / ca.sin(safe))
    return ca.vertcat(a * local_x + half * local_y, -half * local_x + a * local_y, dtheta)


class ShootingNLP:
    """The eliminated multiple-shooting NLP of one system and ``M = steps`` steps, solved by IPOPT.

    Unknowns: the interior nodes ``q_1..q_{M-1}`` (``dimension`` chart coordinates each), bounded
    by ``lower`` / ``upper`` per node (None: unbounded); parameters ``[start, goal, eps, reg]``.
    ``objective(nodes, eps, reg)`` is the CasADi objective of the node list (start, interior
    nodes, goal); ``options`` the IPOPT options (e.g. an exact Hessian of the Lagrangian). The
    problem is built once and serves every pair and every continuation stage.
    """

    def __init__(
        self,
        system: KinematicSystem,
        steps: int,
        dimension: int,
        objective: Callable[[list, ca.SX, ca.SX], ca.SX],
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
        options: dict | None = None,
    ) -> None:
        self.system = system
        self.steps = steps
        n = self.dimension = dimension
        inf = np.full(n, np.inf)
        self._lower = np.tile(-inf if lower is None else lower, steps - 1)
        self._upper = np.tile(inf if upper is None else upper, steps - 1)
        interior = ca.SX.sym("x", n * (steps - 1))
        start, goal = ca.SX.sym("a", n), ca.SX.sym("b", n)
        eps, reg = ca.SX.sym("eps"), ca.SX.sym("reg")
        nodes = [start] + [interior[k * n : (k + 1) * n] for k in range(steps - 1)] + [goal]
        self._solver = ca.nlpsol(
            f"geodesic_{type(self).__name__}",
            "ipopt",
            {
                "x": interior,
                "p": ca.vertcat(start, goal, eps, reg),
                "f": objective(nodes, eps, reg),
            },
            IPOPT_OPTIONS if options is None else options,
        )

    def solve(
        self, start: np.ndarray, goal: np.ndarray, guess: np.ndarray, eps: float, reg: float
    ) -> tuple[np.ndarray, str, int]:
        """Solve from the guess ``(M+1, n)`` (chart coordinates; its interior clipped into the
        bounds); returns (path, status, iterations)."""
        params = np.r_[start, goal, eps, reg]
        x0 = np.clip(np.asarray(guess)[1:-1].ravel(), self._lower, self._upper)
        solution = self._solver(x0=x0, p=params, lbx=self._lower, ubx=self._upper)
        stats = self._solver.stats()
        # IPOPT relaxes bounds by ~1e-8 relative: clip so that every node is a valid configuration.
        x = np.clip(np.asarray(solution["x"]).ravel(), self._lower, self._upper)
        interior = x.reshape(self.steps - 1, self.dimension)
        return np.vstack([start, interior, goal]), stats["return_status"], stats["iter_count"]


class ShootingProblem(ShootingNLP):
    """The eliminated multiple-shooting NLP for one planar system and ``M = steps`` steps."""

    def __init__(self, system: KinematicSystem, steps: int) -> None:
        if system.is_rigid_body and not system.planar:
            raise NotImplementedError("SE(3) geodesics use the SE(3) shooting problem")
        rate = symbolic_swept_volume_rate(system)

        def objective(nodes: list, eps: ca.SX, reg: ca.SX) -> ca.SX:
            energy, regulariser = 0, 0
            for qa, qb in zip(nodes[:-1], nodes[1:]):
                w = se2_log(qa, qb) if system.is_rigid_body else qb - qa
                energy += rate((qa + qb) / 2, w, eps) ** 2
                regulariser += ca.sumsqr(w)
            return steps * (energy + reg * regulariser)

        # Joint limits bound the interior nodes (free bodies and continuous joints: unbounded).
        bounded = not system.is_rigid_body
        lower, upper = (system.lower, system.upper) if bounded else (None, None)
        super().__init__(system, steps, system.nv, objective, lower, upper)
