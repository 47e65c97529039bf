"""The generated msv_planner_msgs types exist with the contracted fields and constants."""

import pytest

from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes
from msv_planner_msgs.srv import ComputeDistance, ComputeGeodesic

pytestmark = pytest.mark.ros

MOVEIT_CODES = {
    "SUCCESS": 1,
    "FAILURE": 99999,
    "PLANNING_FAILED": -1,
    "INVALID_MOTION_PLAN": -2,
    "TIMED_OUT": -6,
    "PREEMPTED": -7,
    "START_STATE_IN_COLLISION": -10,
    "START_STATE_VIOLATES_PATH_CONSTRAINTS": -11,
    "GOAL_IN_COLLISION": -12,
    "INVALID_GROUP_NAME": -15,
    "INVALID_GOAL_CONSTRAINTS": -16,
    "INVALID_ROBOT_STATE": -17,
}


def fields(cls) -> dict[str, str]:
    """Field name -> ROS type string of a generated message class."""
    return cls.get_fields_and_field_types()


@pytest.mark.parametrize(("name", "value"), sorted(MOVEIT_CODES.items()))
def test_error_codes_mirror_moveit(name, value):
    assert getattr(ErrorCodes, name) == value


def test_error_codes_are_distinct():
    names = [n for n in dir(ErrorCodes) if n.isupper() and isinstance(getattr(ErrorCodes, n), int)]
    values = [getattr(ErrorCodes, n) for n in names]
    assert len(names) >= len(MOVEIT_CODES) + 4
    assert len(set(values)) == len(values)
    assert fields(ErrorCodes) == {"val": "int32"}


REQUEST = {
    "model": "string",
    "metric": "string",
    "start": "sequence<double>",
    "goal": "sequence<double>",
}
STATUS = {"success": "boolean", "error_code": "int32", "message": "string"}
TRAJECTORIES = {
    "joint_trajectory": "trajectory_msgs/JointTrajectory",
    "multi_dof_joint_trajectory": "trajectory_msgs/MultiDOFJointTrajectory",
}


def test_compute_distance_fields():
    assert REQUEST.items() <= fields(ComputeDistance.Request).items()
    assert (STATUS | {"distance": "double"}).items() <= fields(ComputeDistance.Response).items()


def test_compute_geodesic_fields():
    assert (REQUEST | {"steps": "uint32"}).items() <= fields(ComputeGeodesic.Request).items()
    expected = STATUS | {"length": "double"} | TRAJECTORIES
    assert expected.items() <= fields(ComputeGeodesic.Response).items()


def test_plan_action_fields():
    goal = REQUEST | {
        "scene": "string",
        "obstacles": "sequence<shape_msgs/SolidPrimitive>",
        "obstacle_poses": "sequence<geometry_msgs/Pose>",
        "timeout": "double",
        "max_nodes": "uint32",
        "seed": "uint32",
    }
    result = (
        STATUS
        | {"nodes": "uint32", "planning_time": "double", "swept_volume": "double"}
        | TRAJECTORIES
    )
    feedback = {"nodes": "uint32", "elapsed": "double", "best_distance_to_goal": "double"}
    assert goal.items() <= fields(Plan.Goal).items()
    assert result.items() <= fields(Plan.Result).items()
    assert feedback.items() <= fields(Plan.Feedback).items()


def test_messages_serialise_round_trip():
    from rclpy.serialization import deserialize_message, serialize_message

    request = ComputeGeodesic.Request(model="rod", start=[0.0, 1.0, 2.0], goal=[3.0, 4.0, 5.0])
    request.steps = 7
    back = deserialize_message(serialize_message(request), ComputeGeodesic.Request)
    assert back.model == "rod"
    assert list(back.goal) == [3.0, 4.0, 5.0]
    assert back.steps == 7
    result = Plan.Result(success=True, error_code=ErrorCodes.SUCCESS, nodes=42)
    assert deserialize_message(serialize_message(result), Plan.Result).nodes == 42
