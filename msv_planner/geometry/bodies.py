"""Built-in bodies (body-frame coordinates in m). Each factory returns a fresh shape."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from msv_planner.geometry.polygon import Polygon
from msv_planner.geometry.polyhedron import Polyhedron


def rod(length: float = 1.0, width: float = 0.1) -> Polygon:
    """Rectangle ``length`` (along x) × ``width`` (along y), centred at the origin (default 1 × 0.1)."""
    hx, hy = 0.5 * length, 0.5 * width
    return Polygon([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)])


def arrowhead() -> Polygon:
    """Concave arrowhead ``(0.5, 0), (-0.5, 0.35), (-0.2, 0), (-0.5, -0.35)``: tip along +x.

    Length 1.0 (x in [-0.5, 0.5]), span 0.7 (y in [-0.35, 0.35]), notch at (-0.2, 0); area 0.245.
    """
    return Polygon([(0.5, 0.0), (-0.5, 0.35), (-0.2, 0.0), (-0.5, -0.35)])


def bracket() -> Polygon:
    """Concave U-shaped bracket opening towards +x, bounding box centred at the origin.

    1.0 wide (y in [-0.5, 0.5]), 0.6 deep (x in [-0.3, 0.3]), bars 0.1 thick: a back bar at
    x in [-0.3, -0.2] and two arms at |y| in [0.4, 0.5]. Area 0.2, centroid (-0.1, 0).
    """
    return Polygon(
        [
            (-0.3, -0.5),
            (0.3, -0.5),
            (0.3, -0.4),
            (-0.2, -0.4),
            (-0.2, 0.4),
            (0.3, 0.4),
            (0.3, 0.5),
            (-0.3, 0.5),
        ]
    )


def regular_polygon(n: int = 64, radius: float = 0.5) -> Polygon:
    """Regular ``n``-gon with circumradius ``radius`` (m) centred at the origin, a vertex on +x."""
    if int(n) != n or n < 3:
        raise ValueError(f"a regular polygon needs an integer n >= 3, got {n}")
    if not np.isfinite(radius) or radius <= 0:
        raise ValueError(f"radius must be finite and positive, got {radius}")
    theta = 2.0 * np.pi * np.arange(int(n)) / int(n)
    return Polygon(radius * np.stack([np.cos(theta), np.sin(theta)], axis=1))


def rod3d(length: float = 1.0, width: float = 0.1, height: float = 0.1) -> Polyhedron:
    """Box ``length`` (x) × ``width`` (y) × ``height`` (z), centred (default 1 × 0.1 × 0.1)."""
    return Polyhedron.box((length, width, height))


#: name -> factory of the built-in planar bodies.
BODIES_2D: dict[str, Callable[[], Polygon]] = {
    "rod": rod,
    "arrowhead": arrowhead,
    "bracket": bracket,
    "regular_polygon": regular_polygon,
}

#: name -> factory of the built-in solid bodies.
BODIES_3D: dict[str, Callable[[], Polyhedron]] = {"rod3d": rod3d}
