"""Initial guesses of the geodesic solver, in the shooting chart: structured first, random last.

The problem is not convex, and its global minima hide where the straight line is a stationary point:
a sideways slide of an elongated body with no change of heading is a local minimum whose basin is
a few hundredths of a radian wide, while d' turns the body, slides it along its long axis and turns
it back (the paper's *turnpike*). So every lift of the goal gets, besides the straight line:

- heading bumps (free bodies): the rotation coordinates lifted by ``beta sin(pi t)``, ``beta`` in
  ``HEADING_BUMPS`` rad, about each rotation axis;
- turnpikes (free bodies): rotate in place until a principal axis of the body points along the
  translation, translate, rotate to the goal's heading; for each principal axis, both ways round;
- bumps of each joint by ``JOINT_BUMP`` rad (arms), and *folded* turnpikes: fold the outer joints
  to ``FOLD_ANGLE`` (either sign), turn the base joint, unfold (the paper's arm turnpike: a base
  rotation with the outer links folded sweeps least);
- ``perturbations`` random smooth perturbations (seeded), as before.

Every guess is a path ``(steps + 1, n)`` in the chart from ``start`` to the lifted ``goal``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from functools import lru_cache

import numpy as np

from msv_planner.systems import KinematicSystem

HEADING_BUMPS = (0.3, -0.3)  # rad (+-0.6 as well found nothing more on the test families)
JOINT_BUMP = 0.5  # rad
FOLD_ANGLE = 2.1  # rad: about 120 degrees, where a base turn of equal links sweeps least
MAX_FOLDS = 2  # folded turnpikes per lift (sign patterns of the outer joints)
MAX_BUMPED_JOINTS = 1  # joints bumped one at a time, from the base


@lru_cache(maxsize=32)
def principal_axes(system: KinematicSystem) -> list[np.ndarray]:
    """Unit principal axes of a free body's vertices (body frame), longest first."""
    vertices = np.vstack([body.shape.vertices for body in system.bodies])
    centred = vertices - vertices.mean(axis=0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    return [axis / np.linalg.norm(axis) for axis in axes]


@lru_cache(maxsize=32)
def _principal_angles(system: KinematicSystem) -> tuple[float, float]:
    """Headings (rad, body frame) of a planar free body's two principal axes, longest first."""
    return tuple(float(np.arctan2(axis[1], axis[0])) for axis in principal_axes(system)[:2])


def initial_guesses(
    system: KinematicSystem,
    start: np.ndarray,
    goal: np.ndarray,
    steps: int,
    perturbations: int,
    rng: np.random.Generator | None,
) -> Iterator[tuple[str, np.ndarray]]:
    """``(name, path)`` of every initial guess from ``start`` to the lifted ``goal`` (chart);
    ``rng`` draws the ``perturbations`` (None when there are none)."""
    t, bump = _timeline(steps)
    line = start + t * (goal - start)
    yield "straight line", line
    if system.is_rigid_body and system.planar:  # SE(2)
        for beta in HEADING_BUMPS:
            heading = line.copy()
            heading[:, 2] += beta * bump[:, 0]
            yield f"heading bump {beta:+.1f}", heading
        yield from _planar_turnpikes(system, goal, steps)
    elif system.is_rigid_body:  # SE(3)
        for axis, beta in itertools.product(range(3), (0.5, -0.5)):
            offset = np.zeros(6)
            offset[3 + axis] = beta
            yield f"rotation bump {'xyz'[axis]}{beta:+.1f}", line + bump * offset
        yield from _spatial_turnpikes(system, goal, steps)
    else:
        for joint in range(min(system.nv, MAX_BUMPED_JOINTS)):
            for beta in (JOINT_BUMP, -JOINT_BUMP):
                offset = np.zeros(system.nv)
                offset[joint] = beta
                yield f"joint {joint} bump {beta:+.1f}", _clip(system, line + bump * offset)
        yield from _folded_turnpikes(system, start, goal, steps)
    span = np.maximum(np.abs(goal - start), 0.25)
    for i in range(perturbations):
        noise = rng.normal(scale=0.5, size=len(start)) * span
        yield f"perturbation {i + 1}", _clip(system, line + bump * noise)


@lru_cache(maxsize=64)
def _timeline(steps: int) -> tuple[np.ndarray, np.ndarray]:
    """``(t, sin(pi t))`` at the ``steps + 1`` nodes, columns ``(steps + 1, 1)`` (read-only)."""
    t = np.linspace(0.0, 1.0, steps + 1)[:, None]
    bump = np.sin(np.pi * t)
    t.flags.writeable = bump.flags.writeable = False
    return t, bump


@lru_cache(maxsize=64)
def _phases(steps: int, first: float = 0.25, second: float = 0.75) -> tuple[np.ndarray, ...]:
    """Progress ``(0..1)`` at the ``steps + 1`` nodes of each of three phases ``[0, first]``,
    ``[first, second]``, ``[second, 1]`` (read-only arrays)."""
    t = _timeline(steps)[0][:, 0]
    one = np.clip(t / first, 0.0, 1.0)
    two = np.clip((t - first) / (second - first), 0.0, 1.0)
    three = np.clip((t - second) / (1.0 - second), 0.0, 1.0)
    for phase in (one, two, three):
        phase.flags.writeable = False
    return one, two, three


def _planar_turnpikes(system: KinematicSystem, goal: np.ndarray, steps: int):
    """Rotate to align a principal axis with the translation, slide, rotate to the goal (SE(2))."""
    gx, gy, gtheta = (float(v) for v in goal)
    if math.hypot(gx, gy) < 1e-9:
        return
    direction = math.atan2(gy, gx)
    middle = gtheta / 2
    named = []
    for index, angle in enumerate(_principal_angles(system)):
        base = direction - angle
        # the two headings (pi apart) of this axis closest to the middle of the goal's rotation
        nearest = base + math.pi * round((middle - base) / math.pi)
        candidates = (nearest, nearest + math.pi, nearest - math.pi)
        named += [(index, h) for h in sorted(candidates, key=lambda h: abs(h - middle))[:2]]
    one, two, three = _phases(steps)
    headings = np.array([h for _, h in named])[:, None]
    paths = np.empty((len(named), steps + 1, 3))
    paths[:, :, 0] = two * gx
    paths[:, :, 1] = two * gy
    paths[:, :, 2] = one * headings + three * (gtheta - headings)
    for (index, heading), path in zip(named, paths):
        yield f"turnpike axis {index} heading {heading:+.2f}", path


def _spatial_turnpikes(system: KinematicSystem, goal: np.ndarray, steps: int):
    """SE(3): rotate the long axis onto the translation (either sense), slide, rotate to the goal."""
    distance = float(np.linalg.norm(goal[:3]))
    if distance < 1e-9:
        return
    direction = goal[:3] / distance
    axis = principal_axes(system)[0]
    one, two, three = _phases(steps)
    for sense in (1.0, -1.0):
        target = sense * direction
        cross, cos = np.cross(axis, target), float(np.dot(axis, target))
        sin = float(np.linalg.norm(cross))
        if sin < 1e-9:
            if cos > 0:
                r_mid = np.zeros(3)
            else:  # half turn about any axis perpendicular to the long axis
                perpendicular = np.cross(axis, np.eye(3)[np.argmin(np.abs(axis))])
                r_mid = np.pi * perpendicular / np.linalg.norm(perpendicular)
        else:
            r_mid = cross / sin * np.arctan2(sin, cos)
        # a guess only: rotation vectors interpolated linearly in the chart
        r = one[:, None] * r_mid + three[:, None] * (goal[3:] - r_mid)
        path = np.column_stack([two[:, None] * goal[:3], r])
        yield f"turnpike {'+' if sense > 0 else '-'}long axis", path


def _folded_turnpikes(system: KinematicSystem, start: np.ndarray, goal: np.ndarray, steps: int):
    """Fold the outer joints, turn the base joint, unfold (arms with at least two joints)."""
    if system.nv < 2:
        return
    one, two, three = _phases(steps, 1 / 3, 2 / 3)
    outer = np.arange(1, system.nv)
    middle = (start + goal) / 2
    circular = system.circular
    signs = list(itertools.product((1.0, -1.0), repeat=len(outer)))[:MAX_FOLDS]
    for pattern in signs:
        fold = middle.copy()
        for joint, sign in zip(outer, pattern):
            angle = sign * FOLD_ANGLE
            if circular[joint]:  # the fold's lift closest to the joint's middle value
                angle += 2 * np.pi * np.round((middle[joint] - angle) / (2 * np.pi))
            fold[joint] = angle
        fold = np.clip(fold, system.lower, system.upper)
        path = np.empty((steps + 1, system.nv))
        path[:, 0] = start[0] + two * (goal[0] - start[0])
        path[:, 1:] = (
            start[1:]
            + one[:, None] * (fold[1:] - start[1:])
            + three[:, None] * (goal[1:] - fold[1:])
        )
        name = "".join("+" if s > 0 else "-" for s in pattern)
        yield f"folded turnpike {name}", _clip(system, path)


def _clip(system: KinematicSystem, path: np.ndarray) -> np.ndarray:
    """A guess kept inside the joint limits (arms); free bodies are unbounded."""
    if system.is_rigid_body:
        return path
    return np.clip(path, system.lower, system.upper)
