"""The commands that start the node in a child process and send it Plan goals from this one:
the main job (``ros.demo``) and ``experiments.ur5_plan``, end to end with a clean stop."""

from __future__ import annotations

import subprocess
import sys


def run_command(module: str, *args: str) -> str:
    """Run ``python -m module args``; its output, once it exited 0 and stopped the node cleanly."""
    done = subprocess.run(
        [sys.executable, "-m", module, *args], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "node ready after" in done.stdout and "node stopped (exit code 0)" in done.stdout
    return done.stdout


def test_demo_runs(ros_context, tmp_path):
    png = tmp_path / "plan.png"
    out = run_command(
        "msv_planner.ros.demo", "--metric", "riemannian", "--grid", "coarse", "--png", str(png)
    )
    assert "success=True" in out
    assert png.stat().st_size > 10_000


def test_ur5_plan_command_draws_the_node_plan(ros_context, tmp_path):
    out = run_command(
        "msv_planner.experiments.ur5_plan", "--metrics", "msv", "--out", str(tmp_path)
    )
    assert "msv: path found" in out
    assert "True" in (tmp_path / "runs.csv").read_text()  # collision_free_5mm
    assert 10_000 < (tmp_path / "figure.png").stat().st_size < 300_000
