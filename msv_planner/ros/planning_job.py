"""A Plan goal as a planning-layer problem: scene, obstacles, checks, then ``RRT.solve``.

``prepare`` turns the goal's plain values into a :class:`PlanJob` or raises
:class:`~msv_planner.ros.errors.RequestError`; ``run`` builds the planner exactly as the planning
layer does for its own experiments (``Scene.space`` / ``Scene.planner`` with
``PLANNING_METRIC_OPTIONS``) and returns the layer's :class:`~msv_planner.planning.PlanReport`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence

import numpy as np
from geometry_msgs.msg import Pose
from shape_msgs.msg import SolidPrimitive

from msv_planner.metric.api import METRICS
from msv_planner.planning import (
    PLANNING_METRIC_OPTIONS,
    Box,
    Box3D,
    CollisionChecker,
    PlannerSettings,
    PlanReport,
    PlanStatus,
    Scene,
    make_estimator,
)
from msv_planner.planning.collision import SetupCancelled
from msv_planner.planning.limits import MAX_POSITION, box_problem
from msv_planner.ros import tables
from msv_planner.ros.backend import Backend
from msv_planner.ros.conversions import pose_to_matrix
from msv_planner.ros.errors import RequestError
from msv_planner_msgs.msg import ErrorCodes


@dataclasses.dataclass
class PlanJob:
    """A checked planning problem."""

    model: str
    metric: str
    scene: Scene
    checker: CollisionChecker
    start: np.ndarray
    goal: np.ndarray
    time_limit: float
    max_nodes: int
    seed: int
    note: str = ""  # what the goal waited for, when it ended before planning


class SetupStopped(Exception):  # noqa: N818 - an outcome, not an error
    """The goal was cancelled, or its time limit passed, while its problem was being set up."""


CHUNK = 500  # obstacles converted between two checks of cancel / time limit


def _box_dimensions(primitive: SolidPrimitive, what: str) -> np.ndarray:
    """The 3 positive sides of a BOX primitive; INVALID_OBSTACLE for anything else."""
    if primitive.type != SolidPrimitive.BOX:
        raise RequestError(
            ErrorCodes.INVALID_OBSTACLE,
            f"{what}: only BOX primitives ({SolidPrimitive.BOX}) are supported, got type "
            f"{primitive.type}",
        )
    dims = np.asarray(primitive.dimensions, dtype=float)
    if dims.shape != (3,) or not np.all(np.isfinite(dims)) or np.any(dims <= 0):
        raise RequestError(
            ErrorCodes.INVALID_OBSTACLE,
            f"{what}: a BOX needs 3 positive finite dimensions [x, y, z], got {dims.tolist()}",
        )
    return dims


def _pose_matrix(pose: Pose, what: str) -> np.ndarray:
    try:
        return pose_to_matrix(pose)
    except ValueError as error:
        raise RequestError(ErrorCodes.INVALID_OBSTACLE, f"{what}: {error}") from error


def _check_magnitude(center, size, what: str) -> None:
    problem = box_problem(center, size)
    if problem is not None:
        raise RequestError(ErrorCodes.INVALID_OBSTACLE, f"{what}: {problem}")


def box_from_primitive(primitive: SolidPrimitive, pose: Pose, index: int) -> Box:
    """A BOX primitive placed by ``pose`` (rotation about z only) as a planning-layer Box."""
    what = f"obstacle {index}"
    dims = _box_dimensions(primitive, what)
    matrix = _pose_matrix(pose, what)
    _check_magnitude(matrix[:3, 3], dims, what)
    if not np.allclose(matrix[2, :3], [0.0, 0.0, 1.0], atol=1e-6):
        raise RequestError(
            ErrorCodes.INVALID_OBSTACLE, f"{what}: the pose may only rotate about z (the plane)"
        )
    yaw = float(np.arctan2(matrix[1, 0], matrix[0, 0]))
    center = (float(matrix[0, 3]), float(matrix[1, 3]))
    return Box(center, (float(dims[0]), float(dims[1])), yaw)


def box3d_from_primitive(primitive: SolidPrimitive, pose: Pose, index: int) -> Box3D:
    """A BOX primitive at a full 3D ``pose`` (spatial models) as a planning-layer Box3D."""
    what = f"obstacle {index}"
    dims = _box_dimensions(primitive, what)
    _pose_matrix(pose, what)  # finite, unit quaternion
    o, p = pose.orientation, pose.position
    _check_magnitude((p.x, p.y, p.z), dims, what)
    quaternion = np.array([o.x, o.y, o.z, o.w]) / np.linalg.norm([o.x, o.y, o.z, o.w])
    return Box3D(
        (float(p.x), float(p.y), float(p.z)),
        tuple(float(d) for d in dims),
        tuple(float(c) for c in quaternion),
    )


def obstacles_from_messages(
    primitives: Sequence[SolidPrimitive],
    poses: Sequence[Pose],
    spatial: bool = False,
    stop: Callable[[], bool] | None = None,
) -> tuple[Box, ...] | tuple[Box3D, ...]:
    """The goal's obstacles; INVALID_OBSTACLE when malformed or the two lists differ in length.

    Planar models get :class:`Box` (the pose may only rotate about z), spatial models
    (``spatial``) :class:`Box3D` at the full pose. Only BOX primitives are supported, in both
    cases. ``stop()`` is checked every :data:`CHUNK` obstacles (SetupStopped when True).
    """
    if len(primitives) != len(poses):
        raise RequestError(
            ErrorCodes.INVALID_OBSTACLE,
            f"{len(primitives)} obstacles but {len(poses)} obstacle_poses: one pose per obstacle",
        )
    convert = box3d_from_primitive if spatial else box_from_primitive
    out: list = []
    for first in range(0, len(primitives), CHUNK):
        if stop is not None and stop():
            raise SetupStopped(f"after {first} of {len(primitives)} obstacles")
        chunk = slice(first, first + CHUNK)
        out += _convert_chunk(primitives[chunk], poses[chunk], first, spatial, convert)
    return tuple(out)


def _convert_chunk(primitives, poses, first: int, spatial: bool, convert) -> list:
    """Obstacles ``first, first + 1, ...`` checked at once with NumPy; the first bad one is
    converted on its own, which raises the precise INVALID_OBSTACLE."""
    count = len(primitives)
    types = np.array([p.type for p in primitives], dtype=int)
    sides = [p.dimensions for p in primitives]
    ok = (types == SolidPrimitive.BOX) & np.array([len(d) == 3 for d in sides], dtype=bool)
    dims = np.array([tuple(d) if len(d) == 3 else (np.nan,) * 3 for d in sides], dtype=float)
    dims = dims.reshape(count, 3)
    positions = np.array(
        [(q.position.x, q.position.y, q.position.z) for q in poses], dtype=float
    ).reshape(count, 3)
    quaternions = np.array(
        [(q.orientation.x, q.orientation.y, q.orientation.z, q.orientation.w) for q in poses],
        dtype=float,
    ).reshape(count, 4)
    with np.errstate(invalid="ignore", over="ignore"):
        ok &= np.all(np.isfinite(dims), axis=1) & np.all(dims > 0, axis=1)
        ok &= np.all(np.isfinite(positions), axis=1) & np.all(np.isfinite(quaternions), axis=1)
        norms = np.linalg.norm(quaternions, axis=1)
        ok &= np.abs(norms - 1.0) <= 1e-3
        ok &= np.all(np.abs(positions) <= MAX_POSITION, axis=1) & np.all(dims <= MAX_POSITION, 1)
        x, y, z, w = (quaternions / norms[:, None]).T
        if not spatial:  # the third row of the rotation must be [0, 0, 1]
            row = np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], 1)
            ok &= np.all(np.abs(row - [0.0, 0.0, 1.0]) <= 1e-6, axis=1)
    if not ok.all():
        k = int(np.argmin(ok))
        convert(primitives[k], poses[k], first + k)  # raises the reason
        raise RequestError(ErrorCodes.INVALID_OBSTACLE, f"obstacle {first + k} is malformed")
    if spatial:
        unit = np.stack([x, y, z, w], axis=1)
        return [
            Box3D(tuple(c), tuple(d), tuple(q))
            for c, d, q in zip(positions.tolist(), dims.tolist(), unit.tolist())
        ]
    yaw = np.arctan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z))
    return [
        Box((c[0], c[1]), (d[0], d[1]), a)
        for c, d, a in zip(positions.tolist(), dims.tolist(), yaw.tolist())
    ]


def request_scene(backend: Backend, model: str, obstacles: tuple = ()) -> Scene:
    """A scene-less goal's problem: the model in ``planner.workspace`` (times
    ``planner.workspace_z`` for spatial models) with the goal's obstacles."""
    p = backend.params
    x0, y0, x1, y1 = p.planner_workspace
    system = backend.models[model]
    bounds = np.array([[x0, y0], [x1, y1]])
    if not system.planar:
        z0, z1 = p.planner_workspace_z
        bounds = np.array([[x0, y0, z0], [x1, y1, z1]])
    msv_step = p.planner_step_size_msv if system.planar else p.planner_step_size_msv_spatial
    settings = PlannerSettings(
        step_size={"msv": msv_step, "riemannian": p.planner_step_size_riemannian},
        goal_bias=p.planner_goal_bias,
        resolution=p.planner_resolution,
        time_limit=p.planner_max_timeout,  # the goal's own limits apply; these are unused
        max_nodes=p.planner_max_nodes_limit,
    )
    neutral = system.neutral()
    return Scene("request", system, bounds, tuple(obstacles), neutral, neutral, settings)


def prepare(
    backend: Backend,
    goal,
    should_stop: Callable[[], bool] | None = None,
    started: float | None = None,
) -> PlanJob:
    """Check a Plan goal (message) and build its problem; RequestError with the code if bad.

    The set-up counts in the goal's time limit (from ``started``, a ``time.perf_counter()``,
    default now) and stops with SetupStopped when ``should_stop()`` or the limit passes.
    """
    started = time.perf_counter() if started is None else started
    metric = backend.metric_name(goal.metric)
    time_limit = backend.timeout(goal.timeout)
    max_nodes = backend.max_nodes(goal.max_nodes)

    def stop() -> bool:
        cancelled = should_stop is not None and should_stop()
        return cancelled or time.perf_counter() - started >= time_limit

    if goal.scene:
        if goal.scene not in backend.scenes:
            raise RequestError(
                ErrorCodes.INVALID_SCENE,
                f"unknown scene {goal.scene!r}: loaded scenes are {sorted(backend.scenes)}",
            )
        scene = backend.scenes[goal.scene]
        model = scene.system.name
        if goal.model and goal.model != model:
            raise RequestError(
                ErrorCodes.INVALID_GROUP_NAME,
                f"scene {goal.scene!r} plans for model {model!r}, not {goal.model!r}",
            )
        if model not in backend.models:
            raise RequestError(
                ErrorCodes.INVALID_GROUP_NAME,
                f"scene {goal.scene!r} needs model {model!r}, "
                f"which is not loaded (models: {sorted(backend.models)})",
            )
    else:
        model, _ = backend.system(goal.model)
        scene = request_scene(backend, model)
    system = scene.system
    limit = backend.params.planner_max_obstacles
    count = len(scene.obstacles) + len(goal.obstacles)
    if count > limit:
        raise RequestError(
            ErrorCodes.INVALID_OBSTACLE,
            f"the goal brings {count} obstacles (scene included), more than "
            f"planner.max_obstacles = {limit}",
        )
    start = scene.start if (goal.scene and len(goal.start) == 0) else goal.start
    target = scene.goal if (goal.scene and len(goal.goal) == 0) else goal.goal
    start = backend.configuration(system, start, "start")
    target = backend.configuration(system, target, "goal")
    obstacles = obstacles_from_messages(
        goal.obstacles, goal.obstacle_poses, spatial=not system.planar, stop=stop
    )
    scene = dataclasses.replace(scene, obstacles=scene.obstacles + obstacles)
    if stop():
        raise SetupStopped(f"before the collision structure of {count} obstacles")
    try:
        checker = scene.checker(stop=stop)
    except SetupCancelled as cancelled:
        raise SetupStopped(f"while the collision structure was built, {cancelled}") from None
    except ValueError as error:
        raise RequestError(
            ErrorCodes.INVALID_GROUP_NAME, f"model {model!r} cannot be planned for: {error}"
        ) from error
    check_endpoint(checker, start, "start")
    check_endpoint(checker, target, "goal")
    return PlanJob(model, metric, scene, checker, start, target, time_limit, max_nodes, goal.seed)


def check_endpoint(checker: CollisionChecker, q: np.ndarray, what: str) -> None:
    """Raise *_IN_COLLISION or *_VIOLATES_PATH_CONSTRAINTS (workspace, limits) with the reason."""
    hits = checker.colliding_obstacles(q)
    reason = checker.explain(q)
    if not hits and reason is None:
        return
    start = what == "start"
    if hits:
        code = ErrorCodes.START_STATE_IN_COLLISION if start else ErrorCodes.GOAL_IN_COLLISION
        reason = reason or f"is in collision with obstacle {hits[0]}"
    else:
        code = (
            ErrorCodes.START_STATE_VIOLATES_PATH_CONSTRAINTS
            if start
            else ErrorCodes.GOAL_VIOLATES_PATH_CONSTRAINTS
        )
    raise RequestError(code, f"{what} {q.tolist()} {reason}")


def estimator(
    backend: Backend,
    job: PlanJob,
    metric,
    should_stop: Callable[[], bool],
    report: Callable[[str], None],
):
    """The nearest-neighbour estimator of the job's model and metric.

    A d' table comes from the node's background builds (:class:`~msv_planner.ros.tables.
    TableBuilds`): a goal waits for it, calling ``report(text)`` with the build's progress, and
    BuildCancelled when ``should_stop()`` meanwhile (the build goes on). Other estimators are
    made once and cached.
    """
    system = job.scene.system
    if tables.needs_table(system, job.metric):
        build = backend.tables.request(
            job.model,
            backend.model_entries[job.model],
            system,
            backend.params.planner_estimator_grid,
            urgent=True,
        )
        if build.state == "ready" and build.estimator is not None:
            return build.estimator
        report(build.describe())
        return backend.tables.wait(
            build, should_stop, report, period=backend.params.planner_feedback_period
        )
    key = (job.model, job.metric)
    with backend.lock(backend.estimator_locks, key):
        if key not in backend.estimators:
            backend.estimators[key] = make_estimator(system, metric, progress=False)
        return backend.estimators[key]


def run(
    backend: Backend,
    job: PlanJob,
    should_stop: Callable[[], bool],
    progress: Callable[[int, float, float], None] | None = None,
    started: float | None = None,
    report: Callable[[str], None] | None = None,
) -> PlanReport:
    """Solve the job. The time limit counts from ``started`` (default now; the node passes the
    time the goal began executing, so set-up and waiting for a d' table count). While a table is
    being prepared, ``report(text)`` gets its progress and ``job.note`` says what the goal waited
    for when it ends without planning."""
    started = time.perf_counter() if started is None else started
    deadline = started + job.time_limit
    metric = METRICS[job.metric](job.scene.system, **PLANNING_METRIC_OPTIONS[job.metric])
    try:
        estimate = estimator(
            backend,
            job,
            metric,
            lambda: should_stop() or time.perf_counter() > deadline,
            report or (lambda _text: None),
        )
    except tables.BuildCancelled as waiting:
        status = PlanStatus.CANCELLED if should_stop() else PlanStatus.TIMEOUT
        elapsed = time.perf_counter() - started
        job.note = (
            f"while {waiting}; the table build goes on in the background, a later goal uses it"
        )
        return PlanReport(status, 0, 0, elapsed, None, float("nan"), float("nan"))
    except tables.BuildFailed as failed:
        raise RequestError(ErrorCodes.FAILURE, str(failed)) from failed
    space = job.scene.space(
        metric, estimator=estimate, edge_deviation=backend.params.planner_edge_deviation
    )
    planner = job.scene.planner(
        metric,
        space=space,
        checker=job.checker,
        shortcut_attempts=backend.params.planner_shortcut_attempts,
        goal_memory=backend.params.planner_goal_memory,
    )
    remaining = deadline - time.perf_counter()
    if remaining <= 0:
        job.note = "during set-up"
        return PlanReport(
            PlanStatus.TIMEOUT, 0, 0, time.perf_counter() - started, None, np.nan, np.nan
        )
    outcome = planner.solve(
        job.start,
        job.goal,
        seed=job.seed,
        time_limit=remaining,
        max_nodes=job.max_nodes,
        should_stop=should_stop,
        progress=progress,
        progress_period=backend.params.planner_feedback_period,
    )
    # the goal's planning time is the job's, set-up included (what its timeout bounds)
    outcome.planning_time = time.perf_counter() - started
    return outcome
