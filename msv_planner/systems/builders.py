"""Factories for kinematic systems: free bodies, planar arms, URDF arms and the built-in names."""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from msv_planner.geometry import Polygon, Polyhedron, bodies
from msv_planner.systems.system import KinematicSystem, LinkBody
from msv_planner.systems.urdf import arm_from_urdf

PLANAR_ARM_THICKNESS = 0.1  # m, thickness h of the shipped planar-arm URDF boxes (along z)


def rigid_body_2d(polygon: Polygon, name: str = "body") -> KinematicSystem:
    """A free body in SE(2): configuration ``[x, y, theta]``, tangent ``[vx, vy, omega]`` (body)."""
    model = pin.Model()
    model.name = name
    joint = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "root")
    return KinematicSystem(name, "se2", model, (LinkBody(joint, polygon, name),), planar=True)


def rigid_body_3d(polyhedron: Polyhedron, name: str = "body") -> KinematicSystem:
    """A free body in SE(3): configuration ``[x, y, z, qx, qy, qz, qw]``, tangent ``[v, omega]``."""
    model = pin.Model()
    model.name = name
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    return KinematicSystem(name, "se3", model, (LinkBody(joint, polyhedron, name),), planar=False)


def planar_arm_urdf(
    link_lengths: Sequence[float],
    width: float = 0.1,
    thickness: float = PLANAR_ARM_THICKNESS,
    name: str = "planar_arm",
) -> str:
    """URDF of a planar serial arm with continuous z joints, base fixed at the origin.

    Link ``i`` is the box ``[0, L_i] x [-w/2, w/2] x [-h/2, h/2]`` in its joint's frame; joint ``i+1``
    sits at ``(L_i, 0, 0)`` of joint ``i``'s frame.
    """
    lengths = [float(length) for length in link_lengths]
    if not lengths or min(lengths) <= 0 or width <= 0 or thickness <= 0:
        raise ValueError(
            f"planar arm needs positive link lengths, width and thickness, got "
            f"lengths={lengths}, width={width}, thickness={thickness}"
        )
    parts = [f'<robot name="{name}">', '<link name="base_link"/>']
    parent, offset = "base_link", 0.0
    for i, length in enumerate(lengths, start=1):
        parts += [
            f'<link name="link{i}"><collision><origin xyz="{length / 2} 0 0"/>'
            f'<geometry><box size="{length} {width} {thickness}"/></geometry></collision></link>',
            f'<joint name="joint{i}" type="continuous"><parent link="{parent}"/>'
            f'<child link="link{i}"/><origin xyz="{offset} 0 0"/><axis xyz="0 0 1"/></joint>',
        ]
        parent, offset = f"link{i}", length
    parts.append("</robot>")
    return "\n".join(parts)


def planar_arm(
    link_lengths: Sequence[float], width: float = 0.1, name: str = "planar_arm"
) -> KinematicSystem:
    """A planar serial arm of rectangular links (see :func:`planar_arm_urdf`), built through URDF."""
    return arm_from_urdf(planar_arm_urdf(link_lengths, width, name=name), planar=True)


def _urdf_path(name: str) -> Path:
    return Path(str(resources.files("msv_planner.systems") / "data" / f"{name}.urdf"))


_FREE_BODIES = {
    "rod": lambda: rigid_body_2d(bodies.rod(), "rod"),
    "arrowhead": lambda: rigid_body_2d(bodies.arrowhead(), "arrowhead"),
    "bracket": lambda: rigid_body_2d(bodies.bracket(), "bracket"),
    "polygon64": lambda: rigid_body_2d(bodies.regular_polygon(64), "polygon64"),
    "rod3d": lambda: rigid_body_3d(bodies.rod3d(), "rod3d"),
}
_PLANAR_ARMS = ("double_pendulum", "triple_pendulum")
_SPATIAL_ARMS = ("ur5",)
BUILTIN_SYSTEMS = (*_FREE_BODIES, *_PLANAR_ARMS, *_SPATIAL_ARMS)


def load_system(name_or_path: str | Path, planar: bool | None = None) -> KinematicSystem:
    """Load a built-in system by name, or an arm from a URDF path through Pinocchio.

    Built-ins: ``rod``, ``arrowhead``, ``bracket``, ``polygon64`` (SE(2)), ``rod3d`` (SE(3)),
    ``double_pendulum``, ``triple_pendulum`` (planar arms of unit links, width 0.1, shipped as URDF),
    ``ur5`` (a 3D arm: UR5 DH kinematics, box links, joint limits +-2 pi; ``data/ur5.urdf``).
    ``planar`` defaults to True for the built-in planar arms and False for ``ur5`` and URDF files.
    """
    key = str(name_or_path)
    if key in _FREE_BODIES:
        return _FREE_BODIES[key]()
    if key in _PLANAR_ARMS:
        system = arm_from_urdf(_urdf_path(key), planar=True if planar is None else planar)
        return system
    if key in _SPATIAL_ARMS:
        return arm_from_urdf(_urdf_path(key), planar=bool(planar))
    if key.endswith(".urdf") or key.lstrip().startswith("<") or Path(key).is_file():
        return arm_from_urdf(key, planar=bool(planar))
    raise ValueError(
        f"unknown system {key!r}: expected one of {', '.join(BUILTIN_SYSTEMS)} or a URDF path"
    )


def write_builtin_urdfs(directory: Path | None = None) -> None:
    """Regenerate the shipped planar-arm URDF files (run when their definition changes)."""
    directory = directory or _urdf_path("x").parent
    for name, links in (("double_pendulum", 2), ("triple_pendulum", 3)):
        text = planar_arm_urdf(np.ones(links), 0.1, name=name)
        (directory / f"{name}.urdf").write_text(text + "\n")
