"""Latency of the node's ``compute_distance`` under concurrent clients (p50 / p99).

Usage::

    python -m msv_planner.experiments.bench_node                      # 8 clients x 100 calls
    python -m msv_planner.experiments.bench_node --metric msv --calls 20

Starts the node in its own process (isolated DDS domain, localhost, UDP), then ``--clients``
client *processes*, each with its own node, which wait at a barrier and send ``--calls`` distance
requests back to back (random rod configurations). Prints the per-call round-trip latency
percentiles, the server-side compute time and the throughput, per metric.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import random
import sys
import time

import numpy as np


def _client(index: int, metric: str, model: str, calls: int, barrier, queue) -> None:
    """One client process: ``calls`` distance requests; puts (latencies, compute times, fails)."""
    import rclpy

    from msv_planner.ros.client import PlannerClient

    rclpy.init()
    rng = np.random.default_rng(index)
    latencies, computes, failures = [], [], 0
    try:
        with PlannerClient(name=f"bench_client_{index}") as client:
            client.wait_for_server(timeout=60.0)
            barrier.wait(timeout=120)
            for _ in range(calls):
                start, goal = rng.uniform(-2.0, 2.0, size=(2, 3))
                sent = time.perf_counter()
                try:
                    response = client.compute_distance(
                        model=model,
                        metric=metric,
                        start=start.tolist(),
                        goal=goal.tolist(),
                        timeout=120.0,
                    )
                except TimeoutError:
                    failures += 1
                    continue
                latencies.append(time.perf_counter() - sent)
                computes.append(response.compute_time)
                failures += not response.success
    finally:
        rclpy.try_shutdown()
        queue.put((latencies, computes, failures))


def run(metric: str, model: str, clients: int, calls: int) -> dict:
    """Run the clients against the running node; latency statistics (ms)."""
    context = mp.get_context("spawn")
    barrier, queue = context.Barrier(clients), context.Queue()
    procs = [
        context.Process(target=_client, args=(i, metric, model, calls, barrier, queue))
        for i in range(clients)
    ]
    for proc in procs:
        proc.start()
    started = None
    results = []
    for _ in procs:
        results.append(queue.get(timeout=1800))
        started = started or time.perf_counter()
    for proc in procs:
        proc.join(timeout=60)
    latencies = np.concatenate([r[0] for r in results]) * 1e3
    computes = np.concatenate([r[1] for r in results]) * 1e3
    failures = sum(r[2] for r in results)
    total = sum(len(r[0]) for r in results)
    return {
        "metric": metric,
        "calls": total,
        "failures": failures,
        "p50_ms": float(np.percentile(latencies, 50)),
        "p99_ms": float(np.percentile(latencies, 99)),
        "mean_ms": float(latencies.mean()),
        "compute_p50_ms": float(np.percentile(computes, 50)),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--calls", type=int, default=100, help="calls per client")
    parser.add_argument("--model", default="rod")
    parser.add_argument("--metric", nargs="+", default=["riemannian", "msv"])
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(120, 200)))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    from msv_planner.ros.process import NodeProcess

    print(
        f"node: 1 process; {args.clients} client processes x {args.calls} calls, model "
        f"{args.model}, ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}"
    )
    header = f"{'metric':<11} {'calls':>6} {'fail':>5} {'p50 ms':>8} {'p99 ms':>8} {'mean ms':>8}"
    rows = []
    with NodeProcess() as node:
        for metric in args.metric:
            rows.append(run(metric, args.model, args.clients, args.calls))
        code = node.stop()
    print(header + f" {'compute p50 ms':>15}")
    for r in rows:
        print(
            f"{r['metric']:<11} {r['calls']:>6} {r['failures']:>5} {r['p50_ms']:>8.2f} "
            f"{r['p99_ms']:>8.2f} {r['mean_ms']:>8.2f} {r['compute_p50_ms']:>15.2f}"
        )
    return 0 if code == 0 and not any(r["failures"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
