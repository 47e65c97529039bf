"""Symmetries of d' on the table grids, and how they map tabulated geodesics.

Each symmetry is an involution of the grid (index map) together with the map of chart paths that
sends the geodesic of a grid node to a geodesic of its image:

- always, reversal ``d'(a, b) = d'(b, a)``: SE(2) ``g -> g^-1`` (path ``g^-1 * reverse(path)``);
  arms ``(dq1, a2, b2) -> (-dq1, b2, a2)`` (path reversed, base angle restarted at 0);
- bodies symmetric under ``y -> -y`` (all links, joints on the x axes): SE(2) ``(x, y, theta) ->
  (x, -y, -theta)``; arms ``q -> -q``;
- free bodies symmetric under ``x -> -x``: ``(x, y, theta) -> (-x, y, -theta)``.

For SE(2) the polar angle is meaningless at ``r = 0``: only ``phi = 0`` is solved there and the
other nodes of that radius copy it.
"""

from __future__ import annotations

import numpy as np

from msv_planner.systems import KinematicSystem
from msv_planner.systems.spaces import IndexMap, PathMap


def generators(system: KinematicSystem, shape: tuple[int, ...]) -> list[tuple[IndexMap, PathMap]]:
    """The symmetries of the system's table grid as (index map, path map) pairs: those its space
    has (:meth:`~msv_planner.systems.SE2Space.table_symmetries`), with the mirrors its bodies have."""
    mirrors = [axis for axis in system.space.mirror_axes if mirror_symmetric(system, axis)]
    return system.space.table_symmetries(shape[-1], mirrors)


def orbits(system: KinematicSystem, shape: tuple[int, ...]):
    """Breadth-first orbits of the grid nodes under :func:`generators`.

    Returns
    -------
    roots : ndarray of int
        Flat index of one node per orbit (the ones to solve).
    steps : list of (node, parent, path_map)
        In an order where each parent comes before its node: ``path(node) = path_map(path(parent))``.
    copies : list of (node, source)
        Nodes that take the value and path of ``source`` as they are (SE(2), ``r = 0``).
    """
    size = int(np.prod(shape))
    index = np.indices(shape).reshape(len(shape), -1).T
    maps = [
        (np.ravel_multi_index(tuple(f(index).T), shape), g) for f, g in generators(system, shape)
    ]
    copies = system.space.table_copies(index, shape)  # SE(2), r = 0: solve phi = 0 only
    seen = np.zeros(size, dtype=bool)
    for node, _ in copies:
        seen[node] = True
    roots, steps = [], []
    for start in range(size):
        if seen[start]:
            continue
        seen[start] = True
        roots.append(start)
        frontier = [start]
        while frontier:
            parent = frontier.pop()
            for image, path_map in maps:
                node = int(image[parent])
                if not seen[node]:
                    seen[node] = True
                    steps.append((node, parent, path_map))
                    frontier.append(node)
    return np.array(roots), steps, copies


def mirror_symmetric(system: KinematicSystem, axis: int) -> bool:
    """True when every body is symmetric under ``x_axis -> -x_axis`` in its own frame, and (arms)
    every joint sits on the x axis of its parent with the same orientation."""
    for body in system.bodies:
        vertices = body.shape.vertices
        flip = np.ones(vertices.shape[1])
        flip[axis] = -1.0
        distance = np.linalg.norm(vertices[:, None, :] - (vertices * flip)[None], axis=-1)
        if not np.all(distance.min(axis=1) < 1e-9):
            return False
    if not system.is_rigid_body:  # an arm's joints: their placements are part of the bodies
        for j in range(1, system.model.njoints):
            placement = system.model.jointPlacements[j]
            if abs(placement.translation[1]) > 1e-9 or not np.allclose(
                placement.rotation, np.eye(3)
            ):
                return False
    return True
