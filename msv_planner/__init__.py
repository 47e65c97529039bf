"""msv_planner: motion planning with the minimum swept-volume metric.

Layers (each imports only those above it): ``geometry`` (bodies and G_B) -> ``systems`` (kinematics,
Lie group, F) -> ``metric`` (geodesics, d', Riemannian baseline) -> ``planning`` (RRT, scenes,
collision) -> ``ros`` (the node). See docs/design.md.
"""

import importlib.metadata

from msv_planner.geometry import Polygon, Polyhedron
from msv_planner.metric import (
    GeodesicResult,
    Metric,
    RiemannianMetric,
    SweptVolumeMetric,
    distance,
    distances,
    geodesic,
    geodesics,
    make_metric,
    path_swept_volume,
)
from msv_planner.systems import (
    KinematicSystem,
    load_system,
    planar_arm,
    rigid_body_2d,
    rigid_body_3d,
)

try:
    __version__ = importlib.metadata.version("msv_planner")  # pyproject.toml's, as installed
except importlib.metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "GeodesicResult",
    "KinematicSystem",
    "Metric",
    "Polygon",
    "Polyhedron",
    "RiemannianMetric",
    "rigid_body_2d",
    "rigid_body_3d",
    "SweptVolumeMetric",
    "distance",
    "distances",
    "geodesic",
    "geodesics",
    "load_system",
    "make_metric",
    "path_swept_volume",
    "planar_arm",
]
