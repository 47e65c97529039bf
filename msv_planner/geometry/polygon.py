"""Simple planar polygons and their local swept-area operator G_B (m²/s)."""

from __future__ import annotations

from typing import Any

import numpy as np
import shapely

from msv_planner.geometry._operator import Polytope, SimplexOperator

#: relative tolerance (to the bounding-box size) for repeated vertices and zero area.
REL_TOL = 1e-12


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


def as_points(points: Any, dim: int, name: str = "vertices") -> np.ndarray:
    """Validate an ``(n, dim)`` array of finite coordinates (m); raise ``ValueError`` naming the issue."""
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape (n, {dim}): {exc}") from None
    if pts.ndim != 2 or pts.shape[1] != dim:
        raise ValueError(f"wrong {name} shape: expected (n, {dim}), got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{name} contain NaN or inf")
    return pts


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace signed area (m²) of a closed ring ``(n, 2)``; positive when counter-clockwise."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


class Polygon(Polytope):
    """A simple polygon (convex or concave) in its body frame.

    Parameters
    ----------
    vertices
        ``(n, 2)`` vertex coordinates (m), ``n >= 3``, either orientation, without repeating the
        first vertex at the end. Stored counter-clockwise.

    Raises
    ------
    ValueError
        Wrong shape, fewer than 3 vertices, NaN/inf, repeated consecutive vertices, (near-)zero area
        (degenerate) or self-intersection.

    Notes
    -----
    Along an edge ``p0 -> p1`` with outward normal ``n`` the normal velocity ``f = <u + ω × x, n>``
    is affine, so ``∫_edge |f| = len · (a² + b² + ab + f0 f1) / (2 (a + b))`` with ``a = |f0|``,
    ``b = |f1|`` exactly (no quadrature); in 2D ``ω × x = ω (-y, x)``.
    """

    def __init__(self, vertices: Any) -> None:
        v = as_points(vertices, 2)
        n = v.shape[0]
        if n < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, got {n}")
        size = float(np.max(np.ptp(v, axis=0)))
        step = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
        if np.any(step <= REL_TOL * size):
            i = int(np.argmax(step <= REL_TOL * size))
            raise ValueError(
                f"repeated consecutive vertices {i} and {(i + 1) % n} (do not close the ring by "
                "repeating the first vertex)"
            )
        area = signed_area(v)
        if abs(area) <= REL_TOL * size * size:
            raise ValueError(f"degenerate polygon: area {area:.3g} is (nearly) zero")
        if not shapely.LinearRing(v).is_simple:
            raise ValueError("self-intersecting polygon: edges cross or touch")
        if area < 0:
            v = v[::-1]
        self._vertices = _readonly(v)
        self._area = abs(area)
        self._operator = _edge_operator(self._vertices)

    @property
    def area(self) -> float:
        """Enclosed area (m²)."""
        return self._area

    @property
    def edges(self) -> np.ndarray:
        """``(n, 2, 2)`` edges ``[p_i, p_{i+1}]`` (m), counter-clockwise."""
        v = self._vertices
        return np.stack([v, np.roll(v, -1, axis=0)], axis=1)

    @property
    def edge_normals(self) -> np.ndarray:
        """``(n, 2)`` outward unit normals of :attr:`edges`."""
        d = np.roll(self._vertices, -1, axis=0) - self._vertices
        return np.stack([d[:, 1], -d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]

    @property
    def perimeter(self) -> float:
        """Boundary length (m)."""
        return float(np.sum(np.linalg.norm(np.diff(self.edges, axis=1)[:, 0], axis=1)))

    @property
    def centroid(self) -> np.ndarray:
        """Area centroid (m)."""
        return np.asarray(self.to_shapely().centroid.coords[0])

    def __len__(self) -> int:
        return self._vertices.shape[0]

    def __repr__(self) -> str:
        return f"Polygon({len(self)} vertices, area={self._area:.6g})"

    def to_shapely(self) -> shapely.Polygon:
        """The polygon as a :class:`shapely.Polygon` (same vertices, counter-clockwise)."""
        return shapely.Polygon(self._vertices)


def _edge_operator(vertices: np.ndarray) -> SimplexOperator:
    """Corner matrix of the edges: ``f = <u, N> + ω (x × N)`` with ``N`` the length-scaled normal."""
    p0 = vertices
    p1 = np.roll(vertices, -1, axis=0)
    d = p1 - p0
    normal = np.stack([d[:, 1], -d[:, 0]], axis=1)  # outward for CCW, |normal| = edge length
    cols = [
        np.vstack([normal.T, p[:, 0] * normal[:, 1] - p[:, 1] * normal[:, 0]]) for p in (p0, p1)
    ]
    length = np.linalg.norm(d, axis=1)
    return SimplexOperator(np.hstack(cols), length, np.full(len(length), 0.5))
