"""The node's parameters: one table of specs, validated into a frozen dataclass.

Each parameter's type, default and range are declared once, in :data:`SPECS`: the
:class:`NodeParameters` dataclass is made from them, and so is each ``ParameterDescriptor`` given
to rclpy (description, type, integer or floating-point range, read-only flag). Values are checked
by :meth:`NodeParameters.from_values`, which the node calls on start-up (a bad value stops the node
with the reason) and before every set (a bad value is rejected with the reason). Integers are
accepted where floats are expected (``timeout: 10`` in YAML, ``-p planner.max_timeout:=10``, a set
to 10): they are declared or set as floats (:func:`declare_parameters`,
:func:`as_declared_types`).
"""

from __future__ import annotations

import array
import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, make_dataclass
from pathlib import Path
from typing import Any

import numpy as np

from msv_planner.metric.base import metric_names

METRICS = metric_names()  # the metric registry's names
#: planner_id values of Plan goals: the planning layer's algorithms
PLANNERS = ("rrt", "rrt_connect", "rrt_star", "prm")
#: the SRDF shipped with the built-in UR5 (disable_collisions of its box links)
UR5_SRDF = str(Path(__file__).resolve().parents[1] / "systems" / "data" / "ur5.srdf")
DEFAULT_MODELS = (
    "rod",
    "arrowhead",
    "bracket",
    "polygon64",
    "rod3d",
    "double_pendulum",
    "triple_pendulum",
    "ur5",
)


class ParameterError(ValueError):
    """One or more parameter values are invalid; the message lists every reason."""


Check = Callable[[Any], "str | None"]


@dataclass(frozen=True)
class Spec:
    """One parameter: ROS name, type (bool int float str str_list float_list), default, doc."""

    name: str
    type: str
    default: Any
    description: str
    check: Check | None = None
    read_only: bool = False

    @property
    def field(self) -> str:
        """The :class:`NodeParameters` field of this parameter."""
        return self.name.replace(".", "_")


@dataclass(frozen=True)
class Between:
    """The check "in ``[low, high]``"; also declared to ROS as the descriptor's range."""

    low: float
    high: float

    def __call__(self, v: float) -> str | None:
        return (
            None if self.low <= v <= self.high else f"must be in [{self.low}, {self.high}], got {v}"
        )


_between = Between
#: geodesic.perturbations / geodesic.refine: leave the choice to the solver (its measured
#: defaults: the node's former 2 and 2 took 1.3-1.5x the time for no d' lower by 0.01 % but on
#: one rod3d pair of 8, -0.1 %; docs/measurements.md)
SOLVER_DEFAULT = -1


def _one_of(choices: tuple[str, ...]) -> Check:
    return lambda v: None if v in choices else f"must be one of {list(choices)}, got {v!r}"


def _non_empty_list(v: tuple[str, ...]) -> str | None:
    if not v:
        return "must list at least one entry"
    if any(not s.strip() for s in v):
        return "entries must be non-empty strings"
    if len(set(v)) != len(v):
        return f"entries must be distinct, got {list(v)}"
    return None


#: m: largest magnitude of a workspace coordinate (the same bound as request positions)
MAX_COORDINATE = 1e6
MAX_NAME_LENGTH = 256  # characters of frame_id


def _within(v: tuple[float, ...]) -> str | None:
    if any(abs(x) > MAX_COORDINATE for x in v):
        return f"entries must lie in [-{MAX_COORDINATE:g}, {MAX_COORDINATE:g}] m, got {list(v)}"
    return None


def _rectangle(v: tuple[float, ...]) -> str | None:
    if len(v) != 4 or not (v[0] < v[2] and v[1] < v[3]):
        return f"must be [x_min, y_min, x_max, y_max] with min < max, got {list(v)}"
    return _within(v)


def _interval(v: tuple[float, ...]) -> str | None:
    if len(v) != 2 or not v[0] < v[1]:
        return f"must be [min, max] with min < max, got {list(v)}"
    return _within(v)


def _positive_list(v: tuple[float, ...]) -> str | None:
    if not v or any(not 0 < x <= 1e3 for x in v):
        return f"must be one or more values in (0, 1000], got {list(v)}"
    return None


def _srdf_entries(v: tuple[str, ...]) -> str | None:
    models = [entry.partition("=")[0] for entry in v]
    if any("=" not in entry or not m or not entry.partition("=")[2] for entry, m in zip(v, models)):
        return f"entries must be 'model=path', got {list(v)}"
    if len(set(models)) != len(models):
        return f"one entry per model, got {list(v)}"
    return None


def _frame(v: str) -> str | None:
    if len(v) > MAX_NAME_LENGTH:
        return f"must be a frame name of at most {MAX_NAME_LENGTH} characters, got {len(v)}"
    if not v or any(c.isspace() or not c.isprintable() for c in v):
        return f"must be a frame name, got {v!r}"
    return None


SPECS: tuple[Spec, ...] = (
    Spec(
        "models",
        "str_list",
        list(DEFAULT_MODELS),
        "Models to load at start-up: built-in names (msv_planner.systems.BUILTIN_SYSTEMS) or URDF "
        "paths; a URDF model is addressed by its robot name.",
        _non_empty_list,
        read_only=True,
    ),
    Spec("default_model", "str", "rod", "Model used when a request leaves `model` empty."),
    Spec(
        "default_metric",
        "str",
        "msv",
        "Metric used when a request leaves `metric` empty: msv or riemannian.",
        _one_of(METRICS),
    ),
    Spec(
        "frame_id",
        "str",
        "map",
        "Frame of published trajectories, paths and markers (at most 256 characters, no spaces).",
        _frame,
    ),
    Spec(
        "geodesic.steps",
        "int",
        20,
        "Default number M of geodesic segments, in [2, 1000].",
        _between(2, 1000),
    ),
    Spec(
        "geodesic.max_steps",
        "int",
        200,
        "Largest `steps` a request may ask for, in [2, 1000].",
        _between(2, 1000),
    ),
    Spec(
        "geodesic.perturbations",
        "int",
        SOLVER_DEFAULT,
        "Random perturbed initial guesses per lift of the MSV solver, besides its structured "
        "ones, in [0, 20]; -1: the solver's own default (0; 2 for spatial arms).",
        _between(SOLVER_DEFAULT, 20),
    ),
    Spec(
        "geodesic.refine",
        "int",
        SOLVER_DEFAULT,
        "Best screened candidates refined through the full continuation (MSV solver) besides "
        "the best of each lift, in [1, 20]; -1: the solver's own default (1).",
        lambda v: (
            None
            if v == SOLVER_DEFAULT or 1 <= v <= 20
            else f"must be -1 (the solver's default) or in [1, 20], got {v}"
        ),
    ),
    Spec(
        "geodesic.seed",
        "int",
        0,
        "Seed of the MSV solver's perturbed guesses, >= 0.",
        _between(0, 2**31 - 1),
    ),
    Spec(
        "planner.max_timeout",
        "float",
        300.0,
        "Largest planning time limit (s) a goal may ask for, in [0.001, 3600].",
        _between(0.001, 3600.0),
    ),
    Spec(
        "planner.max_nodes_limit",
        "int",
        200000,
        "Largest tree size limit a goal may ask for, >= 1.",
        _between(1, 10**7),
    ),
    Spec(
        "planner.step_size.msv",
        "float",
        0.25,
        "Largest RRT extension under msv (m^2 of swept area) for planar models, in [1e-6, 100]; scene-less "
        "goals only (a scene brings its own).",
        _between(1e-6, 100.0),
    ),
    Spec(
        "planner.step_size.msv_spatial",
        "float",
        0.022,
        "Largest RRT extension under msv (m^3 of swept volume) for spatial models such as ur5, "
        "in [1e-6, 100]; scene-less goals only. The default moves a UR5 vertex about 0.3 m per step.",
        _between(1e-6, 100.0),
    ),
    Spec(
        "planner.step_size.riemannian",
        "float",
        0.5,
        "Largest RRT extension under riemannian (m and rad), in [1e-6, 100]; scene-less goals only.",
        _between(1e-6, 100.0),
    ),
    Spec(
        "planner.goal_bias",
        "float",
        0.05,
        "Probability of sampling the goal, in [0, 1]; scene-less goals only.",
        _between(0.0, 1.0),
    ),
    Spec(
        "planner.resolution",
        "float",
        0.01,
        "Collision-check resolution (m of vertex motion), in [1e-4, 1]; obstacles are kept at a "
        "clearance of just over half of it, so plans are collision-free between checks too; "
        "scene-less goals only.",
        _between(1e-4, 1.0),
    ),
    Spec(
        "planner.shortcut_attempts",
        "int",
        100,
        "Random shortcut attempts on each found plan (along the metric's own edges, kept when "
        "shorter in its units: under msv, when they sweep less), in [0, 10000]; 0 returns the "
        "tree's path as found. Every goal, scene or not.",
        _between(0, 10000),
    ),
    Spec(
        "planner.geodesic_shortcut_attempts",
        "int",
        0,
        "Further shortcut attempts after those, along solved geodesics of the metric (msv on the "
        "ur5, whose tree edges are straight joint segments: about 0.5 s each, and on ur5_boxes 20 "
        "of them cut the swept volume by 9-14 %), in [0, 1000]; 0: none. A geodesic is curved, so "
        "the trajectory takes longer to run even with blended corners (a ur5_boxes plan: 3.0 s "
        "-> 8.0 s).",
        _between(0, 1000),
    ),
    Spec(
        "planner.goal_memory",
        "bool",
        True,
        "RRT: steer each goal sample from the nearest node that has not stepped toward the goal "
        "yet (false: the textbook RRT, which retries the nearest node). Every goal, scene or not.",
    ),
    Spec(
        "planner.edge_deviation",
        "float",
        0.03,
        "m: an MSV edge blended from the d' table that collides, but by less than this (its stray "
        "from the solved geodesic), is solved warm-started (a few ms) and checked again, in [0, 1]; "
        "0 refuses it at once. Every goal, scene or not.",
        _between(0.0, 1.0),
    ),
    Spec(
        "planner.workspace",
        "float_list",
        [-5.0, -5.0, 5.0, 5.0],
        "Workspace [x_min, y_min, x_max, y_max] (m) of scene-less goals, within +-1e6 m.",
        _rectangle,
    ),
    Spec(
        "planner.workspace_z",
        "float_list",
        [-5.0, 5.0],
        "Height range [z_min, z_max] (m) of the workspace of scene-less goals for spatial models "
        "(UR5); x and y come from planner.workspace.",
        _interval,
    ),
    Spec(
        "planner.estimator_grid",
        "str",
        "default",
        "Grid of the d' tables that rank tree nodes under msv: default (about a minute to build "
        "per model, cached) or coarse (seconds, less accurate).",
        _one_of(("default", "coarse")),
    ),
    Spec(
        "planner.prepare_tables",
        "bool",
        True,
        "Build the d' tables of the loaded models (estimator_grid) in the background at start-up, "
        "one at a time, so that the first msv plan of each does not wait for its table.",
        read_only=True,
    ),
    Spec(
        "planner.max_obstacles",
        "int",
        10000,
        "Most obstacles a goal may bring (scene obstacles included); larger goals are refused "
        "with INVALID_OBSTACLE, in [0, 1000000].",
        _between(0, 10**6),
    ),
    Spec(
        "planner.feedback_period",
        "float",
        0.1,
        "Time between Plan feedback messages (s), in [0.01, 10].",
        _between(0.01, 10.0),
    ),
    Spec(
        "planner.max_concurrent_goals",
        "int",
        2,
        "Plan goals executing at once; more are rejected, in [1, 16].",
        _between(1, 16),
    ),
    Spec(
        "scenes",
        "str_list",
        ["narrow_passage", "crossroad", "random_boxes", "arm_tight", "arm_cluttered", "ur5_boxes"],
        "Scenes to load at start-up: names of config/scenes/<name>.yaml or YAML paths.",
        _non_empty_list,
        read_only=True,
    ),
    Spec(
        "planner.default_planner_id",
        "str",
        "rrt",
        f"Planner of goals that leave planner_id empty: one of {list(PLANNERS)}.",
        _one_of(PLANNERS),
    ),
    Spec(
        "self_collision.srdf",
        "str_list",
        [f"ur5={UR5_SRDF}"],
        "SRDF file per spatial arm, as 'model=path' (package:// works): its disable_collisions "
        "pairs are not checked (MoveIt's convention). Links of spatial arms are checked against "
        "every non-adjacent link otherwise; entries of models not loaded are ignored. Default: "
        "the UR5's shipped msv_planner/systems/data/ur5.srdf.",
        _srdf_entries,
        read_only=True,
    ),
    Spec(
        "trajectory.time_step",
        "float",
        0.05,
        "Largest time between consecutive points of a returned trajectory (s), in [0.001, 3600]; "
        "the path's waypoints are points too.",
        _between(0.001, 3600.0),
    ),
    Spec(
        "trajectory.blend_tolerance",
        "float",
        0.05,
        "Distance within which a trajectory may round a corner of the path by a circular blend "
        "instead of stopping there, in [0, 1], in the tangent coordinates at the corner (arms: "
        "rad of joint space; free bodies: m and rad of the body twist together); each blend is "
        "re-checked for collision with the plan's checker and left sharp (a stop) if it "
        "collides. 0: stop at every corner, exactly on the planned path.",
        _between(0.0, 1.0),
    ),
    Spec(
        "trajectory.max_acceleration",
        "float_list",
        [3.0],
        "Joint acceleration limits (rad/s^2, m/s^2 for prismatic joints; URDF has none): one "
        "value for every joint, or one per joint (then every loaded arm must have that many).",
        _positive_list,
    ),
    Spec(
        "trajectory.default_max_velocity",
        "float",
        1.0,
        "Velocity limit (rad/s) of joints whose URDF gives none (the built-in planar arms), in "
        "[1e-6, 1000].",
        _between(1e-6, 1000.0),
    ),
    Spec(
        "trajectory.max_linear_velocity",
        "float",
        1.0,
        "Free bodies: largest speed of the body origin (m/s), in [1e-6, 1000].",
        _between(1e-6, 1000.0),
    ),
    Spec(
        "trajectory.max_angular_velocity",
        "float",
        1.0,
        "Free bodies: largest rotation rate (rad/s), in [1e-6, 1000].",
        _between(1e-6, 1000.0),
    ),
    Spec(
        "trajectory.max_linear_acceleration",
        "float",
        2.0,
        "Free bodies: largest linear acceleration (m/s^2, of the body twist), in [1e-6, 1000].",
        _between(1e-6, 1000.0),
    ),
    Spec(
        "trajectory.max_angular_acceleration",
        "float",
        2.0,
        "Free bodies: largest angular acceleration (rad/s^2), in [1e-6, 1000].",
        _between(1e-6, 1000.0),
    ),
    Spec(
        "trajectory.default_velocity_scaling_factor",
        "float",
        1.0,
        "Velocity scaling of requests that leave max_velocity_scaling_factor at 0, in [1e-6, 1].",
        _between(1e-6, 1.0),
    ),
    Spec(
        "trajectory.default_acceleration_scaling_factor",
        "float",
        1.0,
        "Acceleration scaling of requests that leave max_acceleration_scaling_factor at 0, in "
        "[1e-6, 1].",
        _between(1e-6, 1.0),
    ),
    Spec(
        "markers.snapshots",
        "int",
        8,
        "Body snapshots drawn along a published plan, in [0, 100].",
        _between(0, 100),
    ),
    Spec("markers.tree", "bool", True, "Draw the planner's tree in ~/markers."),
    Spec(
        "threads",
        "int",
        8,
        "Executor threads (services, actions, cancels), in [2, 64].",
        _between(2, 64),
        read_only=True,
    ),
)
SPEC_BY_NAME = {spec.name: spec for spec in SPECS}


#: the Python type of each spec type (the :class:`NodeParameters` field annotations)
PYTHON_TYPES: dict[str, Any] = {
    "bool": bool,
    "int": int,
    "float": float,
    "str": str,
    "str_list": tuple[str, ...],
    "float_list": tuple[float, ...],
}


class _NodeParametersMethods:
    """The methods of :class:`NodeParameters` (its fields come from :data:`SPECS`)."""

    @classmethod
    def defaults(cls) -> NodeParameters:
        """All defaults of :data:`SPECS`."""
        return cls.from_values({})

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> NodeParameters:
        """Validate ``{parameter name: value}`` (missing names take their default).

        Raises
        ------
        ParameterError
            Listing every unknown name, wrong type and out-of-range value.
        """
        reasons = [f"unknown parameter {name!r}" for name in values if name not in SPEC_BY_NAME]
        kwargs: dict[str, Any] = {}
        for spec in SPECS:
            value, reason = checked(spec, values.get(spec.name, spec.default))
            if reason:
                reasons.append(f"{spec.name}: {reason}")
            kwargs[spec.field] = value
        if not reasons:
            reasons = _cross_checks(kwargs)
        if reasons:
            raise ParameterError("; ".join(reasons))
        return cls(**kwargs)

    def as_values(self) -> dict[str, Any]:
        """``{parameter name: value}`` (lists for string arrays)."""
        out = {}
        for spec in SPECS:
            value = getattr(self, spec.field)
            out[spec.name] = list(value) if spec.type.endswith("_list") else value
        return out


#: Validated parameter values, frozen: one field per spec (the parameter name with dots as
#: underscores, typed by :data:`PYTHON_TYPES`), made from :data:`SPECS` so the two cannot differ.
NodeParameters = make_dataclass(
    "NodeParameters",
    [(spec.field, PYTHON_TYPES[spec.type]) for spec in SPECS],
    bases=(_NodeParametersMethods,),
    frozen=True,
)
NodeParameters.__module__ = __name__  # make_dataclass(module=) needs Python 3.12
NodeParameters.__doc__ = (
    "Validated parameter values (field = parameter name with dots as underscores), one field "
    "per :data:`SPECS` entry."
)


def _cross_checks(v: dict[str, Any]) -> list[str]:
    reasons = []
    if v["geodesic_steps"] > v["geodesic_max_steps"]:
        reasons.append("geodesic.steps must not exceed geodesic.max_steps")
    return reasons


def coerce(spec: Spec, value: Any) -> Any:
    """``value`` as the spec's Python type; ValueError with the reason if it is not one."""
    kind = spec.type
    if kind == "bool":
        if isinstance(value, bool):
            return value
    elif kind == "int":
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif kind == "float":
        if isinstance(value, int | float) and not isinstance(value, bool):
            if not math.isfinite(value):
                raise ValueError(f"must be finite, got {value}")
            return float(value)
    elif kind == "str":
        if isinstance(value, str):
            return value
    elif kind == "str_list":
        if isinstance(value, list | tuple) and all(isinstance(s, str) for s in value):
            return tuple(value)
    elif kind == "float_list":
        if isinstance(value, array.array | np.ndarray):  # how rclpy hands over DOUBLE_ARRAY
            value = np.asarray(value).tolist()
        numbers = isinstance(value, list | tuple) and all(
            isinstance(x, int | float) and not isinstance(x, bool) for x in value
        )
        if numbers:
            if not all(math.isfinite(x) for x in value):
                raise ValueError(f"must be finite, got {list(value)}")
            return tuple(float(x) for x in value)
    else:  # pragma: no cover - a spec table error
        raise AssertionError(f"unknown spec type {kind}")
    shown = repr(value) if len(repr(value)) <= 80 else repr(value)[:77] + "..."
    raise ValueError(f"expected {kind}, got {type(value).__name__} {shown}")


def checked(spec: Spec, raw: Any) -> tuple[Any, str | None]:
    """``(value, None)`` for a valid ``raw`` value of ``spec``, else ``(value or None, reason)``:
    the wrong type (:func:`coerce`) or the spec's range check."""
    try:
        value = coerce(spec, raw)
    except ValueError as error:
        return None, str(error)
    return value, spec.check(value) if spec.check else None


# --------------------------------------------------------------------------- rclpy side
#: rcl_interfaces/ParameterType of each spec type (the descriptors' ``type``)
ROS_TYPES = {"bool": 1, "int": 2, "float": 3, "str": 4, "float_list": 8, "str_list": 9}


def descriptor(spec: Spec):
    """The ``ParameterDescriptor`` of a spec: description, type, read-only flag, numeric range
    (the spec's :class:`Between`)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    result = ParameterDescriptor(
        description=spec.description, type=ROS_TYPES[spec.type], read_only=spec.read_only
    )
    if isinstance(spec.check, Between):
        if spec.type == "int":
            result.integer_range = [
                IntegerRange(from_value=int(spec.check.low), to_value=int(spec.check.high), step=1)
            ]
        elif spec.type == "float":
            result.floating_point_range = [
                FloatingPointRange(
                    from_value=float(spec.check.low), to_value=float(spec.check.high), step=0.0
                )
            ]
    return result


#: Parameters every rclpy node may get without declaring them (not reported as unknown).
STANDARD_PARAMETERS = ("use_sim_time", "start_type_description_service")


def declare_parameters(node) -> NodeParameters:
    """Declare every spec on ``node`` (overrides from ``--params-file``/``-p`` apply) and validate.

    Each value (override, else default) is checked by the spec first, then declared as the spec's
    type with its typed descriptor: an integer given for a float (``timeout: 10`` in YAML) is
    declared as 10.0, which rclpy's typed declaration would refuse. Raises ParameterError with
    every reason when a start-up value is invalid.
    """
    reasons = []
    declare = []
    for spec in SPECS:
        given = node._parameter_overrides.get(spec.name)  # noqa: SLF001 - what was given
        value, reason = checked(spec, spec.default if given is None else given.value)
        if reason:
            reasons.append(f"{spec.name}: {reason}")
        declare.append((spec, value))
    if reasons:
        raise ParameterError("; ".join(reasons))
    for spec, value in declare:
        ros_value = list(value) if spec.type.endswith("_list") else value
        described = descriptor(spec)
        if ros_value == []:  # rclpy types an empty list as a byte array: no type to declare
            described.type, described.dynamic_typing = 0, True
        node.declare_parameter(spec.name, ros_value, described, ignore_override=True)
    return NodeParameters.from_values(current_values(node))


def as_declared_types(parameters: list) -> list:
    """A pre-set-parameters callback: integers set for float parameters (and integer lists for
    float lists) become floats, so the typed descriptors take them as before."""
    from rclpy.parameter import Parameter

    out = []
    for parameter in parameters:
        spec = SPEC_BY_NAME.get(parameter.name)
        kind = parameter.type_
        if spec is not None and spec.type == "float" and kind == Parameter.Type.INTEGER:
            parameter = Parameter(parameter.name, Parameter.Type.DOUBLE, float(parameter.value))
        elif (
            spec is not None and spec.type == "float_list" and kind == Parameter.Type.INTEGER_ARRAY
        ):
            values = [float(v) for v in parameter.value]
            parameter = Parameter(parameter.name, Parameter.Type.DOUBLE_ARRAY, values)
        out.append(parameter)
    return out


def type_refusal(parameters: list):
    """The refusal (a ``SetParametersResult``) of a set that gives a writable parameter a value of
    the wrong type, with the reason of :func:`coerce` (``geodesic.steps: expected int, got str
    'twenty'``); None otherwise. The node calls it before rclpy's own checks (read-only, type,
    range), whose type refusal would not say what is expected in these words."""
    from rcl_interfaces.msg import SetParametersResult

    for parameter in parameters:
        spec = SPEC_BY_NAME.get(parameter.name)
        if spec is None or spec.read_only:
            continue  # rclpy refuses these itself (undeclared, read-only)
        try:
            coerce(spec, parameter.value)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=f"{spec.name}: {error}")
    return None


def unknown_overrides(node) -> list[str]:
    """One warning per parameter given to the node (params file, ``-p``) that it does not know,
    with the nearest known name."""
    given = getattr(node, "_parameter_overrides", {})
    out = []
    for name in sorted(given):
        if name in SPEC_BY_NAME or name in STANDARD_PARAMETERS or name.startswith("qos_overrides."):
            continue
        near = difflib.get_close_matches(name, list(SPEC_BY_NAME), n=1, cutoff=0.6)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        out.append(f"unknown parameter {name!r} (params file or -p) is ignored{hint}")
    return out


def current_values(node) -> dict[str, Any]:
    """``{name: value}`` of the declared specs on ``node``."""
    return {spec.name: node.get_parameter(spec.name).value for spec in SPECS}


def make_validator(
    node, extra_check: Callable[[NodeParameters], None] | None = None
) -> Callable[[list], Any]:
    """An on-set-parameters callback that rejects, with the reason, any set leaving bad values.

    ``extra_check`` (raising ParameterError) adds checks that need more than the values, such as
    "default_model is a loaded model".
    """
    from rcl_interfaces.msg import SetParametersResult

    def validate(parameters: list) -> SetParametersResult:
        values = current_values(node)
        for parameter in parameters:
            if parameter.name in SPEC_BY_NAME:
                values[parameter.name] = parameter.value
        try:
            checked = NodeParameters.from_values(values)
            if extra_check is not None:
                extra_check(checked)
        except ParameterError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    return validate
