"""Why a scene ties: where the goal-biased RRT extensions of each metric fail (SE(2) bodies).

Usage::

    python -m msv_planner.experiments.goal_extensions --scene crossroad --seeds 50

With probability ``goal_bias`` the RRT steers from the node nearest to the goal (under the
metric's distance) toward the goal. In a corridor narrower than the body is long, a node facing
away from the goal cannot turn round, yet a distance that ignores obstacles may rank it nearest.
This command counts, per metric, the goal extensions, those that collide, and those that collide
from a node whose heading differs from the goal's by more than 90 degrees, the steps retried from
a node that already stepped toward the goal (none with goal memory, the planner's default;
``--no-goal-memory`` is the textbook RRT), and the colliding tabulated steps that the planner then
solved and checked again (``collided_then_solved``; counted among the collided). It changes
nothing in the planner (each goal extension is checked once more, by the same checker). Writes
``summary.csv``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from msv_planner.experiments.fanout import write_rows
from msv_planner.experiments.planning import METRICS, TrialRunner, print_table
from msv_planner.planning import Edge, MotionSpace, load_scene
from msv_planner.systems import wrap_angle


class GoalExtensionLog:
    """A motion space that records every steer toward ``goal``: (start node, valid), and counts
    the colliding tabulated steps toward the goal that the planner then solves (``solved``;
    their validity is the planner's business, the log records the step as steered)."""

    def __init__(self, space: MotionSpace, checker, goal: np.ndarray) -> None:
        self._space, self._checker, self._goal = space, checker, goal
        self.extensions: list[tuple[np.ndarray, bool]] = []
        self.solved = 0

    def __getattr__(self, name):
        return getattr(self._space, name)

    def steer(self, a: np.ndarray, b: np.ndarray, step: float) -> Edge:
        edge = self._space.steer(a, b, step)
        if np.array_equal(b, self._goal):
            valid = len(edge.path) >= 2 and self._checker.motion_valid(edge.path)
            self.extensions.append((np.array(a), bool(valid)))
        return edge

    def solve_edge(self, a: np.ndarray, b: np.ndarray) -> Edge:
        self.solved += bool(np.array_equal(b, self._goal) and self._space.edge(a, b).tabulated)
        return self._space.solve_edge(a, b)


def count(scene, runner: TrialRunner, metric: str, seeds: int, progress) -> dict:
    """Goal extensions of ``seeds`` RRT runs of ``scene`` under ``metric``."""
    tried = failed = facing_away = retried = solved = 0
    nodes = []
    logs: list[GoalExtensionLog] = []

    def observe(space, checker) -> GoalExtensionLog:
        logs.append(GoalExtensionLog(space, checker, scene.goal))
        return logs[-1]

    for seed in range(seeds):
        nodes.append(runner.run(scene, metric, seed, observe=observe).report.nodes)
        log = logs[-1]
        solved += log.solved
        seen: set[bytes] = set()
        for node, valid in log.extensions:
            tried += 1
            retried += node.tobytes() in seen
            seen.add(node.tobytes())
            if not valid:
                failed += 1
                facing_away += abs(wrap_angle(node[2] - scene.goal[2])) > np.pi / 2
        progress.update()
    return {
        "scene": scene.name,
        "metric": metric,
        "runs": seeds,
        "mean_nodes": round(float(np.mean(nodes)), 1),
        "goal_extensions": tried,
        "collided": failed,
        "collided_facing_away": int(facing_away),
        "facing_away_share": round(facing_away / max(failed, 1), 3),
        "retried": int(retried),
        "collided_then_solved": int(solved),
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="crossroad")
    parser.add_argument("--metrics", nargs="+", default=list(METRICS), choices=METRICS)
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument(
        "--no-goal-memory", action="store_true", help="textbook RRT (retries refused goal steps)"
    )
    parser.add_argument("--out", type=Path, default=Path("results/goal_extensions"))
    args = parser.parse_args(argv)
    scene = load_scene(args.scene)
    if not (scene.system.is_rigid_body and scene.system.planar):
        parser.error(f"scene {args.scene!r} is not an SE(2) body (headings are compared)")
    runner = TrialRunner(shortcut_attempts=0, goal_memory=not args.no_goal_memory)
    with tqdm(total=args.seeds * len(args.metrics), desc="goal extensions", unit="run") as bar:
        rows = [count(scene, runner, metric, args.seeds, bar) for metric in args.metrics]
    write_rows(args.out / "summary.csv", rows)
    print_table(rows, list(rows[0]))
    print(f"wrote {args.out}/summary.csv")


if __name__ == "__main__":
    main()
