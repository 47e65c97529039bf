"""First use on a damaged or unwritable d' cache (issue 14, point 5): a bad cached table is
rebuilt and logged once, an unwritable cache keeps tables in memory with one warning.

Every node here runs in its own process with its cache in a fresh temporary folder
(``MSV_PLANNER_CACHE``) and the coarse grid (tables in seconds). Split from test_first_use.py so
that the test workers can run the two halves side by side.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from action_msgs.msg import GoalStatus
from first_use import COARSE, connect, goal, node_in, send_and_wait

from msv_planner.planning import TableGrid, planning_metric
from msv_planner.planning.estimators import load_table, table_path
from msv_planner.systems import load_system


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
