"""Accuracy and speed of the d' estimators used for nearest neighbours (table vs solved geodesics).

Usage::

    python -m msv_planner.experiments.estimator_error --pairs 100 --out results/estimator_error

For each system: the relative error ``|estimate / d' - 1|`` on random pairs (median, 90th
percentile, by distance band; spatial arms also the signed error ``estimate / d' - 1`` by chart
length of the pair), the median nearest-neighbour query time on a 5000-node tree, and how often
the estimated nearest node of a small tree is the true nearest one (all geodesics solved).
The first run builds the tables (minutes; docs/measurements.md) and caches them.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from msv_planner.experiments.fanout import write_rows
from msv_planner.experiments.planning import print_table
from msv_planner.planning import MotionSpace, make_estimator, planning_metric
from msv_planner.planning.estimators import random_pair
from msv_planner.systems import load_system

BANDS = ((0.0, 0.5), (0.5, 2.0), (2.0, np.inf))  # d' bands, m^2


RADII = (0.5, 2.0, 4.0)  # m, SE(2) pairs are drawn within each radius in turn
ARM_LENGTHS = (0.1, 0.3, 1.0, 3.0)  # rad, chart lengths of the spatial-arm pairs, in turn


def spatial_arm_pair(system, rng, length: float) -> tuple[np.ndarray, np.ndarray]:
    """``a`` uniform in [-pi, pi]^n, ``b = a + length * u`` (``u`` a random unit direction)."""
    a = rng.uniform(-np.pi, np.pi, system.nq)
    direction = rng.normal(size=system.nq)
    return a, a + length * direction / np.linalg.norm(direction)


def pair_errors(system, metric, estimator, pairs: int, rng) -> list[dict]:
    """Estimate vs solved d' on random pairs (SE(2): positions within 0.5, 2 or 4 m in turn;
    spatial arms: chart lengths 0.1, 0.3, 1 and 3 rad in turn)."""
    rows = []
    for k in tqdm(range(pairs), desc=f"pairs {system.name}", unit="pair", leave=False):
        if not system.is_rigid_body and not system.planar:
            length = ARM_LENGTHS[k % len(ARM_LENGTHS)]
            a, b = spatial_arm_pair(system, rng, length)
        else:
            length = np.nan
            a, b = random_pair(system, rng, RADII[k % len(RADII)])
        result = metric.geodesic(a, b)
        estimate = float(estimator(a[None], b)[0])
        rows.append(
            {
                "system": system.name,
                "true": result.length,
                "estimate": estimate,
                "relative_error": abs(estimate / result.length - 1) if result.length > 0 else 0.0,
                "signed_error": estimate / result.length - 1 if result.length > 0 else 0.0,
                "chart_length": length,
                "converged": bool(result.success),
                "solve_time_s": result.solve_time,
            }
        )
    return rows


def query_time(space: MotionSpace, nodes: int, queries: int, rng) -> float:
    """Median wall time (s) of one nearest-neighbour query on a tree of ``nodes`` random nodes."""
    index = space.nearest_neighbors()
    for _ in range(nodes):
        index.add(space.sample(rng))
    times = []
    for _ in range(queries):
        q = space.sample(rng)
        started = time.perf_counter()
        index.nearest(q)
        times.append(time.perf_counter() - started)
    return float(np.median(times))


def nearest_agreement(space: MotionSpace, nodes: int, queries: int, rng) -> tuple[float, float]:
    """Fraction of queries whose estimated nearest node is the true nearest, and the median
    relative excess ``d'(chosen) / d'(true nearest) - 1`` (all geodesics solved)."""
    tree = np.array([space.sample(rng) for _ in range(nodes)])
    hits, excess = 0, []
    for _ in tqdm(range(queries), desc="nearest check", unit="query", leave=False):
        q = space.sample(rng)
        chosen = int(np.argmin(space.estimate(tree, q)))
        true = np.array([space.metric.geodesic(n, q).length for n in tree])
        hits += int(chosen == int(np.argmin(true)))
        excess.append(true[chosen] / true.min() - 1)
    return hits / queries, float(np.median(excess))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", default=["arrowhead", "double_pendulum"])
    parser.add_argument("--pairs", type=int, default=100)
    parser.add_argument("--tree", type=int, default=5000, help="nodes of the timing tree")
    parser.add_argument("--queries", type=int, default=200, help="timed queries")
    parser.add_argument("--check-nodes", type=int, default=100, help="nodes of the exact check")
    parser.add_argument("--check-queries", type=int, default=10)
    parser.add_argument("--out", type=Path, default=Path("results/estimator_error"))
    args = parser.parse_args(argv)

    rng = np.random.default_rng(2)
    all_rows, summary = [], []
    for name in args.systems:
        system = load_system(name)
        metric = planning_metric(system, "msv")
        estimator = make_estimator(system, metric)
        planar_body = system.is_rigid_body and system.planar
        box = (np.r_[-5.0, -5.0, -np.pi], np.r_[5.0, 5.0, np.pi]) if planar_body else ()
        space = MotionSpace(system, metric, *box, estimator=estimator)
        rows = pair_errors(system, metric, estimator, args.pairs, rng)
        all_rows += rows
        errors = np.array([r["relative_error"] for r in rows])
        table = getattr(estimator, "table", None)
        info = table.info if table is not None else {}
        true = np.array([r["true"] for r in rows])
        hit_rate, excess = nearest_agreement(space, args.check_nodes, args.check_queries, rng)
        entry = {
            "system": name,
            "pairs": len(rows),
            "median_rel_error": round(float(np.median(errors)), 4),
            "p90_rel_error": round(float(np.quantile(errors, 0.9)), 4),
            "table_solves": info.get("solves", ""),
            "table_build_s": round(info.get("build_time", np.nan), 1),
            "median_solve_ms": round(1e3 * float(np.median([r["solve_time_s"] for r in rows])), 1),
            "nn_query_ms_5000": round(1e3 * query_time(space, args.tree, args.queries, rng), 3),
            "nn_true_nearest_rate": round(hit_rate, 3),
            "nn_median_excess": round(excess, 4),
        }
        for low, high in BANDS:
            band = errors[(true >= low) & (true < high)]
            label = f"p90_err_d{low:g}-{high:g}"
            entry[label] = round(float(np.quantile(band, 0.9)), 4) if len(band) else ""
        lengths = np.array([r["chart_length"] for r in rows])
        for length in np.unique(lengths[np.isfinite(lengths)]):
            signed = np.array([r["signed_error"] for r in rows])[lengths == length]
            entry[f"median_signed_err_{length:g}rad"] = round(float(np.median(signed)), 4)
            entry[f"max_signed_err_{length:g}rad"] = round(float(np.max(signed)), 4)
        summary.append(entry)
    write_rows(args.out / "pairs.csv", all_rows)
    write_rows(args.out / "summary.csv", summary)
    print_table(summary, list(summary[0]))
    print(f"wrote {args.out}/pairs.csv, summary.csv")


if __name__ == "__main__":
    main()
