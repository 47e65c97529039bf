"""msv_planner: motion planning with the minimum swept-volume metric.

Layers (each imports only those above it): ``geometry`` (bodies and G_B) -> ``systems`` (kinematics,
Lie group, F) -> ``metric`` (geodesics, d', Riemannian baseline) -> ``planning`` (RRT, scenes,
collision) -> ``ros`` (the node). See docs/design.md.
"""

from msv_planner.geometry import Polygon, Polyhedron
from msv_planner.metric import (
    GeodesicResult,
    RiemannianMetric,
    SweptVolumeMetric,
    distance,
    distances,
    geodesic,
    geodesics,
    path_swept_volume,
)
from msv_planner.systems import (
    KinematicSystem,
    RigidBody2D,
    RigidBody3D,
    load_system,
    planar_arm,
)

__all__ = [
    "GeodesicResult",
    "KinematicSystem",
    "Polygon",
    "Polyhedron",
    "RiemannianMetric",
    "RigidBody2D",
    "RigidBody3D",
    "SweptVolumeMetric",
    "distance",
    "distances",
    "geodesic",
    "geodesics",
    "load_system",
    "path_swept_volume",
    "planar_arm",
]
