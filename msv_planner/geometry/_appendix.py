"""The paper's APPENDIX closed form of G_B for a polyhedron, kept as printed for reference.

Per facet ``i`` with unit outward normal ``n_i``, area ``A_i`` and edges ``x^s -> x^e``::

    g_i = A_i |<n_i, u>|                                              if ω ∝ n_i (ω = 0 included)
    g_i = Σ_j [l^e|l^e| + l^s|l^s| + χ(l^e, l^s)] (z^s - z^e) / (6 (|ω|² - <ω, n_i>²))   otherwise

with ``l = det(ω, x, n_i) + <u, n_i>`` (the normal velocity), ``z = <ω, x> - <ω, n_i><x, n_i>``,
``χ(x, y) = x y (|x| - |y|) / (x - y)``, ``χ(x, x) = x|x|``, and ``G_B = 1/2 Σ_i g_i``.

What we verified (test/test_polyhedron.py, against independent quadrature):

* Correct as printed, provided each facet's edges run counter-clockwise about the outward normal
  (right-hand rule, as :class:`Polyhedron` stores them); with clockwise edges every ``g_i`` flips
  sign. The sum over ``k`` in the paper is over the edges ``j``; the proof's change of variable
  ``z -> sqrt(|ω|² - <ω,n>²) z`` is missing the factor ``z`` (harmless typos).
* Pure translation (ω = 0) must take the parallel branch (the denominator is 0).
* Degraded regime: ω nearly parallel to a facet normal. With ``t = |ω_t|/|ω|`` the tangential
  fraction of ω for that facet, the denominator is ``t²|ω|²`` after the cancelling difference
  ``|ω|² - <ω,n>²`` and the numerator is a cancelling sum over a closed loop, so the relative
  error grows like ``1e-16 / t²`` (measured values: docs/measurements.md).
  :class:`Polyhedron` therefore uses the stable fan/split formula instead.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from msv_planner.geometry._mesh import Faces, newell_normal
from msv_planner.geometry._operator import as_twists


def _chi(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``χ(x, y) = x y (|x| - |y|) / (x - y)`` with ``χ(x, x) = x |x|``."""
    same = x == y
    d = np.where(same, 1.0, x - y)
    return np.where(same, x * np.abs(x), x * y * (np.abs(x) - np.abs(y)) / d)


def appendix_facet_rates(
    vertices: np.ndarray,
    faces: Faces,
    twist: Any,
    parallel_tol: float = 0.0,
    cross_denominator: bool = False,
    normals: np.ndarray | None = None,
) -> np.ndarray:
    """Per-facet ``g_i = ∫_facet |<ω × x + u, n_i>| dS`` (m³/s) by the appendix formula.

    Parameters
    ----------
    vertices, faces
        A closed mesh with faces counter-clockwise about the outward normal (``Polyhedron`` order).
    twist
        ``(..., 6)`` body twists ``[vx, vy, vz, wx, wy, wz]`` (m/s, rad/s).
    parallel_tol
        Use the parallel branch when ``|ω - <ω,n>n| <= parallel_tol · |ω|`` (always when ω = 0).
        With 0, only exactly parallel (up to rounding of the printed denominator) facets take it.
    cross_denominator
        Compute ``|ω|² - <ω,n>²`` as ``|ω × n|²`` (not in the paper; more accurate, see Notes).
    normals
        ``(n_faces, 3)`` unit normals ``n_i``; default: from each face's vertex order (right-hand
        rule). Giving outward normals with clockwise faces shows the sign convention: every
        ``g_i`` flips sign.

    Returns
    -------
    ``(..., n_faces)`` array.

    Notes
    -----
    Near-parallel ω the relative error grows like ``1e-16 / t²`` (``t`` the tangential fraction
    of ω), from the cancelling ``|ω|² - <ω,n>²``, and exact parallelism is not detected once
    rounding makes that difference nonzero. A threshold ``parallel_tol = τ`` replaces this by an
    O(τ) model error; ``cross_denominator=True`` removes the denominator's cancellation, which
    leaves the numerator's (about ``1e-15 / t``), but still needs a threshold at ``t = 0``. The
    measured errors: docs/measurements.md.
    """
    arr = as_twists(twist, 6)
    u, w = arr[..., :3], arr[..., 3:]
    ww = np.einsum("...i,...i->...", w, w)
    out = np.empty(arr.shape[:-1] + (len(faces),))
    for i, face in enumerate(faces):
        x = vertices[list(face)]
        nv = newell_normal(x)
        area = 0.5 * float(np.linalg.norm(nv))
        n = nv / (2.0 * area) if normals is None else np.asarray(normals[i], dtype=float)
        un, wn = u @ n, w @ n
        denom = np.sum(np.cross(w, n) ** 2, axis=-1) if cross_denominator else ww - wn * wn
        l_ = (w @ np.cross(x, n).T) + un[..., None]  # det(ω, x, n) = <ω, x × n>
        z = (w @ x.T) - wn[..., None] * (x @ n)
        ls, le = l_, np.roll(l_, -1, axis=-1)
        zs, ze = z, np.roll(z, -1, axis=-1)
        terms = (le * np.abs(le) + ls * np.abs(ls) + _chi(le, ls)) * (zs - ze)
        parallel = denom <= (parallel_tol * parallel_tol) * ww
        safe = np.where(parallel, 1.0, denom)
        out[..., i] = np.where(parallel, area * np.abs(un), terms.sum(axis=-1) / (6.0 * safe))
    return out


def appendix_swept_volume_rate(
    vertices: np.ndarray, faces: Faces, twist: Any, **options
) -> np.ndarray:
    """``G_B = 1/2 Σ_i g_i`` by the appendix formula; ``options`` (``parallel_tol``,
    ``cross_denominator``) as for :func:`appendix_facet_rates`."""
    return 0.5 * appendix_facet_rates(vertices, faces, twist, **options).sum(axis=-1)
