"""The main job end to end: node process, one Plan goal from a client process, PNG, clean stop."""

from __future__ import annotations

import subprocess
import sys


def test_demo_runs(ros_context, tmp_path):
    png = tmp_path / "plan.png"
    command = [
        sys.executable,
        "-m",
        "msv_planner.ros.demo",
        "--metric",
        "riemannian",
        "--grid",
        "coarse",
        "--png",
        str(png),
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "success=True" in done.stdout and "node stopped (exit code 0)" in done.stdout
    assert png.stat().st_size > 10_000


def test_ur5_plan_command_draws_the_node_plan(ros_context, tmp_path):
    command = [
        sys.executable,
        "-m",
        "msv_planner.experiments.ur5_plan",
        "--metrics",
        "msv",
        "--out",
        str(tmp_path),
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "msv: path found" in done.stdout and "node stopped (exit code 0)" in done.stdout
    assert "True" in (tmp_path / "runs.csv").read_text()  # collision_free_5mm
    assert 10_000 < (tmp_path / "figure.png").stat().st_size < 300_000
