"""compute_distance / compute_geodesic over DDS against a node process: results equal the core."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msv_planner.metric import make_metric
from msv_planner.planning.trajectory import corner_waypoints, path_deviation
from msv_planner.ros.conversions import (
    joint_trajectory_arrays,
    multi_dof_trajectory_arrays,
    resting_positions,
)
from msv_planner.ros.parameters import NodeParameters
from msv_planner.systems import load_system, wrap_angle
from msv_planner_msgs.msg import ErrorCodes

S, C = math.sin(0.4), math.cos(0.4)  # a rotation by 0.8 rad about z
CASES = [
    # (model, metric, start, goal)
    ("rod", "msv", [0.0, 0.0, 0.0], [1.0, 0.5, 1.2]),
    ("rod", "riemannian", [0.0, 0.0, 0.0], [1.0, 0.5, 1.2]),
    ("arrowhead", "msv", [0.2, -0.1, 0.3], [-0.4, 0.6, -2.0]),
    ("double_pendulum", "msv", [0.0, 0.0], [1.0, -0.5]),
    ("double_pendulum", "riemannian", [0.0, 0.0], [1.0, -0.5]),
    ("rod3d", "riemannian", [0, 0, 0, 0, 0, 0, 1.0], [1, 0.5, 0.2, 0, 0, S, C]),
    ("rod3d", "msv", [0, 0, 0, 0, 0, 0, 1.0], [1, 0.5, 0.2, 0, 0, S, C]),
]


def core_metric(model: str, metric: str):
    """The metric the node uses, built directly with the node's default options."""
    options = {"steps": 20}
    if metric == "msv":
        options |= {"seed": 0}  # perturbations and refine: the solver's defaults, as the node's
    return make_metric(load_system(model), metric, **options)


@pytest.mark.parametrize(("model", "metric", "start", "goal"), CASES)
def test_distance_equals_core(client, model, metric, start, goal):
    response = client.compute_distance(model=model, metric=metric, start=start, goal=goal)
    assert response.success, response.message
    assert response.error_code == ErrorCodes.SUCCESS
    expected = core_metric(model, metric).dist(np.array(start), np.array(goal))
    assert response.distance == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert response.compute_time >= 0


@pytest.mark.parametrize(("model", "metric", "start", "goal"), CASES)
def test_geodesic_equals_core(client, model, metric, start, goal):
    response = client.compute_geodesic(model=model, metric=metric, start=start, goal=goal, steps=10)
    assert response.success, response.message
    expected = core_metric(model, metric).geodesic(np.array(start), np.array(goal), steps=10)
    assert response.length == pytest.approx(expected.length, rel=1e-9, abs=1e-12)
    system = load_system(model)
    if system.kind == "arm":
        assert list(response.joint_trajectory.joint_names) == system.joint_names
        assert not response.multi_dof_joint_trajectory.points
        arrays = joint_trajectory_arrays(response.joint_trajectory)
        rests = resting_positions(arrays)  # the ends (no obstacles: every corner blended)
        np.testing.assert_allclose(rests, expected.path[[0, -1]], atol=1e-12)
        tolerance = NodeParameters.defaults().trajectory_blend_tolerance
        assert path_deviation(system, arrays["positions"], expected.path) <= tolerance + 1e-9
    else:
        assert response.multi_dof_joint_trajectory.joint_names == [model]
        assert not response.joint_trajectory.points
        arrays = multi_dof_trajectory_arrays(response.multi_dof_joint_trajectory, system.space)
        path = resting_positions(arrays)  # the ends (no obstacles: every corner blended)
        corners = corner_waypoints(system, expected.path)[[0, -1]]
        assert path.shape == corners.shape and expected.path.shape == (11, system.nq)
        if system.kind == "se2":
            np.testing.assert_allclose(path[:, :2], corners[:, :2], atol=1e-9)
            np.testing.assert_allclose(wrap_angle(path[:, 2] - corners[:, 2]), 0, atol=1e-9)
        else:
            np.testing.assert_allclose(path[:, :3], corners[:, :3], atol=1e-9)
            dots = np.abs(np.sum(path[:, 3:] * corners[:, 3:], axis=1))
            np.testing.assert_allclose(dots, 1.0, atol=1e-9)
        tolerance = NodeParameters.defaults().trajectory_blend_tolerance
        assert path_deviation(system, arrays["positions"], expected.path) <= tolerance + 1e-6
    header = response.joint_trajectory.header
    assert header.frame_id == "map"


def test_geodesic_default_steps_and_times(client):
    response = client.compute_geodesic(model="double_pendulum", start=[0.0, 0.0], goal=[0.5, 0.5])
    assert response.success, response.message
    arrays = joint_trajectory_arrays(response.joint_trajectory)
    path = resting_positions(arrays)  # the corners of the 20 steps (geodesic.steps), at rest
    assert 2 <= len(path) <= 21 and np.all(np.isfinite(path))
    steps = np.diff(arrays["times"])  # trajectory.time_step = 0.05 s at most between points
    assert np.all(steps > 0) and np.all(steps <= 0.05 + 1e-9)


def test_empty_model_and_metric_use_defaults(client):
    response = client.compute_distance(start=[0.0, 0.0, 0.0], goal=[0.3, 0.0, 0.0])
    assert response.success, response.message
    expected = core_metric("rod", "msv").dist(np.zeros(3), np.array([0.3, 0.0, 0.0]))
    assert response.distance == pytest.approx(expected, rel=1e-9)


NAN, INF = float("nan"), float("inf")
BAD_REQUESTS = [
    # (fields, expected code, words the message must contain)
    ({"model": "no_such_model"}, ErrorCodes.INVALID_GROUP_NAME, "unknown model"),
    ({"metric": "euclid"}, ErrorCodes.INVALID_METRIC, "unknown metric"),
    ({"start": [0.0, 0.0]}, ErrorCodes.INVALID_ROBOT_STATE, "start"),
    ({"start": []}, ErrorCodes.INVALID_ROBOT_STATE, "empty"),
    ({"start": [0.0, NAN, 0.0]}, ErrorCodes.INVALID_ROBOT_STATE, "NaN"),
    ({"goal": [0.0, 0.0, INF]}, ErrorCodes.INVALID_GOAL_CONSTRAINTS, "inf"),
    ({"goal": [0.0] * 7}, ErrorCodes.INVALID_GOAL_CONSTRAINTS, "goal"),
    (
        {"model": "rod3d", "start": [0, 0, 0, 0, 0, 0, 2.0], "goal": [0, 0, 0, 0, 0, 0, 1.0]},
        ErrorCodes.INVALID_ROBOT_STATE,
        "quaternion",
    ),
]
GOOD = {"model": "rod", "metric": "riemannian", "start": [0.0, 0.0, 0.0], "goal": [1.0, 0.0, 0.0]}


@pytest.mark.parametrize(("fields", "code", "words"), BAD_REQUESTS)
@pytest.mark.parametrize("service", ["distance", "geodesic"])
def test_bad_requests_are_refused(client, service, fields, code, words):
    call = client.compute_distance if service == "distance" else client.compute_geodesic
    response = call(**(GOOD | fields))
    assert not response.success
    assert response.error_code == code, response.message
    assert words in response.message


@pytest.mark.parametrize("steps", [1, 201, 10**6])
def test_bad_steps_are_refused(client, steps):
    response = client.compute_geodesic(**GOOD, steps=steps)
    assert not response.success
    assert response.error_code == ErrorCodes.INVALID_PLANNER_LIMITS
    assert "steps" in response.message
