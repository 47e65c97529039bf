"""Parameters: validation of values (pure), refusal on start-up and on set (node process)."""

from __future__ import annotations

import time

import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from msv_planner.ros.parameters import SPECS, NodeParameters, ParameterError
from msv_planner.ros.process import NodeProcess


def test_defaults_are_valid_and_complete():
    params = NodeParameters.defaults()
    assert set(params.as_values()) == {spec.name for spec in SPECS}
    assert NodeParameters.from_values(params.as_values()) == params


def test_integers_are_accepted_for_floats():
    assert NodeParameters.from_values({"planner.max_timeout": 10}).planner_max_timeout == 10.0


@pytest.mark.parametrize(
    ("name", "value", "words"),
    [
        ("planner.max_timeout", -1.0, "> 0"),
        ("planner.max_timeout", float("inf"), "finite"),
        ("planner.goal_bias", 1.5, "[0.0, 1.0]"),
        ("default_metric", "euclid", "must be one of"),
        ("geodesic.steps", 1, "[2, 1000]"),
        ("geodesic.steps", 2.5, "expected int"),
        ("geodesic.steps", 300, "must not exceed geodesic.max_steps"),
        ("models", [], "at least one"),
        ("models", ["rod", "rod"], "distinct"),
        ("frame_id", "my frame", "frame name"),
        ("planner.workspace", [1.0, 0.0, 0.0, 1.0], "min < max"),
        ("planner.workspace_z", [1.0, 0.0], "min < max"),
        ("planner.estimator_grid", "fine", "must be one of"),
        ("markers.tree", 1, "expected bool"),
        ("planner.goal_memory", "yes", "expected bool"),
        ("planner.edge_deviation", -0.01, "[0.0, 1.0]"),
        ("threads", 1, "[2, 64]"),
        ("no.such.parameter", 1, "unknown parameter"),
    ],
)
def test_bad_values_are_rejected_with_a_reason(name, value, words):
    with pytest.raises(ParameterError, match=None) as info:
        NodeParameters.from_values({name: value})
    assert name in str(info.value) and words in str(info.value)


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        ({"planner.max_timeout": -5.0}, "planner.max_timeout"),
        ({"default_model": "unicycle"}, "default_model"),
        ({"models": ["rod", "/nonexistent/robot.urdf"]}, "cannot load"),
        ({"scenes": ["atlantis"]}, "unknown scene"),
    ],
)
def test_bad_start_up_values_stop_the_node(ros_context, tmp_path, overrides, words):
    process = NodeProcess(overrides=overrides, log_path=tmp_path / "node.log").start()
    try:
        process.process.wait(timeout=60)
    finally:
        process.stop()
    assert process.process.returncode == 2, process.output()
    assert "invalid parameters" in process.output() and words in process.output()


def set_parameters(client, *parameters: Parameter):
    service = client.node.create_client(SetParameters, "/msv_planner/set_parameters")
    assert service.wait_for_service(timeout_sec=30)
    request = SetParameters.Request(parameters=[p.to_parameter_msg() for p in parameters])
    response = client.spin_until(service.call_async(request), 30.0)
    client.node.destroy_client(service)
    return response.results


@pytest.mark.parametrize(
    ("name", "value", "words"),
    [
        ("planner.max_timeout", -1.0, "planner.max_timeout"),
        ("default_metric", "euclid", "default_metric"),
        ("default_model", "unicycle", "not a loaded model"),
        ("geodesic.steps", "twenty", "expected int"),
        ("models", ["rod"], "read-only"),
    ],
)
def test_bad_sets_are_rejected_with_a_reason(client, name, value, words):
    (result,) = set_parameters(client, Parameter(name, value=value))
    assert not result.successful
    assert words in result.reason


def test_good_set_takes_effect(client):
    (result,) = set_parameters(client, Parameter("geodesic.steps", value=6))
    assert result.successful, result.reason
    try:
        response = client.compute_geodesic(
            model="double_pendulum", start=[0.0, 0.0], goal=[0.4, 0.2]
        )
        assert response.success and len(response.joint_trajectory.points) == 7
    finally:
        (result,) = set_parameters(client, Parameter("geodesic.steps", value=20))
        assert result.successful
    time.sleep(0.1)
    response = client.compute_geodesic(model="double_pendulum", start=[0.0, 0.0], goal=[0.4, 0.2])
    assert len(response.joint_trajectory.points) == 21


def test_scene_less_goals_take_the_step_size_in_the_models_own_units():
    from msv_planner.ros.backend import Backend
    from msv_planner.ros.planning_job import request_scene

    params = NodeParameters.from_values(
        {
            "models": ["arrowhead", "ur5"],
            "default_model": "arrowhead",
            "scenes": ["narrow_passage"],
            "planner.step_size.msv": 0.3,
            "planner.step_size.msv_spatial": 0.01,
        }
    )
    backend = Backend(params)
    planar, spatial = request_scene(backend, "arrowhead"), request_scene(backend, "ur5")
    assert planar.settings.step_size == {"msv": 0.3, "riemannian": 0.5}  # m^2, chart units
    assert spatial.settings.step_size == {"msv": 0.01, "riemannian": 0.5}  # m^3, rad
    assert spatial.bounds.shape == (2, 3) and planar.bounds.shape == (2, 2)
