"""Independent numerical quadratures of G_B, used only to verify the closed forms.

Nothing here shares code with the closed forms: the integrand ``|<u + ω × x, n>|`` is evaluated from
its definition (``np.cross``) at quadrature points, the boundary orientation is irrelevant (``|.|``),
and the integration domains are split where the integrand changes sign, so each piece is a
polynomial integrated exactly (Gauss–Legendre in 2D, area × centroid value of shapely clips in 3D).
``polygon_rate_adaptive`` uses scipy's adaptive QUADPACK without any splitting as a third opinion.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy import integrate

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W  # on [0, 1]


def _velocity_2d(twist: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``u + ω × x`` in the plane; twist ``(B, 3)`` broadcast against points ``(B, ..., 2)``."""
    shape = (-1,) + (1,) * (x.ndim - 2)
    u = twist[:, :2].reshape(shape + (2,))
    w = twist[:, 2].reshape(shape)
    w3 = np.zeros(x.shape[:-1] + (3,))
    w3[..., 2] = w
    x3 = np.concatenate([x, np.zeros(x.shape[:-1] + (1,))], axis=-1)
    return u + np.cross(w3, x3)[..., :2]


def sample_twists(
    rng: np.random.Generator, n: int, dof: int, points: np.ndarray | None = None
) -> np.ndarray:
    """``(n, dof)`` test twists (dof 3 or 6): a mix of generic, pure translation, pure rotation and
    rotation about an axis through one of ``points`` (so that ``f`` vanishes there exactly), with
    scales spread over [1e-3, 1e3]."""
    lin = 2 if dof == 3 else 3  # number of linear components
    t = rng.normal(size=(n, dof)) * 10.0 ** rng.uniform(-1.5, 1.5, size=(n, 1))
    kind = rng.integers(0, 4, size=n)
    t[kind == 1, lin:] = 0.0
    t[kind == 2, :lin] = 0.0
    if points is not None:
        c = np.asarray(points, dtype=float)[rng.integers(0, len(points), size=n)]
        k3 = kind == 3
        if dof == 3:  # u = -ω × c for a rotation about c
            t[k3, 0], t[k3, 1] = t[k3, 2] * c[k3, 1], -t[k3, 2] * c[k3, 0]
        else:
            t[k3, :3] = -np.cross(t[k3, 3:], c[k3])
    return t


def polygon_rate_quadrature(
    vertices: np.ndarray, twist: np.ndarray, part: str = "half_abs"
) -> np.ndarray:
    """``1/2 ∮ |f| ds`` by 8-point Gauss–Legendre on each edge piece between sign changes of f.

    ``part="positive"`` integrates ``max(0, f)`` instead (outward normal: vertices counter-clockwise),
    ``part="signed"`` integrates ``f``.
    """
    v = np.asarray(vertices, dtype=float)
    tw = np.atleast_2d(np.asarray(twist, dtype=float))
    p0, p1 = v, np.roll(v, -1, axis=0)
    d = p1 - p0
    length = np.linalg.norm(d, axis=1)
    n = np.stack([d[:, 1], -d[:, 0]], axis=1) / length[:, None]

    def f(t: np.ndarray) -> np.ndarray:  # t: (B, E, q) edge parameters -> normal velocity
        x = p0[None, :, None, :] + t[..., None] * d[None, :, None, :]
        return np.einsum("beqi,ei->beq", _velocity_2d(tw, x), n)

    ends = f(np.broadcast_to(np.array([0.0, 1.0]), (len(tw), len(v), 2)))
    f0, f1 = ends[..., 0], ends[..., 1]
    root = np.where(f0 * f1 < 0, f0 / np.where(f0 == f1, 1.0, f0 - f1), 1.0)  # (B, E)
    total = np.zeros(tw.shape[0])
    for lo, hi in ((np.zeros_like(root), root), (root, np.ones_like(root))):
        t = lo[..., None] + (hi - lo)[..., None] * _GL_X
        piece = np.sum(f(t) * _GL_W, axis=-1) * (hi - lo)  # f has one sign on a piece
        if part == "half_abs":
            piece = 0.5 * np.abs(piece)
        elif part == "positive":
            piece = np.maximum(piece, 0.0)
        total += np.sum(piece * length, axis=1)
    return total


def polygon_rate_adaptive(vertices: np.ndarray, twist: np.ndarray, tol: float = 1e-13) -> float:
    """``1/2 ∮ |f| ds`` for one twist with ``scipy.integrate.quad`` (no split points given)."""
    v = np.asarray(vertices, dtype=float)
    tw = np.asarray(twist, dtype=float).reshape(1, 3)
    total = 0.0
    for p0, p1 in zip(v, np.roll(v, -1, axis=0), strict=True):
        d = p1 - p0
        length = float(np.hypot(*d))
        n = np.array([d[1], -d[0]]) / length

        def g(t: float, p0: np.ndarray = p0, d: np.ndarray = d, n: np.ndarray = n) -> float:
            return abs(float(_velocity_2d(tw, (p0 + t * d)[None, :])[0] @ n))

        val, _ = integrate.quad(g, 0.0, 1.0, epsabs=tol, epsrel=tol, limit=200)
        total += val * length
    return 0.5 * total


def _face_frame(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Origin, unit normal and ``(3, 2)`` in-plane basis of a planar face ``(m, 3)``."""
    o = pts[0]
    n = np.zeros(3)
    for a, b in zip(pts, np.roll(pts, -1, axis=0), strict=True):
        n += np.cross(a - o, b - o)
    n /= np.linalg.norm(n)
    e1 = pts[1] - o
    e1 -= (e1 @ n) * n
    e1 /= np.linalg.norm(e1)
    return o, n, np.stack([e1, np.cross(n, e1)], axis=1)


def polyhedron_rate_quadrature(
    vertices: np.ndarray, faces: list[list[int]], twist: np.ndarray
) -> np.ndarray:
    """``1/2 ∮ |f| dS``: each face clipped by shapely into ``f >= 0`` and ``f <= 0`` parts.

    ``f`` is affine on a face, so its integral over a clipped part is exactly
    ``area(part) · f(centroid(part))``.
    """
    v = np.asarray(vertices, dtype=float)
    tw = np.atleast_2d(np.asarray(twist, dtype=float))
    u, w = tw[:, :3], tw[:, 3:]
    total = np.zeros(len(tw))
    for face in faces:
        pts = v[list(face)]
        o, n, basis = _face_frame(pts)
        uv = (pts - o) @ basis
        poly = shapely.Polygon(uv)
        diam = float(np.max(np.ptp(uv, axis=0)))

        def f_at(y: np.ndarray, o: np.ndarray = o, n: np.ndarray = n, basis: np.ndarray = basis):
            x = o + y @ basis.T  # (B, 3) points on the face
            return (u + np.cross(w, x)) @ n

        c0 = f_at(np.zeros((len(tw), 2)))  # f(y) = c0 + g . y
        g = np.stack([f_at(np.tile(e, (len(tw), 1))) - c0 for e in np.eye(2)], axis=1)
        fv = c0[:, None] + g @ uv.T  # (B, m) at vertices
        whole = (fv.min(axis=1) >= 0) | (fv.max(axis=1) <= 0)
        cen = np.asarray(poly.centroid.coords[0])
        total += np.where(whole, np.abs(poly.area * (c0 + g @ cen)), 0.0)
        idx = np.flatnonzero(~whole)
        if idx.size == 0:
            continue
        gn = g[idx] / np.linalg.norm(g[idx], axis=1)[:, None]
        foot = -(c0[idx] / np.linalg.norm(g[idx], axis=1))[:, None] * gn  # on the zero line
        along = np.stack([-gn[:, 1], gn[:, 0]], axis=1)
        r = 4.0 * diam + np.linalg.norm(foot, axis=1)[:, None]
        for side in (1.0, -1.0):
            quads = np.stack(
                [
                    foot - r * along,
                    foot + r * along,
                    foot + r * along + side * 2 * r * gn,
                    foot - r * along + side * 2 * r * gn,
                ],
                axis=1,
            )
            parts = shapely.intersection(poly, shapely.polygons(quads))
            area = shapely.area(parts)
            ok = area > 0
            val = np.zeros(idx.size)
            if np.any(ok):
                cen_parts = shapely.centroid(parts[ok])
                cxy = np.stack([shapely.get_x(cen_parts), shapely.get_y(cen_parts)], axis=1)
                val[ok] = np.abs(area[ok] * (c0[idx][ok] + np.einsum("bi,bi->b", g[idx][ok], cxy)))
            total[idx] += val
    return 0.5 * total
