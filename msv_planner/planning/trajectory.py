"""Time parameterisation of a planned path: a trajectory a joint trajectory controller can run.

Two ways along a path, both time-optimal under velocity and acceleration limits
(:class:`MotionLimits`):

- **exactly**, at rest at every corner (a waypoint where the direction changes; waypoints inside a
  straight run are passed at speed): between waypoints ``q_k`` and ``q_{k+1}`` the motion is the
  one the planner checked, ``q(u) = integrate(q_k, u xi_k)`` with ``xi_k = difference(q_k,
  q_{k+1})`` (a straight joint segment for arms, a one-parameter subgroup for free bodies). A
  path with a corner cannot be followed at non-zero speed with bounded acceleration, and each
  segment is a rest-to-rest motion along a fixed direction, so its timing is the trapezoidal
  (or triangular) profile of ``u`` under the tightest limit: exact, no grid.
- **blended** (``blend_tolerance > 0``): each corner is rounded by a circular arc within the
  tolerance in the tangent space at the corner (:mod:`msv_planner.planning.blends`, MoveIt's TOTG
  scheme; for free bodies the segments are lines there too), re-checked by the caller's
  ``motion_valid`` and left sharp where it collides; the C^1 path from rest to rest is timed by
  TOPP-RA (the ``toppra`` library, reachability analysis on a grid of the arc length; Pham & Pham
  2018; the limits as :mod:`msv_planner.planning.blended_timing` states them). A curved path (a
  solved geodesic, every row a corner) is then run without stopping.

Limits: arms per joint coordinate (rad/s, rad/s^2; m for prismatic joints); free bodies on the
speed of the body origin (m/s, m/s^2) and the rotation rate (rad/s, rad/s^2). Free-body velocities
are body twists (linear part first, docs/design.md); accelerations are their time derivatives.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from msv_planner.systems import KinematicSystem

_LOG = logging.getLogger(__name__)
LIMIT_SLACK = 1e-9  # relative excess of a limit tolerated in the returned samples (rounding)


class TrajectoryError(ValueError):
    """The path or the limits cannot be time-parameterised; the message says why."""


@dataclass(frozen=True)
class MotionLimits:
    """Velocity and acceleration limits of the limited quantities (all positive, finite).

    ``names`` labels the quantities: the joint names for arms, ``("linear", "angular")`` for free
    bodies (speed of the body origin in m/s, rotation rate in rad/s; accelerations per s)."""

    names: tuple[str, ...]
    velocity: np.ndarray
    acceleration: np.ndarray

    def __post_init__(self) -> None:
        for what in ("velocity", "acceleration"):
            value = np.asarray(getattr(self, what), dtype=float).reshape(-1)
            if value.shape != (len(self.names),):
                raise TrajectoryError(
                    f"{what} limits: {value.size} values for {len(self.names)} quantities "
                    f"{list(self.names)}"
                )
            if not np.all(np.isfinite(value)) or np.any(value <= 0):
                raise TrajectoryError(f"{what} limits must be positive and finite: {value}")
            object.__setattr__(self, what, value)

    def scaled(self, velocity_factor: float, acceleration_factor: float) -> MotionLimits:
        """The limits times the factors (each in (0, 1], as MoveIt's scaling factors)."""
        for name, factor in (("velocity", velocity_factor), ("acceleration", acceleration_factor)):
            if not 0 < factor <= 1:
                raise TrajectoryError(f"{name} scaling factor must be in (0, 1], got {factor}")
        return MotionLimits(
            self.names, self.velocity * velocity_factor, self.acceleration * acceleration_factor
        )


def motion_limits(
    system: KinematicSystem,
    max_acceleration,
    default_velocity: float = 1.0,
    linear: tuple[float, float] = (1.0, 2.0),
    angular: tuple[float, float] = (1.0, 2.0),
) -> MotionLimits:
    """The limits of ``system``: arms take their URDF velocity limits (``default_velocity`` where
    the URDF gives none or 0) and ``max_acceleration`` (one value, or one per joint); free bodies
    take ``linear = (m/s, m/s^2)`` and ``angular = (rad/s, rad/s^2)``."""
    if system.space.twist_parts is not None:  # a free body
        velocity, acceleration = zip(linear, angular)
        return MotionLimits(("linear", "angular"), np.array(velocity), np.array(acceleration))
    urdf = np.asarray(system.model.velocityLimit, dtype=float)
    velocity = np.where(np.isfinite(urdf) & (urdf > 0) & (urdf < 1e300), urdf, default_velocity)
    acceleration = np.asarray(max_acceleration, dtype=float).reshape(-1)
    if acceleration.size == 1:
        acceleration = np.full(system.nv, acceleration[0])
    elif acceleration.size != system.nv:
        raise TrajectoryError(
            f"max_acceleration has {acceleration.size} values but {system.name!r} has "
            f"{system.nv} joints: give one value or one per joint"
        )
    return MotionLimits(tuple(system.joint_names), velocity, acceleration)


@dataclass(frozen=True)
class Trajectory:
    """A timed path: ``K`` samples of time (s), configuration, velocity and acceleration.

    ``velocities`` / ``accelerations`` are ``(K, nv)`` tangent vectors (joint rates; body twists
    for free bodies). ``waypoints`` are the sample indices where the motion is at rest (both
    ends, and every corner of the path unless it was blended), there exactly at the path's
    waypoints; the samples between them are at most ``time_step`` apart."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    waypoints: np.ndarray
    limits: MotionLimits

    @property
    def duration(self) -> float:
        """Time from the first to the last sample (s)."""
        return float(self.times[-1])


def limited_quantities(system: KinematicSystem, tangents: np.ndarray) -> np.ndarray:
    """What the limits bound, per tangent vector ``(..., nv)``: ``|joint rates|`` for arms,
    ``[|linear|, |angular|]`` for free bodies."""
    tangents = np.asarray(tangents, dtype=float)
    parts = system.space.twist_parts  # linear and angular entries of a free body's twist
    if parts is None:
        return np.abs(tangents)
    return np.stack([np.linalg.norm(tangents[..., part], axis=-1) for part in parts], axis=-1)


class _ParameterPath:
    """``s`` itself, so that toppra's parameterisation can be evaluated for ``s(t)``."""

    def __init__(self, end: float) -> None:
        self.end = end

    def __call__(self, s, order: int = 0) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        value = s if order == 0 else (np.ones_like(s) if order == 1 else np.zeros_like(s))
        return value[..., None]

    @property
    def dof(self) -> int:
        return 1

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, float(self.end)])

    @property
    def waypoints(self):
        return None


def corner_waypoints(system: KinematicSystem, path: np.ndarray) -> np.ndarray:
    """The waypoints where a path turns (its ends included): repeated waypoints and those inside
    a straight run (consecutive tangents with the same direction, within 1e-9) are dropped. The
    trajectory comes to rest exactly at these."""
    return _corners(system, np.atleast_2d(np.asarray(path, dtype=float)))[0]


def _corners(system: KinematicSystem, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`corner_waypoints` and the tangents ``xi_k`` of the segments between them."""
    keep = [0]
    for k in range(1, len(path)):
        if np.max(np.abs(system.difference(path[keep[-1]], path[k]))) <= 1e-12:
            continue  # repeated
        if len(keep) >= 2:
            a = system.difference(path[keep[-2]], path[keep[-1]])
            b = system.difference(path[keep[-1]], path[k])
            if np.linalg.norm(a / np.linalg.norm(a) - b / np.linalg.norm(b)) <= 1e-9:
                keep[-1] = k  # the same straight run (one-parameter subgroup) goes on
                continue
        keep.append(k)
    corners = path[keep]
    tangents = [system.difference(a, b) for a, b in zip(corners[:-1], corners[1:])]
    return corners, np.array(tangents).reshape(-1, system.nv)


def time_parameterize(
    system: KinematicSystem,
    path: np.ndarray,
    limits: MotionLimits,
    time_step: float = 0.05,
    blend_tolerance: float = 0.0,
    motion_valid: Callable[[np.ndarray], bool] | None = None,
) -> Trajectory:
    """The time-optimal trajectory along ``path`` ``(N, nq)`` under ``limits``, sampled at the
    points where it rests and at most ``time_step`` s apart in between.

    ``blend_tolerance = 0``: exactly the path, at rest at every corner (:func:`corner_waypoints`).
    ``blend_tolerance > 0`` (tangent coordinates: rad for joints, m and rad together for a free
    body's twist): each corner is rounded by a circular arc passing within that distance of it
    (:mod:`~msv_planner.planning.blends`), kept where ``motion_valid(configurations (K, nq))``
    accepts it (the planner's collision checker; None accepts every arc), so the motion rests
    only at the ends and at the corners left sharp (a section toppra cannot time, e.g. of
    segments of 1e-11, rests at each of its corners instead, with a logged warning).

    Raises TrajectoryError when the path is malformed or toppra finds no parameterisation."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if path.ndim != 2 or path.shape[1] != system.nq or not np.all(np.isfinite(path)):
        raise TrajectoryError(f"path must be finite of shape (N, {system.nq}), got {path.shape}")
    if not (np.isfinite(time_step) and time_step > 0):
        raise TrajectoryError(f"time_step must be positive (s), got {time_step}")
    if not (np.isfinite(blend_tolerance) and blend_tolerance >= 0):
        raise TrajectoryError(f"blend_tolerance must be >= 0 (rad), got {blend_tolerance}")
    waypoints, tangents = _corners(system, path)
    if len(waypoints) == 1:  # nothing to move: one sample at rest
        zero = np.zeros((1, system.nv))
        return Trajectory(np.zeros(1), waypoints, zero, zero, np.zeros(1, int), limits)
    if blend_tolerance > 0 and len(waypoints) > 2:
        return _blended(
            system, waypoints, tangents, limits, time_step, blend_tolerance, motion_valid
        )
    return _rest_to_rest(system, waypoints, tangents, limits, time_step)


def _rest_to_rest(system, waypoints, tangents, limits, time_step) -> Trajectory:
    """At rest at every corner: each segment ``q(u) = integrate(q_k, u xi_k)``, ``u`` in [0, 1],
    is one straight (one-parameter subgroup) motion from rest to rest, so its time-optimal
    timing is the trapezoidal (or triangular) profile of ``u`` under the tightest of the limits
    divided by the segment's extent in each limited quantity: exact, no grid."""
    extents = limited_quantities(system, tangents)  # (m, d) per unit of u
    with np.errstate(divide="ignore"):
        speed = np.min(np.where(extents > 0, limits.velocity / extents, np.inf), axis=1)
        accel = np.min(np.where(extents > 0, limits.acceleration / extents, np.inf), axis=1)
    speed, accel = speed * (1 - LIMIT_SLACK), accel * (1 - LIMIT_SLACK)  # rounding: within
    ramp = np.minimum(speed / accel, np.sqrt(1.0 / accel))  # s of acceleration (triangle: half)
    peak = accel * ramp  # largest du/dt
    durations = 2 * ramp + (1.0 - peak * ramp) / peak
    corner_times = np.r_[0.0, np.cumsum(durations)]
    total = float(corner_times[-1])
    uniform = np.linspace(0, total, int(np.ceil(total / time_step - 1e-9)) + 1)
    times = np.unique(np.r_[uniform, corner_times])
    times = times[np.r_[True, np.diff(times) > 1e-9]]
    times[-1] = total
    at_corner = np.isclose(times[:, None], corner_times[None], rtol=0, atol=1e-9)
    corner = np.where(at_corner.any(1), at_corner.argmax(1), -1)
    k = np.clip(np.searchsorted(corner_times, times, side="right") - 1, 0, len(tangents) - 1)
    k = np.where(corner >= 0, np.minimum(corner, len(tangents) - 1), k)  # a corner leaves
    t = np.clip(times - corner_times[k], 0.0, durations[k])
    r, v, a, T = ramp[k], peak[k], accel[k], durations[k]
    rising, falling = t < r, t > T - r
    u = np.where(
        rising,
        0.5 * a * t**2,
        np.where(falling, 1 - 0.5 * a * (T - t) ** 2, 0.5 * v * r + v * (t - r)),
    )
    u_dot = np.where(rising, a * t, np.where(falling, a * (T - t), v))
    u_ddot = np.where(rising, a, np.where(falling, -a, 0.0))
    u = np.where(corner == len(tangents), 1.0, np.clip(u, 0.0, 1.0))
    xi = tangents[k]
    velocities = xi * u_dot[:, None]
    accelerations = xi * u_ddot[:, None]
    positions = np.array(
        [
            waypoints[c] if c >= 0 else system.integrate(waypoints[j], w * x)
            for c, j, w, x in zip(corner, k, u, xi)
        ]
    )
    velocities[corner >= 0] = 0.0
    ends = (corner == 0) | (corner == len(tangents))
    accelerations[ends] = 0.0  # at rest at both ends
    index = np.flatnonzero(corner >= 0)
    return Trajectory(times, positions, velocities, accelerations, index, limits)


def _time_optimal(motion, limits: MotionLimits, grid: np.ndarray):
    """TOPP-RA on the blended section ``motion`` (its arc length), at rest at both ends: ``(timing, grid_times)``, ``timing(t, order)`` the path parameter and its derivatives
    at toppra's times ``t`` (s) and ``grid_times`` the times of the grid points."""
    import toppra
    import toppra.algorithm
    from toppra.parametrizer import ParametrizeConstAccel

    from msv_planner.planning.blended_timing import twist_limits

    toppra.setup_logging("WARNING")
    constraint = twist_limits(motion, limits)
    instance = toppra.algorithm.TOPPRA([constraint], motion, gridpoints=grid)
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)[:3]
    if sd is None or not np.all(np.isfinite(sd)):
        raise TrajectoryError(
            f"toppra found no time parameterisation of the path ({len(grid)} grid points)"
        )
    sd = np.maximum(sd, 0.0)
    timing = ParametrizeConstAccel(_ParameterPath(motion.section.length), grid, sd)
    # gridpoint times, as toppra's constant-acceleration parametrizer computes them
    steps = 2 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-300)
    return timing, np.r_[0.0, np.cumsum(steps)]


def _samples(system, timing, marks, end, time_step, limits, states):
    """Samples at most ``time_step`` apart and at the times ``marks`` (s; ``marks[-1]`` the
    duration), slowed down uniformly until every sample is within the limits (toppra enforces
    them on its grid; between grid points the constant path acceleration may exceed them a
    little). ``states(s, s_dot, s_ddot, mark)`` gives the configurations, velocities and
    accelerations at path parameters ``s`` (``mark``: index into ``marks``, -1 elsewhere).
    Returns ``(times, mark, (positions, velocities, accelerations))``."""
    duration = float(marks[-1])

    def sample(stretch: float):
        total = duration * stretch
        uniform = np.linspace(0, total, int(np.ceil(total / time_step - 1e-9)) + 1)
        times = np.unique(np.r_[uniform, marks * stretch])
        times = times[np.r_[True, np.diff(times) > 1e-9]]  # strictly increasing
        times[-1] = total
        tau = np.minimum(times / stretch, duration)  # toppra's own time
        s = np.clip(timing(tau, 0)[:, 0], 0, end)
        s_dot = timing(tau, 1)[:, 0] / stretch
        s_ddot = timing(tau, 2)[:, 0] / stretch**2
        at_mark = np.isclose(times[:, None], marks[None] * stretch, rtol=0, atol=1e-9)
        mark = np.where(at_mark.any(1), at_mark.argmax(1), -1)
        return times, mark, states(s, s_dot, s_ddot, mark)

    stretch = 1.0
    for _ in range(5):
        times, mark, (positions, velocities, accelerations) = sample(stretch)
        excess = max(
            float(np.max(limited_quantities(system, velocities) / limits.velocity)),
            float(np.sqrt(np.max(limited_quantities(system, accelerations) / limits.acceleration))),
        )
        if excess <= 1 + LIMIT_SLACK:
            return times, mark, (positions, velocities, accelerations)
        stretch *= excess * (1 + 1e-6)
    raise TrajectoryError(f"the samples exceed the limits by a factor {excess:.6g}")


# toppra's grid on a blended section: at most BLEND_GRID_STEP of arc length apart, at least
# BLEND_ARC_INTERVALS per arc and BLEND_LINE_INTERVALS per straight piece. The msv plans of
# trajectory_figure --table took 3.24 / 7.31 / 6.82 / 19.63 s (ur5_boxes, arm_tight,
# narrow_passage, random_boxes) with 0.005, 3.27 / 7.32 / 6.83 / 19.72 s with 0.02 in half the
# computation (82-198 ms), 3.44 / 7.32 / 6.84 / 20.32 s with 0.05
BLEND_GRID_STEP = 0.02
BLEND_ARC_INTERVALS = 8
BLEND_LINE_INTERVALS = 4


def _blended(system, waypoints, tangents, limits, time_step, tolerance, motion_valid) -> Trajectory:
    """:func:`time_parameterize` with blended corners: one toppra problem per section (rest to
    rest), the samples joined end to end; a section toppra cannot time (badly conditioned: tiny
    segments) is timed exactly instead, at rest at each of its corners."""
    from msv_planner.planning.blends import blended_sections

    def arc_valid(k: int, points: np.ndarray) -> bool:
        corner = np.broadcast_to(waypoints[k], (len(points), system.nq))
        return motion_valid(system.integrate_many(corner, points))

    sections = blended_sections(tangents, tolerance, None if motion_valid is None else arc_valid)
    offset, parts, rests, start = 0.0, [], [], 0
    for section in sections:
        end = int(section.frames[-1]) + 1  # the corner where this section rests
        timed = None
        if section.arcs:  # one segment alone is timed exactly, as below
            try:
                timed = _timed_section(system, waypoints, section, limits, time_step)
            except TrajectoryError:
                _LOG.warning(
                    "toppra cannot time the blends of corners %d-%d: resting at each", start, end
                )
        if timed is None:
            timed = _rest_to_rest(
                system, waypoints[start : end + 1], tangents[start:end], limits, time_step
            )
        first = 0 if not parts else 1  # a section starts where the previous one rests
        count = sum(len(part[0]) for part in parts)
        rests += [count + i - first for i in timed.waypoints if i >= first]
        parts.append(
            (
                timed.times[first:] + offset,
                timed.positions[first:],
                timed.velocities[first:],
                timed.accelerations[first:],
            )
        )
        offset += timed.duration
        start = end
    times, positions, velocities, accelerations = (np.concatenate(c) for c in zip(*parts))
    return Trajectory(times, positions, velocities, accelerations, np.array(rests), limits)


def _timed_section(system, waypoints, section, limits, time_step) -> Trajectory:
    """One blended section timed by toppra, from rest at its first corner to rest at its last
    (the waypoints exactly there)."""
    from msv_planner.planning.blended_timing import SectionMotion

    motion = SectionMotion(system, waypoints, section)
    grid = section.grid(BLEND_GRID_STEP, BLEND_ARC_INTERVALS, BLEND_LINE_INTERVALS)
    timing, grid_times = _time_optimal(motion, limits, grid)

    def states(s, s_dot, s_ddot, mark):
        a, b = motion.rates(s)
        velocities = a * s_dot[:, None]
        accelerations = a * s_ddot[:, None] + b * (s_dot**2)[:, None]
        rest = mark >= 0  # the section's two ends: exactly at rest
        velocities[rest], accelerations[rest] = 0.0, 0.0
        return motion.configurations(s), velocities, accelerations

    times, _, (positions, velocities, accelerations) = _samples(
        system, timing, grid_times[[0, -1]], section.length, time_step, limits, states
    )
    first, last = int(section.frames[0]), int(section.frames[-1]) + 1
    positions[0], positions[-1] = waypoints[first], waypoints[last]
    rests = np.array([0, len(times) - 1])
    return Trajectory(times, positions, velocities, accelerations, rests, limits)


def path_deviation(system: KinematicSystem, positions: np.ndarray, path: np.ndarray) -> float:
    """Largest distance of ``positions (K, nq)`` (a trajectory's samples) from the path through
    the rows of ``path``: per sample, the least distance, in the tangent coordinates at a corner
    (``difference(c_k, q)``: rad for joints, m and rad together for a free body's twist), to the
    path's segments at that corner (the lines ``t xi_k`` and ``-t xi_{k-1}``); for arms the
    joint-space distance to the polyline. How far a blended trajectory strays from its planned
    path (at most the blend tolerance)."""
    corners, tangents = _corners(system, np.atleast_2d(np.asarray(path, dtype=float)))
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    best = np.full(len(positions), np.inf)
    for k, corner in enumerate(corners):
        local = system.difference_many(np.broadcast_to(corner, positions.shape), positions)
        for d in ([tangents[k]] if k < len(tangents) else []) + ([-tangents[k - 1]] if k else []):
            t = np.clip(local @ d / float(d @ d), 0.0, 1.0)
            best = np.minimum(best, np.linalg.norm(local - t[:, None] * d, axis=1))
    return float(best.max())


def trajectory_problems(
    system: KinematicSystem,
    times: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    accelerations: np.ndarray,
    limits: MotionLimits,
    slack: float = 1e-6,
) -> list[str]:
    """What is wrong with a timed trajectory (empty when nothing): times not strictly increasing
    from 0, a limit exceeded (relative ``slack``), not at rest at both ends, or velocities that
    disagree with the positions (the mean velocity over a step, ``difference / dt``, must be
    within ``a_max dt / 2`` of the mean of its two end velocities). Any ``K`` samples of a
    trajectory received from the node can be checked this way."""
    times = np.asarray(times, dtype=float)
    velocities, accelerations = np.atleast_2d(velocities), np.atleast_2d(accelerations)
    problems = []
    shape = (len(times), system.nv)
    if velocities.shape != shape or accelerations.shape != shape or len(positions) != len(times):
        return [
            f"expected {shape} velocities and accelerations, got {velocities.shape}, "
            f"{accelerations.shape} for {len(positions)} positions"
        ]
    if times[0] != 0 or np.any(np.diff(times) <= 0):
        problems.append("times do not increase strictly from 0")
    for what, values, bound in (
        ("velocity", velocities, limits.velocity),
        ("acceleration", accelerations, limits.acceleration),
    ):
        ratio = limited_quantities(system, values) / bound
        if np.max(ratio) > 1 + slack:
            problems.append(f"{what} reaches {np.max(ratio):.6g} x its limit")
    for end, label in ((0, "start"), (-1, "end")):
        if np.any(velocities[end] != 0) or np.any(accelerations[end] != 0):
            problems.append(f"not at rest at the {label}")
    steps = np.diff(times)
    if len(steps):
        mean = system.difference_many(positions[:-1], positions[1:]) / steps[:, None]
        ends = 0.5 * (velocities[1:] + velocities[:-1])
        allowed = 0.5 * float(np.max(limits.acceleration)) * steps * (1 + slack) + 1e-9
        worst = np.max(np.max(limited_quantities(system, mean - ends), axis=1) / allowed)
        if worst > 1:
            problems.append(
                f"finite differences of positions disagree with the velocities "
                f"({worst:.3g} x the allowed a_max dt / 2)"
            )
    return problems
