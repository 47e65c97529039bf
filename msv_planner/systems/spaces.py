"""Configuration spaces: how user coordinates map to Pinocchio's, their Lie-group closed forms, and
the frame changes of free bodies. A :class:`~msv_planner.systems.KinematicSystem` holds one.

- :class:`SE2Space`: ``[x, y, theta]`` (m, m, rad), theta circular; body twists ``[vx, vy, omega]``.
- :class:`SE3Space`: ``[x, y, z, qx, qy, qz, qw]``; body twists ``[v, omega]`` (Pinocchio's log).
- :class:`JointSpace`: joint angles (rad) and prismatic offsets (m) of an arm; continuous joints
  are circular, revolute joints with limits are intervals (UR5: +-2 pi, q and q + 2 pi differ).

Free bodies are left invariant, so the metric works on ``a^-1 b``: :meth:`SE2Space.relative` and
:meth:`SE2Space.compose` are the one place where the SE(2) frame change is written.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

_UNBOUNDED_REVOLUTE = ("JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRUBU")
_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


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


class SE2Space(ConfigurationSpace):
    """A free body in the plane, ``[x, y, theta]``; closed-form log and exp (no Pinocchio)."""

    kind = "se2"
    closed_form = True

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
        theta = wrap_angle(b[..., 2] - a[..., 2])
        return np.stack([c * dx + s * dy, -s * dx + c * dy, theta], axis=-1)

    @staticmethod
    def compose(a: np.ndarray, g: np.ndarray) -> np.ndarray:
        """``a * g`` for poses ``g`` ``(K, 3)`` (or ``(3,)``) given in ``a``'s frame; theta is
        continued from ``a``'s (``theta_a + theta_g``, not wrapped)."""
        a, g = np.asarray(a, dtype=float), np.asarray(g, dtype=float)
        c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
        x, y, theta = g[..., 0], g[..., 1], g[..., 2]
        return np.stack(
            [a[..., 0] + c * x - s * y, a[..., 1] + s * x + c * y, a[..., 2] + theta], -1
        )

    @staticmethod
    def place(q: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Body-frame points ``(P, 2)`` placed at each pose of ``q`` ``(K, 3)``: ``(K, P, 2)``."""
        q = np.atleast_2d(q)
        c, s = np.cos(q[:, 2])[:, None], np.sin(q[:, 2])[:, None]
        x = q[:, :1] + c * points[:, 0] - s * points[:, 1]
        y = q[:, 1:2] + s * points[:, 0] + c * points[:, 1]
        return np.stack([x, y], axis=-1)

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


class SE3Space(ConfigurationSpace):
    """A free body in space, ``[x, y, z, qx, qy, qz, qw]`` (Pinocchio's coordinates)."""

    kind = "se3"

    def __init__(self) -> None:
        inf = np.full(7, np.inf)
        super().__init__(-inf, inf, np.zeros(7, dtype=bool))


class JointSpace(ConfigurationSpace):
    """The joint coordinates of an arm, built from a Pinocchio model (revolute, continuous and
    prismatic joints; a continuous joint is ``[cos, sin]`` in Pinocchio, one angle here)."""

    kind = "arm"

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


def space_of(model: pin.Model, kind: str) -> ConfigurationSpace:
    """The configuration space of a model of kind ``"se2"``, ``"se3"`` or ``"arm"``."""
    if kind == "se2":
        return SE2Space()
    if kind == "se3":
        return SE3Space()
    if kind == "arm":
        return JointSpace(model)
    raise ValueError(f"unknown system kind {kind!r}: expected se2, se3 or arm")


def se2_v_entries(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sin(theta) / theta`` and ``(1 - cos(theta)) / theta`` (series near 0): the entries of the
    SE(2) left Jacobian ``V(theta) = [[a, -b], [b, a]]`` that maps a body twist to a translation."""
    theta = np.asarray(theta, dtype=float)
    small = np.abs(theta) < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0, np.sin(theta) / safe)
    b = np.where(small, 0.5 * theta, 2.0 * np.sin(0.5 * theta) ** 2 / safe)  # no cancellation
    return a, b
