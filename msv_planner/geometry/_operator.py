"""The swept-volume operator of a body as a sum over simplices of the mean of an affine |f|.

:class:`SimplexOperator` is shared by :class:`~msv_planner.geometry.Polygon` (simplices = edges, two
corners) and :class:`~msv_planner.geometry.Polyhedron` (simplices = fan triangles of the faces, three
corners). See :mod:`msv_planner.geometry._kernels` for the integrals.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from msv_planner.geometry._kernels import (
    segment_mean_exact,
    segment_mean_smooth,
    triangle_mean_exact,
    triangle_mean_smooth,
)

#: twists per chunk: keeps the (chunk, corners * simplices) work arrays around a few MB.
CHUNK = 2048

_EXACT = {2: segment_mean_exact, 3: triangle_mean_exact}
_SMOOTH = {2: segment_mean_smooth, 3: triangle_mean_smooth}


def as_twists(twist: Any, dof: int) -> np.ndarray:
    """Validate a batch of twists ``(..., dof)`` and return it as a float64 array.

    Raises
    ------
    ValueError
        If the twist is not numeric, has the wrong shape, or contains NaN/inf.
    """
    try:
        arr = np.asarray(twist, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"twist must be a numeric array of shape (..., {dof}): {exc}") from None
    if arr.ndim == 0 or arr.shape[-1] != dof:
        raise ValueError(f"wrong twist shape: expected (..., {dof}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("twist contains NaN or inf")
    return arr


def as_symbolic_twist(twist: Any, dof: int) -> Any:
    """Validate a CasADi twist (SX/MX/DM column or row of length ``dof``); return it as a column."""
    if not isinstance(twist, ca.SX | ca.MX | ca.DM):
        try:
            twist = ca.DM(as_twists(twist, dof).reshape(dof, 1))
        except (NotImplementedError, RuntimeError) as exc:
            raise ValueError(f"twist must be a CasADi SX/MX/DM of length {dof}") from exc
    if twist.shape == (1, dof):
        twist = twist.T
    if twist.shape != (dof, 1):
        raise ValueError(f"wrong twist shape: expected ({dof}, 1) CasADi column, got {twist.shape}")
    return twist


def check_smoothing(smoothing: Any) -> Any:
    """Validate the smoothing ε (m/s): a finite float > 0, or a CasADi scalar (not checked)."""
    if isinstance(smoothing, ca.SX | ca.MX):
        if smoothing.shape != (1, 1):
            raise ValueError(f"smoothing must be a scalar, got shape {smoothing.shape}")
        return smoothing
    try:
        eps = float(smoothing)
    except (TypeError, ValueError):
        raise ValueError(f"smoothing must be a positive float, got {smoothing!r}") from None
    if not np.isfinite(eps) or eps <= 0.0:
        raise ValueError(f"smoothing must be a finite float > 0 (m/s), got {eps}")
    return eps


class SimplexOperator:
    """``G(xi) = Σ_s weight_s · mean_s |f|`` with corner values ``f = xi @ matrix``.

    Parameters
    ----------
    matrix
        ``(dof, corners * m)``: column ``c * m + s`` maps a twist to the normal velocity at corner
        ``c`` of simplex ``s``, using the simplex normal scaled by its measure (length or area).
    measure
        ``(m,)`` length/area of each simplex (scales the smoothing ε to a per-simplex value).
    weights
        ``(m,)`` constant factor of each simplex (1/2, times the sign of a fan triangle).
    """

    def __init__(self, matrix: np.ndarray, measure: np.ndarray, weights: np.ndarray) -> None:
        self.dof = matrix.shape[0]
        self.m = measure.shape[0]
        self.corners = matrix.shape[1] // self.m
        self.matrix = np.ascontiguousarray(matrix, dtype=np.float64)
        self.measure = np.asarray(measure, dtype=np.float64)
        self.weights = np.asarray(weights, dtype=np.float64)
        self._kernel = _EXACT[self.corners]
        self._smooth = _SMOOTH[self.corners]
        self.classes = self._equivalent_simplices()

    def _equivalent_simplices(self) -> list[tuple[int, int]]:
        """``[(simplex, count), ...]``: the simplices grouped by the function of the twist they
        contribute, one representative each. A simplex's term is ``weight * mean|f|`` of its corner
        values ``f = A^T xi``, symmetric in the corners and even in ``f``, so two simplices with the
        same weight and measure whose corner columns ``A`` agree up to order and a common sign
        contribute the same term: opposite edges of a rectangle, opposite faces of a box (half the
        simplices of every built-in body but the arrowhead). Exact, up to rounding at 1e-12 of the
        body's largest column entry and simplex measure (relative: any size of body)."""
        classes: dict[tuple, list[int]] = {}
        scale = float(np.abs(self.matrix).max()) or 1.0
        size = float(self.measure.max()) or 1.0
        for s in range(self.m):
            columns = self.matrix[:, [c * self.m + s for c in range(self.corners)]] / scale
            forms = []
            for sign in (1.0, -1.0):
                rounded = np.round(sign * columns, 12) + 0.0  # + 0.0: no -0.0 in the key
                forms.append(tuple(rounded[:, np.lexsort(rounded[::-1])].T.ravel()))
            key = (round(self.weights[s], 12), round(self.measure[s] / size, 12), min(forms))
            classes.setdefault(key, []).append(s)
        return [(members[0], len(members)) for members in classes.values()]

    def __call__(self, twist: Any, chunk: int = CHUNK) -> np.ndarray:
        """Exact value for a twist batch ``(..., dof)``; returns shape ``(...)`` (float or array)."""
        arr = as_twists(twist, self.dof)
        flat = arr.reshape(-1, self.dof)
        # G is positively homogeneous: evaluate unit-scaled twists (no under/overflow in products).
        scale = np.max(np.abs(flat), axis=1) if flat.shape[0] else np.zeros(0)
        scale[scale == 0.0] = 1.0
        out = np.empty(flat.shape[0])
        m = self.m
        for start in range(0, flat.shape[0], chunk):
            sl = slice(start, start + chunk)
            f = (flat[sl] / scale[sl, None]) @ self.matrix
            mean = self._kernel(*(f[:, c * m : (c + 1) * m] for c in range(self.corners)))
            out[sl] = (mean @ self.weights) * scale[sl]
        out = out.reshape(arr.shape[:-1])
        return float(out) if out.ndim == 0 else out

    def symbolic(self, twist: Any, smoothing: Any) -> Any:
        """Smoothed CasADi expression: ``|f|`` replaced by ``sqrt(f² + ε²)``, ε in m/s."""
        xi = as_symbolic_twist(twist, self.dof)
        eps = check_smoothing(smoothing) * ca.DM(self.measure)
        f = ca.mtimes(ca.DM(self.matrix.T), xi)
        m = self.m
        mean = self._smooth(*(f[c * m : (c + 1) * m] for c in range(self.corners)), eps)
        return ca.dot(ca.DM(self.weights), mean)

    def symbolic_derivatives(self, twist: Any, smoothing: Any) -> tuple[Any, Any, Any]:
        """``(value, gradient (dof, 1), Hessian (dof, dof))`` of :meth:`symbolic`, simplex by simplex.

        Each simplex's kernel depends on the twist only through its corner values ``f = A^T xi``
        (``A`` constant, ``dof x corners``), so its derivatives are taken in those few variables and
        mapped back, ``A h A^T``: the same values as differentiating the whole sum, in a fraction of
        the operations (the Newton geodesic solver evaluates this at every step and iteration);
        equivalent simplices (:attr:`classes`) are differentiated once and counted with their
        multiplicity.
        """
        xi = as_symbolic_twist(twist, self.dof)
        eps = check_smoothing(smoothing)
        corners = ca.SX.sym("f", self.corners)
        scale = ca.SX.sym("e")
        kernel_value = self._smooth(*(corners[c] for c in range(self.corners)), scale)
        kernel_hessian, kernel_gradient = ca.hessian(kernel_value, corners)
        kernel = ca.Function(
            "kernel", [corners, scale], [kernel_value, kernel_gradient, kernel_hessian]
        )
        f = ca.mtimes(ca.DM(self.matrix.T), xi)
        value, gradient, hessian = 0, ca.SX.zeros(self.dof), ca.SX.zeros(self.dof, self.dof)
        m = self.m
        for s, count in self.classes:
            columns = [c * m + s for c in range(self.corners)]
            a = ca.DM(self.matrix[:, columns])
            v, g, h = kernel(f[columns], eps * self.measure[s])
            weight = count * self.weights[s]
            value += weight * v
            gradient += weight * (a @ g)
            hessian += weight * (a @ h @ a.T)
        return value, gradient, hessian


class Polytope:
    """A body with vertices whose swept-volume rate ``G_B`` (eq. GB) is a :class:`SimplexOperator`
    over its boundary simplices (``_operator``): :class:`~msv_planner.geometry.Polygon` (edges, twists
    ``[vx, vy, omega]``, m²/s) and :class:`~msv_planner.geometry.Polyhedron` (fan triangles, twists
    ``[vx, vy, vz, wx, wy, wz]``, m³/s); velocities in m/s and rad/s, body frame."""

    _operator: SimplexOperator
    _vertices: np.ndarray

    @property
    def vertices(self) -> np.ndarray:
        """``(n, 2)`` or ``(n, 3)`` read-only vertices (m); a polygon's counter-clockwise."""
        return self._vertices

    def swept_volume_rate(self, twist: Any) -> np.ndarray | float:
        """Exact ``G_B = 1/2 ∫_∂B |<ω × x + u, n>|`` of body-frame twists ``(..., dof)``: an array
        ``(...)`` (a float for a single twist)."""
        return self._operator(twist)

    def swept_volume_rate_symbolic(self, twist: Any, smoothing: Any) -> Any:
        """Smooth CasADi expression of :meth:`swept_volume_rate` for a column ``(dof, 1)`` (a row
        or a NumPy vector is accepted too): each ``|f|`` becomes ``sqrt(f² + ε²)``, ``smoothing``
        ε > 0 in m/s (a normal velocity; may be a CasADi scalar, for continuation). The result
        exceeds the exact value by at most about ``ε`` times half the boundary measure and tends
        to it as ε -> 0."""
        return self._operator.symbolic(twist, smoothing)

    def swept_volume_rate_derivatives_symbolic(
        self, twist: Any, smoothing: Any
    ) -> tuple[Any, Any, Any]:
        """(value, gradient, Hessian) in the twist of :meth:`swept_volume_rate_symbolic` (CasADi)."""
        return self._operator.symbolic_derivatives(twist, smoothing)
