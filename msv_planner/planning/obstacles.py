"""Round obstacles beside the boxes of :mod:`~msv_planner.planning.collision`: a disc in the plane,
a sphere and a cylinder in space (m, world frame). Each can be grown by a clearance margin (the
grown shape holds every point within the margin of the original) and reports its thickness.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar, Self

import numpy as np
import pinocchio as pin

OUTLINE_SIDES = 32  # sides of the polygon that circumscribes a disc (shapely checks)


def _finite_positive(name: str, center, lengths: dict[str, float]) -> None:
    values = np.r_[np.asarray(center, dtype=float), list(lengths.values())]
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name} needs finite values, got centre {center} and {lengths}")
    bad = {k: v for k, v in lengths.items() if not v > 0}
    if bad:
        raise ValueError(f"{name} needs positive {', '.join(bad)}, got {bad}")


class _Round:
    """What a disc and a sphere share: ``center`` (m, world frame, one value per letter of
    ``AXES``) and ``radius`` (m)."""

    AXES: ClassVar[str] = ""
    center: tuple[float, ...]
    radius: float

    def __post_init__(self) -> None:
        name = type(self).__name__
        if np.shape(self.center) != (len(self.AXES),):
            raise ValueError(f"{name} needs an {self.AXES} centre, got {self.center!r}")
        _finite_positive(name, self.center, {"radius": self.radius})

    def grown(self, margin: float) -> Self:
        """The same shape with its radius grown by ``margin`` (m)."""
        return replace(self, radius=self.radius + margin)

    @property
    def thickness(self) -> float:
        """Smallest width (m)."""
        return 2 * self.radius


@dataclass(frozen=True)
class Disc(_Round):
    """A disc obstacle in the plane: ``center`` (m, world xy), ``radius`` (m). The footprint of a
    sphere or of an upright cylinder."""

    AXES: ClassVar[str] = "xy"
    center: tuple[float, float]
    radius: float

    def outline(self, sides: int = OUTLINE_SIDES) -> np.ndarray:
        """A regular polygon *circumscribing* the disc (so it holds all of it), ``(sides, 2)``."""
        angles = (np.arange(sides) + 0.5) * 2 * np.pi / sides
        reach = self.radius / np.cos(np.pi / sides)
        return np.asarray(self.center) + reach * np.c_[np.cos(angles), np.sin(angles)]


@dataclass(frozen=True)
class Sphere3D(_Round):
    """A sphere obstacle in space: ``center`` (m, world xyz), ``radius`` (m)."""

    AXES: ClassVar[str] = "xyz"
    center: tuple[float, float, float]
    radius: float

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """Orientation ``(x, y, z, w)`` (a sphere has none: the identity)."""
        return (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Cylinder3D:
    """A cylinder obstacle in space: ``center`` (m, world xyz), ``radius`` and ``height`` (m, the
    full length along its own z axis), ``quaternion`` ``(x, y, z, w)`` of its orientation."""

    center: tuple[float, float, float]
    radius: float
    height: float
    quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        if np.shape(self.center) != (3,) or np.shape(self.quaternion) != (4,):
            raise ValueError(f"Cylinder3D needs centre (3,) and quaternion (4,), got {self!r}")
        _finite_positive("Cylinder3D", self.center, {"radius": self.radius, "height": self.height})
        if abs(np.linalg.norm(self.quaternion) - 1.0) > 1e-6:
            raise ValueError(f"Cylinder3D quaternion {self.quaternion!r} is not a unit quaternion")

    def grown(self, margin: float) -> Cylinder3D:
        """Radius grown by ``margin``, length by ``2 margin`` (m): it holds every point within
        ``margin`` of this cylinder."""
        return Cylinder3D(
            self.center, self.radius + margin, self.height + 2 * margin, self.quaternion
        )

    @property
    def thickness(self) -> float:
        """Smallest width (m)."""
        return min(2 * self.radius, self.height)

    def rotation(self) -> np.ndarray:
        """Rotation matrix ``(3, 3)`` of the cylinder axes in the world frame."""
        x, y, z, w = self.quaternion
        return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
