"""Validity checkers: bodies against obstacles inside a box-shaped workspace.

Two back ends behind one interface (OMPL's ``StateValidityChecker`` plus a motion check):

- :class:`PolygonChecker` (planar systems): shapely polygons of the bodies against a
  ``shapely.STRtree`` of the obstacle footprints (boxes, discs), vectorised over many
  configurations.
- :class:`CoalChecker` (arms, SE(3) bodies): the links of the system's Pinocchio
  ``GeometryModel`` (or an SE(3) body's convex hull) against one coal broad-phase structure of
  the obstacles (boxes, spheres, cylinders), and spatial arms against themselves (links on
  non-adjacent joints, less the SRDF's disabled pairs). Planar arms take 2D obstacles, extruded
  along z; spatial models (UR5, rod3d) take 3D ones (:class:`Box3D`, ...) at their full 3D pose.

Both build their obstacle structure once, in time linear in the number of obstacles.

A configuration is valid when it respects the system's coordinate limits and its bodies keep a
clearance ``margin`` from every obstacle and from the border of the workspace ``bounds`` (a
rectangle ``(2, 2)`` for planar systems, an axis-aligned box ``(2, 3)`` for spatial arms): the
obstacles are grown, and the workspace shrunk, by ``margin`` on every side. Obstacles: boxes and
discs (:mod:`~msv_planner.planning.obstacles`) in the plane; boxes, spheres and cylinders in
space. Links of a spatial arm on non-adjacent joints keep ``2 margin`` from each other (both
move), except the pairs its SRDF disables (MoveIt's convention); planar arms are not checked for
self-collision.

A motion (a discrete path, see :mod:`msv_planner.planning.motion`) is valid when the configurations
along it are, checked so that no vertex moves more than ``resolution`` metres between two checks.
With the default ``margin = MARGIN_FACTOR * resolution`` (just over half of it) the *continuous*
motion is then collision-free, not only its checked configurations: a rigid link's displacement
``x -> (R - I) x + t`` is largest at a vertex, so between two checks every point of a link travels
at most about ``resolution`` (arcs are up to 1 % longer than the chords ``subdivide`` measures) and
stays within ``margin`` of where it was at one of the two checks, where the link had that clearance.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin
import shapely

from msv_planner.planning.motion import subdivide, world_vertices
from msv_planner.planning.obstacles import Cylinder3D, Disc, Sphere3D
from msv_planner.systems import KinematicSystem
from msv_planner.systems.batched import joint_placements_many
from msv_planner.systems.urdf import link_name, self_collision_pairs, shipped_srdf

DEFAULT_RESOLUTION = 0.01  # m of vertex motion between two checks
MARGIN_FACTOR = 1.01 / 2  # default clearance margin = MARGIN_FACTOR * resolution (see above)
OBSTACLE_HEIGHT = 2.0  # m, z extent of obstacle boxes for planar arms (links are 0.1 thick)


@dataclass(frozen=True)
class Box:
    """A box obstacle: ``center`` (m, world xy), ``size`` (m, full side lengths), ``yaw`` (rad)."""

    center: tuple[float, float]
    size: tuple[float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:  # plain floats: hashable, and printed plainly in messages
        object.__setattr__(self, "center", tuple(float(x) for x in self.center))
        object.__setattr__(self, "size", tuple(float(x) for x in self.size))
        object.__setattr__(self, "yaw", float(self.yaw))

    def corners(self) -> np.ndarray:
        """Corners in the world frame, counter-clockwise, ``(4, 2)`` (m)."""
        half = 0.5 * np.asarray(self.size, dtype=float)
        local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center, dtype=float)

    def grown(self, margin: float) -> Box:
        """The box with every side pushed out by ``margin`` (m): it holds every point within
        ``margin`` of this box."""
        return Box(self.center, tuple(float(x) + 2 * margin for x in self.size), self.yaw)

    @property
    def thickness(self) -> float:
        """Smallest side (m)."""
        return float(min(self.size))


@dataclass(frozen=True)
class Box3D:
    """A box obstacle in space: ``center`` (m, world xyz), ``size`` (m, full side lengths along its
    own axes), ``quaternion`` ``(x, y, z, w)`` of its orientation (ROS order, unit norm)."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        center, size = np.asarray(self.center, float), np.asarray(self.size, float)
        quaternion = np.asarray(self.quaternion, float)
        if center.shape != (3,) or size.shape != (3,) or quaternion.shape != (4,):
            raise ValueError(
                f"Box3D needs center (3,), size (3,), quaternion (4,), got {self.center!r}, "
                f"{self.size!r}, {self.quaternion!r}"
            )
        if not np.all(np.isfinite(np.r_[center, size, quaternion])) or np.any(size <= 0):
            raise ValueError(f"Box3D needs finite values and a positive size, got {self!r}")
        if abs(np.linalg.norm(quaternion) - 1.0) > 1e-6:
            raise ValueError(f"Box3D quaternion {self.quaternion!r} is not a unit quaternion")
        for name, value in (("center", center), ("size", size), ("quaternion", quaternion)):
            object.__setattr__(self, name, tuple(float(x) for x in value))  # hashable, comparable

    @classmethod
    def from_rpy(cls, center, size, rpy=(0.0, 0.0, 0.0)) -> Box3D:
        """A box rotated by roll, pitch, yaw (rad, fixed axes x then y then z, as URDF)."""
        quaternion = pin.Quaternion(pin.rpy.rpyToMatrix(*map(float, rpy))).coeffs()  # x y z w
        return cls(_floats(center), _floats(size), _floats(quaternion))

    def grown(self, margin: float) -> Box3D:
        """The box with every face pushed out by ``margin`` (m): it holds every point within
        ``margin`` of this box."""
        return Box3D(self.center, tuple(x + 2 * margin for x in self.size), self.quaternion)

    @property
    def thickness(self) -> float:
        """Smallest side (m)."""
        return float(min(self.size))

    def rotation(self) -> np.ndarray:
        """Rotation matrix ``(3, 3)`` of the box axes in the world frame."""
        x, y, z, w = self.quaternion
        return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()

    def placement(self) -> pin.SE3:
        """The box frame in the world (its centre, its axes)."""
        return pin.SE3(self.rotation(), np.asarray(self.center, dtype=float))

    def corners(self) -> np.ndarray:
        """The 8 corners in the world frame, ``(8, 3)`` (m); index bits 0/1/2 = -/+ x, y, z."""
        signs = np.array([[(k >> i & 1) * 2 - 1 for i in range(3)] for k in range(8)])
        local = signs * 0.5 * np.asarray(self.size, dtype=float)
        return local @ self.rotation().T + np.asarray(self.center, dtype=float)


def _floats(values) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


#: obstacle types of planar systems and of spatial ones
PLANAR_OBSTACLES = (Box, Disc)
SPATIAL_OBSTACLES = (Box3D, Sphere3D, Cylinder3D)
Obstacle = Box | Disc | Box3D | Sphere3D | Cylinder3D


class CollisionChecker:
    """Common part of the checkers: limits, workspace bounds, motion subdivision.

    Parameters
    ----------
    system : KinematicSystem
    obstacles : sequence of Box (planar systems) or Box3D (spatial arms)
    bounds : array_like, shape (2, 2) or (2, 3)
        Workspace ``[[x_min, y_min], [x_max, y_max]]`` (m; planar systems) or
        ``[[x_min, y_min, z_min], [x_max, y_max, z_max]]`` (spatial arms); bodies must stay inside.
    resolution : float
        Largest vertex displacement (m) between two checks along a motion.
    margin : float, optional
        Clearance (m) kept from the obstacles and the workspace border; default
        ``MARGIN_FACTOR * resolution``, which makes valid motions collision-free between checks.
    """

    def __init__(
        self,
        system: KinematicSystem,
        obstacles: Sequence[Box | Box3D],
        bounds: np.ndarray,
        resolution: float = DEFAULT_RESOLUTION,
        margin: float | None = None,
    ) -> None:
        if not resolution > 0:
            raise ValueError(f"resolution must be positive (m), got {resolution}")
        margin = MARGIN_FACTOR * resolution if margin is None else float(margin)
        if not margin >= 0:
            raise ValueError(f"margin must be >= 0 (m), got {margin}")
        self.system = system
        self.obstacles = tuple(obstacles)
        self.bounds = np.asarray(bounds, dtype=float)
        dim = workspace_dimension(system)
        if self.bounds.shape != (2, dim) or np.any(self.bounds[1] <= self.bounds[0]):
            expected = "[[x_min, y_min], [x_max, y_max]]"
            if dim == 3:
                expected = "[[x_min, y_min, z_min], [x_max, y_max, z_max]]"
            raise ValueError(f"bounds of {system.name!r} must be {expected}, got {bounds!r}")
        kinds = PLANAR_OBSTACLES if dim == 2 else SPATIAL_OBSTACLES
        for i, obstacle in enumerate(self.obstacles):
            if not isinstance(obstacle, kinds):
                takes = (
                    "is planar and takes 2D Box, Disc" if dim == 2 else "moves in space and takes"
                )
                if dim == 3:
                    takes += " Box3D, Sphere3D, Cylinder3D"
                raise ValueError(
                    f"obstacle {i} is a {type(obstacle).__name__}: system {system.name!r} "
                    f"{takes} obstacles"
                )
        self.resolution = float(resolution)
        self.margin = margin
        self._grown = tuple(box.grown(margin) for box in self.obstacles)  # what is tested
        if np.any(self.bounds[1] - self.bounds[0] <= 2 * margin):
            raise ValueError(f"bounds {bounds!r} are too small for the {margin:g} m margin")
        self.checks = 0  # configurations checked so far (statistics)
        self._options: dict = {}  # back-end constructor options, for the relaxed twins
        self._relaxed: dict[float, CollisionChecker] = {}

    # ------------------------------------------------------------------ configurations
    def is_valid(self, q: np.ndarray) -> bool:
        """True when ``q`` is inside the limits and the workspace and collision-free."""
        return bool(self.valid_many(np.atleast_2d(q))[0])

    def valid_many(self, configurations: np.ndarray) -> np.ndarray:
        """Validity of each row of ``(K, nq)``; boolean ``(K,)``."""
        q = np.atleast_2d(np.asarray(configurations, dtype=float))
        self.checks += len(q)
        ok = self._in_limits(q) & self._in_workspace(world_vertices(self.system, q))
        if np.any(ok):
            ok[ok] = ~self._collides(q[ok])
        return ok

    def explain(self, q: np.ndarray) -> str | None:
        """Why ``q`` is invalid ("outside ...", "in collision with obstacle i"), or None if valid."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.system.nq,) or not np.all(np.isfinite(q)):
            return f"has shape {q.shape} or non-finite values, expected ({self.system.nq},) finite"
        if not self._in_limits(q[None])[0]:
            return f"is outside the coordinate limits of system {self.system.name!r}"
        vertices = world_vertices(self.system, q)
        if not self._in_workspace(vertices)[0]:
            lo, hi = self.bounds
            box = " x ".join(f"[{a:g}, {b:g}]" for a, b in zip(lo, hi))
            return (
                f"is out of bounds: the body leaves the workspace {box} m (or comes within the "
                f"{self.margin:g} m clearance margin of its border)"
            )
        hits = self.colliding_obstacles(q)
        if hits:
            return (
                f"is in collision with obstacle {hits[0]} ({self.obstacles[hits[0]]}), or within "
                f"the {self.margin:g} m clearance margin of it"
            )
        links = self.self_collisions(q)
        if links:
            a, b = links[0]
            return (
                f"is in self-collision: links {a!r} and {b!r} touch, or come within the "
                f"{2 * self.margin:g} m self-clearance of each other"
            )
        return None

    def colliding_obstacles(self, q: np.ndarray) -> list[int]:
        """Indices of the obstacles that the bodies at ``q`` touch or come within ``margin`` of."""
        raise NotImplementedError

    def self_collisions(self, q: np.ndarray) -> list[tuple[str, str]]:
        """Link pairs in self-collision at ``q`` (spatial arms; none for other systems)."""
        return []

    # ------------------------------------------------------------------ motions
    def motion_valid(self, path: np.ndarray) -> bool:
        """True when the whole motion along ``path`` ``(K, nq)`` is valid (see module docstring).

        The far end is checked first, before the path is subdivided (RRT extensions fail there
        most often), then every checkpoint."""
        path = np.atleast_2d(np.asarray(path, dtype=float))
        if not self.valid_many(path[-1:])[0]:
            return False
        return bool(self.valid_many(self.checkpoints(path)[:-1]).all())

    def motion_valid_within(self, path: np.ndarray, tolerance: float) -> bool:
        """``motion_valid`` with every obstacle shrunk and the workspace grown by ``tolerance``
        (m): a motion refused here comes more than ``tolerance`` inside an obstacle's margin
        somewhere. Planners use it to decide whether a nearby motion (a solved geodesic in place
        of a tabulated one) may be valid; obstacles thinner than ``2 tolerance`` are dropped."""
        if not tolerance >= 0:
            raise ValueError(f"tolerance must be >= 0 (m), got {tolerance}")
        key = float(tolerance)
        if key not in self._relaxed:
            obstacles = [box.grown(-key) for box in self.obstacles if box.thickness > 2 * key]
            bounds = self.bounds + np.array([[-key], [key]])
            self._relaxed[key] = type(self)(
                self.system, obstacles, bounds, self.resolution, self.margin, **self._options
            )
        return self._relaxed[key].motion_valid(path)

    def checkpoints(self, path: np.ndarray) -> np.ndarray:
        """The configurations checked along ``path``: ``subdivide(path, resolution)``."""
        return subdivide(self.system, path, self.resolution)

    # ------------------------------------------------------------------ back-end hooks
    def _collides(self, configurations: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _in_limits(self, q: np.ndarray) -> np.ndarray:
        lower, upper = self.system.lower, self.system.upper
        return np.all((q >= lower - 1e-9) & (q <= upper + 1e-9), axis=1)

    def _in_workspace(self, vertices: np.ndarray) -> np.ndarray:
        points = vertices[..., : self.bounds.shape[1]]
        lo, hi = self.bounds[0] + self.margin, self.bounds[1] - self.margin
        return np.all((points >= lo) & (points <= hi), axis=(1, 2))


class PolygonChecker(CollisionChecker):
    """Planar bodies against the obstacle boxes with shapely (exact polygon intersection).

    The grown boxes are indexed once in a ``shapely.STRtree`` (set-up linear in the number of
    obstacles, queries logarithmic), queried for every body polygon of many configurations at
    once."""

    def __init__(
        self, system, obstacles, bounds, resolution=DEFAULT_RESOLUTION, margin=None
    ) -> None:
        if not system.planar:
            raise ValueError(
                f"model {system.name!r} moves in space: it takes 3D boxes (Box3D), not planar ones"
            )
        super().__init__(system, obstacles, bounds, resolution, margin)
        self._sizes = [len(b.shape.vertices) for b in system.bodies]
        self._boxes = obstacle_polygons(self._grown)
        self._tree = shapely.STRtree(self._boxes)

    def _polygons(self, configurations: np.ndarray) -> list[np.ndarray]:
        """One shapely polygon array ``(K,)`` per body."""
        vertices = world_vertices(self.system, configurations)
        split = np.cumsum(self._sizes)[:-1]
        return [shapely.polygons(part) for part in np.split(vertices, split, axis=1)]

    def _collides(self, configurations: np.ndarray) -> np.ndarray:
        hits = np.zeros(len(configurations), dtype=bool)
        if not len(self._boxes):
            return hits
        for polygons in self._polygons(configurations):
            touching, _ = self._tree.query(polygons, predicate="intersects")
            hits[touching] = True
        return hits

    def colliding_obstacles(self, q: np.ndarray) -> list[int]:
        if not len(self._boxes):
            return []
        hits: set[int] = set()
        for polygons in self._polygons(np.atleast_2d(q)):
            _, boxes = self._tree.query(polygons, predicate="intersects")
            hits.update(int(i) for i in boxes)
        return sorted(hits)


def box_corners(boxes: Sequence[Box]) -> np.ndarray:
    """Corners of many 2D boxes at once, ``(N, 4, 2)`` (as :meth:`Box.corners`)."""
    if not len(boxes):
        return np.zeros((0, 4, 2))
    centers = np.array([b.center for b in boxes], dtype=float)
    half = 0.5 * np.array([b.size for b in boxes], dtype=float)
    yaw = np.array([b.yaw for b in boxes], dtype=float)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)[None] * half[:, None, :]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    x = local[..., 0] * c - local[..., 1] * s + centers[:, :1]
    y = local[..., 0] * s + local[..., 1] * c + centers[:, 1:]
    return np.stack([x, y], axis=-1)


def obstacle_polygons(obstacles: Sequence[Box | Disc]) -> np.ndarray:
    """Shapely polygons of planar obstacles, in order: boxes exactly (all at once), discs as
    circumscribing polygons (:meth:`Disc.outline`)."""
    out = np.empty(len(obstacles), dtype=object)
    boxes = [i for i, item in enumerate(obstacles) if isinstance(item, Box)]
    if boxes:
        out[boxes] = shapely.polygons(box_corners([obstacles[i] for i in boxes]))
    for i, item in enumerate(obstacles):
        if isinstance(item, Disc):
            out[i] = shapely.Polygon(item.outline())
    return out


class SetupCancelled(Exception):  # noqa: N818 - an outcome, not an error
    """A checker's construction was stopped by its ``stop()`` callable."""


class CoalChecker(CollisionChecker):
    """Arms and SE(3) bodies against obstacle boxes with coal, through one broad-phase structure.

    Obstacles (grown by the margin) are ``coal.Box`` objects registered once in a
    ``coal.DynamicAABBTreeCollisionManager`` (set-up linear in the number of obstacles, queries
    logarithmic): for planar arms ``coal.Box(size_x, size_y, height)`` centred at z = 0
    (``height`` = :data:`OBSTACLE_HEIGHT`), for spatial models ``coal.Box(*size)`` at the
    :class:`Box3D`'s pose. The moving links are the geometry objects of an arm's Pinocchio
    ``GeometryModel`` (the fixed base link included), or, for an SE(3) body, the convex hull of
    its polyhedron (exact for convex bodies such as ``rod3d``, conservative otherwise), placed by
    Pinocchio's forward kinematics. Spheres and cylinders are ``coal.Sphere`` / ``coal.Cylinder``
    (a planar disc: an upright cylinder). Spatial arms: the pairs of
    :func:`~msv_planner.systems.urdf.self_collision_pairs` are checked against each other too.
    One checker owns its placement data: use one checker per thread.
    """

    def __init__(
        self,
        system,
        obstacles,
        bounds,
        resolution=DEFAULT_RESOLUTION,
        margin=None,
        height=OBSTACLE_HEIGHT,
        stop=None,
        srdf=None,
    ) -> None:
        spatial_body = system.is_rigid_body and not system.planar  # its polyhedron's hull
        if system.geometry_model is None and not spatial_body:
            raise ValueError(f"system {system.name!r} has no geometry_model (a URDF arm is needed)")
        super().__init__(system, obstacles, bounds, resolution, margin)
        self._options = {"height": height}
        self._links = _link_objects(system)  # (joint id, placement in the joint, object)
        self._shapes, self._objects = [], []  # the obstacles (shapes kept alive with them)
        self._manager = coal.DynamicAABBTreeCollisionManager()
        lower, upper = [], []
        for i, box in enumerate(self._grown):
            if stop is not None and i % 1000 == 0 and stop():
                raise SetupCancelled(f"after {i} of {len(self._grown)} obstacles")
            shape, rotation, center = coal_shape(box, height)
            item = coal.CollisionObject(shape, coal.Transform3s(rotation, center))
            item.computeAABB()
            aabb = item.getAABB()
            lower.append(np.array(aabb.min_))
            upper.append(np.array(aabb.max_))
            self._manager.registerObject(item)
            self._shapes.append(shape)
            self._objects.append(item)
        self._manager.setup()
        self._lower = np.array(lower).reshape(-1, 3)
        self._upper = np.array(upper).reshape(-1, 3)
        self._data = system.model.createData()
        self._request = coal.CollisionRequest()
        self.srdf = shipped_srdf(system) if srdf is None else (srdf or None)
        self._options["srdf"] = self.srdf or ""
        self._pairs = self_collision_pairs(system, self.srdf)  # geometry-object index pairs
        # two moving links: each point stays within `margin` of a checked place, so together
        # they keep twice the margin (see the module docstring)
        self._self_request = coal.CollisionRequest()
        self._self_request.security_margin = 2 * self.margin

    def _placements(self, configurations: np.ndarray) -> list:
        """Per configuration, the world transform of every link (``[(R, t), ...]``): arms by the
        batched recursion over all rows at once, SE(3) bodies by Pinocchio row by row."""
        if not self.system.is_rigid_body:
            rotations, translations = joint_placements_many(self.system, configurations)
            out = []
            for rotation, translation in zip(rotations, translations):
                links = []
                for joint_id, placement, _ in self._links:
                    r = rotation[joint_id]
                    links.append(
                        (r @ placement.rotation, translation[joint_id] + r @ placement.translation)
                    )
                out.append(links)
            return out
        out = []
        for q in configurations:
            pin.forwardKinematics(self.system.model, self._data, self.system.to_pinocchio(q))
            links = []
            for joint_id, placement, _ in self._links:
                world = self._data.oMi[joint_id] * placement
                links.append((world.rotation, world.translation))
            out.append(links)
        return out

    def _place(self, q: np.ndarray, links: list | None = None) -> None:
        links = self._placements(np.atleast_2d(q))[0] if links is None else links
        for (rotation, translation), (_, _, link) in zip(links, self._links):
            link.setTransform(coal.Transform3s(rotation, translation))
            link.computeAABB()

    def _collide_one(self, q: np.ndarray, links: list | None = None) -> bool:
        if not self._objects and not self._pairs:
            return False
        self._place(q, links)
        for _, _, link in self._links if self._objects else ():
            callback = coal.CollisionCallBackDefault()
            self._manager.collide(link, callback)
            if callback.data.result.isCollision():
                return True
        return any(self._pair_collides(i, j) for i, j in self._pairs)

    def _pair_collides(self, i: int, j: int) -> bool:
        result = coal.CollisionResult()
        return bool(coal.collide(self._links[i][2], self._links[j][2], self._self_request, result))

    def self_collisions(self, q: np.ndarray) -> list[tuple[str, str]]:
        if not self._pairs:
            return []
        self._place(np.asarray(q, dtype=float))
        return [
            (link_name(self.system, i), link_name(self.system, j))
            for i, j in self._pairs
            if self._pair_collides(i, j)
        ]

    def _collides(self, configurations: np.ndarray) -> np.ndarray:
        if not self._objects and not self._pairs:
            return np.zeros(len(configurations), dtype=bool)
        placements = self._placements(configurations)
        return np.array(
            [self._collide_one(q, links) for q, links in zip(configurations, placements)],
            dtype=bool,
        )

    def colliding_obstacles(self, q: np.ndarray) -> list[int]:
        if not self._objects:
            return []
        self._place(np.asarray(q, dtype=float))
        hits = set()
        for _, _, link in self._links:
            aabb = link.getAABB()
            low, high = np.array(aabb.min_), np.array(aabb.max_)
            near = np.all((self._lower <= high) & (self._upper >= low), axis=1)
            for i in np.flatnonzero(near):
                result = coal.CollisionResult()
                if coal.collide(link, self._objects[i], self._request, result):
                    hits.add(int(i))
        return sorted(hits)


def _link_objects(system: KinematicSystem) -> list[tuple[int, pin.SE3, coal.CollisionObject]]:
    """The moving collision objects of a system: ``(joint id, placement in the joint, object)``."""
    if system.geometry_model is not None:
        out = []
        for geometry in system.geometry_model.geometryObjects:
            item = coal.CollisionObject(geometry.geometry, coal.Transform3s())
            out.append((int(geometry.parentJoint), pin.SE3(geometry.placement), item))
        return out
    out = []
    for body in system.bodies:
        points = coal.StdVec_Vec3s()
        for vertex in np.asarray(body.shape.vertices, dtype=float):
            points.append(vertex)
        hull = coal.Convex.convexHull(points, False, None)
        out.append((int(body.joint_id), pin.SE3.Identity(), coal.CollisionObject(hull)))
    return out


def coal_shape(obstacle: Obstacle, height: float = OBSTACLE_HEIGHT):
    """``(coal shape, rotation (3, 3), centre (3,))`` of an obstacle; planar ones are extruded
    ``height`` m along z, centred at z = 0 (for planar arms)."""
    if isinstance(obstacle, Box3D):
        return (
            coal.Box(*map(float, obstacle.size)),
            obstacle.rotation(),
            np.asarray(obstacle.center),
        )
    if isinstance(obstacle, Sphere3D):
        return coal.Sphere(float(obstacle.radius)), np.eye(3), np.asarray(obstacle.center)
    if isinstance(obstacle, Cylinder3D):
        shape = coal.Cylinder(float(obstacle.radius), float(obstacle.height))
        return shape, obstacle.rotation(), np.asarray(obstacle.center, dtype=float)
    center = np.r_[np.asarray(obstacle.center, dtype=float), 0.0]
    if isinstance(obstacle, Disc):
        return coal.Cylinder(float(obstacle.radius), float(height)), np.eye(3), center
    size = obstacle.size
    shape = coal.Box(float(size[0]), float(size[1]), float(height))
    return shape, pin.utils.rotate("z", obstacle.yaw), center


def workspace_dimension(system: KinematicSystem) -> int:
    """2 for systems moving in the plane, 3 for spatial ones (bounds, obstacles, vertices)."""
    return 2 if system.planar else 3


def make_checker(
    system: KinematicSystem,
    obstacles: Sequence[Box | Box3D],
    bounds: np.ndarray,
    resolution: float = DEFAULT_RESOLUTION,
    backend: str | None = None,
    margin: float | None = None,
    stop=None,
    srdf=None,
) -> CollisionChecker:
    """The checker for a system: coal for arms with a geometry model and SE(3) bodies, shapely
    otherwise.

    ``backend`` forces "shapely" or "coal" (e.g. to cross-check one against the other);
    ``margin`` defaults to ``MARGIN_FACTOR * resolution`` (see the module docstring); ``stop()``
    is polled while a coal structure is built (SetupCancelled when True; shapely builds its
    index in one vectorised call). Spatial arms are also checked for self-collision: links on
    non-adjacent joints, less the ``disable_collisions`` pairs of ``srdf`` (a path; None: the
    SRDF shipped with a built-in model of the same name; "": none).
    """
    if backend is None:
        # coal: free bodies in space (their polyhedra's hulls) and arms with a geometry model
        coal_ok = not system.planar if system.is_rigid_body else system.geometry_model is not None
        backend = "coal" if coal_ok else "shapely"
    if backend == "coal":
        return CoalChecker(system, obstacles, bounds, resolution, margin, stop=stop, srdf=srdf)
    if backend == "shapely":
        return PolygonChecker(system, obstacles, bounds, resolution, margin)
    raise ValueError(f"unknown collision backend {backend!r}: expected 'shapely' or 'coal'")
