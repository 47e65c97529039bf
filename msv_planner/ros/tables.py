"""d' estimator tables for planning, built in a child process so that a build can be cancelled.

The planning layer builds a table of solved geodesics the first time a model is planned for under
the MSV metric (about a minute per model on 2 cores with the default grid) and caches it on disk.
The node must not fork its own multi-threaded DDS process for that, and a plan must stay
cancellable meanwhile, so the build runs as ``python -m msv_planner.ros.tables MODEL GRID``;
the node then loads the cached table.

Usage::

    python -m msv_planner.ros.tables arrowhead default   # pre-build a table (e.g. before a demo)
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable

from msv_planner.planning import TableGrid, make_estimator, planning_metric
from msv_planner.planning.estimators import supports_table, table_path
from msv_planner.systems import KinematicSystem, load_system

GRIDS = {"default": TableGrid, "coarse": TableGrid.coarse}


class BuildCancelled(Exception):  # noqa: N818 - an outcome, not an error
    """The table build was stopped by ``should_stop``."""


def grid(name: str) -> TableGrid:
    """The table grid named ``default`` or ``coarse``."""
    return GRIDS[name]()


def needs_build(system: KinematicSystem, metric_name: str, grid_name: str) -> bool:
    """True when planning ``system`` under ``metric_name`` needs a table not cached yet."""
    if metric_name != "msv" or not supports_table(system):
        return False
    metric = planning_metric(system, metric_name)
    return not table_path(system, metric, grid(grid_name)).is_file()


def build_in_child(
    model_entry: str,
    grid_name: str,
    should_stop: Callable[[], bool],
    poll: float = 0.05,
) -> None:
    """Build and cache the MSV table of a model in a child process; BuildCancelled if stopped."""
    command = [sys.executable, "-m", "msv_planner.ros.tables", model_entry, grid_name]
    child = subprocess.Popen(
        command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )
    while child.poll() is None:
        if should_stop():
            child.kill()
            child.wait()
            raise BuildCancelled(f"table build for {model_entry!r} stopped")
        time.sleep(poll)
    output = child.stdout.read().decode(errors="replace") if child.stdout else ""
    if child.returncode != 0:
        raise RuntimeError(f"table build for {model_entry!r} failed: {output[-2000:]}")


def estimator(system: KinematicSystem, metric, grid_name: str):
    """The planning layer's estimator of ``metric`` on ``system`` (loads a cached table)."""
    return make_estimator(system, metric, grid=grid(grid_name), progress=False)


def main(argv: list[str] | None = None) -> int:
    """``python -m msv_planner.ros.tables MODEL [default|coarse]``: build and cache a table."""
    args = sys.argv[1:] if argv is None else argv
    if not 1 <= len(args) <= 2 or (len(args) == 2 and args[1] not in GRIDS):
        print(__doc__, file=sys.stderr)
        return 2
    system = load_system(args[0])
    grid_name = args[1] if len(args) == 2 else "default"
    started = time.perf_counter()
    metric = planning_metric(system, "msv")
    if not supports_table(system):
        print(f"{system.name}: no table needed (estimates use the chart distance)")
        return 0
    make_estimator(system, metric, grid=grid(grid_name), progress=False)
    path = table_path(system, metric, grid(grid_name))
    print(f"{system.name}: table {path} ready in {time.perf_counter() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
