"""Systems layer: kinematic systems (Pinocchio models + bodies) and the Finsler metric F."""

from msv_planner.systems.builders import (
    BUILTIN_SYSTEMS,
    load_system,
    planar_arm,
    planar_arm_urdf,
    rigid_body_2d,
    rigid_body_3d,
)
from msv_planner.systems.spaces import JointSpace, SE2Space, SE3Space, wrap_angle
from msv_planner.systems.system import KinematicSystem, LinkBody
from msv_planner.systems.urdf import UrdfError

__all__ = [
    "BUILTIN_SYSTEMS",
    "JointSpace",
    "KinematicSystem",
    "LinkBody",
    "rigid_body_2d",
    "rigid_body_3d",
    "SE2Space",
    "SE3Space",
    "UrdfError",
    "load_system",
    "planar_arm",
    "planar_arm_urdf",
    "wrap_angle",
]
