"""Exact and smoothed integrals of |f| for affine f on a segment or a triangle (shared kernels).

Both the polygon (edges) and the polyhedron (fan triangles of its faces) reduce the operator
``G_B(xi) = 1/2 ∫_∂B |<omega × x + u, n>| dS`` to sums of the mean of ``|f|`` over simplices on
which ``f`` is affine. A body is therefore described by a constant matrix ``M`` of shape
``(dof, k * m)`` whose columns give the normal velocity at the ``k`` corners of ``m`` simplices,
``f = twist @ M``, where each column uses the simplex normal scaled by its measure (edge length,
triangle area), so that ``mean|f|`` is directly ``∫_simplex |f_unit|``.

The kernels are written with arithmetic operators only, so the same code evaluates NumPy arrays and
CasADi SX/MX expressions (the smoothed variants).
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: added to denominators of the exact kernels: only changes results where the numerator is 0.
_TINY = 1e-300


def segment_mean(f0: Any, f1: Any, a0: Any, a1: Any, tiny: float = 0.0) -> Any:
    """Mean of |f| over a segment for affine f with end values ``f0, f1``.

    ``a0, a1`` are ``|f0|, |f1|`` (exact) or a smooth substitute such as ``sqrt(f² + ε²)``.
    With exact absolute values this is the unified form
    ``(a0² + a1² + a0 a1 + f0 f1) / (2 (a0 + a1))``: ``(a0 + a1)/2`` when the signs agree,
    ``(a0² + a1²) / (2 (a0 + a1))`` when ``f`` changes sign.
    """
    s = a0 + a1
    return 0.5 * s + (f0 * f1 - a0 * a1) / (2.0 * (s + tiny))


def triangle_mean(a: tuple[Any, Any, Any], w: tuple[Any, Any, Any], tiny: float = 0.0) -> Any:
    """Mean of |f| over a triangle for affine f with vertex magnitudes ``a`` and odd-vertex weights.

    ``mean = (a0 + a1 + a2)/3 - (2/3) (a0 a1 + a1 a2 + a2 a0) Σ_i w_i a_i / ((a_i+a_j)(a_i+a_k))``,
    where ``w_i = (1 - s_i s_j)(1 - s_i s_k) / 4`` is 1 when the sign ``s_i`` of vertex ``i`` differs
    from both others and 0 when all signs agree. Derivation: if vertex ``i`` alone has the other sign,
    ``f`` has that sign on the corner triangle of relative area ``a_i² / ((a_i+a_j)(a_i+a_k))``, whose
    integral is that area times ``f_i / 3``; ``∫|f| = s ∫f - 2 s ∫_corner f`` then simplifies to the
    expression above. A vertex with ``f = 0`` gets weight 1/2 on both sides, which gives the same value.
    All terms are bounded by ``max a``: no cancellation beyond a constant factor.
    """
    a0, a1, a2 = a
    pair_sum = a0 * a1 + a1 * a2 + a2 * a0
    odd = (
        w[0] * a0 / ((a0 + a1) * (a0 + a2) + tiny)
        + w[1] * a1 / ((a1 + a0) * (a1 + a2) + tiny)
        + w[2] * a2 / ((a2 + a0) * (a2 + a1) + tiny)
    )
    return (a0 + a1 + a2) / 3.0 - (2.0 / 3.0) * pair_sum * odd


def segment_mean_exact(f0: np.ndarray, f1: np.ndarray) -> np.ndarray:
    """Exact mean of |f| over segments, NumPy arrays of any (equal) shape; 0 where ``f0 = f1 = 0``."""
    return segment_mean(f0, f1, np.abs(f0), np.abs(f1), _TINY)


def triangle_mean_exact(f0: np.ndarray, f1: np.ndarray, f2: np.ndarray) -> np.ndarray:
    """Exact mean of |f| over triangles from vertex values (NumPy arrays of any equal shape).

    The odd vertex is chosen by sign bits, so a vertex with ``f = ±0`` is grouped consistently
    (either grouping gives the same value, see :func:`triangle_mean`).
    """
    b0, b1, b2 = np.signbit(f0), np.signbit(f1), np.signbit(f2)
    w = ((b0 != b1) & (b0 != b2), (b1 != b0) & (b1 != b2), (b2 != b0) & (b2 != b1))
    return triangle_mean((np.abs(f0), np.abs(f1), np.abs(f2)), w, _TINY)


def smooth_abs(f: Any, eps: Any) -> Any:
    """``sqrt(f² + eps²)``: a smooth, strictly positive stand-in for ``|f|`` (NumPy or CasADi)."""
    return (f * f + eps * eps) ** 0.5


def segment_mean_smooth(f0: Any, f1: Any, eps: Any) -> Any:
    """Smoothed :func:`segment_mean`; converges to the exact value as ``eps -> 0`` (error O(eps))."""
    return segment_mean(f0, f1, smooth_abs(f0, eps), smooth_abs(f1, eps))


def triangle_mean_smooth(f0: Any, f1: Any, f2: Any, eps: Any) -> Any:
    """Smoothed :func:`triangle_mean` with ``s_i s_j ≈ f_i f_j / (a_i a_j)``, ``a = sqrt(f² + eps²)``.

    Smooth everywhere (all denominators are at least ``eps``) and converges to the exact value as
    ``eps -> 0``; where a vertex value is exactly 0 the weights become 1/2, which is still exact.
    """
    a0, a1, a2 = smooth_abs(f0, eps), smooth_abs(f1, eps), smooth_abs(f2, eps)
    c01, c12, c20 = 1.0 - f0 * f1 / (a0 * a1), 1.0 - f1 * f2 / (a1 * a2), 1.0 - f2 * f0 / (a2 * a0)
    w = (0.25 * c01 * c20, 0.25 * c01 * c12, 0.25 * c20 * c12)
    return triangle_mean((a0, a1, a2), w)
