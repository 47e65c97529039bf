"""Validation and triangulation helpers for closed polygonal meshes (used by ``Polyhedron``)."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np
import shapely

#: relative tolerance (to the bounding-box size) for planarity, zero areas and zero volume.
PLANAR_TOL = 1e-9
ZERO_TOL = 1e-12

Faces = tuple[tuple[int, ...], ...]


def as_faces(faces: Any, n_vertices: int) -> Faces:
    """Validate faces as sequences of >= 3 distinct vertex indices in ``range(n_vertices)``."""
    try:
        faces = [list(face) for face in faces]
        out = tuple(tuple(int(i) for i in face) for face in faces)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"faces must be sequences of vertex indices: {exc}") from None
    for k, face in enumerate(faces):
        if not all(float(i) == int(i) for i in face):
            raise ValueError(f"face {k} has non-integer vertex indices: {list(face)}")
    if len(out) < 4:
        raise ValueError(f"a closed polyhedron needs at least 4 faces, got {len(out)}")
    for k, face in enumerate(out):
        if len(face) < 3:
            raise ValueError(f"face {k} has fewer than 3 vertices: {list(face)}")
        if len(set(face)) != len(face):
            raise ValueError(f"face {k} repeats a vertex: {list(face)}")
        bad = [i for i in face if not 0 <= i < n_vertices]
        if bad:
            raise ValueError(f"face {k} has vertex index {bad[0]} out of range 0..{n_vertices - 1}")
    return out


def newell_normal(points: np.ndarray) -> np.ndarray:
    """Newell vector of a planar polygon ``(m, 3)``: normal times twice the area (right-hand rule)."""
    nxt = np.roll(points, -1, axis=0)
    return np.cross(points, nxt).sum(axis=0)


def check_faces(vertices: np.ndarray, faces: Faces, size: float) -> None:
    """Each face must have nonzero area, be planar within ``PLANAR_TOL · size`` and be simple."""
    for k, face in enumerate(faces):
        pts = vertices[list(face)]
        nv = newell_normal(pts)
        norm = float(np.linalg.norm(nv))
        if norm <= 2 * ZERO_TOL * size * size:
            raise ValueError(f"degenerate face {k}: area is (nearly) zero")
        n = nv / norm
        dev = float(np.max(np.abs((pts - pts.mean(axis=0)) @ n)))
        if dev > PLANAR_TOL * size:
            raise ValueError(f"non-planar face {k}: a vertex is {dev:.3g} m off the face plane")
        if len(face) > 3:
            e1 = pts[1] - pts[0]
            e1 = e1 - (e1 @ n) * n
            e1 /= np.linalg.norm(e1)
            uv = (pts - pts[0]) @ np.stack([e1, np.cross(n, e1)], axis=1)
            if not shapely.LinearRing(uv).is_simple:
                raise ValueError(f"self-intersecting face {k}: its edges cross")


def check_closed_manifold(faces: Faces) -> None:
    """Every undirected edge in exactly two faces, traversed once in each direction."""
    directed: Counter[tuple[int, int]] = Counter()
    undirected: dict[tuple[int, int], list[int]] = {}
    for k, face in enumerate(faces):
        for a, b in zip(face, face[1:] + face[:1], strict=True):
            directed[(a, b)] += 1
            undirected.setdefault((min(a, b), max(a, b)), []).append(k)
    for edge, owners in sorted(undirected.items()):
        if len(owners) == 1:
            raise ValueError(f"open mesh: edge {edge} belongs to 1 face ({owners[0]})")
        if len(owners) > 2:
            raise ValueError(
                f"non-manifold mesh: edge {edge} belongs to {len(owners)} faces {owners}"
            )
        a, b = edge
        if directed[(a, b)] != 1:
            raise ValueError(
                f"inconsistent face orientation: faces {owners[0]} and {owners[1]} traverse edge "
                f"{edge} in the same direction"
            )


def fan_triangles(vertices: np.ndarray, faces: Faces) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fan-triangulate every face from its first vertex.

    Returns
    -------
    tri : ``(T, 3)`` vertex indices; normal : ``(T, 3)`` unit normal of the owning face (right-hand
    rule); area : ``(T,)`` signed area about that normal. A fan with signed areas integrates any
    function exactly over a simple planar face, convex or not.
    """
    tri, normal, area = [], [], []
    for face in faces:
        pts = vertices[list(face)]
        nv = newell_normal(pts)
        n = nv / np.linalg.norm(nv)
        for j in range(1, len(face) - 1):
            tri.append((face[0], face[j], face[j + 1]))
            normal.append(n)
            area.append(0.5 * float(np.cross(pts[j] - pts[0], pts[j + 1] - pts[0]) @ n))
    return np.array(tri, dtype=np.int64), np.array(normal), np.array(area)


def signed_volume(vertices: np.ndarray, faces: Faces) -> float:
    """Divergence-theorem volume (m³); positive when faces are counter-clockwise seen from outside."""
    tri, _, _ = fan_triangles(vertices, faces)
    p = vertices[tri]
    return float(np.sum(np.einsum("ti,ti->t", p[:, 0], np.cross(p[:, 1], p[:, 2])))) / 6.0


def merge_coplanar(
    points: np.ndarray,
    simplices: np.ndarray,
    neighbors: np.ndarray,
    equations: np.ndarray,
    tol: float = 1e-10,
) -> Faces:
    """Merge a convex hull's triangles into polygonal faces, counter-clockwise about the outward normal.

    Adjacent triangles join when their plane equations agree within ``tol`` (relative to the size).
    """
    size = float(np.max(np.ptp(points, axis=0)))
    parent = list(range(len(simplices)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, nbrs in enumerate(neighbors):
        for j in nbrs:
            same_n = np.allclose(equations[i, :3], equations[j, :3], rtol=0.0, atol=tol)
            if same_n and abs(equations[i, 3] - equations[j, 3]) <= tol * size:
                parent[root(i)] = root(int(j))
    groups: dict[int, list[int]] = {}
    for i in range(len(simplices)):
        groups.setdefault(root(i), []).append(i)
    faces = []
    for members in groups.values():
        edges: set[tuple[int, int]] = set()
        for i in members:
            a, b, c = (int(x) for x in simplices[i])
            nv = np.cross(points[b] - points[a], points[c] - points[a])
            if nv @ equations[i, :3] < 0:
                b, c = c, b
            for e in ((a, b), (b, c), (c, a)):
                if e[::-1] in edges:
                    edges.remove(e[::-1])
                else:
                    edges.add(e)
        nxt = dict(edges)
        loop = [next(iter(nxt))]
        while len(loop) < len(nxt):
            loop.append(nxt[loop[-1]])
        faces.append(tuple(loop))
    return tuple(faces)
