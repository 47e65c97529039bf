"""First use on a cold d' cache (issue 14, points 1, 2): tables are prepared in the background,
never thrown away when a goal ends, reported in feedback and results; every build process belongs
to the node and dies with it (point 5, damaged and unwritable caches: test_first_use_cache.py).

Every node here runs in its own process with its cache in a fresh temporary folder
(``MSV_PLANNER_CACHE``) and the coarse grid (tables in seconds).
"""

from __future__ import annotations

import signal
import threading
import time

import pytest
from action_msgs.msg import GoalStatus
from first_use import (  # noqa: E402  (test/ros is on the path: pytest's prepend mode)
    COARSE,
    MODELS,
    alive,
    connect,
    descendants,
    goal,
    node_in,
    send_and_wait,
    wait_for,
)

from msv_planner.planning import TableGrid, planning_metric
from msv_planner.planning.estimators import load_table, table_path
from msv_planner.systems import load_system
from msv_planner_msgs.msg import ErrorCodes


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
