"""d' estimator tables for planning: built in owned child processes, in the background, kept.

The planning layer needs a table of solved geodesics to plan a model under the MSV metric (SE(2)
bodies and planar two-joint arms; about a minute per model on 2 cores with the default grid and
today's solver). The node must not fork its own multi-threaded DDS process for that, so a build
runs as ``python -m msv_planner.ros.tables MODEL GRID --out PATH --progress`` and the node loads the
result. :class:`TableBuilds` owns those builds:

- they run one at a time, in the background, queued at start-up for the models the node serves
  (parameter ``planner.prepare_tables``); a goal that needs a table not built yet moves it to the
  front of the queue and waits for it, reporting progress (:meth:`Build.describe`);
- a build is never stopped because the goal waiting for it ended (cancel, time out): later goals
  reuse it; a finished table is kept in memory and in the cache;
- each child runs in its own process group (its pool workers included) and dies with the node
  (``PR_SET_PDEATHSIG``); :meth:`TableBuilds.shutdown` kills the groups still running;
- a cached table is checked on load (:func:`~msv_planner.planning.estimators.load_table`); a bad
  one is rebuilt, logged once; an unwritable cache folder keeps tables in memory for the run, with
  one warning.

Usage::

    python -m msv_planner.ros.tables arrowhead default   # pre-build a table (e.g. before a demo)
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from msv_planner.planning import TableGrid, planning_metric
from msv_planner.planning.estimators import (
    InvalidTable,
    TableEstimator,
    build_table,
    load_table,
    supports_table,
    table_path,
)
from msv_planner.planning.table import cache_dir, die_with_parent
from msv_planner.systems import KinematicSystem, load_system

GRIDS = {"default": TableGrid, "coarse": TableGrid.coarse}
KILL_WAIT = 2.0  # s between SIGTERM and SIGKILL of a build's process group


class BuildCancelled(Exception):  # noqa: N818 - an outcome, not an error
    """The goal waiting for a table stopped waiting (the build goes on)."""


class BuildFailed(RuntimeError):  # noqa: N818 - an outcome reported to the goal
    """A table build failed; the message says why (one line)."""


def grid(name: str) -> TableGrid:
    """The table grid named ``default`` or ``coarse``."""
    return GRIDS[name]()


def needs_table(system: KinematicSystem, metric_name: str) -> bool:
    """True when planning ``system`` under ``metric_name`` uses a d' table."""
    return metric_name == "msv" and supports_table(system)


def needs_build(system: KinematicSystem, metric_name: str, grid_name: str) -> bool:
    """True when planning ``system`` under ``metric_name`` needs a table not validly cached yet."""
    if not needs_table(system, metric_name):
        return False
    metric = planning_metric(system, metric_name)
    path = table_path(system, metric, grid(grid_name))
    try:
        load_table(path, system, metric, grid(grid_name))
    except InvalidTable:
        return True
    return False


@dataclass
class Build:
    """One table: queued, building (with progress), ready (estimator in memory) or failed."""

    model: str
    entry: str
    system: KinematicSystem
    grid_name: str
    state: str = "queued"  # queued | building | ready | failed
    done: int = 0
    total: int = 0
    started: float | None = None
    estimator: TableEstimator | None = None
    error: str = ""
    finished: threading.Event = field(default_factory=threading.Event)

    def describe(self) -> str:
        """``"preparing d' table for arrowhead: 40 % (est. 50 s left)"`` and the like."""
        what = f"d' table for {self.model}"
        if self.state == "ready":
            return f"{what} ready"
        if self.state == "failed":
            return f"{what} failed: {self.error}"
        if self.state == "queued" or not self.total:
            return f"preparing {what}: queued" if self.state == "queued" else f"preparing {what}"
        percent = 100.0 * self.done / self.total
        text = f"preparing {what}: {percent:.0f} %"
        if self.done and self.started is not None:
            left = (time.monotonic() - self.started) * (self.total - self.done) / self.done
            text += f" (est. {left:.0f} s left)"
        return text


class TableBuilds:
    """The node's d' tables: background builds in owned child processes, one at a time.

    Parameters
    ----------
    log : callable ``(level, message)``
        Where warnings and progress go (``level`` is "info" or "warning").
    directory : path, optional
        The cache folder (default :func:`~msv_planner.planning.table.cache_dir`).
    """

    def __init__(
        self, log: Callable[[str, str], None], directory: str | Path | None = None
    ) -> None:
        self.log = log
        self.directory = cache_dir(directory)
        self.builds: dict[tuple[str, str], Build] = {}
        self._queue: list[Build] = []
        self._lock = threading.Condition()
        self._children: dict[int, subprocess.Popen] = {}
        self._stopping = False
        self._private: Path | None = None  # tables kept in memory: their files go here
        self._check_cache()
        self._worker = threading.Thread(target=self._run, name="d' tables", daemon=True)
        self._worker.start()

    # ------------------------------------------------------------------ cache folder
    def _check_cache(self) -> None:
        folder = self.directory / "estimators"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(dir=folder, prefix=".write_test_"):
                pass
        except OSError as error:
            self._private = Path(tempfile.mkdtemp(prefix="msv_planner_tables_"))
            self.log(
                "warning",
                f"d' table cache {folder} is not writable ({error.strerror or error}): tables "
                "are built and kept in memory for this run only",
            )

    def _output_path(self, build: Build) -> Path:
        metric = planning_metric(build.system, "msv")
        path = table_path(build.system, metric, grid(build.grid_name), self.directory)
        return path if self._private is None else self._private / path.name

    # ------------------------------------------------------------------ requests
    def request(
        self, model: str, entry: str, system: KinematicSystem, grid_name: str, urgent: bool = False
    ) -> Build:
        """The build of ``model``'s table on ``grid_name``, queued if new; ``urgent`` moves a
        queued one to the front (a goal waits for it)."""
        key = (model, grid_name)
        with self._lock:
            build = self.builds.get(key)
            if build is None or build.state == "failed" and urgent:
                build = Build(model, entry, system, grid_name)
                self.builds[key] = build
                self._queue.append(build)
            if urgent and build.state == "queued" and build in self._queue:
                self._queue.remove(build)
                if self._load_cached(build):  # a valid cached table: no waiting behind others
                    return build
                self._queue.insert(0, build)
            self._lock.notify_all()
            return build

    def _load_cached(self, build: Build) -> bool:
        """Make ``build`` ready from a valid cached table (a fraction of a second); False if none."""
        metric = planning_metric(build.system, "msv")
        table_grid = grid(build.grid_name)
        cached = table_path(build.system, metric, table_grid, self.directory)
        if not cached.is_file():
            return False
        try:
            table = load_table(cached, build.system, metric, table_grid)
        except InvalidTable:
            return False  # the worker logs it and rebuilds
        build.estimator = TableEstimator(build.system, table)
        build.state = "ready"
        build.finished.set()
        self.log("info", f"d' table for {build.model} loaded from {cached}")
        return True

    def wait(
        self,
        build: Build,
        should_stop: Callable[[], bool],
        report: Callable[[str], None],
        period: float = 0.5,
    ) -> TableEstimator:
        """Block until ``build`` is ready and return its estimator, calling ``report(text)``
        every ``period`` s; BuildCancelled when ``should_stop()`` (the build goes on),
        BuildFailed when the build failed."""
        last = 0.0
        while not build.finished.wait(timeout=0.05):
            if should_stop():
                raise BuildCancelled(build.describe())
            if time.monotonic() - last >= period:
                report(build.describe())
                last = time.monotonic()
        if build.state != "ready" or build.estimator is None:
            raise BuildFailed(build.describe())
        return build.estimator

    # ------------------------------------------------------------------ the worker
    def _run(self) -> None:
        while True:
            with self._lock:
                while not self._queue and not self._stopping:
                    self._lock.wait()
                if self._stopping:
                    return
                build = self._queue.pop(0)
                build.state, build.started = "building", time.monotonic()
            try:
                build.estimator = self._prepare(build)
                build.state = "ready"
            except Exception as error:  # noqa: BLE001 - a failed build is reported, not raised
                build.state = "failed"
                build.error = " ".join(str(error).split())[-500:] or type(error).__name__
                if not self._stopping:
                    self.log("warning", build.describe())
            finally:
                build.finished.set()

    def _prepare(self, build: Build) -> TableEstimator:
        metric = planning_metric(build.system, "msv")
        table_grid = grid(build.grid_name)
        cached = table_path(build.system, metric, table_grid, self.directory)
        if cached.is_file():
            try:
                table = load_table(cached, build.system, metric, table_grid)
                self.log("info", f"d' table for {build.model} loaded from {cached}")
                return TableEstimator(build.system, table)
            except InvalidTable as error:
                self.log("warning", f"d' table for {build.model}: {error}; rebuilding it")
        out = self._output_path(build)
        started = time.monotonic()
        self.log("info", f"preparing d' table for {build.model} (grid {build.grid_name})")
        self._build_in_child(build, out)
        table = load_table(out, build.system, metric, table_grid)
        if self._private is not None:
            out.unlink(missing_ok=True)  # kept in memory only
        self.log("info", f"d' table for {build.model} ready in {time.monotonic() - started:.1f} s")
        return TableEstimator(build.system, table)

    def _build_in_child(self, build: Build, out: Path) -> None:
        command = [sys.executable, "-m", "msv_planner.ros.tables", build.entry, build.grid_name]
        command += ["--out", str(out), "--progress"]
        with self._lock:
            if self._stopping:
                raise BuildFailed("node shutting down")
            child = subprocess.Popen(
                command,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                start_new_session=True,  # its own process group: its pool workers die with it
                text=True,
            )
            self._children[child.pid] = child
        tail: list[str] = []
        try:
            for line in child.stdout:
                words = line.split()
                if len(words) == 3 and words[0] == "progress":
                    build.done, build.total = int(words[1]), int(words[2])
                else:
                    tail = (tail + [line.strip()])[-5:]
            child.wait()
        finally:
            with self._lock:
                self._children.pop(child.pid, None)
        if child.returncode != 0:
            last = next((t for t in reversed(tail) if t), f"exit code {child.returncode}")
            raise BuildFailed(f"the build process failed: {last}")

    # ------------------------------------------------------------------ shutdown
    def shutdown(self) -> None:
        """Stop the worker and kill every build process group still running (then wait)."""
        with self._lock:
            self._stopping = True
            children = list(self._children.values())
            for build in self._queue:
                build.state, build.error = "failed", "node shutting down"
                build.finished.set()
            self._queue.clear()
            self._lock.notify_all()
        for child in children:
            _signal_group(child, signal.SIGTERM)
        deadline = time.monotonic() + KILL_WAIT
        for child in children:
            with contextlib.suppress(subprocess.TimeoutExpired):
                child.wait(timeout=max(deadline - time.monotonic(), 0.01))
            _signal_group(child, signal.SIGKILL)  # the workers too, even if the leader exited
            with contextlib.suppress(subprocess.TimeoutExpired):
                child.wait(timeout=KILL_WAIT)
        self._worker.join(timeout=KILL_WAIT)
        if self._private is not None:
            shutil.rmtree(self._private, ignore_errors=True)

    @property
    def child_pids(self) -> list[int]:
        """Pids of the build processes running now (their process group ids)."""
        with self._lock:
            return list(self._children)


def _signal_group(child: subprocess.Popen, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(child.pid, sig)


# --------------------------------------------------------------------------- the child
def main(argv: list[str] | None = None) -> int:
    """``python -m msv_planner.ros.tables MODEL [default|coarse] [--out PATH] [--progress]``."""
    parser = argparse.ArgumentParser(
        prog="python -m msv_planner.ros.tables", description="Build and cache a d' table."
    )
    parser.add_argument("model", help="built-in model name or URDF path")
    parser.add_argument("grid", nargs="?", default="default", choices=sorted(GRIDS))
    parser.add_argument("--out", help="write the table here (default: the cache folder)")
    parser.add_argument("--progress", action="store_true", help="print 'progress DONE TOTAL'")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    die_with_parent()  # a build started by the node never outlives it
    try:
        system = load_system(args.model)
    except (ValueError, OSError, RuntimeError) as error:
        print(f"cannot load {args.model!r}: {error}")
        return 2
    if not supports_table(system):
        print(f"{system.name}: no table needed (estimates use the chart distance)")
        return 0
    started = time.perf_counter()
    metric = planning_metric(system, "msv")
    table_grid = grid(args.grid)
    path = Path(args.out) if args.out else table_path(system, metric, table_grid)

    def progress(done: int, total: int) -> None:
        print(f"progress {done} {total}", flush=True)

    table = build_table(
        system,
        metric,
        table_grid,
        progress=not args.progress,
        on_progress=progress if args.progress else None,
    )
    table.save(path)
    print(f"{system.name}: table {path} ready in {time.perf_counter() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
