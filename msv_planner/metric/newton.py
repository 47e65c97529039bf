"""The default geodesic solver: batched damped Newton on the eliminated shooting problem, in C.

The problem is that of :mod:`msv_planner.metric.shooting` (eq. EM with the constraints eliminated):
the unknowns are the interior nodes of a chart path and the objective is a sum of *step* terms
``phi(q_k, q_{k+1}) = M ((L_k / s)^2 + reg |w_k|^2)``, each touching two consecutive nodes, so the
Hessian is block tridiagonal and a Newton step costs ``O(M nq^3)``. ``L_k`` is the step's swept
volume with |.| smoothed by ``eps``: ``F_eps(w_k)`` with ``w_k = Log(q_k^-1 q_{k+1})`` for free
bodies (exact: F is constant along the step), and the ``action.ARM_QUADRATURE``-point Gauss-Legendre rule
of ``F_eps(q(t), q_{k+1} - q_k)`` along the joint segment for arms (the midpoint rule understates
the action of the returned path, and the optimiser exploits it); two-joint planar arms screen
their candidates with the cheaper :data:`SCREEN_QUADRATURE`-point rule. ``s`` is 1
for planar systems and the volume scale of :func:`shooting_se3._volume_scale` in 3D.

Why C: the solve is dominated by fixed per-call costs, not arithmetic (a rigid step term and its
6 x 6 Hessian are a few hundred flops). CasADi derives the step term, its gradient and Hessian
symbolically (from the same kinematic description as the IPOPT backend) and generates C for them;
``newton_driver.c`` holds the Newton iteration (block Cholesky, Levenberg-Marquardt damping, the
continuation with a predictor: each stage after two of the same regulariser starts from their
solutions extrapolated linearly in eps) and runs every problem of a batch (pairs x lifts x guesses)
in one call, so Python touches each batch twice, not each iteration. The driver is compiled with
the system's number of coordinates as a constant (``MSV_N``), so its block loops unroll, and the
step functions also come as lane copies (:mod:`msv_planner.metric.lanes`: 4 steps per call in AVX2
registers, 2 in SSE2 or NEON ones), which made a Newton iteration 1.5-3x cheaper (rod3d and the
arms most). The library is compiled once per system with the
machine's C compiler and cached in :func:`solver_folder`, named by :func:`system_fingerprint`;
``python -m msv_planner.metric.newton`` compiles the built-in systems' solvers ahead of use (the
set-up script does).
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import subprocess
import tempfile
import threading
from pathlib import Path

import casadi as ca
import numpy as np

from msv_planner.metric.action import ARM_QUADRATURE, gauss_legendre
from msv_planner.metric.lanes import lane_flags, lane_source
from msv_planner.metric.shooting import se2_log
from msv_planner.metric.shooting_se3 import _volume_scale, se3_log
from msv_planner.systems import KinematicSystem

SOLVER_CACHE_ENV = "MSV_PLANNER_SOLVER_CACHE"
COMPILER_ENV = "CC"
_DRIVER = Path(__file__).with_name("newton_driver.c")
_LOCK = threading.Lock()
# characters of generated C below which the solver is compiled with -O2 (1.1-1.4x faster solves
# than -O1 for the planar systems and rod3d); above, -O1 (a UR5 solver, 6 MB, is no faster at -O2
# and compiled in half the time: 33 s against 67 s); docs/measurements.md
OPTIMIZE_BELOW = 2_000_000
# floating-point freedoms that change round-off only: no errno from sqrt, x / c as x * (1 / c), the
# sign of zero ignored, no trapping; never the finite-math assumption (the driver tests isfinite and
# uses INFINITY). Rod solves 1.18x, rod3d 1.03x faster, the same iterations (docs/measurements.md)
MATH_FLAGS = ("-fno-math-errno", "-freciprocal-math", "-fno-signed-zeros", "-fno-trapping-math")
# Gauss-Legendre points of the screening problems of planar arms of at most SCREEN_MAX_JOINTS
# joints (``solve(..., screening=True)``): they only rank candidates, whose actions are then
# computed with the full rule; the double pendulum 1.2x faster, d' unchanged on 600 random pairs.
# The others keep the full rule: the triple pendulum's screening ranked a basin away (one pair of
# 100 +13.8 %, with 2 or 3 points), the UR5's moved 1-3 of 10 pairs by up to +2.5 %
# (docs/measurements.md)
SCREEN_QUADRATURE = 2
SCREEN_MAX_JOINTS = 2
_LOG = logging.getLogger(__name__)


def _link_twist_terms(
    system: KinematicSystem, z: ca.SX, points: int = ARM_QUADRATURE
) -> tuple[list, ca.SX]:
    """The twists the step's swept volume is made of: ``([(weight, shape, twist(z)), ...], w)``.

    ``L = sum weight * G_shape(twist)``; ``w`` is the step's tangent vector (regulariser); arms
    integrate along the joint segment with the ``points``-point Gauss-Legendre rule.
    """
    n = system.nv
    qa, qb = z[:n], z[n:]
    if system.is_rigid_body:
        w = se2_log(qa, qb) if system.planar else se3_log(qa, qb)
        return [(1.0, system.bodies[0].shape, w)], w
    from msv_planner.systems.symbolic import arm_link_twists

    w = qb - qa
    terms = []
    nodes, weights = gauss_legendre(points)
    for t, weight in zip(nodes, weights):
        for body, twist in zip(system.bodies, arm_link_twists(system, qa + t * w, w)):
            if system.planar:
                twist = ca.vertcat(twist[0], twist[1], twist[5])
            terms.append((float(weight), body.shape, twist))
    return terms, w


def step_derivatives(
    system: KinematicSystem, points: int = ARM_QUADRATURE
) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """``(z, p, phi, gradient, Hessian)`` of the step term, ``z = [q_k, q_{k+1}]`` (chart),
    ``p = [eps, reg, M]``, ``phi = M ((L / s)^2 + reg |w|^2)`` (arms: ``L`` by the ``points``-point
    Gauss-Legendre rule).

    The Hessian is assembled by the chain rule through the link twists ``xi_j(z)``:
    ``d2L = sum_j c_j (J_j^T d2G_j J_j + d2(dG_j . xi_j))``, the second term differentiating the
    kinematics only (``dG_j`` held fixed). It has the same value as CasADi's Hessian of the whole
    expression at a fraction of its size (G's Hessian is taken in twist space, 3 or 6 variables,
    not in the 2 nq of the step).
    """
    n = system.nv
    z, p = ca.SX.sym("z", 2 * n), ca.SX.sym("p", 3)
    eps, reg, steps = p[0], p[1], p[2]
    scale = 1.0 if system.planar else _volume_scale(system)
    terms, w = _link_twist_terms(system, z, points)
    length, gradient, hessian = 0, ca.SX.zeros(2 * n), ca.SX.zeros(2 * n, 2 * n)
    slopes, twists = [], []
    operators = {}
    for weight, shape, twist in terms:
        key = id(shape)
        if key not in operators:
            xi = ca.SX.sym("xi", twist.numel())
            g_value, g_grad, g_hess = shape.swept_volume_rate_derivatives_symbolic(xi, eps)
            operators[key] = ca.Function("G", [xi, eps], [g_value, g_grad, g_hess])
        value, g_grad, g_hess = operators[key](twist, eps)
        jac = ca.jacobian(twist, z)
        length += weight * value
        gradient += weight * (jac.T @ g_grad)
        hessian += weight * (jac.T @ g_hess @ jac)
        slopes.append(weight * g_grad)
        twists.append(twist)
    length, gradient, hessian = length / scale, gradient / scale, hessian / scale
    phi = steps * (length**2 + reg * ca.sumsqr(w))
    jw = ca.jacobian(w, z)
    grad_phi = steps * (2 * length * gradient + 2 * reg * (jw.T @ w))
    hess_phi = steps * (2 * (gradient @ gradient.T + length * hessian) + 2 * reg * (jw.T @ jw))
    # second derivatives of the kinematics (twists as functions of the nodes), weighted by the
    # objective's slope in each twist; for free bodies the regulariser's w is the twist itself
    weights = [steps * 2 * length / scale * slope for slope in slopes]
    if system.is_rigid_body:
        weights[0] = weights[0] + steps * 2 * reg * w
    stacked = ca.vertcat(*twists)
    lam = ca.SX.sym("lam", stacked.numel())
    curvature = ca.Function("curvature", [z, lam], [ca.hessian(ca.dot(lam, stacked), z)[0]])
    hess_phi += curvature(z, ca.vertcat(*weights))  # arms: w = q_{k+1} - q_k has none
    return z, p, phi, grad_phi, hess_phi


def _generated_source(system: KinematicSystem) -> str:
    """C of the step functions ``step_val`` and ``step_hes`` (and, for planar arms of at most
    :data:`SCREEN_MAX_JOINTS` joints, ``screen_val`` and ``screen_hes`` with the
    :data:`SCREEN_QUADRATURE`-point rule) followed by the driver."""
    generator = ca.CodeGenerator(
        "msv_step.c", {"with_header": False, "casadi_int": "long long int"}
    )
    rules = [("step", ARM_QUADRATURE)]
    if system.planar and not system.is_rigid_body and system.nv <= SCREEN_MAX_JOINTS:
        rules.append(("screen", SCREEN_QUADRATURE))
    for prefix, points in rules:
        z, p, phi, gradient, hessian = step_derivatives(system, points)
        options = {"cse": True}  # common subexpressions shared: 16-35 % fewer instructions
        generator.add(ca.Function(f"{prefix}_val", [z, p], [phi], options))
        outputs = [phi, gradient, ca.densify(hessian)]
        generator.add(ca.Function(f"{prefix}_hes", [z, p], outputs, options))
    defines = f"#define MSV_N {system.nv}\n"  # the driver's loops over coordinates unrolled
    if len(rules) > 1:
        defines += "#define MSV_SCREEN_RULE 1\n"
    code = generator.dump()
    names = tuple(f"{prefix}_{kind}" for prefix, _ in rules for kind in ("val", "hes"))
    try:  # several steps per call (lanes.py); the scalar functions stay for the rest
        lanes = f"#define MSV_LANES {lane_flags()[0]}\n" + lane_source(code, names)
    except ValueError as error:
        _LOG.warning("%s: the step functions stay scalar (%s)", system.name, error)
        lanes = ""
    return code + "\n" + lanes + defines + _DRIVER.read_text()


def solver_folder() -> Path:
    """Where compiled solvers live: ``$MSV_PLANNER_SOLVER_CACHE``, else
    ``~/.cache/msv_planner/newton``. Build artefacts, not data: independent of the d' table cache
    (``$MSV_PLANNER_CACHE``), so a fresh table cache does not recompile every solver."""
    root = os.environ.get(SOLVER_CACHE_ENV)
    return Path(root) if root else Path.home() / ".cache" / "msv_planner" / "newton"


def system_fingerprint(system: KinematicSystem) -> str:
    """A digest of everything the generated code depends on: the kinematic model (joint types,
    placements, parents, limits), the bodies (vertices, faces, joints), the planar flag, and the
    code that generates it (this module, the driver, the geometry kernels, the arm quadrature of
    :mod:`action`, the kinematic recursion, CasADi's version).

    Lets a process find the compiled library without generating the code first (seconds for a
    6-joint arm)."""
    from msv_planner.geometry import _kernels, _operator
    from msv_planner.metric import action, lanes, shooting, shooting_se3
    from msv_planner.systems import recursion, symbolic

    digest = hashlib.sha256()
    model = system.model
    digest.update(
        f"{type(system.space).__name__}|{system.planar}|{model.nq}|{model.nv}|{ca.__version__}".encode()
    )
    for j in range(1, model.njoints):
        digest.update(model.joints[j].shortname().encode())
        digest.update(np.asarray(model.jointPlacements[j].homogeneous).tobytes())
        digest.update(str(model.parents[j]).encode())
    for array in (model.lowerPositionLimit, model.upperPositionLimit):
        digest.update(np.asarray(array, dtype=float).tobytes())
    for body in system.bodies:
        digest.update(str(body.joint_id).encode())
        digest.update(np.asarray(body.shape.vertices, dtype=float).tobytes())
        digest.update(repr(getattr(body.shape, "faces", None)).encode())
    digest.update(repr(lane_flags()).encode())  # e.g. AVX2 code: not for another machine
    for module in (_kernels, _operator, action, lanes, shooting, shooting_se3, recursion, symbolic):
        digest.update(Path(module.__file__).read_bytes())
    digest.update(Path(__file__).read_bytes())
    digest.update(_DRIVER.read_bytes())
    return digest.hexdigest()[:24]


def _library(system: KinematicSystem) -> Path:
    """The compiled solver of a system: found by its fingerprint, else generated and compiled
    (atomically, so concurrent builders never see half a file); RuntimeError on failure."""
    name = f"geodesic_{system_fingerprint(system)}.so"
    folders = [solver_folder(), Path(tempfile.gettempdir()) / f"msv_planner_newton_{os.getuid()}"]
    for folder in folders:
        if (folder / name).exists():
            return folder / name
    _LOG.warning(
        "compiling the Newton geodesic solver of %s (once per system and version; seconds for "
        "planar systems, about 3 min for a 6-joint arm)",
        system.name,
    )
    source = _generated_source(system)
    compiler = os.environ.get(COMPILER_ENV, "cc")
    errors = []
    for folder in folders:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=folder) as work:
                c_file = Path(work) / "geodesic.c"
                c_file.write_text(source)
                out = Path(work) / "geodesic.so"
                level = "-O2" if len(source) < OPTIMIZE_BELOW else "-O1"
                cmd = [compiler, level, *MATH_FLAGS, *lane_flags()[1], "-shared", "-fPIC"]
                cmd += ["-o", str(out)]
                cmd += [str(c_file), "-lm"]
                done = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
                if done.returncode != 0:
                    raise RuntimeError(done.stderr.strip()[-2000:])
                os.replace(out, folder / name)
                return folder / name
        except (OSError, RuntimeError, subprocess.TimeoutExpired) as exc:
            errors.append(f"{folder}: {exc}")
    raise RuntimeError("cannot compile the Newton geodesic solver: " + "; ".join(errors))


class NewtonSolver:
    """The compiled batched solver of one system (built on first use, shared by all M).

    ``solve(paths, scale, stages)`` runs the continuation ``stages`` (``(eps_rel, reg, max_iter,
    ftol)``: a stage ends when the Newton decrement falls below ``ftol * J``)
    on every path of ``paths (B, M+1, n)`` (chart coordinates; the ends are fixed) in place.
    """

    def __init__(self, system: KinematicSystem) -> None:
        self.system = system
        n = system.nv
        bounded = not system.is_rigid_body
        self.lower = np.ascontiguousarray(system.lower if bounded else np.full(n, -np.inf))
        self.upper = np.ascontiguousarray(system.upper if bounded else np.full(n, np.inf))
        with _LOCK:
            library = ctypes.CDLL(str(_library(system)))
        self.volume_scale = 1.0 if system.planar else _volume_scale(system)
        # arrays go in as bare addresses (c_void_p), checked here rather than by ndpointer: its
        # checks cost about 3 us per argument, a fifth of a planar geodesic's time in 9 calls
        self._actions = library.msv_actions
        self._actions.restype = ctypes.c_int
        self._actions.argtypes = [ctypes.c_int] * 3 + [ctypes.c_void_p] * 2
        self._solve = library.msv_solve
        self._solve.restype = ctypes.c_int
        self._solve.argtypes = (
            [ctypes.c_int] * 5
            + [ctypes.c_void_p] * 2
            + [ctypes.c_int]
            + [ctypes.c_void_p] * 6
            + [ctypes.c_double] * 2
            + [ctypes.c_void_p] * 3
        )
        self._stages: dict[tuple, tuple[tuple[np.ndarray, ...], tuple[int, ...]]] = {}
        self._bounds = (_address(self.lower), _address(self.upper))  # the arrays live in self

    def _stage_arrays(self, stages: tuple[tuple[float, float, int, float], ...]) -> tuple:
        """The addresses of the ``(eps, reg, maxit, ftol)`` arrays of a continuation, built once
        per ``stages`` (and kept alive with it in the cache)."""
        cached = self._stages.get(stages)
        if cached is None:
            types = (np.float64, np.float64, np.int32, np.float64)
            arrays = tuple(np.array([s[k] for s in stages], dtype=t) for k, t in enumerate(types))
            cached = arrays, tuple(_address(array) for array in arrays)
            self._stages[stages] = cached
        return cached[1]

    def actions(self, paths: np.ndarray) -> np.ndarray:
        """The action (m^2 or m^3) of each chart path of ``paths (B, K, n)``, ``(B,)``: the step terms
        with the smoothing at ``eps = 1e-150`` (exact to round-off)."""
        paths = np.ascontiguousarray(paths, dtype=np.float64)
        if paths.ndim != 3 or paths.shape[2] != self.system.nv:
            raise ValueError(f"paths of shape {paths.shape}: expected (B, K, {self.system.nv})")
        batch, nodes, n = paths.shape
        out = np.zeros(batch)
        if batch and self._actions(batch, nodes - 1, n, _address(paths), _address(out)) != 0:
            raise ValueError(f"the Newton solver refused the problem shape {paths.shape}")
        return out * self.volume_scale

    def solve(
        self,
        paths: np.ndarray,
        scale: np.ndarray,
        stages: tuple[tuple[float, float, int, float], ...],
        screening: bool = False,
        action: bool = False,
        prior: tuple[float, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Returns ``(paths, converged (B,) bool, iterations (B,), objective (B,))``; ``screening``:
        planar arms of at most :data:`SCREEN_MAX_JOINTS` joints integrate each step with the
        :data:`SCREEN_QUADRATURE`-point rule (other systems have one rule); ``action``: minimise
        the action ``sum_k L_k / s`` (each stage's regulariser ignored) instead of the energy
        ``M sum_k (L_k / s)^2``, whose minimiser has equal step sweeps.

        Each stage after two solved ones of the same regulariser starts from their solutions
        extrapolated linearly in ``eps`` (where that lowers J): smoothed kinks move linearly in
        ``eps``, so the sharp stages need fewer iterations. ``prior = (eps_rel, reg)``: the
        ``paths`` given are already the solutions of that stage (e.g. of a previous call), the
        first of those two."""
        paths = np.array(paths, dtype=np.float64, order="C")
        if paths.ndim != 3 or paths.shape[2] != self.system.nv:
            raise ValueError(f"paths of shape {paths.shape}: expected (B, M+1, {self.system.nv})")
        batch, nodes, n = paths.shape
        if batch == 0:
            return paths, np.zeros(0, bool), np.zeros(0, int), np.zeros(0)
        eps, reg, maxit, ftol = self._stage_arrays(tuple(map(tuple, stages)))
        converged = np.zeros(batch, dtype=np.int32)
        iterations = np.zeros(batch, dtype=np.int32)
        energy = np.zeros(batch)
        scale = np.asarray(scale, dtype=np.float64)
        if scale.shape != (batch,) or not scale.flags.c_contiguous:
            scale = np.array(np.broadcast_to(scale, (batch,)), dtype=np.float64, order="C")
        code = self._solve(
            batch,
            nodes - 1,
            n,
            int(screening),
            int(action),
            _address(paths),
            _address(scale),
            len(stages),
            eps,
            reg,
            maxit,
            *self._bounds,
            ftol,
            float(prior[0]) if prior else -1.0,
            float(prior[1]) if prior else 0.0,
            _address(converged),
            _address(iterations),
            _address(energy),
        )
        if code != 0:
            raise ValueError(f"the Newton solver refused the problem shape {paths.shape}")
        return paths, converged.astype(bool), iterations, energy


def _address(array: np.ndarray) -> int:
    """The data address of a C-contiguous array (the caller keeps it alive over the call)."""
    if not array.flags.c_contiguous:
        raise ValueError("the Newton solver takes C-contiguous arrays only")
    return array.ctypes.data


def main(argv: list[str] | None = None) -> None:
    """Compile (or find) the solvers of the built-in systems, or of the systems named."""
    import argparse
    import time

    from msv_planner.systems import BUILTIN_SYSTEMS, load_system

    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("systems", nargs="*", default=list(BUILTIN_SYSTEMS))
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(message)s")
    for name in args.systems:
        started = time.perf_counter()
        library = _library(load_system(name))
        print(f"{name:16s} {time.perf_counter() - started:7.1f} s  {library}", flush=True)


if __name__ == "__main__":
    main()
