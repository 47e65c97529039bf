"""The least swept area of a planar 2-joint arm scene by an exhaustive grid search.

A reference for the planners of issue 17 (how low can a path on this scene sweep?), exact up to
the grid: the configuration space of a 2-joint arm is a torus, so a ``G x G`` grid over it with
16 neighbours per vertex (king and knight moves, wrapping around) covers it. Each edge costs the
swept area of its straight joint segment (``step_swept_volumes``, the action with the arm's
4-point Gauss rule), Dijkstra finds the cheapest grid path from start to goal (both joined to the
grid vertices around them), and the path's edges are then checked with the scene's own checker
(lazily, as lazy PRM does: an invalid edge is dropped and the search repeated). The path is
finally shortcut along the metric's own edges by the planners' simplifier. The result is a valid
path, so its swept area bounds the scene's optimum from above; a 16-neighbour grid path is at most
a few per cent longer than the best path in its homotopy class, and the shortcut removes most of
that.

    python -m msv_planner.experiments.grid_optimum --scene arm_cluttered --grid 180
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from msv_planner.metric import path_swept_volume
from msv_planner.metric.action import step_swept_volumes
from msv_planner.planning import PlanQuery, PlanReport, PlanStatus, load_scene
from msv_planner.planning.rrt import join_motions
from msv_planner.planning.simplify import PathSimplifier

MOVES = [(a, b) for a in range(-2, 3) for b in range(-2, 3) if (a, b) != (0, 0)]
MOVES = [m for m in MOVES if abs(m[0]) + abs(m[1]) <= 3 and not (abs(m[0]) == 2 == abs(m[1]))]
MOVES = [m for m in MOVES if np.gcd(*m) == 1]  # king and knight moves: 16 directions
SAMPLES = 4  # interior checks per edge in the search (the final path is checked in full)


def _edge_costs(system, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Swept area of each straight joint segment ``a[i] -> b[i]`` (m^2)."""
    rows = np.stack([a, b], axis=1).reshape(-1, a.shape[1])
    return step_swept_volumes(system, rows)[::2]


def grid_path(scene, grid: int) -> tuple[list[np.ndarray] | None, dict]:
    """The cheapest valid grid path of ``scene`` (its straight joint segments) and statistics."""
    system, checker = scene.system, scene.checker()
    if system.nv != 2 or not np.all(system.circular):
        raise ValueError(
            f"grid_optimum needs a 2-joint arm with circular joints, not {system.name!r}"
        )
    angles = -np.pi + 2 * np.pi * np.arange(grid) / grid
    step = 2 * np.pi / grid
    ij = np.stack(np.meshgrid(np.arange(grid), np.arange(grid), indexing="ij"), -1).reshape(-1, 2)
    vertices = angles[ij]
    free = checker.valid_many(vertices)
    n = len(vertices)
    start_id, goal_id = n, n + 1
    sources, targets, a_rows, b_rows = [], [], [], []
    for di, dj in MOVES:
        other = ((ij[:, 0] + di) % grid) * grid + (ij[:, 1] + dj) % grid
        keep = free & free[other]
        sources.append(np.flatnonzero(keep))
        targets.append(other[keep])
        a_rows.append(vertices[keep])
        b_rows.append(vertices[keep] + step * np.array([di, dj]))
    for end, end_id in ((scene.start, start_id), (scene.goal, goal_id)):
        near = np.round((np.asarray(end) + np.pi) / step).astype(int)
        for di in range(-2, 3):
            for dj in range(-2, 3):
                k = ((near[0] + di) % grid) * grid + (near[1] + dj) % grid
                if not free[k]:
                    continue
                offset = 2 * np.pi * np.round((np.asarray(end) - vertices[k]) / (2 * np.pi))
                sources.append(np.array([end_id]))
                targets.append(np.array([k]))
                a_rows.append(np.asarray(end, dtype=float)[None])
                b_rows.append((vertices[k] + offset)[None])
    source, target = np.concatenate(sources), np.concatenate(targets)
    a, b = np.vstack(a_rows), np.vstack(b_rows)
    fractions = np.arange(1, SAMPLES + 1) / (SAMPLES + 1)
    inner = a[:, None] + fractions[None, :, None] * (b - a)[:, None]
    ok = checker.valid_many(inner.reshape(-1, 2)).reshape(len(a), SAMPLES).all(axis=1)
    source, target, a, b = source[ok], target[ok], a[ok], b[ok]
    cost = _edge_costs(system, a, b)
    # edges from the ends run end -> vertex; the graph is undirected (cost symmetric)
    stats = {"vertices free": int(free.sum()), "edges": len(cost), "searches": 0, "dropped": 0}
    banned = np.zeros(len(cost), dtype=bool)
    while True:
        stats["searches"] += 1
        use = ~banned
        graph = coo_matrix((cost[use], (source[use], target[use])), shape=(n + 2, n + 2)).tocsr()
        distance, predecessors = dijkstra(
            graph, directed=False, indices=start_id, return_predecessors=True
        )
        if not np.isfinite(distance[goal_id]):
            return None, stats
        chain = [goal_id]
        while chain[-1] != start_id:
            chain.append(int(predecessors[chain[-1]]))
        chain.reverse()
        edge_of = {(int(s), int(t)): e for e, (s, t) in enumerate(zip(source, target)) if use[e]}
        motions, bad = [], []
        position = np.asarray(scene.start, dtype=float)
        for u, v in zip(chain[:-1], chain[1:]):
            e = edge_of.get((u, v), edge_of.get((v, u)))
            forward = (int(source[e]), int(target[e])) == (u, v)
            delta = (b[e] - a[e]) if forward else (a[e] - b[e])
            motion = np.array([position, position + delta])
            if not checker.motion_valid(motion):
                bad.append(e)
            motions.append(motion)
            position = motion[-1]
        if not bad:
            stats["grid swept area"] = float(distance[goal_id])
            return motions, stats
        banned[bad] = True
        stats["dropped"] += len(bad)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="arm_cluttered")
    parser.add_argument("--grid", type=int, default=180, help="vertices per joint")
    parser.add_argument("--shortcuts", type=int, default=2000, help="attempts on the grid path")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    scene = load_scene(args.scene)
    began = time.perf_counter()
    motions, stats = grid_path(scene, args.grid)
    searched = time.perf_counter() - began
    print(f"{args.scene}, grid {args.grid} x {args.grid}: {stats} ({searched:.1f} s)")
    if motions is None:
        print("no grid path: the grid is too coarse for this scene's passages")
        return
    system = scene.system
    path = join_motions(system.circular, motions, scene.goal)
    found = PlanReport(
        PlanStatus.EXACT,
        len(motions),
        0,
        searched,
        path,
        path_swept_volume(system, path),
        0.0,
        motions=motions,
    )
    print(f"grid path: {len(motions)} edges, swept area {found.swept_volume:.4f} m^2")
    space = scene.space("msv")
    simplifier = PathSimplifier(space, scene.checker(), args.shortcuts)
    query = PlanQuery(scene.start, scene.goal, seed=args.seed, time_limit=3600.0)
    short = simplifier.simplify(found, query)
    print(
        f"shortcut ({args.shortcuts} attempts, {short.shortcuts} taken, "
        f"{short.shortcut_time:.1f} s): swept area {short.swept_volume:.4f} m^2; "
        f"valid at the scene's checker: {scene.checker().motion_valid(short.path)}"
    )


if __name__ == "__main__":
    main()
