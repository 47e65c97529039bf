"""Shared plumbing of the experiments: Dask fan-out, resumable CSV output, progress bars.

One code path: a ``distributed.LocalCluster`` by default, or an existing cluster when a scheduler
address is given. Rows are appended to the CSV as tasks complete, so an interrupted run resumes
where it stopped (tasks whose key is already in the CSV are not submitted again).
"""

from __future__ import annotations

import argparse
import csv
from collections.abc import Callable, Iterable, Sequence
from contextlib import contextmanager
from pathlib import Path

from tqdm import tqdm


def add_cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """``--out``, ``--scheduler`` and ``--workers`` for every experiment command."""
    parser.add_argument("--out", type=Path, required=True, help="folder for the CSV and PNG files")
    parser.add_argument(
        "--scheduler", default=None, help="address of an existing Dask scheduler (tcp://host:port)"
    )
    parser.add_argument("--workers", type=int, default=2, help="local cluster size (processes)")


@contextmanager
def dask_client(scheduler: str | None = None, workers: int = 2):
    """A Dask client on the given scheduler, or on a local cluster of single-threaded processes."""
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    with (
        LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def done_keys(path: Path, key_columns: Sequence[str]) -> set[tuple[str, ...]]:
    """Keys of the rows already in a CSV (empty when the file does not exist)."""
    if not path.exists():
        return set()
    with path.open(newline="") as handle:
        return {tuple(row[c] for c in key_columns) for row in csv.DictReader(handle)}


def run_resumable(
    client,
    function: Callable[..., list[dict]],
    tasks: Iterable[tuple[tuple[str, ...], tuple]],
    path: Path,
    columns: Sequence[str],
    key_columns: Sequence[str],
    description: str,
) -> None:
    """Submit ``function(*args)`` for each ``(key, args)`` not yet in ``path``; append rows as they come.

    ``key`` must equal the values of ``key_columns`` (as strings) of the rows the task returns.
    """
    from distributed import as_completed

    tasks = list(tasks)
    done = done_keys(path, key_columns)
    todo = [(key, args) for key, args in tasks if key not in done]
    path.parent.mkdir(parents=True, exist_ok=True)
    new_file = not path.exists()
    with path.open("a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns))
        if new_file:
            writer.writeheader()
        futures = [client.submit(function, *args, pure=False) for _, args in todo]
        with tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc=description) as bar:
            for future in as_completed(futures):
                for row in future.result():
                    writer.writerow(row)
                handle.flush()
                bar.update(1)


def read_rows(path: Path) -> list[dict[str, str]]:
    """All rows of a CSV file."""
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def write_rows(path: Path, rows: Sequence[dict]) -> None:
    """Write dict rows (the first row's keys as header) to a CSV file (its folder made if needed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
