"""The ROS-free side of the ROS layer: the backend and the planning job load no ROS types, and the
plain constants mirroring message constants cannot drift from the generated message classes."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from shape_msgs.msg import SolidPrimitive

from msv_planner.ros import primitives, scene_edits
from msv_planner.ros.errors import ErrorCode, code_name
from msv_planner_msgs.msg import ErrorCodes
from msv_planner_msgs.srv import EditScene


def message_constants(message_class) -> dict[str, int]:
    return {
        name: getattr(message_class, name)
        for name in dir(message_class)
        if name.isupper() and isinstance(getattr(message_class, name), int)
    }


def test_error_codes_mirror_the_message_value_for_value():
    generated = message_constants(ErrorCodes)
    assert generated, "no constants found on msv_planner_msgs.msg.ErrorCodes"
    assert {code.name: int(code) for code in ErrorCode} == generated
    assert code_name(ErrorCodes.PREEMPTED) == "PREEMPTED" and code_name(5) == "UNKNOWN(5)"


def test_primitive_and_edit_codes_mirror_the_messages():
    for name in ("BOX", "SPHERE", "CYLINDER", "CONE"):
        assert getattr(primitives, name) == getattr(SolidPrimitive, name), name
    for name in ("ADD", "REMOVE", "CLEAR"):
        assert getattr(scene_edits, name) == getattr(EditScene.Request, name), name


@pytest.mark.parametrize(
    "module",
    [
        "msv_planner.ros.backend",
        "msv_planner.ros.planning_job",
        "msv_planner.ros.scene_edits",
        "msv_planner.ros.parameters",
    ],
)
def test_plain_modules_load_no_ros(module):
    code = (
        f"import json, sys; import {module}; "
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('rclpy', 'msv_planner_msgs', 'rcl_interfaces', 'geometry_msgs', 'shape_msgs', "
        "'std_msgs', 'trajectory_msgs', 'visualization_msgs', 'nav_msgs', 'builtin_interfaces'))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
