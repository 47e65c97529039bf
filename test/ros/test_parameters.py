"""Parameters: validation of values (pure), refusal on start-up and on set (node process)."""

from __future__ import annotations

import array
import time
from pathlib import Path

import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from msv_planner.ros.conversions import joint_trajectory_arrays, resting_positions
from msv_planner.ros.parameters import SPECS, NodeParameters, ParameterError
from msv_planner.ros.process import NodeProcess


def test_defaults_are_valid_and_complete():
    params = NodeParameters.defaults()
    assert set(params.as_values()) == {spec.name for spec in SPECS}
    assert NodeParameters.from_values(params.as_values()) == params


def test_integers_are_accepted_for_floats():
    assert NodeParameters.from_values({"planner.max_timeout": 10}).planner_max_timeout == 10.0


def test_the_dataclass_and_the_descriptor_types_come_from_the_specs():
    from dataclasses import fields

    from rcl_interfaces.msg import ParameterType

    from msv_planner.ros.parameters import PYTHON_TYPES, ROS_TYPES

    assert [f.name for f in fields(NodeParameters)] == [spec.field for spec in SPECS]
    assert set(PYTHON_TYPES) == set(ROS_TYPES) == {spec.type for spec in SPECS}
    expected = {
        "bool": ParameterType.PARAMETER_BOOL,
        "int": ParameterType.PARAMETER_INTEGER,
        "float": ParameterType.PARAMETER_DOUBLE,
        "str": ParameterType.PARAMETER_STRING,
        "float_list": ParameterType.PARAMETER_DOUBLE_ARRAY,
        "str_list": ParameterType.PARAMETER_STRING_ARRAY,
    }
    assert expected == ROS_TYPES


@pytest.mark.parametrize(
    ("name", "value", "words"),
    [
        ("planner.max_timeout", -1.0, "must be in [0.001, 3600.0]"),
        ("trajectory.time_step", 1e-300, "must be in [0.001, 3600.0]"),
        ("planner.step_size.msv", 1e308, "must be in [1e-06, 100.0]"),
        ("planner.max_obstacles", -1, "must be in [0, 1000000]"),
        ("frame_id", "f" * 100_000, "at most 256 characters"),
        ("planner.workspace", [-1e308, -5.0, 5.0, 5.0], "[-1e+06, 1e+06] m"),
        ("planner.workspace_z", [-5.0, 1e7], "[-1e+06, 1e+06] m"),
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
        ("geodesic.perturbations", -2, "[-1, 20]"),
        ("geodesic.refine", 0, "-1 (the solver's default) or in [1, 20]"),
        ("no.such.parameter", 1, "unknown parameter"),
    ],
)
def test_bad_values_are_rejected_with_a_reason(name, value, words):
    with pytest.raises(ParameterError, match=None) as info:
        NodeParameters.from_values({name: value})
    assert name in str(info.value) and words in str(info.value)


def test_the_node_leaves_guesses_and_refinement_to_the_solver_by_default():
    """geodesic.perturbations and geodesic.refine default to -1: the core metric's own measured
    defaults (what ``msv.distance`` uses); set, they are passed on."""
    from msv_planner.ros.backend import metric_options

    assert metric_options(NodeParameters.defaults(), "msv") == {"steps": 20, "seed": 0}
    chosen = NodeParameters.from_values({"geodesic.perturbations": 3, "geodesic.refine": 2})
    assert metric_options(chosen, "msv") == {
        "steps": 20,
        "seed": 0,
        "perturbations": 3,
        "refine": 2,
    }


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
        waypoints = resting_positions(joint_trajectory_arrays(response.joint_trajectory))
        assert response.success and 2 <= len(waypoints) <= 7  # 6 steps: at most 7 corners
    finally:
        (result,) = set_parameters(client, Parameter("geodesic.steps", value=20))
        assert result.successful
    time.sleep(0.1)
    response = client.compute_geodesic(model="double_pendulum", start=[0.0, 0.0], goal=[0.4, 0.2])
    waypoints = resting_positions(joint_trajectory_arrays(response.joint_trajectory))
    assert response.success and 2 <= len(waypoints) <= 21  # back to 20 steps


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


def test_a_failing_collision_check_during_timing_is_a_clear_refusal():
    import numpy as np

    from msv_planner.ros.backend import Backend
    from msv_planner.ros.errors import ErrorCode, RequestError

    params = {
        "models": ["double_pendulum"],
        "default_model": "double_pendulum",
        "scenes": ["arm_tight"],
    }
    backend = Backend(NodeParameters.from_values(params))
    system = backend.models["double_pendulum"]
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])

    def broken(configurations):
        raise RuntimeError("checker lost its obstacles")

    with pytest.raises(RequestError) as raised:
        backend.timed(system, path, (1.0, 1.0), broken)
    assert raised.value.code == ErrorCode.FAILURE
    assert "RuntimeError: checker lost its obstacles" in str(raised.value)
    assert backend.timed(system, path, (1.0, 1.0), lambda q: True).duration > 0


# ----------------------------------------------------------------------------- issue 14, point 6
def test_float_lists_arrive_as_arrays_from_rclpy():
    values = {"planner.workspace": array.array("d", [-2.0, -3.0, 4.0, 5.0])}
    assert NodeParameters.from_values(values).planner_workspace == (-2.0, -3.0, 4.0, 5.0)


def test_workspace_can_be_set_at_run_time_and_is_used(client):
    from msv_planner_msgs.action import Plan
    from msv_planner_msgs.msg import ErrorCodes

    goal = Plan.Goal(
        model="rod",
        metric="riemannian",
        start=[0.0, 0.0, 0.0],
        goal=[7.0, 0.0, 0.0],
        timeout=30.0,
        max_nodes=20000,
    )
    _, result = client.plan(goal, timeout=60.0)
    assert result.error_code == ErrorCodes.GOAL_VIOLATES_PATH_CONSTRAINTS, result.message
    (done,) = set_parameters(client, Parameter("planner.workspace", value=[-8.0, -2.0, 8.0, 2.0]))
    assert done.successful, done.reason
    (done,) = set_parameters(client, Parameter("planner.workspace_z", value=[-1.0, 1.0]))
    assert done.successful, done.reason
    try:
        time.sleep(0.1)
        _, result = client.plan(goal, timeout=60.0)
        assert result.success, result.message
    finally:
        (done,) = set_parameters(
            client, Parameter("planner.workspace", value=[-5.0, -5.0, 5.0, 5.0])
        )
        assert done.successful, done.reason


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("trajectory.time_step", 1e-300),
        ("planner.step_size.msv", 1e308),
        ("frame_id", "f" * 100_000),
        ("planner.workspace", [-1e308, -5.0, 5.0, 5.0]),
        ("planner.max_obstacles", 10**9),
    ],
)
def test_absurd_values_are_refused_at_run_time(client, name, value):
    (result,) = set_parameters(client, Parameter(name, value=value))
    assert not result.successful
    assert name in result.reason


def test_numeric_parameters_declare_their_ranges(client):
    from rcl_interfaces.srv import DescribeParameters

    service = client.node.create_client(DescribeParameters, "/msv_planner/describe_parameters")
    assert service.wait_for_service(timeout_sec=30)
    names = ["trajectory.time_step", "planner.max_obstacles", "planner.workspace", "models"]
    request = DescribeParameters.Request(names=names)
    response = client.spin_until(service.call_async(request), 30.0)
    client.node.destroy_client(service)
    step, obstacles, workspace, models = response.descriptors
    assert step.floating_point_range[0].from_value == 0.001
    assert step.floating_point_range[0].to_value == 3600.0
    assert obstacles.integer_range[0].to_value == 1_000_000
    assert not workspace.floating_point_range and "1e6" in workspace.description
    # typed descriptors (not dynamic typing): the type and read-only flag of each spec
    assert (step.type, obstacles.type, workspace.type) == (3, 2, 8)  # double, integer, double[]
    assert models.type == 9 and models.read_only  # string[]
    assert not any(d.dynamic_typing for d in response.descriptors)


def test_integers_are_taken_for_floats_at_run_time(client):
    from rcl_interfaces.srv import GetParameters

    (result,) = set_parameters(client, Parameter("planner.feedback_period", value=1))
    assert result.successful, result.reason
    (result,) = set_parameters(client, Parameter("planner.workspace_z", value=[-2, 2]))
    assert result.successful, result.reason
    try:
        service = client.node.create_client(GetParameters, "/msv_planner/get_parameters")
        assert service.wait_for_service(timeout_sec=30)
        request = GetParameters.Request(names=["planner.feedback_period", "planner.workspace_z"])
        response = client.spin_until(service.call_async(request), 30.0)
        client.node.destroy_client(service)
        period, height = response.values
        assert (period.type, period.double_value) == (3, 1.0)  # stored as the double 1.0
        assert height.type == 8 and list(height.double_array_value) == [-2.0, 2.0]
    finally:
        (result,) = set_parameters(client, Parameter("planner.feedback_period", value=0.1))
        assert result.successful
        (result,) = set_parameters(client, Parameter("planner.workspace_z", value=[-5.0, 5.0]))
        assert result.successful


def test_integers_are_taken_for_floats_at_start_up(ros_context, tmp_path):
    overrides = {"models": ["rod"], "scenes": ["narrow_passage"], "planner.max_timeout": 10}
    process = NodeProcess(overrides=overrides, log_path=tmp_path / "node.log").start()
    try:
        deadline = time.monotonic() + 60
        while "ready" not in process.output() and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        code = process.stop()
    assert code == 0 and "ready" in process.output(), process.output()


def run_node_until_exit(tmp_path, overrides=None, params_file=None, wait=60.0):
    process = NodeProcess(
        params_file=params_file, overrides=overrides, log_path=tmp_path / "node.log"
    ).start()
    try:
        process.process.wait(timeout=wait)
    finally:
        process.stop()
    return process.process.returncode, process.output()


ZERO_DOF_URDF = """<?xml version="1.0"?>
<robot name="statue"><link name="base"><visual><geometry><box size="1 1 1"/></geometry></visual>
<collision><geometry><box size="1 1 1"/></geometry></collision></link></robot>
"""


@pytest.mark.parametrize(
    ("case", "words"),
    [
        ("package", "package 'no_such_pkg' is not installed"),
        ("zero_dof", "no degrees of freedom"),
        ("time_step", "trajectory.time_step"),
        ("missing_params_file", "cannot start"),
    ],
)
def test_every_start_up_failure_is_one_fatal_line(ros_context, tmp_path, case, words):
    overrides, params_file = {}, None
    if case == "package":
        overrides = {"models": ["rod", "package://no_such_pkg/urdf/robot.urdf"]}
    elif case == "zero_dof":
        urdf = tmp_path / "statue.urdf"
        urdf.write_text(ZERO_DOF_URDF)
        overrides = {"models": ["rod", str(urdf)]}
    elif case == "time_step":
        overrides = {"trajectory.time_step": 1e-300}
    else:
        params_file = tmp_path / "no_such_file.yaml"
    code, output = run_node_until_exit(tmp_path, overrides, params_file)
    assert code != 0, output
    assert words in output, output
    assert "Traceback" not in output, output
    fatal = [line for line in output.splitlines() if "FATAL" in line]
    assert len(fatal) == 1, output
    assert "ready" not in output


def test_unknown_keys_in_the_params_file_are_reported(ros_context, tmp_path):
    from msv_planner.ros.process import default_params_file

    text = default_params_file().read_text()
    text = text.replace("    planner:\n", "    planer:\n      max_timeout: 5.0\n    planner:\n", 1)
    text = text.replace("    threads: 8", "    threads: 8\n    frame: odom")
    params = tmp_path / "misspelt.yaml"
    params.write_text(text)
    process = NodeProcess(
        params_file=params,
        overrides={"models": ["rod"], "scenes": ["narrow_passage"]},
        log_path=tmp_path / "node.log",
    ).start()
    try:
        deadline = time.monotonic() + 60
        while "ready" not in process.output() and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        code = process.stop()
    output = process.output()
    assert code == 0, output
    assert "unknown parameter 'planer.max_timeout'" in output, output
    assert "did you mean 'planner.max_timeout'" in output
    assert "unknown parameter 'frame'" in output
    assert Path(params).exists()
