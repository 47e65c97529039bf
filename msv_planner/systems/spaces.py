"""Configuration spaces: how user coordinates map to Pinocchio's, their Lie-group closed forms, and
the frame changes of free bodies. A :class:`~msv_planner.systems.KinematicSystem` holds one.

- :class:`SE2Space`: ``[x, y, theta]`` (m, m, rad), theta circular; body twists ``[vx, vy, omega]``.
- :class:`SE3Space`: ``[x, y, z, qx, qy, qz, qw]``; body twists ``[v, omega]`` (Pinocchio's log).
- :class:`JointSpace`: joint angles (rad) and prismatic offsets (m) of an arm; continuous joints
  are circular, revolute joints with limits are intervals (UR5: +-2 pi, q and q + 2 pi differ).

Free bodies are left invariant, so the metric works on ``a^-1 b``: :meth:`SE2Space.relative` and
:meth:`SE2Space.compose` are the one place where the SE(2) frame change is written.

The spaces with a d' table (SE(2) bodies, planar two-joint arms) also define its *chart*: the
table coordinates of a pair (:meth:`~SE2Space.table_coordinates`), the straight chart line of a
table point, the map of chart paths back to the world, and the symmetries of the grid
(:mod:`msv_planner.planning.relative`, :mod:`msv_planner.planning.symmetry`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

_UNBOUNDED_REVOLUTE = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRUBU")
_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")

IndexMap = Callable[[np.ndarray], np.ndarray]  # (K, 3) table grid indices -> (K, 3)
PathMap = Callable[[np.ndarray], np.ndarray]  # chart path (M+1, nq) -> chart path
Symmetry = tuple[IndexMap, PathMap]


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap angles (rad) into ``[-pi, pi)``."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


class ConfigurationSpace:
    """User coordinates of a system: dimensions, bounds, circular coordinates, Pinocchio's ``q``.

    ``closed_form`` spaces implement :meth:`difference_many` and :meth:`integrate_many` in closed
    form; the others leave them to Pinocchio (the system does that).
    """

    kind = ""
    closed_form = False
    #: a free body: configurations are poses and F is left invariant (depends on the body twist)
    rigid_body = False
    #: how many leading coordinates are a free body's position (m): 2 in SE(2), 3 in SE(3)
    position_dims = 0
    #: the linear (m/s) and angular (rad/s) entries of a free body's twist; None for joint rates
    twist_parts: tuple[slice, slice] | None = None
    #: the entries of a unit quaternion ``[qx, qy, qz, qw]`` in the coordinates (SE(3)); None
    quaternion: slice | None = None
    #: per axis of the d' table grid, whether it is periodic (an angle); None: no table chart
    table_periodic: tuple[bool, ...] | None = None
    #: body axes whose mirror symmetry is a symmetry of the d' table grid (checked in this order)
    mirror_axes: tuple[int, ...] = ()

    def __init__(self, lower: np.ndarray, upper: np.ndarray, circular: np.ndarray) -> None:
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.circular = np.asarray(circular, dtype=bool)

    @property
    def nq(self) -> int:
        """Number of user coordinates."""
        return len(self.lower)

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(q, dtype=float).copy()

    def from_pinocchio(self, q_pin: np.ndarray) -> np.ndarray:
        return np.asarray(q_pin, dtype=float).copy()

    def unwrap_like(self, q: np.ndarray, reference: np.ndarray) -> np.ndarray:
        """Shift circular coordinates of ``q`` by multiples of 2 pi to lie within pi of ``reference``."""
        out = np.array(q, dtype=float)
        c = self.circular  # unbounded angles only: a bounded revolute joint is never shifted
        out[..., c] = reference[..., c] + wrap_angle(out[..., c] - reference[..., c])
        return out

    def difference_many(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        raise NotImplementedError(f"{type(self).__name__} has no closed-form difference")

    def integrate_many(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        raise NotImplementedError(f"{type(self).__name__} has no closed-form exponential")

    # ------------------------------------------------------------------ free-body poses
    def pose(self, q: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """A free body's world position ``(x, y, z)`` (m) and orientation quaternion
        ``(x, y, z, w)`` at ``q``."""
        raise ValueError(f"kind {self.kind!r} is not a free body (expected 'se2' or 'se3')")

    def from_pose(self, position: Sequence[float], quaternion: Sequence[float]) -> np.ndarray:
        """Inverse of :meth:`pose`: the configuration of a world position and quaternion."""
        raise ValueError(f"kind {self.kind!r} is not a free body (expected 'se2' or 'se3')")

    def spatial_twist(self, v: np.ndarray) -> tuple[list[float], list[float]]:
        """A free body's body twist ``v`` as 3-D linear (m/s) and angular (rad/s) parts."""
        raise ValueError(f"kind {self.kind!r} is not a free body (expected 'se2' or 'se3')")

    def from_spatial_twist(self, linear: Sequence[float], angular: Sequence[float]) -> np.ndarray:
        """Inverse of :meth:`spatial_twist`: the body twist ``(nv,)``."""
        raise ValueError(f"kind {self.kind!r} is not a free body (expected 'se2' or 'se3')")

    # ------------------------------------------------------------------ the d' table chart
    def table_coordinates(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Table coordinates ``(N, 3)`` of the pairs ``(node, q)``, ``nodes (N, nq)``."""
        raise NotImplementedError(f"{type(self).__name__} has no d' table chart")

    def table_leading_coordinate(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The first column of :meth:`table_coordinates` ``(N,)``, computed alone (cheaper: the
        nearest-neighbour search bounds d' by it before it reads the table)."""
        raise NotImplementedError(f"{type(self).__name__} has no d' table chart")

    def chart_line(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Chart start ``(N, nq)`` and nominal displacement ``(N, nq)`` (no 2 pi lift) of table
        points ``(N, 3)``; periodic coordinates are used as given (unwrapped is fine)."""
        raise NotImplementedError(f"{type(self).__name__} has no d' table chart")

    @property
    def chart_circular(self) -> np.ndarray:
        """Mask of the chart coordinates that are angles (2 pi lifts)."""
        raise NotImplementedError(f"{type(self).__name__} has no d' table chart")

    def from_chart(self, a: np.ndarray, chart_path: np.ndarray) -> np.ndarray:
        """A chart path ``(K, nq)`` starting at the chart start of ``(a, .)`` as a path from ``a``."""
        raise NotImplementedError(f"{type(self).__name__} has no d' table chart")

    def table_symmetries(self, n: int, mirrors: Sequence[int]) -> list[Symmetry]:
        """The grid symmetries of d' (``n`` nodes per angle axis): reversal ``d'(a, b) = d'(b,
        a)``, then one per body axis in ``mirrors`` (of :attr:`mirror_axes`) the bodies are
        symmetric under, as (index map, chart path map) pairs."""
        raise NotImplementedError(f"{type(self).__name__} has no d' table chart")

    def table_copies(self, index: np.ndarray, shape: tuple[int, ...]) -> list[tuple[int, int]]:
        """``(node, source)`` flat indices of the grid nodes ``index (K, 3)`` that stand for the
        same pair as another node and copy it (none unless the chart is singular there)."""
        return []


class SE2Space(ConfigurationSpace):
    """A free body in the plane, ``[x, y, theta]``; closed-form log and exp (no Pinocchio)."""

    kind = "se2"
    closed_form = True
    rigid_body = True
    position_dims = 2
    twist_parts = (slice(0, 2), slice(2, 3))
    table_periodic = (False, True, True)  # r (m) on a radial grid; phi, theta (rad)
    mirror_axes = (1, 0)

    def __init__(self) -> None:
        inf = np.full(3, np.inf)
        super().__init__(-inf, inf, [False, False, True])

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        return np.array([q[0], q[1], np.cos(q[2]), np.sin(q[2])])

    def from_pinocchio(self, q_pin: np.ndarray) -> np.ndarray:
        return np.array([q_pin[0], q_pin[1], np.arctan2(q_pin[3], q_pin[2])])

    @staticmethod
    def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``a^-1 b`` as ``[x, y, theta]`` rows: ``b``'s translation in ``a``'s frame and the
        turn ``theta_b - theta_a`` wrapped into ``[-pi, pi)``; ``a``, ``b`` ``(N, 3)`` or ``(3,)``."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
        dx, dy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
        out = np.empty(np.broadcast_shapes(a.shape, b.shape))  # (np.stack costs more: hot path)
        out[..., 0], out[..., 1] = c * dx + s * dy, -s * dx + c * dy
        out[..., 2] = wrap_angle(b[..., 2] - a[..., 2])
        return out

    @staticmethod
    def compose(a: np.ndarray, g: np.ndarray) -> np.ndarray:
        """``a * g`` for poses ``g`` ``(K, 3)`` (or ``(3,)``) given in ``a``'s frame; theta is
        continued from ``a``'s (``theta_a + theta_g``, not wrapped)."""
        a, g = np.asarray(a, dtype=float), np.asarray(g, dtype=float)
        c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
        x, y, theta = g[..., 0], g[..., 1], g[..., 2]
        out = np.empty(np.broadcast_shapes(a.shape, g.shape))
        out[..., 0], out[..., 1] = a[..., 0] + c * x - s * y, a[..., 1] + s * x + c * y
        out[..., 2] = a[..., 2] + theta
        return out

    @staticmethod
    def place(q: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Body-frame points ``(P, 2)`` placed at each pose of ``q`` ``(K, 3)``: ``(K, P, 2)``."""
        q = np.atleast_2d(q)
        c, s = np.cos(q[:, 2])[:, None], np.sin(q[:, 2])[:, None]
        out = np.empty((len(q), len(points), 2))
        out[..., 0] = q[:, :1] + c * points[:, 0] - s * points[:, 1]
        out[..., 1] = q[:, 1:2] + s * points[:, 0] + c * points[:, 1]
        return out

    def difference_many(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """The SE(2) logarithm of ``q0^-1 q1`` row by row (rotation in ``[-pi, pi)``; no cancellation
        near theta = 0, where Pinocchio's is less accurate; docs/measurements.md)."""
        x, y, theta = self.relative(q0, q1).T
        a, b = se2_v_entries(theta)  # V(theta) = [[a, -b], [b, a]]
        scale = 1.0 / (a * a + b * b)
        return np.stack([scale * (a * x + b * y), scale * (a * y - b * x), theta], axis=1)

    def integrate_many(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``q exp(v)`` row by row (theta continued: ``theta_q + omega``)."""
        a, b = se2_v_entries(v[:, 2])
        local = np.stack([a * v[:, 0] - b * v[:, 1], b * v[:, 0] + a * v[:, 1], v[:, 2]], axis=1)
        return self.compose(q, local)

    def pose(self, q: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Position ``(x, y, 0)`` (m) and the quaternion of the turn by theta about z."""
        return (float(q[0]), float(q[1]), 0.0), yaw_quaternion(float(q[2]))

    def from_pose(self, position: Sequence[float], quaternion: Sequence[float]) -> np.ndarray:
        """``[x, y, theta]`` (theta in ``(-pi, pi]``), assuming a rotation about z only."""
        return np.array([position[0], position[1], quaternion_yaw(quaternion)])

    def spatial_twist(self, v: np.ndarray) -> tuple[list[float], list[float]]:
        """``[vx, vy, omega]`` as ``[vx, vy, 0]``, ``[0, 0, omega]``."""
        vx, vy, omega = (float(x) for x in v)
        return [vx, vy, 0.0], [0.0, 0.0, omega]

    def from_spatial_twist(self, linear: Sequence[float], angular: Sequence[float]) -> np.ndarray:
        return np.array([linear[0], linear[1], angular[2]])

    def table_coordinates(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``(r, phi, theta)`` (m, rad, rad) of ``a^-1 b``: its translation in ``a``'s frame in
        polar form, and the turn."""
        x, y, theta = self.relative(np.atleast_2d(nodes), np.asarray(q, dtype=float)).T
        return np.stack([np.hypot(x, y), np.arctan2(y, x), theta], axis=1)

    def table_leading_coordinate(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``r`` (m) of ``a^-1 b``: the distance of the positions (a rotation keeps it; no trig)."""
        nodes, q = np.atleast_2d(nodes), np.asarray(q, dtype=float)
        dx, dy = q[0] - nodes[:, 0], q[1] - nodes[:, 1]
        return np.sqrt(dx * dx + dy * dy)  # (hypot's overflow guard costs 4x: not for metres)

    def chart_line(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """From the identity to ``(r cos phi, r sin phi, theta)``."""
        r, phi, theta = np.atleast_2d(points).T
        start = np.zeros((len(r), 3))
        return start, np.column_stack((r * np.cos(phi), r * np.sin(phi), theta))

    @property
    def chart_circular(self) -> np.ndarray:
        return np.array([False, False, True])

    def from_chart(self, a: np.ndarray, chart_path: np.ndarray) -> np.ndarray:
        """``a * g`` for each chart pose ``g`` (theta continued from ``a``)."""
        return self.compose(a, chart_path)

    def table_symmetries(self, n: int, mirrors: Sequence[int]) -> list[Symmetry]:
        """Reversal ``g -> g^-1``; mirrors ``y -> -y``: ``(x, y, theta) -> (x, -y, -theta)``,
        ``x -> -x``: ``(-x, y, -theta)``; every index map with "phi = 0 at r = 0"."""
        out = [(lambda i: np.c_[i[:, 0], (i[:, 1] - i[:, 2]) % n, (n - i[:, 2]) % n], _se2_inverse)]
        for axis in mirrors:
            if axis == 1:
                out.append(
                    (
                        lambda i: np.c_[i[:, 0], (n - i[:, 1]) % n, (n - i[:, 2]) % n],
                        lambda p: p * np.array([1.0, -1.0, -1.0]),
                    )
                )
            else:
                out.append(
                    (
                        lambda i: np.c_[i[:, 0], (n // 2 - i[:, 1]) % n, (n - i[:, 2]) % n],
                        lambda p: p * np.array([-1.0, 1.0, -1.0]),
                    )
                )
        return [(_collapse_origin(index_map), path_map) for index_map, path_map in out]

    def table_copies(self, index: np.ndarray, shape: tuple[int, ...]) -> list[tuple[int, int]]:
        """The polar angle is meaningless at ``r = 0``: those nodes copy ``phi = 0``."""
        nodes = np.flatnonzero((index[:, 0] == 0) & (index[:, 1] != 0))
        return [(int(k), int(np.ravel_multi_index((0, 0, index[k, 2]), shape))) for k in nodes]


class SE3Space(ConfigurationSpace):
    """A free body in space, ``[x, y, z, qx, qy, qz, qw]`` (Pinocchio's coordinates)."""

    kind = "se3"
    rigid_body = True
    position_dims = 3
    twist_parts = (slice(0, 3), slice(3, 6))
    quaternion = slice(3, 7)

    def __init__(self) -> None:
        inf = np.full(7, np.inf)
        super().__init__(-inf, inf, np.zeros(7, dtype=bool))

    def pose(self, q: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``q`` itself: position (m) and quaternion ``(x, y, z, w)``."""
        return tuple(float(v) for v in q[:3]), tuple(float(v) for v in q[3:7])

    def from_pose(self, position: Sequence[float], quaternion: Sequence[float]) -> np.ndarray:
        return np.array([*position, *quaternion])

    def spatial_twist(self, v: np.ndarray) -> tuple[list[float], list[float]]:
        """``[v, omega]`` split in two."""
        v = [float(x) for x in v]
        return v[:3], v[3:6]

    def from_spatial_twist(self, linear: Sequence[float], angular: Sequence[float]) -> np.ndarray:
        return np.array([*linear, *angular])


class JointSpace(ConfigurationSpace):
    """The joint coordinates of an arm, built from a Pinocchio model (revolute, continuous and
    prismatic joints; a continuous joint is ``[cos, sin]`` in Pinocchio, one angle here)."""

    kind = "arm"
    # the table chart of planar two-joint arms (continuous base joint): F does not depend on the
    # base angle, so d' is a function of (q1_b - q1_a, q_a[1:], q_b[1:]) (rad)
    table_periodic = (True, True, True)
    mirror_axes = (1,)

    def __init__(self, model: pin.Model) -> None:
        lower, upper, circular, joints = [], [], [], []
        for j in range(1, model.njoints):
            joint = model.joints[j]
            name = joint.shortname()
            if name in _UNBOUNDED_REVOLUTE:
                lower.append(-np.inf)
                upper.append(np.inf)
                circular.append(True)
            elif name in _REVOLUTE + _PRISMATIC:
                lower.append(model.lowerPositionLimit[joint.idx_q])
                upper.append(model.upperPositionLimit[joint.idx_q])
                # A revolute joint with limits is an interval, as in Pinocchio, even when its
                # range exceeds 2 pi (UR5: +-2 pi): q and q + 2 pi are different joint states
                # (cable wind-up), so it has no lifts and is never wrapped.
                circular.append(False)
            else:
                raise ValueError(
                    f"joint {model.names[j]!r} of type {name} is not supported in an arm "
                    "(revolute, continuous and prismatic joints are)"
                )
            joints.append((joint.idx_q, joint.nq))
        super().__init__(np.array(lower), np.array(upper), np.array(circular, dtype=bool))
        self.joints = tuple(joints)  # per joint: (idx_q in Pinocchio's q, its nq there)
        self.closed_form = len(joints) == model.nv  # one velocity per coordinate

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        out = []
        for qi, (_, nq) in zip(q, self.joints):
            out.extend([np.cos(qi), np.sin(qi)] if nq == 2 else [qi])
        return np.array(out)

    def from_pinocchio(self, q_pin: np.ndarray) -> np.ndarray:
        return np.array(
            [np.arctan2(q_pin[i + 1], q_pin[i]) if nq == 2 else q_pin[i] for i, nq in self.joints]
        )

    def difference_many(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """``q1 - q0`` row by row, circular joints the short way (``[-pi, pi)``)."""
        delta = np.array(q1 - q0, dtype=float)
        delta[:, self.circular] = wrap_angle(delta[:, self.circular])
        return delta

    def integrate_many(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``q + v`` row by row."""
        return np.asarray(q + v, dtype=float)

    def table_coordinates(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``(wrap(q1_b - q1_a), q_a[1:], q_b[1:])`` wrapped to ``[-pi, pi)``."""
        nodes = np.atleast_2d(nodes)
        q = np.asarray(q, dtype=float)
        rest = nodes[:, 1:]
        return np.column_stack(
            [
                wrap_angle(q[0] - nodes[:, 0]),
                wrap_angle(rest),
                np.broadcast_to(wrap_angle(q[1:]), rest.shape),
            ]
        )

    def table_leading_coordinate(self, nodes: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``wrap(q1_b - q1_a)`` (rad)."""
        return wrap_angle(np.asarray(q, dtype=float)[0] - np.atleast_2d(nodes)[:, 0])

    def chart_line(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """From ``(0, q_a[1:])`` to ``(q1_b - q1_a, q_b[1:])``."""
        points = np.atleast_2d(points)
        start = np.column_stack((np.zeros(len(points)), points[:, 1]))
        return start, np.column_stack((points[:, 0], points[:, 2] - points[:, 1]))

    @property
    def chart_circular(self) -> np.ndarray:
        return self.circular.copy()

    def from_chart(self, a: np.ndarray, chart_path: np.ndarray) -> np.ndarray:
        """``a`` plus the chart path's change since its start."""
        return a[None, :] + chart_path - chart_path[:1]

    def table_symmetries(self, n: int, mirrors: Sequence[int]) -> list[Symmetry]:
        """Reversal ``(dq1, a2, b2) -> (-dq1, b2, a2)`` (path reversed, base angle restarted at
        0); the mirror ``y -> -y`` of the links: ``q -> -q``."""
        out = [
            (
                lambda i: np.c_[(n - i[:, 0]) % n, i[:, 2], i[:, 1]],
                lambda p: p[::-1] - [p[-1, 0], 0.0],
            )
        ]
        if 1 in mirrors:
            out.append((lambda i: (n - i) % n, lambda p: -p))
        return out


def space_of(model: pin.Model, kind: str) -> ConfigurationSpace:
    """The configuration space of a model of kind ``"se2"``, ``"se3"`` or ``"arm"``."""
    if kind == "se2":
        return SE2Space()
    if kind == "se3":
        return SE3Space()
    if kind == "arm":
        return JointSpace(model)
    raise ValueError(f"unknown system kind {kind!r}: expected se2, se3 or arm")


def yaw_quaternion(theta: float) -> tuple[float, float, float, float]:
    """The quaternion ``(x, y, z, w)`` of a rotation by ``theta`` (rad) about z."""
    return 0.0, 0.0, math.sin(theta / 2.0), math.cos(theta / 2.0)


def quaternion_yaw(quaternion: Sequence[float]) -> float:
    """Rotation about z (rad, in ``(-pi, pi]``) of a quaternion ``(x, y, z, w)`` that rotates
    about z only."""
    z, w = quaternion[2], quaternion[3]
    return 2.0 * math.atan2(z, w) if w >= 0 else 2.0 * math.atan2(-z, -w)


def _collapse_origin(index_map: IndexMap) -> IndexMap:
    """Compose an SE(2) index map with "phi = 0 at r = 0"."""

    def mapped(i: np.ndarray) -> np.ndarray:
        out = index_map(i)
        out[out[:, 0] == 0, 1] = 0
        return out

    return mapped


def _se2_inverse(path: np.ndarray) -> np.ndarray:
    """Chart path of ``e -> g^-1`` from the chart path of ``e -> g``: ``g^-1 * reverse(path)``."""
    x_g, y_g, theta_g = path[-1]
    c, s = np.cos(theta_g), np.sin(theta_g)
    reverse = path[::-1]
    dx, dy = reverse[:, 0] - x_g, reverse[:, 1] - y_g
    return np.column_stack((c * dx + s * dy, -s * dx + c * dy, reverse[:, 2] - theta_g))


def se2_v_entries(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sin(theta) / theta`` and ``(1 - cos(theta)) / theta`` (series near 0): the entries of the
    SE(2) left Jacobian ``V(theta) = [[a, -b], [b, a]]`` that maps a body twist to a translation."""
    theta = np.asarray(theta, dtype=float)
    small = np.abs(theta) < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0, np.sin(theta) / safe)
    b = np.where(small, 0.5 * theta, 2.0 * np.sin(0.5 * theta) ** 2 / safe)  # no cancellation
    return a, b
