"""Load: 8 concurrent clients (own nodes, own executors) x 100 distance calls, no failure (20 calls
each in the default suite, the full 100 in the slow one)."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from msv_planner.metric import make_metric
from msv_planner.ros.client import PlannerClient
from msv_planner.systems import load_system

CLIENTS, CALLS = 8, 100


def run_clients(metric: str, calls: int) -> tuple[list, list[BaseException]]:
    """Each client sends ``calls`` requests; returns ((start, goal, response) list, errors)."""
    results: list = []
    errors: list[BaseException] = []
    lock = threading.Lock()
    barrier = threading.Barrier(CLIENTS)

    def worker(index: int) -> None:
        rng = np.random.default_rng(index)
        try:
            with PlannerClient(name=f"load_client_{index}") as client:
                client.wait_for_server()
                barrier.wait(timeout=60)
                for _ in range(calls):
                    start, goal = rng.uniform(-2, 2, size=(2, 3))
                    response = client.compute_distance(
                        model="rod",
                        metric=metric,
                        start=start.tolist(),
                        goal=goal.tolist(),
                        timeout=120.0,
                    )
                    with lock:
                        results.append((start, goal, response))
        except BaseException as error:  # noqa: BLE001 - reported by the test
            with lock:
                errors.append(error)

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(CLIENTS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=600)
    return results, errors


def check(results, errors, metric: str, calls: int) -> None:
    assert not errors, errors
    assert len(results) == CLIENTS * calls
    failures = [r.message for _, _, r in results if not r.success]
    assert not failures, failures[:5]
    core = make_metric(load_system("rod"), metric, steps=20)
    for start, goal, response in results[:: max(1, len(results) // 50)]:
        assert response.distance == pytest.approx(core.dist(start, goal), rel=1e-9)


@pytest.mark.parametrize("calls", [20, pytest.param(CALLS, marks=pytest.mark.slow)])
def test_eight_clients_hundred_calls_each(client, calls):
    results, errors = run_clients("riemannian", calls)
    check(results, errors, "riemannian", calls)


@pytest.mark.slow
def test_eight_clients_swept_volume(client):
    results, errors = run_clients("msv", 10)
    assert not errors, errors
    assert all(r.success for _, _, r in results)
