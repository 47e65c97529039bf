"""Closed polyhedra and their local swept-volume operator G_B (m³/s)."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from msv_planner.geometry._appendix import appendix_facet_rates, appendix_swept_volume_rate
from msv_planner.geometry._mesh import (
    ZERO_TOL,
    Faces,
    as_faces,
    check_closed_manifold,
    check_faces,
    fan_triangles,
    merge_coplanar,
    newell_normal,
    signed_volume,
)
from msv_planner.geometry._operator import Polytope, SimplexOperator
from msv_planner.geometry.polygon import Polygon, _readonly, as_points

__all__ = ["Polyhedron", "appendix_facet_rates", "appendix_swept_volume_rate"]


class Polyhedron(Polytope):
    """A closed polyhedron (convex or not) in its body frame.

    Parameters
    ----------
    vertices
        ``(n, 3)`` vertex coordinates (m).
    faces
        Sequences of vertex indices: triangles or larger planar simple polygons. Faces must form a
        closed, consistently oriented 2-manifold. If the signed volume is negative (faces clockwise
        seen from outside) every face is reversed, so :attr:`faces` is counter-clockwise about the
        outward normal.

    Raises
    ------
    ValueError
        Wrong shape, NaN/inf, a face with fewer than 3 distinct vertices, an index out of range, a
        non-planar, degenerate or self-intersecting face, an open or non-manifold mesh, inconsistent
        orientation, or zero volume.

    Notes
    -----
    ``G_B`` is computed by fan-triangulating each face (signed areas, exact for any simple planar
    face) and integrating the affine normal velocity ``|f|`` exactly on each triangle, split at its
    zero line (:func:`~msv_planner.geometry._kernels.triangle_mean`). This is stable for all twists.
    The paper's APPENDIX formula (:func:`appendix_swept_volume_rate`) agrees with it to rounding
    error away from ω nearly parallel to a facet normal, where it loses accuracy (see that function).
    Smoothed (:meth:`swept_volume_rate_symbolic`), each triangle's ``|f_i|`` becomes
    ``a_i = sqrt(f_i² + ε²)`` and the sign products ``s_i s_j`` become ``f_i f_j / (a_i a_j)`` in the
    exact split formula: smooth for ε > 0, and exact as ε -> 0.
    """

    def __init__(self, vertices: Any, faces: Any) -> None:
        v = as_points(vertices, 3)
        if v.shape[0] < 4:
            raise ValueError(f"a polyhedron needs at least 4 vertices, got {v.shape[0]}")
        f = as_faces(faces, v.shape[0])
        size = float(np.max(np.ptp(v, axis=0)))
        if size == 0.0:
            raise ValueError("degenerate polyhedron: all vertices coincide")
        check_faces(v, f, size)
        check_closed_manifold(f)
        volume = signed_volume(v, f)
        if abs(volume) <= ZERO_TOL * size**3:
            raise ValueError(f"degenerate polyhedron: volume {volume:.3g} is (nearly) zero")
        if volume < 0:
            f = tuple(face[::-1] for face in f)
        self._vertices = _readonly(v)
        self._faces: Faces = f
        self._volume = abs(volume)
        self._area = sum(0.5 * float(np.linalg.norm(newell_normal(v[list(fc)]))) for fc in f)
        self._operator = _triangle_operator(self._vertices, f, size)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def box(cls, size: Any, center: Any = (0.0, 0.0, 0.0)) -> Polyhedron:
        """Axis-aligned box with edge lengths ``size`` (m; scalar or ``(3,)``) centred at ``center``."""
        s = np.broadcast_to(np.asarray(size, dtype=np.float64), (3,))
        if not np.all(np.isfinite(s)) or np.any(s <= 0):
            raise ValueError(f"box size must be finite and positive, got {s.tolist()}")
        c = as_points(np.reshape(center, (1, -1)), 3, "center")[0]
        corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)]) * 0.5
        faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        return cls(c + corners * s, faces)

    @classmethod
    def convex_hull(cls, points: Any) -> Polyhedron:
        """Convex hull of ``(n, 3)`` points (m); coplanar hull triangles are merged into polygons."""
        p = as_points(points, 3, "points")
        try:
            hull = ConvexHull(p)
        except QhullError as exc:
            first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            raise ValueError(f"degenerate point set: no 3D convex hull ({first_line})") from None
        used = np.unique(hull.simplices)
        remap = np.full(len(p), -1)
        remap[used] = np.arange(len(used))
        faces = merge_coplanar(p, hull.simplices, hull.neighbors, hull.equations)
        return cls(p[used], [[int(remap[i]) for i in face] for face in faces])

    @classmethod
    def extrude(cls, polygon: Polygon, height: float) -> Polyhedron:
        """Prism of a :class:`Polygon` (concave allowed) between ``z = -height/2`` and ``height/2`` (m)."""
        if not isinstance(polygon, Polygon):
            polygon = Polygon(polygon)
        h = float(height)
        if not np.isfinite(h) or h <= 0:
            raise ValueError(f"extrusion height must be finite and positive, got {h}")
        xy = polygon.vertices
        n = len(xy)
        bottom = np.hstack([xy, np.full((n, 1), -0.5 * h)])
        top = np.hstack([xy, np.full((n, 1), 0.5 * h)])
        sides = [(i, (i + 1) % n, n + (i + 1) % n, n + i) for i in range(n)]
        caps = [tuple(range(n - 1, -1, -1)), tuple(range(n, 2 * n))]
        return cls(np.vstack([bottom, top]), caps + sides)

    # ------------------------------------------------------------------ properties
    @property
    def faces(self) -> Faces:
        """Faces as tuples of vertex indices, counter-clockwise about the outward normal."""
        return self._faces

    @property
    def volume(self) -> float:
        """Enclosed volume (m³)."""
        return self._volume

    @property
    def area(self) -> float:
        """Surface area (m²)."""
        return self._area

    @property
    def face_normals(self) -> np.ndarray:
        """``(n_faces, 3)`` outward unit normals."""
        nv = np.array([newell_normal(self._vertices[list(f)]) for f in self._faces])
        return nv / np.linalg.norm(nv, axis=1)[:, None]

    def __repr__(self) -> str:
        return (
            f"Polyhedron({len(self._vertices)} vertices, {len(self._faces)} faces, "
            f"volume={self._volume:.6g})"
        )

    # ------------------------------------------------------------------ operator
    def appendix_swept_volume_rate(
        self, twist: Any, parallel_tol: float = 0.0, cross_denominator: bool = False
    ) -> np.ndarray:
        """``G_B`` by the paper's APPENDIX formula (reference only; see :func:`appendix_facet_rates`)."""
        return appendix_swept_volume_rate(
            self._vertices,
            self._faces,
            twist,
            parallel_tol=parallel_tol,
            cross_denominator=cross_denominator,
        )


def _triangle_operator(vertices: np.ndarray, faces: Faces, size: float) -> SimplexOperator:
    """Corner matrix of the fan triangles: ``f = <u, N> + <ω, x × N>`` with ``N = |A| n``."""
    tri, normal, area = fan_triangles(vertices, faces)
    keep = np.abs(area) > ZERO_TOL * size * size  # drop collinear fan triangles (no contribution)
    tri, normal, area = tri[keep], normal[keep], area[keep]
    scaled = normal * np.abs(area)[:, None]
    cols = [np.vstack([scaled.T, np.cross(vertices[tri[:, c]], scaled).T]) for c in range(3)]
    return SimplexOperator(np.hstack(cols), np.abs(area), 0.5 * np.sign(area))
