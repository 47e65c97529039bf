"""Arms from URDF through Pinocchio: the kinematic model and each link's collision geometry as a body.

Collision geometry becomes the bodies ``B_i`` of F, expressed in the frame of the joint that carries
the link. Supported shapes (from coal): boxes exactly; cylinders, capsules and spheres as polyhedra
with ``RESOLUTION`` sides (an approximation from inside, stated here); meshes as closed polyhedra, or
their convex hull when the mesh is not a closed 2-manifold.

A *planar* arm moves in the xy plane of its joint frames (all joint axes along z): its bodies are
the footprints of the boxes in that plane and F is an area rate.
"""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from msv_planner.geometry import Polygon, Polyhedron
from msv_planner.systems.system import KinematicSystem, LinkBody

RESOLUTION = 24  # sides of the polygons approximating round collision shapes


class UrdfError(ValueError):
    """The URDF could not be read or does not describe a system this package handles."""


def arm_from_urdf(
    urdf: str | Path, planar: bool = False, package_dirs: list[str] | None = None
) -> KinematicSystem:
    """Load a fixed-base arm from a URDF file path or an XML string, through Pinocchio.

    Parameters
    ----------
    urdf : str or Path
        Path to a ``.urdf`` file, or the URDF XML itself (a string starting with ``<``).
    planar : bool
        Treat the arm as planar (joint axes along z, link footprints in the xy planes).
    package_dirs : list of str, optional
        Where ``package://`` mesh URIs are looked up.
    """
    text = str(urdf)
    try:
        if text.lstrip().startswith("<"):
            model = pin.buildModelFromXML(text)
            geometry = pin.buildGeomFromUrdfString(
                model, text, pin.GeometryType.COLLISION, package_dirs=package_dirs
            )
        else:
            if not Path(text).is_file():
                raise UrdfError(f"URDF file not found: {text}")
            model = pin.buildModelFromUrdf(text)
            dirs = package_dirs or [str(Path(text).parent)]
            geometry = pin.buildGeomFromUrdf(
                model, text, pin.GeometryType.COLLISION, package_dirs=dirs
            )
    except UrdfError:
        raise
    except (RuntimeError, ValueError, OSError) as error:
        raise UrdfError(f"URDF failed to parse: {error}") from error
    bodies = tuple(_body_from_geometry(obj, planar) for obj in geometry.geometryObjects)
    if not bodies:
        raise UrdfError(f"URDF {model.name!r} has no collision geometry: F would be zero")
    if planar:
        _check_planar(model)
    return KinematicSystem(
        name=model.name,
        kind="arm",
        model=model,
        bodies=bodies,
        planar=planar,
        geometry_model=geometry,
    )


def _check_planar(model: pin.Model) -> None:
    for j in range(1, model.njoints):
        joint = model.joints[j]
        axis_ok = joint.shortname() in ("JointModelRZ", "JointModelRUBZ")
        placement = model.jointPlacements[j]
        in_plane = abs(placement.translation[2]) < 1e-9 and np.allclose(
            placement.rotation[:, 2], [0, 0, 1], atol=1e-9
        )
        if not (axis_ok and in_plane):
            raise UrdfError(
                f"joint {model.names[j]!r} is not a z-axis revolute joint in the plane: "
                "the arm cannot be loaded as planar"
            )


def _body_from_geometry(obj: pin.GeometryObject, planar: bool) -> LinkBody:
    """The collision object as a shape in its parent joint's frame."""
    vertices, faces = _shape_mesh(obj)
    placement = obj.placement
    vertices = vertices @ placement.rotation.T + placement.translation
    if planar:
        return LinkBody(obj.parentJoint, _footprint(vertices, obj.name), obj.name)
    return LinkBody(obj.parentJoint, Polyhedron(vertices, faces), obj.name)


def _footprint(vertices: np.ndarray, name: str) -> Polygon:
    """The xy footprint of a prism whose axis is z (a box or cylinder standing in the plane)."""
    z = vertices[:, 2]
    top = vertices[np.isclose(z, z.max())]
    bottom = vertices[np.isclose(z, z.min())]
    if len(top) != len(bottom) or not np.allclose(
        np.sort(top[:, :2], axis=0), np.sort(bottom[:, :2], axis=0)
    ):
        raise UrdfError(f"collision shape {name!r} is not a prism along z: no planar footprint")
    hull_order = _convex_order(top[:, :2])
    return Polygon(top[hull_order, :2])


def _convex_order(points: np.ndarray) -> np.ndarray:
    centre = points.mean(axis=0)
    return np.argsort(np.arctan2(points[:, 1] - centre[1], points[:, 0] - centre[0]))


def _shape_mesh(obj: pin.GeometryObject) -> tuple[np.ndarray, list[list[int]]]:
    """Vertices and faces of a coal collision shape, in the geometry object's own frame."""
    geom = obj.geometry
    if isinstance(geom, coal.Box):
        shape = Polyhedron.box(2 * np.asarray(geom.halfSide))
    elif isinstance(geom, coal.Cylinder):
        shape = _prism(geom.radius, 2 * geom.halfLength)
    elif isinstance(geom, coal.Capsule):
        shape = _capsule(geom.radius, 2 * geom.halfLength)
    elif isinstance(geom, coal.Sphere):
        shape = _capsule(geom.radius, 0.0)
    elif isinstance(geom, coal.BVHModelBase | coal.ConvexBase):
        return _mesh(geom, obj.name, getattr(obj, "meshScale", np.ones(3)))
    else:
        raise UrdfError(f"collision shape {obj.name!r} of type {type(geom).__name__} unsupported")
    return shape.vertices, [list(f) for f in shape.faces]


def _prism(radius: float, length: float) -> Polyhedron:
    angles = np.linspace(0, 2 * np.pi, RESOLUTION, endpoint=False)
    return Polyhedron.extrude(Polygon(radius * np.c_[np.cos(angles), np.sin(angles)]), length)


def _capsule(radius: float, length: float) -> Polyhedron:
    points = []
    for polar in np.linspace(0, np.pi, RESOLUTION // 2 + 1):
        ring = RESOLUTION if 0 < polar < np.pi else 1
        for azimuth in np.linspace(0, 2 * np.pi, ring, endpoint=False):
            z = radius * np.cos(polar)
            point = [
                radius * np.sin(polar) * np.cos(azimuth),
                radius * np.sin(polar) * np.sin(azimuth),
            ]
            points.append([*point, z + np.sign(z) * length / 2])
            if length > 0 and 0 < polar < np.pi and abs(z) < 1e-12:
                points.append([*point, -length / 2])
    return Polyhedron.convex_hull(np.array(points))


def _mesh(geom, name: str, scale: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    vertices = np.array([geom.vertices(i) for i in range(geom.num_vertices)]) * scale
    faces = []
    if hasattr(geom, "num_tris"):
        faces = [
            [int(i) for i in (t[0], t[1], t[2])]
            for t in (geom.tri_indices(k) for k in range(geom.num_tris))
        ]
    try:
        shape = Polyhedron(vertices, faces)
    except ValueError:
        shape = Polyhedron.convex_hull(vertices)  # open or non-manifold mesh: its convex hull
    return shape.vertices, [list(f) for f in shape.faces]


def shipped_srdf(system: KinematicSystem) -> Path | None:
    """The SRDF shipped next to a built-in URDF of the same name (``data/ur5.srdf``), if any."""
    path = Path(__file__).parent / "data" / f"{system.name}.srdf"
    return path if path.is_file() else None


def disabled_pairs(srdf: str | Path) -> set[frozenset[str]]:
    """The ``disable_collisions`` link pairs of an SRDF file (MoveIt's convention)."""
    import xml.etree.ElementTree as ElementTree

    try:
        root = ElementTree.parse(str(srdf)).getroot()
    except (OSError, ElementTree.ParseError) as error:
        raise UrdfError(f"SRDF {srdf} cannot be read: {error}") from error
    pairs = set()
    for item in root.iter("disable_collisions"):
        a, b = item.get("link1"), item.get("link2")
        if not a or not b:
            raise UrdfError(f"SRDF {srdf}: disable_collisions needs link1 and link2")
        pairs.add(frozenset((a, b)))
    return pairs


def link_name(system: KinematicSystem, index: int) -> str:
    """The URDF link of geometry object ``index`` of a system's geometry model."""
    geometry = system.geometry_model.geometryObjects[index]
    return system.model.frames[geometry.parentFrame].name


def self_collision_pairs(
    system: KinematicSystem, srdf: str | Path | None = None
) -> list[tuple[int, int]]:
    """Geometry-object index pairs of a spatial arm to check against each other: links on
    non-adjacent joints (neither the same joint nor parent and child), minus the SRDF's
    ``disable_collisions`` pairs. Planar arms and free bodies: none."""
    if system.is_rigid_body or system.planar or system.geometry_model is None:
        return []
    disabled = disabled_pairs(srdf) if srdf else set()
    parents = system.model.parents
    objects = system.geometry_model.geometryObjects
    pairs = []
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            a, b = objects[i].parentJoint, objects[j].parentJoint
            if a == b or parents[a] == b or parents[b] == a:
                continue
            if frozenset((link_name(system, i), link_name(system, j))) in disabled:
                continue
            pairs.append((i, j))
    return pairs
