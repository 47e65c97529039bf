"""Kinematic systems: a Pinocchio model, the rigid bodies attached to its joints, and F.

A system is the paper's poly-articulated body (section II-D): links ``B_i`` attached to joints of a
Pinocchio ``Model``, with the Finsler metric ``F(q, qdot) = sum_i G_{B_i}(J_i(q) qdot)`` (eq. fin).

Configurations are in *user coordinates* (SE(2) ``[x, y, theta]``; SE(3) ``[x, y, z, qx, qy, qz, qw]``;
arms: joint angles in rad) and converted to Pinocchio's coordinates internally (a continuous joint is
``[cos, sin]`` there). Tangent vectors are Pinocchio velocities: body twists for free bodies (linear part
first), joint rates for arms. Lie group operations have closed forms on SE(2) and on arms whose
coordinates are their velocities (:mod:`msv_planner.systems.spaces`), and go through Pinocchio
otherwise (SE(3)).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pinocchio as pin

from msv_planner.geometry import Polygon, Polyhedron
from msv_planner.systems.spaces import ConfigurationSpace, space_of

SystemKind = Literal["se2", "se3", "arm"]
LIMIT_TOLERANCE = 1e-9  # rad or m by which a configuration may exceed its coordinate limits
QUATERNION_TOLERANCE = 1e-6  # largest | |quaternion| - 1 | of a valid SE(3) configuration


@dataclass(frozen=True)
class LinkBody:
    """A rigid link ``B_i``: a shape whose vertices are expressed in the frame of joint ``joint_id``."""

    joint_id: int
    shape: Polygon | Polyhedron
    name: str = ""


@dataclass(frozen=True, eq=False)
class KinematicSystem:
    """An immutable kinematic system; per-query workspaces are created internally (Model/Data split).

    Attributes
    ----------
    name : str
        Name of the system (built-in name or URDF robot name).
    kind : {"se2", "se3", "arm"}
        Free body in SE(2), free body in SE(3), or a fixed-base serial arm.
    model : pinocchio.Model
        The kinematic model (one Planar or FreeFlyer joint for free bodies).
    bodies : tuple of LinkBody
        The links; 2D polygons when ``planar`` (motion in the joint frames' xy planes), else polyhedra.
    planar : bool
        True when the system moves in the plane and F is an area rate (m^2 per unit time).
    """

    name: str
    kind: SystemKind
    model: pin.Model
    bodies: tuple[LinkBody, ...]
    planar: bool
    geometry_model: pin.GeometryModel | None = None
    space: ConfigurationSpace = field(init=False, repr=False)
    _workspace: threading.local = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.bodies:
            raise ValueError(f"system {self.name!r} has no bodies with geometry")
        shape_type = Polygon if self.planar else Polyhedron
        for body in self.bodies:
            if not isinstance(body.shape, shape_type):
                raise ValueError(
                    f"body {body.name!r}: expected a {shape_type.__name__} for a "
                    f"{'planar' if self.planar else '3D'} system"
                )
        object.__setattr__(self, "space", space_of(self.model, self.kind))
        object.__setattr__(self, "_workspace", threading.local())

    def data(self) -> pin.Data:
        """This thread's Pinocchio workspace (created on first use; Model/Data split)."""
        workspace = self._workspace
        if not hasattr(workspace, "data"):
            workspace.data = self.model.createData()
        return workspace.data

    # ------------------------------------------------------------------ dimensions and bounds
    @property
    def nq(self) -> int:
        """Number of user coordinates."""
        return self.space.nq

    @property
    def nv(self) -> int:
        """Dimension of the tangent space (Pinocchio ``nv``)."""
        return self.model.nv

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds of the user coordinates (``-inf`` where there is none)."""
        return self.space.lower.copy()

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds of the user coordinates (``+inf`` where there is none)."""
        return self.space.upper.copy()

    @property
    def circular(self) -> np.ndarray:
        """Mask of the user coordinates that are angles (rad) on a circle: they have 2 pi lifts.

        SE(2) theta and continuous (unbounded revolute) joints; revolute joints with limits are not
        circular, whatever their range.
        """
        return self.space.circular.copy()

    @property
    def joint_names(self) -> list[str]:
        """Names of the joints that carry the configuration (arms), or the free joint's name."""
        return [self.model.names[j] for j in range(1, self.model.njoints)]

    # ------------------------------------------------------------------ coordinates
    def validate_configuration(self, q: Sequence[float], what: str = "configuration") -> np.ndarray:
        """Return ``q`` as a float array, or raise ValueError naming what is wrong with it."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ValueError(
                f"{what} has shape {q.shape}, expected ({self.nq},) for system {self.name!r}"
            )
        if not np.all(np.isfinite(q)):
            raise ValueError(f"{what} contains NaN or inf: {q.tolist()}")
        if self.space.quaternion is not None:
            norm = np.linalg.norm(q[self.space.quaternion])
            if abs(norm - 1.0) > QUATERNION_TOLERANCE:
                raise ValueError(f"{what}: quaternion [qx, qy, qz, qw] has norm {norm:.6g}, not 1")
        outside = (q < self.space.lower - LIMIT_TOLERANCE) | (
            q > self.space.upper + LIMIT_TOLERANCE
        )
        if np.any(outside):
            i = int(np.flatnonzero(outside)[0])
            raise ValueError(
                f"{what}: coordinate {i} = {q[i]:.6g} outside its limits "
                f"[{self.space.lower[i]:.6g}, {self.space.upper[i]:.6g}]"
            )
        return q

    def validate_configurations(self, q: np.ndarray) -> np.ndarray:
        """:meth:`validate_configuration` for each row of ``q`` ``(N, nq)``, checked at once."""
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != self.nq:
            raise ValueError(f"configurations have shape {q.shape}, expected (N, {self.nq})")
        lower, upper = self.space.lower - LIMIT_TOLERANCE, self.space.upper + LIMIT_TOLERANCE
        ok = np.all(np.isfinite(q) & (q >= lower) & (q <= upper), axis=1)
        if self.space.quaternion is not None:
            norms = np.linalg.norm(q[:, self.space.quaternion], axis=1)
            ok &= np.abs(norms - 1.0) <= QUATERNION_TOLERANCE
        if not ok.all():
            k = int(np.argmin(ok))
            self.validate_configuration(q[k], f"configuration {k}")
        return q

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        """User coordinates -> Pinocchio configuration vector."""
        return self.space.to_pinocchio(np.asarray(q, dtype=float))

    def from_pinocchio(self, q_pin: np.ndarray) -> np.ndarray:
        """Pinocchio configuration vector -> user coordinates (angles in (-pi, pi])."""
        return self.space.from_pinocchio(np.asarray(q_pin, dtype=float))

    def neutral(self) -> np.ndarray:
        """The neutral configuration (identity placement, zero joint angles)."""
        return self.from_pinocchio(pin.neutral(self.model))

    def random_configuration(
        self,
        rng: np.random.Generator,
        lower: Sequence[float] | None = None,
        upper: Sequence[float] | None = None,
    ) -> np.ndarray:
        """A uniform random configuration inside ``[lower, upper]``.

        Infinite bounds on angles are replaced by ``[-pi, pi]``; a free body's position needs finite
        bounds (the default is the unit box ``[-1, 1]``). SE(3) rotations are uniform (Haar).
        """
        lo = self.space.lower if lower is None else np.asarray(lower, dtype=float)
        hi = self.space.upper if upper is None else np.asarray(upper, dtype=float)
        lo = np.where(np.isfinite(lo), lo, np.where(self.space.circular, -np.pi, -1.0))
        hi = np.where(np.isfinite(hi), hi, np.where(self.space.circular, np.pi, 1.0))
        q = rng.uniform(lo, hi)
        if self.space.quaternion is not None:  # uniform rotations: a normalised Gaussian
            quat = rng.normal(size=4)
            q[self.space.quaternion] = quat / np.linalg.norm(quat)
        return q

    # ------------------------------------------------------------------ Lie group (Pinocchio)
    def integrate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``Exp_q(v)``: the configuration reached from ``q`` along the tangent vector ``v``.

        Circular coordinates are continued (not wrapped) so that paths stay continuous.
        """
        q = np.asarray(q, dtype=float)
        q_next = self.from_pinocchio(pin.integrate(self.model, self.to_pinocchio(q), v))
        return self.space.unwrap_like(q_next, q)

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """``Log_{q0}(q1)``: the tangent vector at ``q0`` reaching ``q1`` (shortest lift; a turn of
        exactly pi is taken as -pi). SE(2) and arms: :meth:`difference_many`'s closed forms."""
        if self._closed_form:
            return self.difference_many(q0, q1)[0]
        return pin.difference(self.model, self.to_pinocchio(q0), self.to_pinocchio(q1))

    @property
    def _closed_form(self) -> bool:
        """True when :meth:`difference_many` / :meth:`integrate_many` have closed forms."""
        return self.space.closed_form

    def interpolate(self, q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
        """``Exp_{q0}(t Log_{q0}(q1))``, continuous in ``t`` from ``q0``."""
        return self.integrate(q0, t * self.difference(q0, q1))

    def difference_many(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """:meth:`difference` row by row: ``q0, q1 (N, nq) -> (N, nv)``.

        Closed forms for SE(2) (the SE(2) logarithm in ``q0``'s body frame, rotation in
        ``[-pi, pi)``; no cancellation near theta = 0,
        where Pinocchio's is less accurate; docs/measurements.md)
        and for arms whose coordinates are their velocities (circular joints the short way, in
        ``[-pi, pi)``); Pinocchio row by row otherwise. A single row broadcasts against many.
        """
        q0, q1 = _same_rows(q0, q1)
        if not self._closed_form:
            return np.array([self.difference(a, b) for a, b in zip(q0, q1)])
        return self.space.difference_many(q0, q1)

    def integrate_many(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """:meth:`integrate` row by row: ``q (N, nq), v (N, nv) -> (N, nq)`` (closed forms as in
        :meth:`difference_many`; circular coordinates within pi of ``q``, as :meth:`integrate`)."""
        q, v = _same_rows(q, v)
        if not self._closed_form:
            return np.array([self.integrate(a, w) for a, w in zip(q, v)])
        out = self.space.integrate_many(q, v)
        return self.space.unwrap_like(out, q)

    # ------------------------------------------------------------------ the metric F
    def link_twists(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Body twists of the links, ``(n_bodies, 6)``, linear first, each in its joint's frame."""
        q = self.validate_configuration(q)
        v = np.asarray(v, dtype=float)
        if v.shape != (self.nv,):
            raise ValueError(f"velocity has shape {v.shape}, expected ({self.nv},)")
        if not np.all(np.isfinite(v)):
            raise ValueError("velocity contains NaN or inf")
        return self._link_twists(q, v)

    def _link_twists(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        data = self.data()
        pin.forwardKinematics(self.model, data, self.to_pinocchio(q), v)
        return np.array([data.v[b.joint_id].vector for b in self.bodies])

    def swept_volume_rate(self, q: np.ndarray, v: np.ndarray) -> float:
        """``F(q, v) = sum_i G_{B_i}(J_i(q) v)``: swept area (planar) or volume per unit time."""
        return float(self.swept_volume_rates(np.asarray(q)[None], np.asarray(v)[None])[0])

    def swept_volume_rates(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """F for a batch: ``q (N, nq)``, ``v (N, nv)`` -> ``(N,)``; one G call per body (arms: link
        twists from :func:`msv_planner.systems.batched.link_twists_many`, all rows at once)."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        if q.ndim != 2 or v.shape != (len(q), self.nv):
            raise ValueError(
                f"expected q (N, {self.nq}) and v (N, {self.nv}), got {q.shape}, {v.shape}"
            )
        self.validate_configurations(q)
        if not np.all(np.isfinite(v)):
            raise ValueError("velocity contains NaN or inf")
        if self.is_rigid_body:  # left invariant: the body twist is the velocity itself
            twists = v[:, None, :]
        else:  # the joint recursion over all rows at once (checked against Pinocchio in tests)
            from msv_planner.systems.batched import link_twists_many

            twists = link_twists_many(self, q, v)
        if self.planar and twists.shape[-1] == 6:
            twists = twists[..., [0, 1, 5]]
        return sum(b.shape.swept_volume_rate(twists[:, i]) for i, b in enumerate(self.bodies))

    @property
    def is_rigid_body(self) -> bool:
        """True for free bodies, whose F is left invariant (it depends on the body twist only)."""
        return self.space.rigid_body


def _same_rows(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``a`` and ``b`` as 2D float arrays with as many rows (a single row is repeated)."""
    a, b = np.atleast_2d(np.asarray(a, dtype=float)), np.atleast_2d(np.asarray(b, dtype=float))
    rows = max(len(a), len(b))
    return np.broadcast_to(a, (rows, a.shape[1])), np.broadcast_to(b, (rows, b.shape[1]))
