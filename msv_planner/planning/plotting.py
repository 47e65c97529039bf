"""Matplotlib drawings of scenes, bodies, explored trees and paths (the paper's planning figure).

Colours follow the paper: start in red, goal in green, trajectory snapshots in blue, explored
positions (body reference point, or the arm's end effector) in dark green.
"""

from __future__ import annotations

import numpy as np

from msv_planner.planning.motion import world_vertices
from msv_planner.planning.rrt import PlanReport
from msv_planner.planning.scenes import Scene
from msv_planner.systems import KinematicSystem


def body_outlines(system: KinematicSystem, q: np.ndarray) -> list[np.ndarray]:
    """World-frame outline ``(n_i, 2)`` of each body at ``q`` (m)."""
    vertices = world_vertices(system, q)[0]
    sizes = np.cumsum([len(b.shape.vertices) for b in system.bodies])[:-1]
    return np.split(vertices, sizes)


def reference_points(system: KinematicSystem, configurations: np.ndarray) -> np.ndarray:
    """Explored positions ``(K, 2)`` (``(K, 3)`` for spatial arms): the body origin (free bodies)
    or the end effector (arms), taken as the centre of the far edge (face) of the last link."""
    configurations = np.atleast_2d(configurations)
    if system.is_rigid_body and system.planar:  # SE(2): the body origin
        return configurations[:, :2]
    last = system.bodies[-1].shape.vertices
    far = np.isclose(last[:, 0], last[:, 0].max())
    offset = sum(len(b.shape.vertices) for b in system.bodies[:-1])
    vertices = world_vertices(system, configurations)
    return vertices[:, offset + np.flatnonzero(far)].mean(axis=1)  # planar: already 2D


def draw_scene(ax, scene: Scene) -> None:
    """Obstacles (grey), workspace border, start (red) and goal (green)."""
    from matplotlib.patches import Polygon as Patch

    lo, hi = scene.bounds
    ax.plot([lo[0], hi[0], hi[0], lo[0], lo[0]], [lo[1], lo[1], hi[1], hi[1], lo[1]], "k-", lw=0.8)
    for box in scene.obstacles:
        ax.add_patch(Patch(box.corners(), closed=True, color="0.55", lw=0))
    if not scene.system.is_rigid_body:  # an arm's fixed base
        ax.plot(0, 0, "ko", ms=3)
    draw_body(ax, scene.system, scene.start, "red", alpha=0.8)
    draw_body(ax, scene.system, scene.goal, "green", alpha=0.8)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def draw_body(ax, system: KinematicSystem, q: np.ndarray, color: str, alpha: float = 0.5) -> None:
    """The bodies at ``q`` as filled polygons."""
    from matplotlib.patches import Polygon as Patch

    for outline in body_outlines(system, q):
        ax.add_patch(Patch(outline, closed=True, fc=color, ec=color, alpha=alpha, lw=0.5))


def draw_report(ax, scene: Scene, report: PlanReport, snapshots: int = 8) -> None:
    """Scene, explored positions of every tree node, and snapshots of the path."""
    draw_scene(ax, scene)
    for tree in report.trees:
        points = reference_points(scene.system, tree.nodes)
        ax.plot(points[:, 0], points[:, 1], ".", color="darkgreen", ms=1.5, alpha=0.6)
    if report.path is not None:
        points = reference_points(scene.system, report.path)
        ax.plot(points[:, 0], points[:, 1], "-", color="royalblue", lw=0.8)
        for k in np.linspace(0, len(report.path) - 1, snapshots + 2).astype(int)[1:-1]:
            draw_body(ax, scene.system, report.path[k], "royalblue", alpha=0.35)
    ax.set_title(f"{report.metric}: {report.nodes} nodes", fontsize=8)
