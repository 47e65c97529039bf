"""Outcome codes and request errors, without ROS: :class:`ErrorCode` mirrors
``msv_planner_msgs/ErrorCodes.msg`` value for value (test/ros/test_ros_free.py checks every one
against the generated message class), so the backend and the planning job need no message types.
"""

from __future__ import annotations

from enum import IntEnum


class ErrorCode(IntEnum):
    """The values of ``msv_planner_msgs/ErrorCodes`` (MoveIt's codes; -100 and below are ours)."""

    UNDEFINED = 0
    SUCCESS = 1
    FAILURE = 99999
    PLANNING_FAILED = -1
    INVALID_MOTION_PLAN = -2
    MOTION_PLAN_INVALIDATED_BY_ENVIRONMENT_CHANGE = -3
    CONTROL_FAILED = -4
    UNABLE_TO_AQUIRE_SENSOR_DATA = -5
    TIMED_OUT = -6
    PREEMPTED = -7
    START_STATE_IN_COLLISION = -10
    START_STATE_VIOLATES_PATH_CONSTRAINTS = -11
    GOAL_IN_COLLISION = -12
    GOAL_VIOLATES_PATH_CONSTRAINTS = -13
    GOAL_CONSTRAINTS_VIOLATED = -14
    INVALID_GROUP_NAME = -15
    INVALID_GOAL_CONSTRAINTS = -16
    INVALID_ROBOT_STATE = -17
    INVALID_LINK_NAME = -18
    INVALID_OBJECT_NAME = -19
    FRAME_TRANSFORM_FAILURE = -21
    COLLISION_CHECKING_UNAVAILABLE = -22
    ROBOT_STATE_STALE = -23
    SENSOR_INFO_STALE = -24
    COMMUNICATION_FAILURE = -25
    START_STATE_INVALID = -26
    GOAL_STATE_INVALID = -27
    UNRECOGNIZED_GOAL_TYPE = -28
    CRASH = -29
    ABORT = -30
    NO_IK_SOLUTION = -31
    INVALID_METRIC = -100
    INVALID_SCENE = -101
    INVALID_OBSTACLE = -102
    INVALID_PLANNER_LIMITS = -103
    INVALID_PLANNER_ID = -104


class RequestError(ValueError):
    """A request the node refuses: ``code`` is an :class:`ErrorCode` value, the message says why."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = int(code)


CODE_NAMES: dict[int, str] = {int(code): code.name for code in ErrorCode}


def code_name(code: int) -> str:
    """``"PREEMPTED"`` for -7, etc.; ``"UNKNOWN(<code>)"`` for values outside ErrorCodes."""
    return CODE_NAMES.get(int(code), f"UNKNOWN({code})")
