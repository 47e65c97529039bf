"""Fixtures of the ROS tests: an isolated DDS domain, ONE node process per module, a client.

Isolation: each test session holds an exclusive lock on a ROS_DOMAIN_ID (1..100) for its whole
life, with discovery kept on localhost and UDP only (no shared-memory files left by a killed node).
The node runs in its own process (``python -m msv_planner.ros.node``); the test process is a
separate client. Node processes are stopped with SIGINT, then SIGTERM, then SIGKILL.
"""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from pathlib import Path

import pytest


def _claim_domain() -> tuple[int, object]:
    """An unused ROS_DOMAIN_ID, locked (flock) by this process until it exits."""
    ids = list(range(1, 101))
    random.Random(os.getpid()).shuffle(ids)
    for domain in ids:
        lock = open(Path(tempfile.gettempdir()) / f"msv_planner_ros_domain_{domain}.lock", "w")  # noqa: SIM115
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        return domain, lock
    raise RuntimeError("no free ROS_DOMAIN_ID in 1..100")


DOMAIN_ID, _DOMAIN_LOCK = _claim_domain()
os.environ["ROS_DOMAIN_ID"] = str(DOMAIN_ID)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
os.environ.pop("ROS_LOCALHOST_ONLY", None)

import rclpy  # noqa: E402  (after the environment is set)

from msv_planner.ros.client import PlannerClient  # noqa: E402
from msv_planner.ros.process import NodeProcess  # noqa: E402


@pytest.fixture(scope="session")
def ros_context():
    """rclpy initialised once for the test process (the client side)."""
    rclpy.init()
    yield
    rclpy.try_shutdown()


#: Test nodes build d' tables on demand only (not all of them at start-up), unless a module says.
TEST_DEFAULTS = {"planner.prepare_tables": False}


def start_node(
    overrides: dict | None = None, tmp_dir: Path | None = None, env: dict | None = None
) -> NodeProcess:
    """Start a node process with parameter ``overrides`` on the session's domain."""
    log = Path(tmp_dir or tempfile.gettempdir()) / f"node_{os.getpid()}_{random.random():.6f}.log"
    return NodeProcess(overrides=TEST_DEFAULTS | (overrides or {}), env=env, log_path=log).start()


@pytest.fixture(scope="module")
def planner_node(request, ros_context, tmp_path_factory):
    """ONE node process for the whole module: the default config plus the module's
    ``NODE_OVERRIDES`` (a dict of parameters), if it has one."""
    overrides = getattr(request.module, "NODE_OVERRIDES", None)
    process = start_node(overrides, tmp_dir=tmp_path_factory.mktemp("node"))
    yield process
    alive = process.alive
    code = process.stop()
    if not alive or code != 0:
        print(process.output())
    assert alive, "the node process died during the module's tests"
    assert code == 0, f"node exited with {code}"


@pytest.fixture(scope="module")
def client(planner_node):
    """A client connected to the module's node."""
    with PlannerClient(name=f"test_client_{os.getpid()}") as planner_client:
        try:
            planner_client.wait_for_server()
        except TimeoutError:
            print(planner_node.output())
            raise
        yield planner_client
