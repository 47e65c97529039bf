"""Smoke tests of the experiment commands on tiny, fast settings (Riemannian and OMPL, and one
MSV comparison on the arrowhead, whose d' table builds in about 2 s)."""

import csv

import numpy as np
import pytest

from msv_planner.experiments import (
    bench_ompl,
    goal_extensions,
    narrow_passage,
    planning,
    solved_edges,
    step_sensitivity,
)
from msv_planner.planning import load_scene


def read(path):
    with path.open() as handle:
        return list(csv.DictReader(handle))


def test_planning_command_writes_runs_summary_and_figure(tmp_path, capsys):
    planning.main(
        [
            "--scenes",
            "narrow_passage",
            "--metrics",
            "riemannian",
            "--seeds",
            "2",
            "--out",
            str(tmp_path),
        ]
    )
    runs = read(tmp_path / "runs.csv")
    assert [r["seed"] for r in runs] == ["0", "1"] and all(r["status"] == "exact" for r in runs)
    (summary,) = read(tmp_path / "summary.csv")
    assert summary["success_rate"] == "1.0" and float(summary["mean_swept_volume"]) > 0
    assert (tmp_path / "figure.png").stat().st_size > 10_000
    assert "narrow_passage" in capsys.readouterr().out


def test_narrow_passage_command_sweeps_widths(tmp_path):
    narrow_passage.main(
        [
            "--widths",
            "1.0",
            "1.2",
            "--metrics",
            "riemannian",
            "--seeds",
            "1",
            "--out",
            str(tmp_path),
        ]
    )
    assert [r["width"] for r in read(tmp_path / "summary.csv")] == ["1.0", "1.2"]
    assert (tmp_path / "nodes_vs_width.png").is_file()


def test_bench_runs_ompl_with_our_checker(tmp_path, capsys):
    pytest.importorskip("ompl")
    bench_ompl.main(
        [
            "--width",
            "1.2",
            "--seeds",
            "1",
            "--time-limit",
            "20",
            "--planners",
            "ompl RRTConnect",
            "riemannian",
            "--out",
            str(tmp_path),
        ]
    )
    rows = {r["planner"]: r for r in read(tmp_path / "runs.csv")}
    assert set(rows) == {"ompl RRTConnect (default range)", "riemannian RRT (ours)"}
    assert all(r["status"] == "exact" and int(r["nodes"]) >= 2 for r in rows.values())
    assert "tunnel width 1.2 m" in capsys.readouterr().out


def test_step_scale_multiplies_the_scene_step(tmp_path, capsys):
    scene = load_scene("narrow_passage")
    trial = planning.TrialRunner().run(scene, "riemannian", seed=0, step_scale=2.0)
    step = scene.step_size(trial.report.metric)
    (tree,) = trial.report.trees
    lengths = [np.linalg.norm(edge[-1] - edge[0]) for edge in tree.edges[1:]]
    assert trial.report.solved and max(lengths) <= 2 * step * (1 + 1e-4)
    assert max(lengths) > 1.5 * step  # some edges use the longer step

    step_sensitivity.main(
        ["--scenes", "narrow_passage", "--scales", "1", "2", "--metrics", "riemannian"]
        + ["--seeds", "1", "--out", str(tmp_path)]
    )
    summary = read(tmp_path / "summary.csv")
    assert [(r["scene"], r["step_scale"]) for r in summary] == [
        ("narrow_passage", "1.0"),
        ("narrow_passage", "2.0"),
    ]
    assert (tmp_path / "nodes_vs_step.png").stat().st_size > 10_000
    with pytest.raises(SystemExit):
        step_sensitivity.main(["--scales", "0", "--out", str(tmp_path)])
    assert "--scales must be positive" in capsys.readouterr().err


def test_goal_extension_log_observes_without_changing_the_run(tmp_path, capsys):
    goal_extensions.main(
        ["--scene", "narrow_passage", "--metrics", "riemannian", "--seeds", "2"]
        + ["--out", str(tmp_path)]
    )
    (row,) = read(tmp_path / "summary.csv")
    plain = [
        planning.TrialRunner().run(load_scene("narrow_passage"), "riemannian", s) for s in (0, 1)
    ]
    assert float(row["mean_nodes"]) == np.mean([t.report.nodes for t in plain])
    tried, collided = int(row["goal_extensions"]), int(row["collided"])
    assert tried > 0 and 0 <= int(row["collided_facing_away"]) <= collided < tried
    assert int(row["retried"]) == 0  # goal memory: each node steps toward the goal once
    assert int(row["collided_then_solved"]) == 0  # Riemannian edges are exact, never tabulated
    with pytest.raises(SystemExit):
        goal_extensions.main(["--scene", "arm_tight", "--seeds", "1", "--out", str(tmp_path)])
    assert "not an SE(2) body" in capsys.readouterr().err


def test_compare_metrics_gives_ratio_p_value_and_volumes():
    def row(metric, nodes, volume):
        return {
            "scene": "s",
            "planner": "rrt",
            "metric": metric,
            "nodes": nodes,
            "status": "exact",
            "swept_volume": volume,
            "shortcut_swept_volume": "",
        }

    rows = [row("msv", n, 1.0) for n in (1, 2, 3)] + [
        row("riemannian", n, 2.0) for n in (10, 11, 12)
    ]
    (entry,) = planning.compare_metrics(rows + [row("msv", 5, 1.0) | {"scene": "only_msv"}])
    assert entry["msv_nodes"] == "2 (2)" and entry["riemannian_nodes"] == "11 (11)"
    assert entry["riemannian_over_msv"] == 5.5
    assert entry["mann_whitney_p"] == 0.1  # exact two-sided U test, 3 vs 3, fully separated
    assert entry["swept_volume"] == "1 / 2" and entry["shortcut_swept_volume"] == "nan / nan"


def test_grid_optimum_finds_a_valid_path_whose_cost_is_its_swept_area():
    from msv_planner.experiments.grid_optimum import grid_path
    from msv_planner.metric import path_swept_volume
    from msv_planner.planning.rrt import join_motions

    scene = load_scene("arm_cluttered")
    motions, stats = grid_path(scene, 32)
    assert motions is not None and stats["searches"] >= 1
    checker = scene.checker()
    assert all(checker.motion_valid(m) for m in motions)  # every edge, at the checker's resolution
    np.testing.assert_allclose(motions[0][0], scene.start)
    for a, b in zip(motions[:-1], motions[1:]):
        np.testing.assert_allclose(a[-1], b[0])
    end = motions[-1][-1] - np.asarray(scene.goal)
    np.testing.assert_allclose(end, 2 * np.pi * np.round(end / (2 * np.pi)), atol=1e-12)
    path = join_motions(scene.system.circular, motions, scene.goal)
    # Dijkstra's cost is the action of the path it returns (edge costs add up)
    assert stats["grid swept area"] == pytest.approx(path_swept_volume(scene.system, path), 1e-9)
    with pytest.raises(ValueError, match="2-joint arm"):
        grid_path(load_scene("narrow_passage"), 10)


def test_solved_edges_experiment_compares_blends_solved_edges_and_riemannian(tmp_path, capsys):
    solved_edges.main(["--scenes", "narrow_passage", "--seeds", "1", "--out", str(tmp_path)])
    runs = {r["configuration"]: r for r in read(tmp_path / "runs.csv")}
    assert set(runs) == {"msv blends", "msv solved", "riemannian"}
    assert all(r["status"] == "exact" for r in runs.values())
    blends, solved = runs["msv blends"], runs["msv solved"]
    assert int(blends["edges_tabulated"]) > 0  # blends (near misses solved from them)
    assert int(solved["edges_tabulated"]) == 0  # every table edge polished by a solve
    assert int(solved["edges_solved_from_table"]) > int(blends["edges_solved_from_table"])
    summary = {r["configuration"]: r for r in read(tmp_path / "summary.csv")}
    assert float(summary["riemannian"]["over_riemannian"]) == 1.0
    assert "msv solved" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        solved_edges.main(["--seeds", "0", "--out", str(tmp_path)])
