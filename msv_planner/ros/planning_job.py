"""A Plan goal as a planning-layer problem: scene, obstacles, checks, then ``RRT.solve``.

No ROS types here: the action (:mod:`~msv_planner.ros.plan_action`) turns a Plan goal into a
:class:`PlanRequest` of plain values; ``prepare`` checks it into a :class:`PlanJob` or raises
:class:`~msv_planner.ros.errors.RequestError`; ``run`` builds the planner exactly as the planning
layer does for its own experiments (``Scene.space`` / ``Scene.planner`` with
``PLANNING_METRIC_OPTIONS``) and returns the layer's :class:`~msv_planner.planning.PlanReport`.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable, Sequence

import numpy as np

from msv_planner.metric.base import metric_types
from msv_planner.planning import (
    PLANNING_METRIC_OPTIONS,
    CollisionChecker,
    PlannerSettings,
    PlanQuery,
    PlanReport,
    PlanStatus,
    Scene,
    make_estimator,
)
from msv_planner.planning.collision import SetupCancelled
from msv_planner.planning.simplify import PathSimplifier, SimplifiedPlanner
from msv_planner.ros import tables
from msv_planner.ros.backend import Backend
from msv_planner.ros.errors import ErrorCode, RequestError
from msv_planner.ros.primitives import Pose, Primitive, SetupStopped, obstacles_from_values
from msv_planner.ros.scene_edits import objects_as_obstacles


@dataclasses.dataclass(frozen=True)
class PlanRequest:
    """A Plan goal as plain values (fields as in ``msv_planner_msgs/action/Plan``; empty strings,
    empty configurations and zeros mean the defaults the action documents)."""

    model: str = ""
    scene: str = ""
    metric: str = ""
    planner_id: str = ""
    start: Sequence[float] = ()
    goal: Sequence[float] = ()
    timeout: float = 0.0
    max_nodes: int = 0
    seed: int = 0
    max_velocity_scaling_factor: float = 0.0
    max_acceleration_scaling_factor: float = 0.0
    obstacles: Sequence[Primitive] = ()
    obstacle_poses: Sequence[Pose] = ()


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
    planner_id: str = "rrt"
    scaling: tuple[float, float] = (1.0, 1.0)  # velocity, acceleration scaling factors
    note: str = ""  # what the goal waited for, when it ended before planning
    reused: str = ""  # what it reused from earlier goals (a PRM roadmap)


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
    goal: PlanRequest,
    should_stop: Callable[[], bool] | None = None,
    started: float | None = None,
) -> PlanJob:
    """Check a Plan goal and build its problem; RequestError with the code if bad.

    The set-up counts in the goal's time limit (from ``started``, a ``time.perf_counter()``,
    default now) and stops with SetupStopped when ``should_stop()`` or the limit passes.
    """
    started = time.perf_counter() if started is None else started
    metric = backend.metric_name(goal.metric)
    time_limit = backend.timeout(goal.timeout)
    max_nodes = backend.max_nodes(goal.max_nodes)
    planner_id = backend.planner_id(goal.planner_id)
    scaling = backend.scaling(
        goal.max_velocity_scaling_factor, goal.max_acceleration_scaling_factor
    )

    def stop() -> bool:
        cancelled = should_stop is not None and should_stop()
        return cancelled or time.perf_counter() - started >= time_limit

    if goal.scene and not backend.edits.known(goal.scene):
        raise RequestError(
            ErrorCode.INVALID_SCENE,
            f"unknown scene {goal.scene!r}: scenes are {backend.edits.names()}",
        )
    objects = backend.edits.snapshot(goal.scene) if goal.scene else ()  # fixed from here on
    if goal.scene in backend.scenes:
        scene = backend.scenes[goal.scene]
        model = scene.system.name
        if goal.model and goal.model != model:
            raise RequestError(
                ErrorCode.INVALID_GROUP_NAME,
                f"scene {goal.scene!r} plans for model {model!r}, not {goal.model!r}",
            )
        if model not in backend.models:
            raise RequestError(
                ErrorCode.INVALID_GROUP_NAME,
                f"scene {goal.scene!r} needs model {model!r}, "
                f"which is not loaded (models: {sorted(backend.models)})",
            )
    else:
        model, _ = backend.system(goal.model)
        scene = dataclasses.replace(request_scene(backend, model), name=goal.scene or "request")
    system = scene.system
    limit = backend.params.planner_max_obstacles
    count = len(scene.obstacles) + len(objects) + len(goal.obstacles)
    if count > limit:
        raise RequestError(
            ErrorCode.INVALID_OBSTACLE,
            f"the goal brings {count} obstacles (scene included), more than "
            f"planner.max_obstacles = {limit}",
        )
    loaded = goal.scene in backend.scenes  # a loaded scene brings a start and a goal
    start = scene.start if (loaded and len(goal.start) == 0) else goal.start
    target = scene.goal if (loaded and len(goal.goal) == 0) else goal.goal
    start = backend.configuration(system, start, "start")
    target = backend.configuration(system, target, "goal")
    edited = objects_as_obstacles(objects, not system.planar, stop)
    first = len(scene.obstacles) + len(edited)  # the goal's obstacles are numbered from here
    obstacles = obstacles_from_values(
        goal.obstacles,
        goal.obstacle_poses,
        spatial=not system.planar,
        stop=stop,
        names=range(first, first + len(goal.obstacles)),
    )
    labels = [f"obstacle {i}" for i in range(len(scene.obstacles))]
    labels += [f"object {key!r} of scene {goal.scene!r}" for key, _, _ in objects]
    labels += [f"obstacle {first + i}" for i in range(len(obstacles))]
    scene = dataclasses.replace(scene, obstacles=scene.obstacles + edited + obstacles)
    if stop():
        raise SetupStopped(f"before the collision structure of {count} obstacles")
    try:
        checker = scene.checker(stop=stop, srdf=backend.srdf.get(model, ""))
    except SetupCancelled as cancelled:
        raise SetupStopped(f"while the collision structure was built, {cancelled}") from None
    except ValueError as error:
        raise RequestError(
            ErrorCode.INVALID_GROUP_NAME, f"model {model!r} cannot be planned for: {error}"
        ) from error
    check_endpoint(checker, start, "start", labels)
    check_endpoint(checker, target, "goal", labels)
    return PlanJob(
        model,
        metric,
        scene,
        checker,
        start,
        target,
        time_limit,
        max_nodes,
        goal.seed,
        planner_id,
        scaling,
    )


def check_endpoint(
    checker: CollisionChecker, q: np.ndarray, what: str, labels: list[str] | None = None
) -> None:
    """Raise *_IN_COLLISION (an obstacle, named by ``labels[i]``, or two links of the arm) or
    *_VIOLATES_PATH_CONSTRAINTS (workspace, limits) with the reason."""
    hits = checker.colliding_obstacles(q)
    reason = checker.explain(q)
    if not hits and reason is None:
        return
    start = what == "start"
    if hits or checker.self_collisions(q):
        code = ErrorCode.START_STATE_IN_COLLISION if start else ErrorCode.GOAL_IN_COLLISION
        if hits:
            label = labels[hits[0]] if labels else f"obstacle {hits[0]}"
            reason = (
                f"is in collision with {label} ({checker.obstacles[hits[0]]}), or within the "
                f"{checker.margin:g} m clearance margin of it"
            )
    else:
        code = (
            ErrorCode.START_STATE_VIOLATES_PATH_CONSTRAINTS
            if start
            else ErrorCode.GOAL_VIOLATES_PATH_CONSTRAINTS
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
    # a metric object of the goal's own (solver workspaces are not shared between goals)
    metric = metric_types()[job.metric](job.scene.system, **PLANNING_METRIC_OPTIONS[job.metric])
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
        raise RequestError(ErrorCode.FAILURE, str(failed)) from failed
    space = job.scene.space(
        metric, estimator=estimate, edge_deviation=backend.params.planner_edge_deviation
    )
    attempts = backend.params.planner_shortcut_attempts
    geodesic_attempts = backend.params.planner_geodesic_shortcut_attempts
    if job.planner_id == "prm":
        prm, lock = roadmap_planner(backend, job, space)
        # the roadmap's path shortened as every planner's is (on the roadmap's space and checker)
        simplifier = PathSimplifier(prm.space, prm.checker, attempts, geodesic_attempts)
        planner = SimplifiedPlanner(prm, simplifier) if simplifier.active else prm
        with lock:  # one goal at a time on a roadmap
            kept = prm.roadmap is not None
            outcome = _solve(planner, backend, job, should_stop, progress, started, deadline)
            if kept:
                job.reused = f"roadmap of {outcome.nodes} vertices kept from earlier goals"
            return outcome
    options = {"shortcut_attempts": attempts, "geodesic_shortcut_attempts": geodesic_attempts}
    if job.planner_id != "rrt_star":
        options["goal_memory"] = backend.params.planner_goal_memory
    planner = job.scene.planner(
        metric, algorithm=job.planner_id, space=space, checker=job.checker, **options
    )
    return _solve(planner, backend, job, should_stop, progress, started, deadline)


def _solve(planner, backend, job, should_stop, progress, started, deadline) -> PlanReport:
    """Run ``planner`` for the job within what is left of its time limit."""
    remaining = deadline - time.perf_counter()
    if remaining <= 0:
        job.note = "during set-up"
        return PlanReport(
            PlanStatus.TIMEOUT, 0, 0, time.perf_counter() - started, None, np.nan, np.nan
        )
    query = PlanQuery(
        job.start,
        job.goal,
        seed=job.seed,
        time_limit=remaining,
        max_nodes=job.max_nodes,
        should_stop=should_stop,
        progress=progress,
        progress_period=backend.params.planner_feedback_period,
    )
    outcome = planner.plan(query)
    # the goal's planning time is the job's, set-up included (what its timeout bounds)
    outcome.planning_time = time.perf_counter() - started
    return outcome


MAX_ROADMAPS = 4  # PRM roadmaps kept by the node (least recently used dropped)


def roadmap_planner(backend: Backend, job: PlanJob, space) -> tuple[object, threading.Lock]:
    """The node's PRM for the goal's model, metric and obstacles (their set is the key: an edited
    scene makes another key, so it never reuses the old scene's roadmap), and the lock a goal
    holds while it queries it; a new one is built on the goal's space and checker."""
    checker = job.checker
    key = (
        job.model,
        job.metric,
        repr(tuple(checker.obstacles)),
        np.asarray(checker.bounds).tobytes(),
        checker.resolution,
    )
    with backend.roadmaps_guard:
        entry = backend.roadmaps.get(key)
        if entry is None:
            prm = job.scene.planner(space.metric, algorithm="prm", space=space, checker=checker)
            entry = backend.roadmaps[key] = (prm, threading.Lock())
            while len(backend.roadmaps) > MAX_ROADMAPS:
                backend.roadmaps.popitem(last=False)
        backend.roadmaps.move_to_end(key)
    return entry
