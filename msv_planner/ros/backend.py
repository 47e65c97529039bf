"""The node's facade over the core library: loaded models, metrics, scenes, and request checks.

No ROS types here (nor in the modules it imports; test/ros/test_ros_free.py checks that importing
it loads neither rclpy nor msv_planner_msgs): the node converts messages to the plain values these
methods take. Invalid requests raise :class:`~msv_planner.ros.errors.RequestError` with an
:class:`~msv_planner.ros.errors.ErrorCode` value. Calls into one metric object are serialised by a
lock (CasADi solver objects are not re-entrant).
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from msv_planner.metric import GeodesicResult, make_metric
from msv_planner.planning import Scene, load_scene
from msv_planner.planning.limits import configuration_problem
from msv_planner.planning.trajectory import (
    MotionLimits,
    Trajectory,
    TrajectoryError,
    motion_limits,
    time_parameterize,
)
from msv_planner.ros.errors import ErrorCode, RequestError
from msv_planner.ros.parameters import (
    METRICS,
    PLANNERS,
    SOLVER_DEFAULT,
    NodeParameters,
    ParameterError,
)
from msv_planner.ros.scene_edits import SceneEdits
from msv_planner.ros.tables import TableBuilds, needs_table
from msv_planner.systems import BUILTIN_SYSTEMS, KinematicSystem, load_system


def _log(level: str, message: str) -> None:
    getattr(logging.getLogger("msv_planner"), level)(message)


def as_vector(values: Sequence[float], what: str = "configuration") -> np.ndarray:
    """A request's ``float64[]`` as a 1-D float array; ValueError if it is empty or not finite."""
    q = np.asarray(values, dtype=float).reshape(-1)
    if q.size == 0:
        raise ValueError(f"{what} is empty")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{what} contains NaN or inf: {q.tolist()}")
    return q


def one_line(error: BaseException) -> str:
    """An exception as one short line: its message (or type), whitespace collapsed."""
    text = " ".join(str(error).split()) or type(error).__name__
    return text if len(text) <= 1000 else text[:997] + "..."


def resolve_path(entry: str) -> str:
    """``package://<pkg>/<rel>`` through the ament index; other strings unchanged.

    ValueError when the package is not installed."""
    if not entry.startswith("package://"):
        return entry
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    package, _, relative = entry[len("package://") :].partition("/")
    try:
        share = get_package_share_directory(package)
    except (PackageNotFoundError, ValueError, LookupError) as error:
        raise ValueError(f"package {package!r} is not installed (ament index)") from error
    return str(Path(share) / relative)


def load_models(entries: tuple[str, ...]) -> dict[str, tuple[str, KinematicSystem]]:
    """Load built-in names and URDF paths: ``{model name: (entry, system)}``.

    URDF models are named by their robot name.
    """
    models: dict[str, tuple[str, KinematicSystem]] = {}
    for entry in entries:
        try:
            system = load_system(resolve_path(entry))
        except Exception as error:  # noqa: BLE001 - any loader failure is a bad parameter
            raise ParameterError(f"models: cannot load {entry!r}: {one_line(error)}") from error
        if system.nq < 1:
            raise ParameterError(
                f"models: {entry!r} has no degrees of freedom (a model needs at least one joint)"
            )
        key = entry if entry in BUILTIN_SYSTEMS else system.name
        if key in models:
            raise ParameterError(f"models: two entries load a model named {key!r}")
        models[key] = (resolve_path(entry), system)  # resolved above
    return models


def load_scenes(entries: tuple[str, ...]) -> dict[str, Scene]:
    """Load scenes by name (``config/scenes/<name>.yaml``) or path: ``{scene name: Scene}``."""
    scenes: dict[str, Scene] = {}
    for entry in entries:
        try:
            scene = load_scene(resolve_path(entry))
        except Exception as error:  # noqa: BLE001 - any loader failure is a bad parameter
            raise ParameterError(f"scenes: cannot load {entry!r}: {one_line(error)}") from error
        if scene.name in scenes:
            raise ParameterError(f"scenes: two entries load a scene named {scene.name!r}")
        scenes[scene.name] = scene
    return scenes


def srdf_files(entries: tuple[str, ...], models: dict[str, KinematicSystem]) -> dict[str, str]:
    """``{model: SRDF path}`` of the loaded models among ``model=path`` entries; ParameterError
    when a loaded model's file is missing."""
    out = {}
    for entry in entries:
        name, _, path = entry.partition("=")
        if name not in models:
            continue
        try:
            resolved = resolve_path(path)
        except ValueError as error:
            raise ParameterError(f"self_collision.srdf: {entry!r}: {error}") from error
        if not Path(resolved).is_file():
            raise ParameterError(f"self_collision.srdf: {entry!r}: no such file {resolved}")
        out[name] = resolved
    return out


@dataclass(frozen=True)
class DistanceOutcome:
    """A distance and the wall-clock time the core took (s)."""

    distance: float
    compute_time: float


def metric_options(p: NodeParameters, metric: str) -> dict:
    """Keyword options of the core metric constructor from the node's parameters; the MSV
    solver's guesses and refinement are left to its own defaults where the parameters say -1."""
    if metric == "riemannian":
        return {"steps": p.geodesic_steps}
    options = {"steps": p.geodesic_steps, "seed": p.geodesic_seed}
    for key, value in (("perturbations", p.geodesic_perturbations), ("refine", p.geodesic_refine)):
        if value != SOLVER_DEFAULT:
            options[key] = value
    return options


class Backend:
    """Loaded models and the metric calls of the node's services and action."""

    def __init__(
        self, params: NodeParameters, log: Callable[[str, str], None] | None = None
    ) -> None:
        loaded = load_models(params.models)
        self.models = {name: system for name, (_, system) in loaded.items()}
        self.model_entries = {name: entry for name, (entry, _) in loaded.items()}
        self.scenes = load_scenes(params.scenes)
        self.srdf = srdf_files(params.self_collision_srdf, self.models)
        self.edits = SceneEdits(
            {name: (not s.system.planar, len(s.obstacles)) for name, s in self.scenes.items()}
        )
        self.estimator_locks: dict[tuple, threading.Lock] = {}
        self.estimators: dict[tuple, object] = {}
        # PRM roadmaps kept across goals, per (model, metric, obstacles): (PRM, its lock)
        self.roadmaps: OrderedDict[tuple, tuple[object, threading.Lock]] = OrderedDict()
        self.roadmaps_guard = threading.Lock()
        self._params = params
        self.check_parameters(params)
        self._locks: dict[tuple[str, str], threading.Lock] = {}
        self._locks_guard = threading.Lock()
        self.tables = TableBuilds(log or _log)  # d' tables: owned background builds

    def prepare_tables(self) -> list[str]:
        """Queue the d' table builds of every loaded model that plans with one (the default model
        first); returns their model names."""
        grid = self.params.planner_estimator_grid
        names = sorted(self.models, key=lambda name: name != self.params.default_model)
        queued = []
        for name in names:
            if needs_table(self.models[name], "msv"):
                self.tables.request(name, self.model_entries[name], self.models[name], grid)
                queued.append(name)
        return queued

    def shutdown(self) -> None:
        """Stop the background table builds (their processes included)."""
        self.tables.shutdown()

    # ------------------------------------------------------------------ parameters
    @property
    def params(self) -> NodeParameters:
        """The parameters in force (replaced atomically by :meth:`update`)."""
        return self._params

    def check_parameters(self, params: NodeParameters) -> None:
        """Checks that need the loaded models; ParameterError with the reason."""
        if params.default_model not in self.models:
            raise ParameterError(
                f"default_model: {params.default_model!r} is not a loaded model "
                f"(models: {sorted(self.models)})"
            )
        count = len(params.trajectory_max_acceleration)
        others = [
            f"{name} ({system.nv})"
            for name, system in sorted(self.models.items())
            if not system.is_rigid_body and count > 1 and system.nv != count
        ]
        if others:
            raise ParameterError(
                f"trajectory.max_acceleration: {count} values (one per joint) but these arms have "
                f"another number of joints: {', '.join(others)}; give one value for all"
            )

    def update(self, params: NodeParameters) -> None:
        """Use new parameter values for the next requests."""
        self.check_parameters(params)
        self._params = params

    # ------------------------------------------------------------------ request checks
    def system(self, model: str) -> tuple[str, KinematicSystem]:
        """The (name, system) of a request's model; empty means ``default_model``."""
        name = model or self.params.default_model
        if name not in self.models:
            raise RequestError(
                ErrorCode.INVALID_GROUP_NAME,
                f"unknown model {name!r}: loaded models are {sorted(self.models)}",
            )
        return name, self.models[name]

    def lock(self, table: dict, key: tuple) -> threading.Lock:
        """The lock of ``key`` in ``table`` (created on first use)."""
        with self._locks_guard:
            return table.setdefault(key, threading.Lock())

    def metric_name(self, metric: str) -> str:
        """A request's metric name; empty means ``default_metric``."""
        name = metric or self.params.default_metric
        if name not in METRICS:
            raise RequestError(
                ErrorCode.INVALID_METRIC, f"unknown metric {name!r}: expected one of {METRICS}"
            )
        return name

    def pair(
        self, model: str, metric: str, start, goal
    ) -> tuple[str, KinematicSystem, str, np.ndarray, np.ndarray]:
        """A distance or geodesic request's ``(model name, system, metric name, start, goal)``,
        each checked as by :meth:`system`, :meth:`metric_name` and :meth:`configuration`."""
        name, system = self.system(model)
        metric = self.metric_name(metric)
        start = self.configuration(system, start, "start")
        return name, system, metric, start, self.configuration(system, goal, "goal")

    @staticmethod
    def configuration(system: KinematicSystem, values, what: str) -> np.ndarray:
        """A start or goal configuration: INVALID_ROBOT_STATE / INVALID_GOAL_CONSTRAINTS when
        malformed (shape, NaN, limits), START_STATE_INVALID / GOAL_STATE_INVALID when beyond the
        magnitude bounds of :mod:`msv_planner.planning.limits` (one rule for every model)."""
        code = (
            ErrorCode.INVALID_ROBOT_STATE if what == "start" else ErrorCode.INVALID_GOAL_CONSTRAINTS
        )
        try:
            q = as_vector(values, what)
        except ValueError as error:
            raise RequestError(code, f"invalid {what}: {error}") from error
        problem = configuration_problem(system, q) if q.shape == (system.nq,) else None
        if problem is not None:  # before the limits: one rule (and code) for every model
            huge = (
                ErrorCode.START_STATE_INVALID if what == "start" else ErrorCode.GOAL_STATE_INVALID
            )
            raise RequestError(huge, f"invalid {what}: {problem}")
        try:
            return system.validate_configuration(q, what)
        except ValueError as error:
            raise RequestError(code, f"invalid {what}: {error}") from error

    def planner_id(self, planner_id: str) -> str:
        """A goal's planner; empty means ``planner.default_planner_id``."""
        name = planner_id or self.params.planner_default_planner_id
        if name not in PLANNERS:
            raise RequestError(
                ErrorCode.INVALID_PLANNER_ID,
                f"unknown planner_id {name!r}: valid planners are {list(PLANNERS)}",
            )
        return name

    def scaling(self, velocity: float, acceleration: float) -> tuple[float, float]:
        """A request's (velocity, acceleration) scaling factors, each in (0, 1]; 0 means the
        parameter default."""
        p = self.params
        defaults = (
            p.trajectory_default_velocity_scaling_factor,
            p.trajectory_default_acceleration_scaling_factor,
        )
        out = []
        for name, value, default in zip(
            ("velocity", "acceleration"), (velocity, acceleration), defaults
        ):
            if value == 0:
                out.append(default)
            elif math.isfinite(value) and 0 < value <= 1:
                out.append(float(value))
            else:
                raise _bad_limit(
                    f"max_{name}_scaling_factor must be in (0, 1] (0: the default {default}), "
                    f"got {value}",
                )
        return out[0], out[1]

    def motion_limits(self, system: KinematicSystem, scaling: tuple[float, float]) -> MotionLimits:
        """The trajectory limits of ``system`` from the URDF and the parameters, scaled."""
        p = self.params
        limits = motion_limits(
            system,
            p.trajectory_max_acceleration,
            p.trajectory_default_max_velocity,
            (p.trajectory_max_linear_velocity, p.trajectory_max_linear_acceleration),
            (p.trajectory_max_angular_velocity, p.trajectory_max_angular_acceleration),
        )
        return limits.scaled(*scaling)

    def timed(
        self,
        system: KinematicSystem,
        path: np.ndarray,
        scaling: tuple[float, float],
        motion_valid: Callable[[np.ndarray], bool] | None = None,
    ) -> Trajectory:
        """The time-parameterised ``path``, its corners blended within
        ``trajectory.blend_tolerance`` where ``motion_valid`` (the plan's collision checker; None:
        no obstacles) accepts the blend; RequestError(PLANNING_FAILED) if toppra fails."""
        p = self.params
        try:
            limits = self.motion_limits(system, scaling)
            return time_parameterize(
                system,
                path,
                limits,
                p.trajectory_time_step,
                p.trajectory_blend_tolerance,
                motion_valid,
            )
        except TrajectoryError as error:
            raise RequestError(
                ErrorCode.PLANNING_FAILED, f"time parameterisation failed: {error}"
            ) from error
        except Exception as error:  # noqa: BLE001 - a defect: a clear refusal, not an empty abort
            logging.getLogger("msv_planner").exception("time parameterisation failed")
            raise RequestError(
                ErrorCode.FAILURE,
                f"time parameterisation failed unexpectedly ({type(error).__name__}: {error})",
            ) from error

    def steps(self, steps: int) -> int:
        """A request's geodesic steps; 0 means ``geodesic.steps``."""
        if steps == 0:
            return self.params.geodesic_steps
        if not 2 <= steps <= self.params.geodesic_max_steps:
            raise _bad_limit(
                f"steps must be 0 (default) or in [2, {self.params.geodesic_max_steps}], got {steps}"
            )
        return int(steps)

    def timeout(self, timeout: float) -> float:
        """A goal's time limit (s), in ``(0, planner.max_timeout]``."""
        limit = self.params.planner_max_timeout
        if not (math.isfinite(timeout) and 0 < timeout <= limit):
            raise _bad_limit(f"timeout must be in (0, {limit}] s, got {timeout}")
        return float(timeout)

    def max_nodes(self, max_nodes: int) -> int:
        """A goal's tree size limit, in ``[2, planner.max_nodes_limit]``."""
        limit = self.params.planner_max_nodes_limit
        if not 2 <= max_nodes <= limit:
            raise _bad_limit(
                f"max_nodes must be in [2, {limit}] (start node included), got {max_nodes}"
            )
        return int(max_nodes)

    # ------------------------------------------------------------------ metric calls
    def metric_options(self, metric: str) -> dict:
        """Keyword options of the core metric constructor, from the parameters."""
        return metric_options(self.params, metric)

    def metric(self, model: str, metric: str):
        """The core metric object and the lock that serialises calls into it."""
        system = self.models[model]
        lock = self.lock(self._locks, (model, metric))
        return make_metric(system, metric, **self.metric_options(metric)), lock

    def distance(self, model: str, metric: str, start: np.ndarray, goal: np.ndarray):
        """``dist(start, goal)``; RequestError(PLANNING_FAILED) when the solver fails."""
        metric_object, lock = self.metric(model, metric)
        with lock:
            started = time.perf_counter()
            try:
                value = float(metric_object.dist(start, goal))
            except RuntimeError as error:
                raise RequestError(ErrorCode.PLANNING_FAILED, str(error)) from error
            if not math.isfinite(value) or value < 0:
                raise RequestError(
                    ErrorCode.PLANNING_FAILED, f"the solver returned a distance of {value}"
                )
            return DistanceOutcome(value, time.perf_counter() - started)

    def geodesic(
        self, model: str, metric: str, start: np.ndarray, goal: np.ndarray, steps: int
    ) -> GeodesicResult:
        """The core geodesic result (``success`` False when the solver did not converge)."""
        metric_object, lock = self.metric(model, metric)
        with lock:
            return metric_object.geodesic(start, goal, steps=steps)


def _bad_limit(message: str) -> RequestError:
    """INVALID_PLANNER_LIMITS: a request's steps, timeout, node limit or scaling is out of range."""
    return RequestError(ErrorCode.INVALID_PLANNER_LIMITS, message)
