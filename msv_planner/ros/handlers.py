"""Service handlers: request message -> checks -> core call -> response message.

Plain functions of a :class:`~msv_planner.ros.backend.Backend`; they never raise: a refused request
or a core failure becomes ``success = False`` with an ErrorCodes value and a message.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from std_msgs.msg import Header
from visualization_msgs.msg import Marker, MarkerArray

from msv_planner.ros.backend import Backend
from msv_planner.ros.conversions import trajectories
from msv_planner.ros.errors import RequestError
from msv_planner.ros.markers import workspace_markers
from msv_planner.ros.obstacles import pose_values, primitive_values
from msv_planner.ros.scene_edits import objects_as_obstacles
from msv_planner_msgs.msg import ErrorCodes
from msv_planner_msgs.srv import ComputeDistance, ComputeGeodesic, EditScene

LOG = logging.getLogger("msv_planner.ros")


def guarded(response: Any, work: Callable[[], None], log: Callable[[str], None] = LOG.error) -> Any:
    """Run ``work`` (which fills ``response``); turn any exception into a failed response."""
    try:
        work()
    except RequestError as error:
        response.success, response.error_code, response.message = False, error.code, str(error)
    except Exception as error:  # noqa: BLE001 - a bad request must never take the node down
        log(f"internal error: {type(error).__name__}: {error}")
        response.success = False
        response.error_code = ErrorCodes.FAILURE
        response.message = f"internal error: {type(error).__name__}: {error}"
    return response


def compute_distance(
    backend: Backend, request: ComputeDistance.Request, response: ComputeDistance.Response
) -> ComputeDistance.Response:
    """Fill ``response`` with the distance between the request's start and goal."""

    def work() -> None:
        name, system, metric, start, goal = backend.pair(
            request.model, request.metric, request.start, request.goal
        )
        outcome = backend.distance(name, metric, start, goal)
        response.distance = outcome.distance
        response.compute_time = outcome.compute_time
        response.success, response.error_code = True, ErrorCodes.SUCCESS
        response.message = f"{metric} distance of {name}"

    return guarded(response, work)


def compute_geodesic(
    backend: Backend,
    request: ComputeGeodesic.Request,
    response: ComputeGeodesic.Response,
    header: Header,
) -> ComputeGeodesic.Response:
    """Fill ``response`` with the geodesic (path as a trajectory) between start and goal."""

    def work() -> None:
        name, system, metric, start, goal = backend.pair(
            request.model, request.metric, request.start, request.goal
        )
        steps = backend.steps(request.steps)
        scaling = backend.scaling(
            request.max_velocity_scaling_factor, request.max_acceleration_scaling_factor
        )
        started = time.perf_counter()
        result = backend.geodesic(name, metric, start, goal, steps)
        finite = np.all(np.isfinite(result.path)) and np.isfinite(result.length)
        if not finite or result.length < 0:
            raise RequestError(
                ErrorCodes.PLANNING_FAILED,
                f"the solver returned a non-finite geodesic (length {result.length})",
            )
        response.compute_time = time.perf_counter() - started
        response.length = float(result.length)
        response.status = str(result.status)
        response.iterations = int(result.iterations)
        timed = backend.timed(system, result.path, scaling)
        response.joint_trajectory, response.multi_dof_joint_trajectory = trajectories(
            timed, system.space, system.joint_names, name, header
        )
        response.success = bool(result.success)
        if result.success:
            response.error_code = ErrorCodes.SUCCESS
            response.message = f"{metric} geodesic of {name}, {steps} steps"
        else:
            response.error_code = ErrorCodes.PLANNING_FAILED
            response.message = f"geodesic solver did not converge ({result.status}); best path sent"

    return guarded(response, work)


def edit_scene(
    backend: Backend, request: EditScene.Request, response: EditScene.Response
) -> EditScene.Response:
    """Apply one scene edit (:class:`~msv_planner.ros.scene_edits.SceneEdits`); the response
    lists the scene's object ids after it."""

    def work() -> None:
        response.ids = backend.edits.apply(
            request.scene,
            request.operation,
            list(request.ids),
            primitive_values(request.primitives),
            pose_values(request.poses),
            backend.params.planner_max_obstacles,
        )
        response.success, response.error_code = True, ErrorCodes.SUCCESS
        response.message = f"scene {request.scene!r}: {len(response.ids)} objects"

    return guarded(response, work)


def edited_scene_markers(backend, scene: str, header) -> MarkerArray:
    """The markers of a scene after an edit (replacing the previous array): its workspace, its
    own obstacles and its objects (a made scene: ``planner.workspace`` x ``workspace_z``)."""
    objects = backend.edits.snapshot(scene)
    if scene in backend.scenes:
        loaded = backend.scenes[scene]
        spatial, bounds, own = not loaded.system.planar, loaded.bounds, loaded.obstacles
    else:
        x0, y0, x1, y1 = backend.params.planner_workspace
        z0, z1 = backend.params.planner_workspace_z
        spatial, bounds, own = True, np.array([[x0, y0, z0], [x1, y1, z1]]), ()
    obstacles = own + objects_as_obstacles(objects, spatial)
    clear = Marker(header=header, action=Marker.DELETEALL)
    return MarkerArray(markers=[clear, *workspace_markers(header, bounds, obstacles)])
