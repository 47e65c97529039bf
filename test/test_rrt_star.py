"""RRT*: anytime, never below the obstacle-free distance, collision-free, metric-agnostic."""

from __future__ import annotations

import numpy as np
import pytest

from msv_planner.experiments.bench_optimal import FLOOR_STEPS
from msv_planner.metric import distance, path_swept_volume
from msv_planner.planning import load_scene, planning_metric
from msv_planner.planning.rrt_star import RRTStar
from msv_planner.planning.simplify import ANYTIME_SHARE, SimplifiedPlanner


@pytest.fixture(scope="module")
def wide():
    return load_scene("narrow_passage", tunnel_width=1.2)


def _star(scene, metric_name, **options):
    """RRT* as the scene builds it: followed by a simplifier when ``shortcut_attempts`` > 0
    (default 100)."""
    metric = planning_metric(scene.system, metric_name)
    return scene.planner(metric, algorithm="rrt_star", space=scene.space(metric), **options)


def test_more_nodes_never_cost_more_and_paths_are_valid(wide, assert_collision_free, assert_ends):
    planner = _star(wide, "riemannian", shortcut_attempts=0)  # the tree's own best path
    costs = []
    for nodes in (150, 400):
        report = planner.solve(wide.start, wide.goal, seed=2, time_limit=120, max_nodes=nodes)
        assert report.solved, report.message
        assert report.nodes == nodes  # anytime: it went on after the first solution
        assert_ends(wide, report.path)
        assert_collision_free(wide, report.path)
        costs.append(planner.space.metric.length(report.path))
    # the same seed grows the same tree further: the best path can only get cheaper
    assert costs[1] <= costs[0] + 1e-9


def test_the_swept_volume_is_never_below_the_obstacle_free_d_prime(wide, assert_collision_free):
    planner = _star(wide, "msv")
    report = planner.solve(wide.start, wide.goal, seed=0, time_limit=120, max_nodes=120)
    assert report.solved, report.message
    assert_collision_free(wide, report.path)
    # d' at M steps is the action of an M-step path: it falls toward the continuum d' as M grows
    # (3.906 at M = 20, 3.899 at M = 160 here), and a shortcut path of hundreds of rows may
    # sweep less than the M = 20 value, never less than the continuum one
    floor = distance(wide.system, wide.start, wide.goal, steps=FLOOR_STEPS)
    assert report.swept_volume >= floor * (1 - 1e-4)


def test_progress_reports_the_best_cost_once_solved(wide):
    planner = _star(wide, "riemannian", warm_start=False, shortcut_attempts=0)
    seen = []
    report = planner.solve(
        wide.start,
        wide.goal,
        seed=2,
        max_nodes=300,
        progress=lambda nodes, elapsed, best: seen.append(best),
        progress_period=0.0,
    )
    assert report.solved
    assert seen[-1] == pytest.approx(planner.space.metric.length(report.path), rel=1e-6)
    assert all(np.isfinite(seen))


def test_bad_settings_are_refused(wide):
    metric = planning_metric(wide.system, "riemannian")
    with pytest.raises(ValueError, match="rewire_factor"):
        RRTStar(wide.space(metric), wide.checker(), 0.5, rewire_factor=0.5)
    with pytest.raises(ValueError, match="step_size"):
        RRTStar(wide.space(metric), wide.checker(), 0.0)


def test_a_scene_builds_each_planner_by_name(wide):
    star = wide.planner("riemannian", algorithm="rrt_star")  # shortcut by default, as before
    assert isinstance(star, SimplifiedPlanner) and isinstance(star.planner, RRTStar)
    assert isinstance(
        wide.planner("riemannian", algorithm="rrt_star", shortcut_attempts=0), RRTStar
    )
    assert wide.planner("riemannian", algorithm="rrt_connect").connect
    assert not wide.planner("riemannian").connect
    with pytest.raises(ValueError, match="unknown algorithm 'bit_star'"):
        wide.planner("riemannian", algorithm="bit_star")


def test_the_warm_start_is_never_beaten_by_its_own_rrt_connect_path(wide):
    # the RRT-Connect path (shortcut) is the tree's first chain: the result is at most as long
    planner = _star(wide, "msv", shortcut_attempts=20)
    report = planner.solve(wide.start, wide.goal, seed=1, time_limit=120, max_nodes=60)
    connect = wide.planner("msv", connect=True, shortcut_attempts=20, space=planner.space)
    first = connect.solve(wide.start, wide.goal, seed=1, time_limit=120)
    assert report.solved and first.solved
    assert report.raw_swept_volume <= first.swept_volume * (1 + 1e-9)
    assert report.swept_volume <= report.raw_swept_volume * (1 + 1e-9)


@pytest.mark.slow  # about 25 s (a coarse arm table and a 150-node RRT* run)
def test_an_arm_path_is_never_below_the_obstacle_free_d_prime(
    cache, assert_collision_free, assert_ends
):
    # acceptance 1 of issue 17 on an arm scene: the floor, and a re-check at 5 mm with shapely
    from msv_planner.planning import TableGrid
    from msv_planner.planning.estimators import make_estimator

    scene = load_scene("arm_tight")
    metric = planning_metric(scene.system, "msv")
    estimator = make_estimator(scene.system, metric, TableGrid.coarse(), cache, progress=False)
    planner = scene.planner(
        metric, algorithm="rrt_star", space=scene.space(metric, estimator=estimator)
    )
    report = planner.solve(scene.start, scene.goal, seed=0, time_limit=120, max_nodes=150)
    assert report.solved, report.message
    assert_ends(scene, report.path)
    assert_collision_free(scene, report.path)
    floor = distance(scene.system, scene.start, scene.goal)
    assert report.swept_volume >= floor * (1 - 1e-6)
    assert path_swept_volume(scene.system, report.path) >= floor * (1 - 1e-6)


def test_the_caller_shortcuts_rrt_stars_path_in_the_last_tenth_of_the_time(wide):
    # the tree's path as found, then the simplifier's: the curve ends with the shortened path
    planner = _star(wide, "msv", shortcut_attempts=40)
    seen = []
    report = planner.solve(
        wide.start,
        wide.goal,
        seed=3,
        time_limit=4.0,
        max_nodes=10**6,
        progress=lambda nodes, elapsed, best: seen.append((elapsed, best)),
        progress_period=0.0,
    )
    assert report.solved and report.shortcuts > 0
    assert report.swept_volume < report.raw_swept_volume
    length = planner.space.metric.length(report.path)
    assert report.history[-1][1] == pytest.approx(length, rel=1e-9)
    assert seen[-1][1] == pytest.approx(length, rel=1e-9)
    # the search stopped at 90 % of the budget (on its own clock), then the shortcut ran
    searched = [t for t, _ in report.history[:-1]]
    assert max(searched) <= 4.0 * (1 - ANYTIME_SHARE)
    assert report.history[-1][0] >= 4.0 * (1 - ANYTIME_SHARE)
