"""First use on a cold d' cache (issue 14, points 1, 2, 5): tables are prepared in the background,
never thrown away when a goal ends, reported in feedback and results; every build process belongs
to the node and dies with it; bad cached tables are rebuilt, an unwritable cache is survived.

Every node here runs in its own process with its cache in a fresh temporary folder
(``MSV_PLANNER_CACHE``) and the coarse grid (tables in seconds).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
from action_msgs.msg import GoalStatus

from msv_planner.planning import TableGrid, planning_metric
from msv_planner.planning.estimators import load_table, table_path
from msv_planner.ros.client import PlannerClient
from msv_planner.ros.process import NodeProcess
from msv_planner.systems import load_system
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes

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


def test_a_timed_out_goal_leaves_its_build_running_and_a_later_goal_uses_it(ros_context, tmp_path):
    process = node_in(tmp_path, COARSE | {"planner.prepare_tables": False})
    try:
        with connect(process, "first_use_client") as client:
            feedback = []
            status, result = send_and_wait(client, goal(0.5), feedback.append)
            # the build takes longer than 0.5 s (a fresh process, then the solves)
            assert status == GoalStatus.STATUS_ABORTED
            assert result.error_code == ErrorCodes.TIMED_OUT, result.message
            assert "preparing d' table for arrowhead" in result.message
            assert "goes on in the background" in result.message
            messages = [f.message for f in feedback]
            assert messages and all("d' table for arrowhead" in m for m in messages), messages
            # a later goal waits for the same build (never restarted) and plans
            progress = []
            status, result = send_and_wait(client, goal(120.0), progress.append)
            assert status == GoalStatus.STATUS_SUCCEEDED, result.message
            assert result.success
            shown = [f.message for f in progress if "%" in f.message]
            print("progress messages:", shown[:3], "...", shown[-1:] if shown else "")
            # a third goal finds it in memory: no waiting at all
            later = []
            status, result = send_and_wait(client, goal(60.0, seed=1), later.append)
            assert status == GoalStatus.STATUS_SUCCEEDED, result.message
            assert not any("table" in f.message for f in later)
    finally:
        code = process.stop()
    log = process.output()
    assert code == 0, log
    assert log.count("preparing d' table for arrowhead (grid coarse)") == 1, log


def test_a_cancelled_goal_does_not_stop_the_build(ros_context, tmp_path):
    process = node_in(tmp_path, COARSE | {"planner.prepare_tables": False})
    try:
        with connect(process, "cancel_build_client") as client:
            waiting = threading.Event()
            handle = client.send_plan(
                goal(120.0, model="double_pendulum", start=[0.0, 0.0], goal=[2.0, -1.0]),
                lambda f: waiting.set() if "d' table" in f.message else None,
            )
            assert handle.accepted
            deadline = time.monotonic() + 60
            while not waiting.is_set() and time.monotonic() < deadline:
                client.executor.spin_once(timeout_sec=0.05)
            assert waiting.is_set(), "no 'preparing' feedback"
            result_future = handle.get_result_async()
            sent = time.perf_counter()
            client.cancel(handle)
            response = client.spin_until(result_future, 30.0)
            print(f"cancel latency while waiting for a table: {time.perf_counter() - sent:.3f} s")
            assert response.status == GoalStatus.STATUS_CANCELED
            assert response.result.error_code == ErrorCodes.PREEMPTED
            assert "d' table for double_pendulum" in response.result.message
            status, result = send_and_wait(
                client, goal(120.0, model="double_pendulum", start=[0.0, 0.0], goal=[2.0, -1.0])
            )
            assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    finally:
        code = process.stop()
    log = process.output()
    assert code == 0, log
    assert log.count("preparing d' table for double_pendulum (grid coarse)") == 1, log


def test_tables_are_prepared_at_start_up_for_the_served_models(ros_context, tmp_path):
    cache = tmp_path / "cache"
    process = node_in(tmp_path, COARSE | {"planner.prepare_tables": True}, cache)
    try:
        with connect(process, "prepare_client") as client:
            ready = wait_for(
                lambda: all(f"d' table for {m} ready" in process.output() for m in MODELS[:2]),
                timeout=300,
            )
            assert ready, process.output()
            for model in MODELS[:2]:  # rod too, after them; the cache holds valid tables
                system = load_system(model)
                metric = planning_metric(system, "msv")
                path = table_path(system, metric, TableGrid.coarse(), cache)
                load_table(path, system, metric, TableGrid.coarse())
            feedback = []
            status, result = send_and_wait(client, goal(30.0), feedback.append)
            assert status == GoalStatus.STATUS_SUCCEEDED, result.message
            assert not any("table" in f.message for f in feedback)
    finally:
        code = process.stop()
    assert code == 0, process.output()
    log = process.output()
    assert log.index("d' table for arrowhead ready") < log.index(
        "d' table for double_pendulum ready"
    )


# ----------------------------------------------------------------------------- point 2
@pytest.mark.parametrize("how", ["timeout", "cancel"])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_no_process_started_by_the_node_outlives_it(ros_context, tmp_path, how, sig):
    # the default grid: a build that outlasts the goal and the node
    process = node_in(tmp_path, {"models": ["arrowhead"], "default_model": "arrowhead"})
    pid = process.process.pid
    try:
        with connect(process, "orphan_client") as client:
            if how == "timeout":
                status, result = send_and_wait(client, goal(1.0))
                assert result.error_code == ErrorCodes.TIMED_OUT, result.message
            else:
                handle = client.send_plan(goal(60.0))
                future = handle.get_result_async()
                assert wait_for(lambda: len(descendants(pid)) >= 2, timeout=60)
                client.cancel(handle)
                assert client.spin_until(future, 30.0).result.error_code == ErrorCodes.PREEMPTED
            # the build goes on: its process and its pool workers are the node's descendants
            assert wait_for(lambda: len(descendants(pid)) >= 3, timeout=60), descendants(pid)
            children = descendants(pid)
            assert any("msv_planner.ros.tables" in " ".join(c.cmdline()) for c in children)
    finally:
        process.process.send_signal(sig)
        process.process.wait(timeout=30)
        code = process.stop()
    assert code == 0, process.output()
    assert wait_for(lambda: not alive(children), timeout=10), alive(children)
    assert not alive(children), [p.cmdline() for p in alive(children)]
    assert "Traceback" not in process.output()


def test_a_killed_node_takes_its_build_processes_with_it(ros_context, tmp_path):
    process = node_in(tmp_path, {"models": ["arrowhead"], "default_model": "arrowhead"})
    pid = process.process.pid
    try:
        with connect(process, "kill_client") as client:
            client.send_plan(goal(30.0))
            assert wait_for(lambda: len(descendants(pid)) >= 3, timeout=60), descendants(pid)
            children = descendants(pid)
    finally:
        process.process.kill()  # SIGKILL: no clean-up code runs in the node
        process.stop()
    assert wait_for(lambda: not alive(children), timeout=10), [p.cmdline() for p in alive(children)]


# ----------------------------------------------------------------------------- point 5
def table_in(cache: Path, model: str) -> Path:
    """Where the node looks for ``model``'s coarse table in ``cache``."""
    system = load_system(model)
    return table_path(system, planning_metric(system, "msv"), TableGrid.coarse(), cache)


@pytest.fixture(scope="module")
def built_tables(tmp_path_factory) -> Path:
    """A cache holding good coarse arrowhead and rod tables, built once by the node's builder
    (``python -m msv_planner.ros.tables``) for the damaged-table tests to copy."""
    cache = tmp_path_factory.mktemp("built") / "cache"
    env = {**os.environ, "MSV_PLANNER_CACHE": str(cache)}
    for model in ("arrowhead", "rod"):
        subprocess.run(
            [sys.executable, "-m", "msv_planner.ros.tables", model, "coarse"],
            check=True,
            env=env,
            capture_output=True,
        )
    return cache


@pytest.mark.parametrize("damage", ["truncated", "foreign", "garbage"])
def test_a_bad_cached_table_is_rebuilt_and_logged_once(ros_context, tmp_path, built_tables, damage):
    cache = tmp_path / "cache"
    path = table_in(cache, "arrowhead")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(table_in(built_tables, "arrowhead").read_bytes())
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    elif damage == "foreign":  # a valid table of another model under arrowhead's name
        path.write_bytes(table_in(built_tables, "rod").read_bytes())
    else:
        path.write_text("not a table")
    process = node_in(tmp_path, COARSE | {"planner.prepare_tables": False}, cache)
    try:
        with connect(process, "bad_table_client") as client:
            for seed in (0, 1):  # the second goal uses the rebuilt table
                status, result = send_and_wait(client, goal(120.0, seed=seed))
                assert status == GoalStatus.STATUS_SUCCEEDED, result.message
                assert "Traceback" not in result.message
    finally:
        code = process.stop()
    log = process.output()
    assert code == 0, log
    assert log.count("rebuilding it") == 1, log
    words = {"truncated": "unreadable", "foreign": "built for another", "garbage": "unreadable"}
    assert words[damage] in log
    system = load_system("arrowhead")
    metric = planning_metric(system, "msv")
    load_table(path, system, metric, TableGrid.coarse())  # the file was replaced by a good one


def test_an_unwritable_cache_keeps_tables_in_memory_with_one_warning(ros_context, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("the cache folder cannot be created under a file")
    process = node_in(tmp_path, COARSE | {"planner.prepare_tables": False}, blocker / "cache")
    try:
        with connect(process, "unwritable_client") as client:
            for seed in (0, 1):
                status, result = send_and_wait(client, goal(120.0, seed=seed))
                assert status == GoalStatus.STATUS_SUCCEEDED, result.message
            status, result = send_and_wait(
                client, goal(120.0, model="double_pendulum", start=[0.0, 0.0], goal=[2.0, -1.0])
            )
            assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    finally:
        code = process.stop()
    log = process.output()
    assert code == 0, log
    assert log.count("is not writable") == 1, log
    assert "kept in memory" in log and "Traceback" not in log
