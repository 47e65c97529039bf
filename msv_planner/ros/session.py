"""Start the node in a child process and talk to it from this one (the demo and ``ur5_plan``)."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from msv_planner.ros.process import NodeProcess

#: DDS on loopback only, as the tests and ``scripts/env.sh`` (kept when already set).
LOOPBACK_ENV = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}


@dataclass
class PlannerSession:
    """The node process, a client of it, and the node's exit code once stopped."""

    node: NodeProcess
    client: Any = None  # msv_planner.ros.client.PlannerClient while the session is open
    exit_code: int | None = None


@contextmanager
def planner_session(
    client_name: str,
    params_file: Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    wait: float = 60.0,
    tag: str = "msv_planner",
) -> Iterator[PlannerSession]:
    """Start the node, init rclpy and wait (``wait`` s) for the node's services and action; on
    exit, whatever happened, shut rclpy down and stop the node (``session.exit_code``)."""
    for name, value in LOOPBACK_ENV.items():
        os.environ.setdefault(name, value)
    import rclpy

    from msv_planner.ros.client import PlannerClient

    session = PlannerSession(NodeProcess(params_file, overrides).start())
    print(f"[{tag}] node started (pid {session.node.process.pid}, log {session.node.log_path})")
    try:
        rclpy.init()  # inside: the node is stopped even when init fails
        with PlannerClient(client_name) as client:
            started = time.perf_counter()
            client.wait_for_server(timeout=wait)
            print(f"[{tag}] node ready after {time.perf_counter() - started:.1f} s")
            session.client = client
            yield session
    finally:
        rclpy.try_shutdown()
        session.exit_code = session.node.stop()
        print(f"[{tag}] node stopped (exit code {session.exit_code})")
