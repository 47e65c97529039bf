"""The Plan action's execute callback (placeholder until the planning layer lands)."""

from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes


def execute(node, goal_handle) -> Plan.Result:
    """Abort: planning is not available yet."""
    goal_handle.abort()
    return Plan.Result(success=False, error_code=ErrorCodes.FAILURE, message="not implemented")
