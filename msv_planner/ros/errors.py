"""Request errors carrying a msv_planner_msgs/ErrorCodes value, and the code names."""

from __future__ import annotations

from msv_planner_msgs.msg import ErrorCodes


class RequestError(ValueError):
    """A request the node refuses: ``code`` is an ErrorCodes value, the message says why."""

    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = int(code)


CODE_NAMES: dict[int, str] = {
    getattr(ErrorCodes, name): name
    for name in dir(ErrorCodes)
    if name.isupper() and isinstance(getattr(ErrorCodes, name), int)
}


def code_name(code: int) -> str:
    """``"PREEMPTED"`` for -7, etc.; ``"UNKNOWN(<code>)"`` for values outside ErrorCodes."""
    return CODE_NAMES.get(int(code), f"UNKNOWN({code})")
