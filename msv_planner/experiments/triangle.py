"""Triangle-inequality rate of d' over random triplets (section III-B of the paper).

For each triplet ``(a, b, c)`` of uniform random configurations it checks
``d'(a, c) <= d'(a, b) + d'(b, c)`` (up to a relative tolerance of 1e-6); a violation means the solver
over-estimated one distance (missed the global geodesic). Triplet ``i`` of a system is drawn from
``default_rng([seed, i])``, so runs are reproducible and resumable: a run records its settings
(seed, M, family, ``--consistent``, ``--polish``) in ``run.json`` (pools in ``pool.json``) and
refuses to resume a folder made with others.

    python -m msv_planner.experiments.triangle --out results/triangle --triplets 2000

Writes ``triplets.csv`` (one row per triplet, appended as results come), ``rates.csv`` and
``rates.png`` (rates beside the paper's).

``--family translations`` draws a structured family instead (free planar bodies only): chains of
two pure translations with no change of heading, ``b = a + D1 e``, ``c = b + D2 e'`` along body axes
``e, e'`` (x or y, either sign), ``D1, D2`` in [0.1, 0.8] m, where the straight slide is a local
minimum and the true geodesic turns the body (a family that broke the triangle inequality before
the structured guesses; README, Geodesics).

    python -m msv_planner.experiments.triangle --family translations --systems rod arrowhead bracket

``--polish`` sets the metric's option of that name (each d' the least action of an M-step path);
``--consistent`` solves the two legs with M/2 steps: at a fixed M the exact action of a discrete
geodesic is above d' by a discretisation error (O(h^1.5) for arms), and the two legs together have
2M steps, so a fixed-M check can fail by that error without any missed optimum; with M/2-step legs
their concatenation is an M-step path from ``a`` to ``c``; with ``--polish`` as well, a violation
means the solver missed the optimum of the M-step problem (without it, d'(a, c) is the action of
the equally spaced energy minimiser, and an unequally spaced concatenation can be lower by
hundredths of a per cent).

``--pool N`` instead draws N configurations once, solves the N(N-1)/2 geodesics between them
(``pairs.csv``) and checks every triplet ``i < j < k`` of the pool, all three of its inequalities:
C(N, 3) triplets for N(N-1)/2 solves instead of 3 per triplet. The triplets share configurations, so
they are not independent draws; this is for systems whose geodesics are slow (UR5: N = 16 gives 560
triplets from 120 solves). Written to ``pool_rates.csv``.

    python -m msv_planner.experiments.triangle --systems ur5 --pool 16 --out results/triangle_pool
"""

from __future__ import annotations

import argparse

import numpy as np

from msv_planner.experiments.fanout import (
    add_cluster_arguments,
    dask_client,
    read_rows,
    run_resumable,
    write_rows,
)

PAPER_RATES = {
    "rod": 97.1,
    "arrowhead": 98.2,
    "bracket": 96.7,
    "double_pendulum": 91.2,
    "triple_pendulum": 87.2,
}
COLUMNS = ("system", "index", "d_ab", "d_bc", "d_ac", "holds", "converged", "seconds")
PAIR_COLUMNS = ("system", "i", "j", "distance", "converged", "seconds")
TOLERANCE = 1e-6
POOL_STREAM = 7  # separates the pool's random stream from the independent triplets'


def sampling_box(system) -> tuple[np.ndarray, np.ndarray]:
    """Where random configurations are drawn: angles (circular or bounded revolute joints) in
    ``[-pi, pi]`` within their limits, positions in ``[-1, 1]`` m."""
    angle = system.circular | (np.isfinite(system.lower) & (not system.is_rigid_body))
    lower = np.where(angle, np.maximum(system.lower, -np.pi), -1.0)
    upper = np.where(angle, np.minimum(system.upper, np.pi), 1.0)
    return lower, upper


def triplet(system, seed: int, index: int, family: str = "random") -> list[np.ndarray]:
    """The ``index``-th triplet of configurations of a system (``family``: see the module)."""
    rng = np.random.default_rng([seed, index])
    if family == "random":
        return [system.random_configuration(rng, *sampling_box(system)) for _ in range(3)]
    if family != "translations" or not (system.is_rigid_body and system.planar):
        raise ValueError(f"family {family!r} needs a free planar body, not {system.name!r}")
    a = system.random_configuration(rng, [-1.0, -1.0, -np.pi], [1.0, 1.0, np.pi])
    rotation = np.array([[np.cos(a[2]), -np.sin(a[2])], [np.sin(a[2]), np.cos(a[2])]])
    points = [a]
    for _ in range(2):
        axis = np.zeros(2)
        axis[rng.integers(2)] = rng.choice([-1.0, 1.0]) * rng.uniform(0.1, 0.8)
        points.append(np.r_[points[-1][:2] + rotation @ axis, a[2]])
    return points


def pool_configuration(system, seed: int, index: int) -> np.ndarray:
    """The ``index``-th configuration of a system's pool (same box as :func:`triplet`)."""
    rng = np.random.default_rng([seed, POOL_STREAM, index])
    return system.random_configuration(rng, *sampling_box(system))


def solve_pairs(
    name: str, seed: int, pairs: list[tuple[int, int]], steps: int, polish: bool = False
) -> list[dict]:
    """Worker task: d' between pool configurations ``i < j`` for each pair."""
    import time

    from msv_planner.metric import make_metric
    from msv_planner.systems import load_system

    system = load_system(name)
    metric = make_metric(system, "msv", steps=steps, polish=polish)
    rows = []
    for i, j in pairs:
        started = time.perf_counter()
        result = metric.geodesic(
            pool_configuration(system, seed, i), pool_configuration(system, seed, j)
        )
        rows.append(
            {
                "system": name,
                "i": str(i),
                "j": str(j),
                "distance": result.length,
                "converged": int(result.success),
                "seconds": time.perf_counter() - started,
            }
        )
    return rows


def pool_triplets(rows: list[dict], size: int) -> tuple[int, int, list[tuple[int, int, int]]]:
    """``(triplets, holding, violated)`` over all ``i < j < k`` of a pool of ``size``.

    A triplet holds when each of its three distances is at most the sum of the other two (up to
    :data:`TOLERANCE`); triplets with a missing pair are skipped.
    """
    d = np.full((size, size), np.nan)
    for row in rows:
        i, j = int(row["i"]), int(row["j"])
        d[i, j] = d[j, i] = float(row["distance"])
    triplets, violated = 0, []
    for i in range(size):
        for j in range(i + 1, size):
            for k in range(j + 1, size):
                sides = np.array([d[i, j], d[j, k], d[i, k]])
                if np.isnan(sides).any():
                    continue
                triplets += 1
                if np.any(sides > (sides.sum() - sides) * (1 + TOLERANCE)):
                    violated.append((i, j, k))
    return triplets, triplets - len(violated), violated


def summarise_pool(out, systems: list[str], size: int) -> list[dict]:
    """Pool rates per system from ``pairs.csv``; writes ``pool_rates.csv``."""

    rows = read_rows(out / "pairs.csv")
    if not any(r["system"] in systems for r in rows):
        raise SystemExit(f"{out}/pairs.csv has no pairs of {systems}")
    table = []
    for name in systems:
        mine = [r for r in rows if r["system"] == name and int(r["j"]) < size]
        if not mine:
            continue
        triplets, holding, violated = pool_triplets(mine, size)
        table.append(
            {
                "system": name,
                "pool": size,
                "pairs": len(mine),
                "triplets": triplets,
                "rate_percent": round(100 * holding / max(triplets, 1), 2),
                "violated": " ".join(f"{i}-{j}-{k}" for i, j, k in violated),
                "not_converged": sum(1 - int(r["converged"]) for r in mine),
                "median_seconds_per_geodesic": round(
                    float(np.median([float(r["seconds"]) for r in mine])), 3
                ),
            }
        )
    write_rows(out / "pool_rates.csv", table)
    return table


def check_triplets(
    name: str,
    seed: int,
    indices: list[int],
    steps: int,
    family: str = "random",
    consistent: bool = False,
    polish: bool = False,
) -> list[dict]:
    """Worker task: solve the three geodesics of each triplet and report whether d' is triangular
    (``polish``: the metric's option of that name)."""
    import time

    from msv_planner.metric import make_metric
    from msv_planner.systems import load_system

    system = load_system(name)
    metric = make_metric(system, "msv", steps=steps, polish=polish)
    rows = []
    for index in indices:
        started = time.perf_counter()
        a, b, c = triplet(system, seed, index, family)
        if consistent:  # legs of M/2 steps: together an M-step path from a to c
            results = metric.geodesics(np.array([a, b]), np.array([b, c]), steps=steps // 2)
            results += metric.geodesics(a[None], c[None], steps=steps)
        else:
            results = metric.geodesics(np.array([a, b, a]), np.array([b, c, c]))
        d_ab, d_bc, d_ac = (r.length for r in results)
        rows.append(
            {
                "system": name,
                "index": str(index),
                "d_ab": d_ab,
                "d_bc": d_bc,
                "d_ac": d_ac,
                "holds": int(d_ac <= (d_ab + d_bc) * (1 + TOLERANCE)),
                "converged": int(all(r.success for r in results)),
                "seconds": time.perf_counter() - started,
            }
        )
    return rows


def summarise(out, systems: list[str]) -> list[dict]:
    """Rates per system from ``triplets.csv``; writes ``rates.csv`` and ``rates.png``."""

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_rows(out / "triplets.csv")
    table = []
    for name in systems:
        mine = [r for r in rows if r["system"] == name]
        if not mine:
            continue
        holds = np.array([int(r["holds"]) for r in mine])
        table.append(
            {
                "system": name,
                "triplets": len(mine),
                "rate_percent": round(100 * holds.mean(), 2),
                "paper_percent": PAPER_RATES.get(name, float("nan")),
                "not_converged": sum(1 - int(r["converged"]) for r in mine),
                "median_seconds_per_triplet": round(
                    float(np.median([float(r["seconds"]) for r in mine])), 3
                ),
            }
        )
    write_rows(out / "rates.csv", table)
    figure, axes = plt.subplots(figsize=(7, 3.5))
    x = np.arange(len(table))
    axes.bar(x - 0.2, [t["paper_percent"] for t in table], 0.4, label="paper")
    axes.bar(x + 0.2, [t["rate_percent"] for t in table], 0.4, label="msv_planner")
    axes.set_xticks(x, [t["system"] for t in table])
    axes.set_ylim(80, 100.5)
    axes.set_ylabel("triangle inequality holds (%)")
    axes.legend(loc="lower left")
    figure.tight_layout()
    figure.savefig(out / "rates.png", dpi=120)
    plt.close(figure)
    return table


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_cluster_arguments(parser)
    parser.add_argument("--systems", nargs="+", default=list(PAPER_RATES))
    parser.add_argument("--triplets", type=int, default=200, help="triplets per system")
    parser.add_argument("--steps", type=int, default=20, help="shooting steps M")
    parser.add_argument("--chunk", type=int, default=10, help="triplets per task")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--pool", type=int, default=0, help="check all triplets of a pool of this many (0: off)"
    )
    parser.add_argument("--family", choices=("random", "translations"), default="random")
    parser.add_argument(
        "--consistent",
        action="store_true",
        help="solve d'(a, b) and d'(b, c) with M/2 steps: their concatenation is an M-step path "
        "from a to c, so d'(a, c) at M can only exceed their sum by missing its optimum",
    )
    parser.add_argument(
        "--polish",
        action="store_true",
        help="the metric's polish option: each d' the least action of an M-step path, not the "
        "action of the equally spaced energy minimiser (with --consistent: an exact check at M)",
    )
    args = parser.parse_args(argv)
    if args.pool:
        run_pool(args)
        return
    settings = ("seed", "steps", "family", "consistent", "polish")
    check_settings(args.out, {k: getattr(args, k) for k in settings}, "run.json", "triplets.csv")
    tasks = [
        (
            (name, str(i)),
            (
                name,
                args.seed,
                list(range(i, min(i + args.chunk, args.triplets))),
                args.steps,
                args.family,
                args.consistent,
                args.polish,
            ),
        )
        for name in args.systems
        for i in range(0, args.triplets, args.chunk)
    ]
    with dask_client(args.scheduler, args.workers) as client:
        run_resumable(
            client,
            check_triplets,
            tasks,
            args.out / "triplets.csv",
            COLUMNS,
            ("system", "index"),
            "triplet chunks",
        )
    for row in summarise(args.out, args.systems):
        print(
            f"{row['system']:16s} {row['triplets']:6d} triplets  {row['rate_percent']:6.2f} %  "
            f"(paper {row['paper_percent']} %)  not converged: {row['not_converged']}"
        )


def check_settings(out, settings: dict, record: str = "pool.json", rows: str = "pairs.csv") -> None:
    """Record a run's settings in ``out/record``; refuse to resume rows (``out/rows``) made with
    other settings or with none recorded (they would silently mix two experiments)."""
    import json

    path = out / record
    if path.exists():
        recorded = json.loads(path.read_text())
        if recorded != settings:
            raise SystemExit(
                f"{out} holds results made with {recorded}, not {settings}: use another --out"
            )
        return
    if (out / rows).exists():
        raise SystemExit(f"{out}/{rows} has no {record} (settings unknown): use another --out")
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(settings))


def run_pool(args: argparse.Namespace) -> None:
    """``--pool``: solve the pool's pairs (resumable), then rate all its triplets."""
    if args.pool < 3:
        raise SystemExit(f"--pool needs at least 3 configurations, got {args.pool}")
    check_settings(args.out, {"seed": args.seed, "steps": args.steps, "polish": args.polish})
    pairs = [(i, j) for j in range(args.pool) for i in range(j)]  # pool can grow on resume
    tasks = [
        ((name, str(i), str(j)), (name, args.seed, [(i, j)], args.steps, args.polish))
        for name in args.systems
        for i, j in pairs
    ]
    with dask_client(args.scheduler, args.workers) as client:
        run_resumable(
            client,
            solve_pairs,
            tasks,
            args.out / "pairs.csv",
            PAIR_COLUMNS,
            ("system", "i", "j"),
            "pool pairs",
        )
    for row in summarise_pool(args.out, args.systems, args.pool):
        print(
            f"{row['system']:16s} pool {row['pool']}: {row['triplets']} triplets "
            f"({row['pairs']} geodesics)  {row['rate_percent']:6.2f} % hold  "
            f"not converged: {row['not_converged']}  violated: {row['violated'] or '-'}"
        )


if __name__ == "__main__":
    main()
