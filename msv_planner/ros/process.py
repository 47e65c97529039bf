"""Start the node in its own process and stop it: SIGINT, then SIGTERM, then SIGKILL."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

REPO_CONFIG = Path(__file__).resolve().parents[2] / "config"


def default_params_file() -> Path:
    """``config/msv_planner.yaml`` of the source tree, else of the installed share directory."""
    candidate = REPO_CONFIG / "msv_planner.yaml"
    if candidate.is_file():
        return candidate
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("msv_planner")) / "config" / "msv_planner.yaml"


def format_value(value: Any) -> str:
    """A parameter value in the YAML syntax of ``-p name:=value``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, str):
        return repr(value) if value == "" or any(c in value for c in ":,[]{}#") else value
    return repr(value)


def node_command(
    params_file: Path | None = None, overrides: Mapping[str, Any] | None = None
) -> list[str]:
    """The command line of a node process (``python -m msv_planner.ros.node --ros-args ...``)."""
    command = [sys.executable, "-m", "msv_planner.ros.node", "--ros-args"]
    command += ["--params-file", str(params_file or default_params_file())]
    for name, value in (overrides or {}).items():
        command += ["-p", f"{name}:={format_value(value)}"]
    return command


class NodeProcess:
    """The ``msv_planner`` node in a child process, its output in a log file."""

    def __init__(
        self,
        params_file: Path | None = None,
        overrides: Mapping[str, Any] | None = None,
        env: Mapping[str, str] | None = None,
        log_path: Path | None = None,
    ) -> None:
        self.command = node_command(params_file, overrides)
        self.env = {**os.environ, **(env or {})}
        self.env.setdefault("PYTHONUNBUFFERED", "1")
        if log_path is None:
            handle, name = tempfile.mkstemp(prefix="msv_planner_node_", suffix=".log")
            os.close(handle)
            log_path = Path(name)
        self.log_path = Path(log_path)
        self.process: subprocess.Popen | None = None

    def start(self) -> NodeProcess:
        """Start the process (returns at once; wait for its services with a client)."""
        log = self.log_path.open("w")
        self.process = subprocess.Popen(
            self.command,
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=subprocess.STDOUT,
            env=self.env,
            start_new_session=True,  # a terminal's Ctrl-C reaches it only through stop()
        )
        log.close()
        return self

    @property
    def alive(self) -> bool:
        """True while the process runs."""
        return self.process is not None and self.process.poll() is None

    def output(self) -> str:
        """What the process printed so far."""
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""

    def stop(self, sigint_wait: float = 10.0, sigterm_wait: float = 5.0) -> int:
        """Stop with SIGINT, escalating to SIGTERM and SIGKILL; returns the exit code."""
        process = self.process
        if process is None:
            return 0
        for sig, wait in ((signal.SIGINT, sigint_wait), (signal.SIGTERM, sigterm_wait)):
            if process.poll() is not None:
                break
            process.send_signal(sig)
            try:
                process.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
        if process.poll() is None:
            process.kill()
            process.wait(timeout=10)
        return process.returncode

    def __enter__(self) -> NodeProcess:
        return self.start()

    def __exit__(self, *_exc) -> None:
        self.stop()
