"""``visualization_msgs/MarkerArray`` of a plan: obstacles, workspace, tree, path, body snapshots.

Namespaces: ``workspace``, ``obstacles``, ``tree`` (explored positions: body origin or end
effector, with tree edges), ``path``, ``snapshots`` (body outlines along the path), ``start`` and
``goal``. The first marker is a DELETEALL so each array replaces the previous plan's.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from msv_planner.planning import Box, Box3D, PlanReport, Scene
from msv_planner.planning.obstacles import Cylinder3D, Disc, Sphere3D
from msv_planner.planning.plotting import body_outlines, reference_points
from msv_planner.ros.conversions import yaw_quaternion

GREY = ColorRGBA(r=0.55, g=0.55, b=0.55, a=1.0)
BLACK = ColorRGBA(r=0.0, g=0.0, b=0.0, a=1.0)
GREEN_TREE = ColorRGBA(r=0.0, g=0.39, b=0.0, a=0.6)
BLUE = ColorRGBA(r=0.25, g=0.41, b=0.88, a=0.9)
RED = ColorRGBA(r=0.9, g=0.1, b=0.1, a=0.9)
GREEN = ColorRGBA(r=0.1, g=0.7, b=0.1, a=0.9)
LINE = 0.02  # m, line width


def _points(xy: np.ndarray) -> list[Point]:
    xy = np.atleast_2d(xy)
    z = xy[:, 2] if xy.shape[1] > 2 else np.zeros(len(xy))
    return [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in zip(xy[:, 0], xy[:, 1], z)]


def _marker(header: Header, ns: str, index: int, kind: int, color: ColorRGBA) -> Marker:
    marker = Marker(header=header, ns=ns, id=index, type=kind, action=Marker.ADD, color=color)
    marker.pose.orientation.w = 1.0
    marker.scale = Vector3(x=LINE, y=LINE, z=LINE)
    return marker


def _outline(header, ns, index, outline: np.ndarray, color) -> Marker:
    marker = _marker(header, ns, index, Marker.LINE_STRIP, color)
    marker.points = _points(np.vstack([outline, outline[:1]]))
    return marker


def scene_markers(header: Header, scene: Scene) -> list[Marker]:
    """Workspace border and obstacles (planar scenes: flat shapes 0.1 m high; spatial scenes: the
    workspace box's 12 edges and each obstacle at its pose)."""
    return workspace_markers(header, scene.bounds, scene.obstacles)


def workspace_markers(header: Header, bounds: np.ndarray, obstacles) -> list[Marker]:
    """:func:`scene_markers` of a workspace ``bounds`` ``(2, 2)`` or ``(2, 3)`` and obstacles."""
    lo, hi = bounds
    if len(lo) == 2:
        (x0, y0), (x1, y1) = lo, hi
        border = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        markers = [_outline(header, "workspace", 0, border, BLACK)]
    else:
        edges = _marker(header, "workspace", 0, Marker.LINE_LIST, BLACK)
        corners = np.array([[(hi if k >> i & 1 else lo)[i] for i in range(3)] for k in range(8)])
        pairs = [(a, a | 1 << i) for a in range(8) for i in range(3) if not a >> i & 1]
        edges.points = _points(corners[np.array(pairs).ravel()])
        markers = [edges]
    markers += [obstacle_marker(header, i, item) for i, item in enumerate(obstacles)]
    return markers


def obstacle_marker(header: Header, index: int, item) -> Marker:
    """One obstacle at its pose: a CUBE (boxes), SPHERE or CYLINDER; planar ones 0.1 m high."""
    kinds = {Sphere3D: Marker.SPHERE, Cylinder3D: Marker.CYLINDER, Disc: Marker.CYLINDER}
    marker = _marker(header, "obstacles", index, kinds.get(type(item), Marker.CUBE), GREY)
    marker.pose = Pose()
    center = [float(c) for c in item.center] + [0.0] * (3 - len(item.center))
    marker.pose.position = Point(**dict(zip("xyz", center)))
    if isinstance(item, Box):
        marker.pose.orientation = yaw_quaternion(item.yaw)
        marker.scale = Vector3(x=float(item.size[0]), y=float(item.size[1]), z=0.1)
        return marker
    qx, qy, qz, qw = map(float, getattr(item, "quaternion", (0.0, 0.0, 0.0, 1.0)))
    marker.pose.orientation = Quaternion(x=qx, y=qy, z=qz, w=qw)
    if isinstance(item, Box3D):
        marker.scale = Vector3(**dict(zip("xyz", map(float, item.size))))
    else:
        width = 2 * float(item.radius)
        height = float(getattr(item, "height", 0.1 if isinstance(item, Disc) else width))
        marker.scale = Vector3(x=width, y=width, z=height)
    return marker


def body_markers(header: Header, scene: Scene, q: np.ndarray, ns: str, first: int, color):
    """One outline per body at ``q`` (planar systems; else the vertices as points)."""
    system = scene.system
    if not system.planar:
        marker = _marker(header, ns, first, Marker.POINTS, color)
        from msv_planner.planning.motion import world_vertices

        marker.points = _points(world_vertices(system, q)[0])
        return [marker]
    return [
        _outline(header, ns, first + k, outline, color)
        for k, outline in enumerate(body_outlines(system, q))
    ]


def plan_markers(
    header: Header,
    scene: Scene,
    report: PlanReport,
    start: np.ndarray,
    goal: np.ndarray,
    snapshots: int = 8,
    tree: bool = True,
) -> MarkerArray:
    """Everything worth seeing of one plan, in ``header.frame_id``."""
    clear = Marker(header=header, action=Marker.DELETEALL)
    markers = [clear, *scene_markers(header, scene)]
    markers += body_markers(header, scene, start, "start", 0, RED)
    markers += body_markers(header, scene, goal, "goal", 0, GREEN)
    if tree:
        for i, explored in enumerate(report.trees):
            points = reference_points(scene.system, explored.nodes)
            nodes = _marker(header, "tree", 2 * i, Marker.POINTS, GREEN_TREE)
            nodes.points = _points(points)
            edges = _marker(header, "tree", 2 * i + 1, Marker.LINE_LIST, GREEN_TREE)
            children = np.flatnonzero(explored.parents >= 0)
            pairs = np.stack([points[explored.parents[children]], points[children]], axis=1)
            edges.points = _points(pairs.reshape(-1, points.shape[1]))
            edges.scale = Vector3(x=LINE / 2, y=LINE / 2, z=LINE / 2)
            markers += [nodes, edges]
    if report.path is not None:
        line = _marker(header, "path", 0, Marker.LINE_STRIP, BLUE)
        line.points = _points(reference_points(scene.system, report.path))
        markers.append(line)
        indices = np.linspace(0, len(report.path) - 1, snapshots + 2).astype(int)[1:-1]
        for k, index in enumerate(indices):
            first = k * len(scene.system.bodies)
            markers += body_markers(header, scene, report.path[index], "snapshots", first, BLUE)
    return MarkerArray(markers=markers)
