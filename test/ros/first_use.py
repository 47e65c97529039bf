"""Helpers of the first-use tests (test_first_use.py, test_first_use_cache.py): node processes
with their own d' cache, a client, goals, and the node's descendant processes."""

from __future__ import annotations

import time
from pathlib import Path

import psutil

from msv_planner.ros.client import PlannerClient
from msv_planner.ros.process import NodeProcess
from msv_planner_msgs.action import Plan

MODELS = ["arrowhead", "double_pendulum", "rod"]
COARSE = {"planner.estimator_grid": "coarse", "models": MODELS, "default_model": "arrowhead"}
ARROWHEAD_GOAL = {"model": "arrowhead", "metric": "msv", "start": [0.0, 0.0, 0.0]}


def goal(timeout: float, **fields) -> Plan.Goal:
    fields = {**ARROWHEAD_GOAL, "goal": [1.5, 0.5, 1.0], **fields}
    return Plan.Goal(timeout=timeout, max_nodes=20000, **fields)


def descendants(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def alive(processes: list[psutil.Process]) -> list[psutil.Process]:
    out = []
    for process in processes:
        try:
            if process.is_running() and process.status() != psutil.STATUS_ZOMBIE:
                out.append(process)
        except psutil.NoSuchProcess:
            pass
    return out


def wait_for(condition, timeout: float = 120.0, period: float = 0.2) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(period)
    return condition()


def node_in(tmp_path: Path, overrides: dict, cache: Path | None = None) -> NodeProcess:
    """A node process with its d' cache in ``cache`` (default: a fresh folder of the test)."""
    cache = cache or tmp_path / "cache"
    env = {"MSV_PLANNER_CACHE": str(cache)}
    overrides = {"planner.prepare_tables": False} | overrides
    return NodeProcess(overrides=overrides, env=env, log_path=tmp_path / "node.log").start()


def connect(process, name: str) -> PlannerClient:
    client = PlannerClient(name=name)
    try:
        client.wait_for_server(timeout=60)
    except TimeoutError:
        client.close()
        print(process.output())
        raise
    return client


def send_and_wait(client, plan_goal, feedback=None, wait: float = 300.0):
    handle = client.send_plan(plan_goal, feedback)
    assert handle.accepted
    return client.plan_result(handle, timeout=wait)
