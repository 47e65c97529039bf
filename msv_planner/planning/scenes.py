"""Planning scenes: a system, a box-shaped workspace with box obstacles, a start and a goal.

Scenes are YAML files under ``config/scenes/`` (see ``narrow_passage.yaml`` for every key). Planar
systems have a rectangular workspace ``bounds: [[x_min, y_min], [x_max, y_max]]`` and 2D boxes
``{center: [x, y], size: [sx, sy], yaw}``; spatial arms (``ur5_boxes.yaml``) an axis-aligned
``bounds: [[x_min, y_min, z_min], [x_max, y_max, z_max]]`` and 3D boxes ``{center: [x, y, z],
size: [sx, sy, sz], rpy: [roll, pitch, yaw]}`` (rpy optional). A planar scene may declare a
``tunnel`` (a wall across the workspace, along x, pierced by one straight tunnel), which is
expanded into two wall boxes; ``load_scene("narrow_passage", tunnel_width=0.7)`` changes its width.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from msv_planner.planning.collision import (
    DEFAULT_RESOLUTION,
    Box,
    Box3D,
    CollisionChecker,
    make_checker,
    workspace_dimension,
)
from msv_planner.planning.prm import PRM
from msv_planner.planning.rrt import RRT
from msv_planner.planning.rrt_star import RRTStar
from msv_planner.planning.simplify import PathSimplifier, SimplifiedPlanner
from msv_planner.planning.space import MotionSpace
from msv_planner.systems import KinematicSystem, load_system

SCENES_ENV = "MSV_PLANNER_SCENES"
ALGORITHMS = ("rrt", "rrt_connect", "rrt_star", "prm")  # scene.planner(algorithm=...)
TOP_KEYS = {
    "name",
    "description",
    "system",
    "bounds",
    "start",
    "goal",
    "obstacles",
    "tunnel",
    "joint_range",
    "planner",
}
PLANNER_KEYS = {"step_size", "goal_bias", "resolution", "time_limit", "max_nodes"}
TUNNEL_KEYS = {"center", "width", "length"}


@dataclass(frozen=True)
class PlannerSettings:
    """Per-scene planner defaults: step size per metric name (metric units), goal bias, the
    collision-check resolution (m of vertex motion), a time limit (s) and a node limit."""

    step_size: dict[str, float] = field(default_factory=lambda: {"msv": 0.25, "riemannian": 0.5})
    goal_bias: float = 0.05
    resolution: float = DEFAULT_RESOLUTION
    time_limit: float = 120.0
    max_nodes: int = 20_000


@dataclass(frozen=True, eq=False)
class Scene:
    """A validated planning problem (start and goal are valid configurations)."""

    name: str
    system: KinematicSystem
    bounds: np.ndarray
    obstacles: tuple[Box | Box3D, ...]
    start: np.ndarray
    goal: np.ndarray
    settings: PlannerSettings
    description: str = ""
    source: Path | None = None
    joint_range: np.ndarray | None = None  # (2, nq) planning sub-range of an arm's limits, rad

    def checker(
        self,
        resolution: float | None = None,
        backend: str | None = None,
        margin: float | None = None,
        stop=None,
        srdf=None,
    ) -> CollisionChecker:
        """A validity checker of this scene (``resolution`` in m, default the scene's; ``margin``
        in m, default just over half the resolution, see :mod:`~msv_planner.planning.collision`;
        an independent re-check of a returned path uses ``margin=0``; ``stop`` and ``srdf`` as in
        :func:`~msv_planner.planning.collision.make_checker`)."""
        resolution = self.settings.resolution if resolution is None else resolution
        return make_checker(
            self.system, self.obstacles, self.bounds, resolution, backend, margin, stop, srdf
        )

    def sampling_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Sampling bounds in user coordinates: the workspace for positions (SE(2), SE(3)), [-pi, pi] for
        unbounded angles, the joint limits (or the scene's ``joint_range``) for bounded joints.

        Straight-line steering keeps every edge inside this box (it is convex)."""
        if self.joint_range is not None:
            return self.joint_range[0].copy(), self.joint_range[1].copy()
        lower, upper = self.system.lower, self.system.upper
        if self.system.is_rigid_body:  # a free body's position: the workspace
            dim = self.bounds.shape[1]
            lower[:dim], upper[:dim] = self.bounds[0], self.bounds[1]
        lower = np.where(np.isfinite(lower), lower, -np.pi)
        upper = np.where(np.isfinite(upper), upper, np.pi)
        return lower, upper

    def space(self, metric, **options) -> MotionSpace:
        """The motion space of this scene's system under ``metric`` (options: estimator, refine)."""
        return MotionSpace(self.system, metric, *self.sampling_box(), **options)

    def step_size(self, metric) -> float:
        """The scene's step size for a metric (by its ``name``)."""
        name = getattr(metric, "name", str(metric))
        if name not in self.settings.step_size:
            raise ValueError(f"scene {self.name!r} has no step_size for metric {name!r}")
        return self.settings.step_size[name]

    def planner(
        self,
        metric,
        connect: bool = False,
        space: MotionSpace | None = None,
        algorithm: str | None = None,
        **kw,
    ):
        """A planner for this scene and metric (a name or a metric object) with the scene's
        settings: ``algorithm`` one of :data:`ALGORITHMS` (default ``"rrt"``, or
        ``"rrt_connect"`` when ``connect``); keywords go to the planner's constructor.

        ``shortcut_attempts`` (default 0, RRT*: 100) > 0 returns the planner followed by a
        :class:`~msv_planner.planning.simplify.PathSimplifier` of that many attempts (a
        :class:`~msv_planner.planning.simplify.SimplifiedPlanner`; RRT* also shortcuts its
        RRT-Connect warm start with it); ``geodesic_shortcut_attempts`` (default 0) more along
        solved geodesics after those (see :class:`~msv_planner.planning.simplify.PathSimplifier`)."""
        algorithm = algorithm or ("rrt_connect" if connect else "rrt")
        if algorithm not in ALGORITHMS:
            raise ValueError(f"unknown algorithm {algorithm!r}: expected one of {ALGORITHMS}")
        space = space or self.space(metric)
        goal_bias = kw.pop("goal_bias", self.settings.goal_bias)
        step = kw.pop("step_size", self.step_size(metric))
        checker = kw.pop("checker", None) or self.checker()
        attempts = kw.pop("shortcut_attempts", 100 if algorithm == "rrt_star" else 0)
        geodesic_attempts = kw.pop("geodesic_shortcut_attempts", 0)
        simplifier = PathSimplifier(space, checker, attempts, geodesic_attempts)
        if algorithm == "rrt_star":
            kw["shortcut_attempts"] = attempts
            planner = RRTStar(space, checker, step, goal_bias=goal_bias, **kw)
        elif algorithm == "prm":  # no step size nor goal bias: a roadmap joins k nearest vertices
            planner = PRM(space, checker, **kw)
        else:
            connect = algorithm == "rrt_connect"
            planner = RRT(space, checker, step, goal_bias=goal_bias, connect=connect, **kw)
        return SimplifiedPlanner(planner, simplifier) if simplifier.active else planner


def scene_dir() -> Path:
    """Folder of the shipped scenes: ``$MSV_PLANNER_SCENES`` if it is a folder, else the package
    data ``msv_planner/config/scenes`` (``config/scenes`` in the source tree links to it)."""
    override = os.environ.get(SCENES_ENV, "")
    if override and Path(override).is_dir():
        return Path(override)
    return Path(str(resources.files("msv_planner") / "config" / "scenes"))  # zip_safe=False


def scene_names() -> list[str]:
    """Names of the shipped scenes."""
    return sorted(p.stem for p in scene_dir().glob("*.yaml"))


def load_scene(name_or_path: str | Path, **overrides: Any) -> Scene:
    """Load a scene by name (``config/scenes/<name>.yaml``) or path, validate it, apply overrides.

    Overrides replace top-level keys (``start``, ``goal``, ``obstacles``, ``bounds``, ``system``,
    ``planner``) or set ``tunnel_width`` / ``tunnel_length`` (m). Raises ValueError naming the problem: unknown scene,
    empty or malformed file, bad obstacle, start or goal out of bounds or in collision.
    """
    path = _scene_path(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ValueError(f"scene file {path} is not valid YAML: {error}") from error
    if raw is None or raw == {}:
        raise ValueError(f"scene file {path} is empty")
    if not isinstance(raw, dict):
        raise ValueError(f"scene file {path} must hold a mapping of keys, got {type(raw).__name__}")
    raw = _apply_overrides(dict(raw), overrides)
    return _build(raw, path)


def _scene_path(name_or_path: str | Path) -> Path:
    text = str(name_or_path)
    path = Path(text)
    if text.endswith((".yaml", ".yml")) or path.is_file():
        if not path.is_file():
            raise ValueError(f"scene file not found: {path}")
        return path
    candidate = scene_dir() / f"{text}.yaml"
    if not candidate.is_file():
        raise ValueError(
            f"unknown scene {text!r}: expected one of {', '.join(scene_names())} or a .yaml path"
        )
    return candidate


def _apply_overrides(raw: dict, overrides: dict) -> dict:
    for key, value in overrides.items():
        if key in ("tunnel_width", "tunnel_length"):
            if "tunnel" not in raw:
                raise ValueError(f"scene {raw.get('name')!r} has no tunnel: {key} is meaningless")
            raw["tunnel"] = {**raw["tunnel"], key.removeprefix("tunnel_"): value}
        elif key in TOP_KEYS:
            raw[key] = value
        else:
            raise ValueError(
                f"unknown scene override {key!r}: expected tunnel_width, tunnel_length or one "
                f"of {sorted(TOP_KEYS)}"
            )
    return raw


def _build(raw: dict, path: Path) -> Scene:
    unknown = set(raw) - TOP_KEYS
    if unknown:
        raise ValueError(f"scene {path.name}: unknown keys {sorted(unknown)}")
    for key in ("system", "bounds", "start", "goal"):
        if key not in raw:
            raise ValueError(f"scene {path.name}: missing key {key!r}")
    name = str(raw.get("name", path.stem))
    system = load_system(str(raw["system"]))
    dim = workspace_dimension(system)
    bounds = _array(raw["bounds"], (2, dim), "bounds")
    if np.any(bounds[1] <= bounds[0]):
        corner = "x_{0}, y_{0}" + (", z_{0}" if dim == 3 else "")
        raise ValueError(
            f"scene {name}: bounds must be [[{corner.format('min')}], [{corner.format('max')}]]"
        )
    make_box = _box if dim == 2 else _box3d
    obstacles = [make_box(item, i) for i, item in enumerate(raw.get("obstacles") or [])]
    if raw.get("tunnel") is not None:
        if dim == 3:
            raise ValueError(f"scene {name}: a tunnel is only for planar scenes")
        obstacles += _tunnel_walls(raw["tunnel"], bounds)
    scene = Scene(
        name=name,
        system=system,
        bounds=bounds,
        obstacles=tuple(obstacles),
        start=system.validate_configuration(_array(raw["start"], (system.nq,), "start"), "start"),
        goal=system.validate_configuration(_array(raw["goal"], (system.nq,), "goal"), "goal"),
        settings=_settings(raw.get("planner") or {}),
        description=str(raw.get("description", "")),
        source=path,
        joint_range=_joint_range(raw.get("joint_range"), system, name),
    )
    checker = scene.checker()
    for label, q in (("start", scene.start), ("goal", scene.goal)):
        reason = checker.explain(q)
        if reason is None and scene.joint_range is not None:
            lower, upper = scene.joint_range
            if np.any(q < lower) or np.any(q > upper):
                reason = f"is outside the scene's joint_range {scene.joint_range.tolist()}"
        if reason is not None:
            raise ValueError(f"scene {name}: {label} {q.tolist()} {reason}")
    return scene


def _joint_range(value: Any, system, name: str) -> np.ndarray | None:
    """``joint_range: [[lower...], [upper...]]`` (rad): where an arm plans, inside its limits
    (as MoveIt's planning joint limits: e.g. +-pi on a UR5 whose joints allow +-2 pi)."""
    if value is None:
        return None
    if system.is_rigid_body:
        raise ValueError(f"scene {name}: joint_range is for arms, {system.name!r} is a free body")
    joint_range = _array(value, (2, system.nq), "joint_range")
    lower, upper = joint_range
    if np.any(upper <= lower):
        raise ValueError(
            f"scene {name}: joint_range needs lower < upper, got {joint_range.tolist()}"
        )
    if np.any(lower < system.lower) or np.any(upper > system.upper):
        raise ValueError(
            f"scene {name}: joint_range {joint_range.tolist()} leaves the joint limits "
            f"[{system.lower.tolist()}, {system.upper.tolist()}]"
        )
    return joint_range


def _array(value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be numbers of shape {shape}, got {value!r}") from None
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise ValueError(f"{what} must be finite numbers of shape {shape}, got {value!r}")
    return array


def _box(item: Any, index: int) -> Box:
    center, size, yaw = _box_fields(item, index, 2, "yaw", "center, size and optional yaw")
    return Box(tuple(center.tolist()), tuple(size.tolist()), float(yaw))


def _box3d(item: Any, index: int) -> Box3D:
    hint = "center [x, y, z], size [sx, sy, sz] and optional rpy"
    center, size, rpy = _box_fields(item, index, 3, "rpy", hint)
    return Box3D.from_rpy(center, size, rpy)


def _box_fields(
    item: Any, index: int, dim: int, angle_key: str, hint: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(center (dim,), size (dim,), angle)`` of obstacle ``index``: yaw (2D) or rpy (3D), rad."""
    what = f"obstacle {index}"
    if not isinstance(item, dict) or not {"center", "size"} <= set(item):
        raise ValueError(f"{what} must be a mapping with {hint}, got {item!r}")
    extra = set(item) - {"center", "size", angle_key}
    if extra:
        raise ValueError(f"{what}: unknown keys {sorted(extra)} ({dim}D boxes take {hint})")
    center = _array(item["center"], (dim,), f"{what} center")
    size = _array(item["size"], (dim,), f"{what} size")
    if np.any(size <= 0):
        raise ValueError(f"{what}: size must be positive, got {size.tolist()}")
    angle_shape = () if dim == 2 else (3,)
    angle = _array(item.get(angle_key, np.zeros(angle_shape)), angle_shape, f"{what} {angle_key}")
    return center, size, angle


def _tunnel_walls(tunnel: Any, bounds: np.ndarray) -> list[Box]:
    """Two boxes leaving a straight tunnel along x, of the given width, through a full-height wall."""
    if not isinstance(tunnel, dict) or not set(tunnel) >= TUNNEL_KEYS:
        raise ValueError(f"tunnel must be a mapping with {sorted(TUNNEL_KEYS)}, got {tunnel!r}")
    center = _array(tunnel["center"], (2,), "tunnel center")
    width = float(_array(tunnel["width"], (), "tunnel width"))
    length = float(_array(tunnel["length"], (), "tunnel length"))
    if width <= 0 or length <= 0:
        raise ValueError(f"tunnel width and length must be positive, got {width}, {length}")
    margin = 1.0  # walls overlap the workspace border
    top = bounds[1, 1] + margin - (center[1] + width / 2)
    bottom = (center[1] - width / 2) - (bounds[0, 1] - margin)
    if top <= margin or bottom <= margin:
        raise ValueError(f"tunnel of width {width} m does not fit in the workspace")
    cx, cy = float(center[0]), float(center[1])
    return [
        Box((cx, cy + width / 2 + top / 2), (length, float(top))),
        Box((cx, cy - width / 2 - bottom / 2), (length, float(bottom))),
    ]


def _settings(planner: Any) -> PlannerSettings:
    if not isinstance(planner, dict):
        raise ValueError(f"planner must be a mapping, got {planner!r}")
    unknown = set(planner) - PLANNER_KEYS
    if unknown:
        raise ValueError(f"planner: unknown keys {sorted(unknown)}")
    defaults = PlannerSettings()
    steps = planner.get("step_size", defaults.step_size)
    if not isinstance(steps, dict) or not all(float(v) > 0 for v in steps.values()):
        raise ValueError(
            f"planner.step_size must map metric names to positive steps, got {steps!r}"
        )
    return PlannerSettings(
        step_size={str(k): float(v) for k, v in steps.items()},
        goal_bias=float(planner.get("goal_bias", defaults.goal_bias)),
        resolution=float(planner.get("resolution", defaults.resolution)),
        time_limit=float(planner.get("time_limit", defaults.time_limit)),
        max_nodes=int(planner.get("max_nodes", defaults.max_nodes)),
    )
