"""Time parameterisation of a planned path: a trajectory a joint trajectory controller can run.

The geometric path is kept exactly: between waypoints ``q_k`` and ``q_{k+1}`` the motion is the
one the planner checked, ``q(u) = integrate(q_k, h(u) xi_k)`` with ``xi_k = difference(q_k,
q_{k+1})`` (a straight joint segment for arms, a one-parameter subgroup for free bodies) and
``u`` in ``[0, 1]``. The timing along it is time-optimal under velocity and acceleration limits,
computed by TOPP-RA (the ``toppra`` library, reachability analysis on a grid of the path
parameter; Pham & Pham 2018).

Why the motion comes to rest at every corner (a waypoint where the direction changes; waypoints
inside a straight run are passed at speed): a path with a corner (two segments of different
direction) cannot be followed at non-zero speed with bounded acceleration. The segments are
therefore parameterised by the smoothstep ``h(u) = 3u^2 - 2u^3`` (``h'(0) = h'(1) = 0``), which
leaves the geometric path unchanged and makes it differentiable, so that TOPP-RA itself finds the
stop at each corner and the fastest motion in between; velocities at the waypoints are exactly 0.

Limits (:class:`MotionLimits`): arms per joint coordinate (rad/s, rad/s^2; m for prismatic
joints); free bodies on the speed of the body origin (m/s, m/s^2) and the rotation rate (rad/s,
rad/s^2). Free-body velocities are body twists (linear part first, docs/design.md); accelerations
are their time derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msv_planner.systems import KinematicSystem

LIMIT_SLACK = 1e-9  # relative excess of a limit tolerated in the returned samples (rounding)
GRID_POINTS = 2000  # path-parameter grid points of TOPP-RA, spread over the segments
MIN_SEGMENT_POINTS, MAX_SEGMENT_POINTS = 8, 40  # grid points per segment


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
    for free bodies). ``waypoints`` are the sample indices of the path's corners (where the
    motion is at rest); the samples between them are at most ``time_step`` apart."""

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


def smoothstep(u: np.ndarray, order: int = 0) -> np.ndarray:
    """``h(u) = 3u^2 - 2u^3`` and its derivatives (``h'(0) = h'(1) = 0``)."""
    u = np.asarray(u, dtype=float)
    if order == 0:
        return u * u * (3 - 2 * u)
    if order == 1:
        return 6 * u * (1 - u)
    return 6 - 12 * u


class _SegmentPath:
    """The limited quantities along the path, as a function of the path parameter ``s`` in
    ``[0, m]`` (segment ``k`` is ``s`` in ``[k, k+1]``): a ``toppra`` geometric path."""

    def __init__(self, extents: np.ndarray) -> None:
        self.extents = extents  # (m, d): |limited quantity| swept by each segment
        self.breaks = np.vstack([np.zeros(extents.shape[1]), np.cumsum(extents, axis=0)])

    def locate(self, s) -> tuple[np.ndarray, np.ndarray]:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k = np.clip(np.floor(s).astype(int), 0, len(self.extents) - 1)
        return k, s - k

    def __call__(self, s, order: int = 0) -> np.ndarray:
        k, u = self.locate(s)
        out = self.extents[k] * smoothstep(u, order)[:, None]
        if order == 0:
            out = out + self.breaks[k]
        return out[0] if np.ndim(s) == 0 else out

    @property
    def dof(self) -> int:
        return self.extents.shape[1]

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, float(len(self.extents))])

    @property
    def waypoints(self):
        return None


class _ParameterPath:
    """``s`` itself, so that toppra's parameterisation can be evaluated for ``s(t)``."""

    def __init__(self, segments: int) -> None:
        self.segments = segments

    def __call__(self, s, order: int = 0) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        value = s if order == 0 else (np.ones_like(s) if order == 1 else np.zeros_like(s))
        return value[..., None]

    @property
    def dof(self) -> int:
        return 1

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, float(self.segments)])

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
) -> Trajectory:
    """The time-optimal trajectory along ``path`` ``(N, nq)`` under ``limits``, at rest at every
    corner of the path (:func:`corner_waypoints`), sampled at the corners and at most
    ``time_step`` s apart in between.

    Raises TrajectoryError when the path is malformed or toppra finds no parameterisation."""
    import toppra
    import toppra.algorithm
    import toppra.constraint
    from toppra.parametrizer import ParametrizeConstAccel

    path = np.atleast_2d(np.asarray(path, dtype=float))
    if path.ndim != 2 or path.shape[1] != system.nq or not np.all(np.isfinite(path)):
        raise TrajectoryError(f"path must be finite of shape (N, {system.nq}), got {path.shape}")
    if not (np.isfinite(time_step) and time_step > 0):
        raise TrajectoryError(f"time_step must be positive (s), got {time_step}")
    waypoints, tangents = _corners(system, path)
    if len(waypoints) == 1:  # nothing to move: one sample at rest
        zero = np.zeros((1, system.nv))
        return Trajectory(np.zeros(1), waypoints, zero, zero, np.zeros(1, int), limits)
    segments = len(tangents)
    extents = limited_quantities(system, tangents)
    if system.space.twist_parts is None:
        extents = tangents  # signed joint displacements
    per_segment = int(np.clip(GRID_POINTS // segments, MIN_SEGMENT_POINTS, MAX_SEGMENT_POINTS))
    grid = np.unique(
        np.concatenate([k + np.linspace(0, 1, per_segment + 1) for k in range(segments)])
    )
    quantities = _SegmentPath(extents)
    toppra.setup_logging("WARNING")
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.c_[-limits.velocity, limits.velocity]),
        toppra.constraint.JointAccelerationConstraint(
            np.c_[-limits.acceleration, limits.acceleration]
        ),
    ]
    instance = toppra.algorithm.TOPPRA(constraints, quantities, gridpoints=grid)
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)[:3]
    if sd is None or not np.all(np.isfinite(sd)):
        raise TrajectoryError(
            f"toppra found no time parameterisation of the {segments}-segment path"
        )
    sd = np.maximum(sd, 0.0)
    timing = ParametrizeConstAccel(_ParameterPath(segments), grid, sd)
    # gridpoint times, as toppra's constant-acceleration parametrizer computes them
    steps = 2 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-300)
    grid_times = np.r_[0.0, np.cumsum(steps)]
    corner_times = grid_times[np.searchsorted(grid, np.arange(segments + 1))]
    duration = float(grid_times[-1])

    def sample(stretch: float):
        """Samples of the trajectory slowed down by ``stretch`` (>= 1): times (s), states."""
        total = duration * stretch
        uniform = np.linspace(0, total, int(np.ceil(total / time_step - 1e-9)) + 1)
        times = np.unique(np.r_[uniform, corner_times * stretch])
        times = times[np.r_[True, np.diff(times) > 1e-9]]  # strictly increasing
        times[-1] = total
        tau = np.minimum(times / stretch, duration)  # toppra's own time
        s = np.clip(timing(tau, 0)[:, 0], 0, segments)
        s_dot = timing(tau, 1)[:, 0] / stretch
        s_ddot = timing(tau, 2)[:, 0] / stretch**2
        at_corner = np.isclose(times[:, None], corner_times[None] * stretch, rtol=0, atol=1e-9)
        corner = np.where(at_corner.any(1), at_corner.argmax(1), -1)
        states = _states(system, waypoints, tangents, s, s_dot, s_ddot, corner)
        return times, corner, states

    # toppra enforces the limits on its grid; between grid points the constant path acceleration
    # may exceed them a little: slow down uniformly until every sample is within them
    stretch = 1.0
    for _ in range(5):
        times, corner, (positions, velocities, accelerations) = sample(stretch)
        excess = max(
            float(np.max(limited_quantities(system, velocities) / limits.velocity)),
            float(np.sqrt(np.max(limited_quantities(system, accelerations) / limits.acceleration))),
        )
        if excess <= 1 + LIMIT_SLACK:
            break
        stretch *= excess * (1 + 1e-6)
    else:
        raise TrajectoryError(f"the samples exceed the limits by a factor {excess:.6g}")
    index = np.flatnonzero(corner >= 0)
    return Trajectory(times, positions, velocities, accelerations, index, limits)


def _states(system, waypoints, tangents, s, s_dot, s_ddot, corner):
    """Configurations, velocities and accelerations at path parameters ``s`` (waypoints exactly
    where ``corner >= 0``; the acceleration at a corner is the one leaving it)."""
    segments = len(tangents)
    k = np.clip(np.floor(s).astype(int), 0, segments - 1)
    k = np.where(corner >= 0, np.minimum(corner, segments - 1), k)
    u = np.where(corner >= 0, (corner == segments).astype(float), s - k)
    xi = tangents[k]
    h1, h2 = smoothstep(u, 1), smoothstep(u, 2)
    velocities = xi * (h1 * s_dot)[:, None]
    accelerations = xi * (h2 * s_dot**2 + h1 * s_ddot)[:, None]
    positions = np.array(
        [
            waypoints[c] if c >= 0 else system.integrate(waypoints[j], smoothstep(w) * x)
            for c, j, w, x in zip(corner, k, u, xi)
        ]
    )
    velocities[corner >= 0] = 0.0
    ends = (corner == 0) | (corner == segments)
    accelerations[ends] = 0.0  # at rest at both ends, h'' s_dot^2 = 0 there
    return positions, velocities, accelerations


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
