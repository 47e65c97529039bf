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
)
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


def box_from_primitive(primitive: SolidPrimitive, pose: Pose, index: int) -> Box:
    """A BOX primitive placed by ``pose`` (rotation about z only) as a planning-layer Box."""
    what = f"obstacle {index}"
    dims = _box_dimensions(primitive, what)
    matrix = _pose_matrix(pose, what)
    if not np.allclose(matrix[2, :3], [0.0, 0.0, 1.0], atol=1e-6):
        raise RequestError(
            ErrorCodes.INVALID_OBSTACLE, f"{what}: the pose may only rotate about z (the plane)"
        )
    yaw = float(np.arctan2(matrix[1, 0], matrix[0, 0]))
    center = (float(matrix[0, 3]), float(matrix[1, 3]))
    return Box(center, (float(dims[0]), float(dims[1])), yaw)


def box3d_from_primitive(primitive: SolidPrimitive, pose: Pose, index: int) -> Box3D:
    """A BOX primitive at a full 3D ``pose`` (spatial arms) as a planning-layer Box3D."""
    what = f"obstacle {index}"
    dims = _box_dimensions(primitive, what)
    _pose_matrix(pose, what)  # finite, unit quaternion
    o, p = pose.orientation, pose.position
    quaternion = np.array([o.x, o.y, o.z, o.w]) / np.linalg.norm([o.x, o.y, o.z, o.w])
    return Box3D(
        (float(p.x), float(p.y), float(p.z)),
        tuple(float(d) for d in dims),
        tuple(float(c) for c in quaternion),
    )


def obstacles_from_messages(
    primitives: Sequence[SolidPrimitive], poses: Sequence[Pose], spatial: bool = False
) -> tuple[Box, ...] | tuple[Box3D, ...]:
    """The goal's obstacles; INVALID_OBSTACLE when malformed or the two lists differ in length.

    Planar models get :class:`Box` (the pose may only rotate about z), spatial arms (``spatial``)
    :class:`Box3D` at the full pose. Only BOX primitives are supported, in both cases.
    """
    if len(primitives) != len(poses):
        raise RequestError(
            ErrorCodes.INVALID_OBSTACLE,
            f"{len(primitives)} obstacles but {len(poses)} obstacle_poses: one pose per obstacle",
        )
    convert = box3d_from_primitive if spatial else box_from_primitive
    return tuple(convert(p, q, i) for i, (p, q) in enumerate(zip(primitives, poses)))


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


def prepare(backend: Backend, goal) -> PlanJob:
    """Check a Plan goal (message) and build its problem; RequestError with the code if bad."""
    metric = backend.metric_name(goal.metric)
    time_limit = backend.timeout(goal.timeout)
    max_nodes = backend.max_nodes(goal.max_nodes)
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
    obstacles = obstacles_from_messages(
        goal.obstacles, goal.obstacle_poses, spatial=not system.planar
    )
    scene = dataclasses.replace(scene, obstacles=scene.obstacles + obstacles)
    start = scene.start if (goal.scene and len(goal.start) == 0) else goal.start
    target = scene.goal if (goal.scene and len(goal.goal) == 0) else goal.goal
    start = backend.configuration(system, start, "start")
    target = backend.configuration(system, target, "goal")
    try:
        checker = scene.checker()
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


def estimator(backend: Backend, job: PlanJob, metric, should_stop: Callable[[], bool]):
    """The (cached) nearest-neighbour estimator of the job's model and metric.

    A missing MSV table is built in a child process; BuildCancelled if ``should_stop`` meanwhile.
    """
    grid = backend.params.planner_estimator_grid
    key = (job.model, job.metric, grid)
    lock = backend.lock(backend.estimator_locks, key)
    while not lock.acquire(timeout=0.05):
        if should_stop():
            raise tables.BuildCancelled("stopped while another goal builds the table")
    try:
        if key not in backend.estimators:
            if tables.needs_build(job.scene.system, job.metric, grid):
                tables.build_in_child(backend.model_entries[job.model], grid, should_stop)
            backend.estimators[key] = tables.estimator(job.scene.system, metric, grid)
        return backend.estimators[key]
    finally:
        lock.release()


def run(
    backend: Backend,
    job: PlanJob,
    should_stop: Callable[[], bool],
    progress: Callable[[int, float, float], None] | None = None,
) -> PlanReport:
    """Solve the job (the time limit counts from this call, table building included)."""
    started = time.perf_counter()
    deadline = started + job.time_limit
    metric = METRICS[job.metric](job.scene.system, **PLANNING_METRIC_OPTIONS[job.metric])
    try:
        estimate = estimator(
            backend, job, metric, lambda: should_stop() or time.perf_counter() > deadline
        )
    except tables.BuildCancelled:
        status = PlanStatus.CANCELLED if should_stop() else PlanStatus.TIMEOUT
        elapsed = time.perf_counter() - started
        return PlanReport(status, 0, 0, elapsed, None, float("nan"), float("nan"))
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
    remaining = max(deadline - time.perf_counter(), 1e-3)
    report = planner.solve(
        job.start,
        job.goal,
        seed=job.seed,
        time_limit=remaining,
        max_nodes=job.max_nodes,
        should_stop=should_stop,
        progress=progress,
        progress_period=backend.params.planner_feedback_period,
    )
    # the goal's planning time is the job's, estimator set-up included (what its timeout bounds)
    report.planning_time = time.perf_counter() - started
    return report
