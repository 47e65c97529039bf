"""Bodies and their local swept-volume operator ``G_B`` (see docs/design.md, "geometry").

Twists are body-frame, linear part first: 2D ``[vx, vy, omega]``, 3D ``[vx, vy, vz, wx, wy, wz]``.
"""

from msv_planner.geometry.bodies import (
    BODIES_2D,
    BODIES_3D,
    arrowhead,
    bracket,
    regular_polygon,
    rod,
    rod3d,
)
from msv_planner.geometry.polygon import Polygon
from msv_planner.geometry.polyhedron import (
    Polyhedron,
    appendix_facet_rates,
    appendix_swept_volume_rate,
)

__all__ = [
    "BODIES_2D",
    "BODIES_3D",
    "Polygon",
    "Polyhedron",
    "appendix_facet_rates",
    "appendix_swept_volume_rate",
    "arrowhead",
    "bracket",
    "regular_polygon",
    "rod",
    "rod3d",
]
