"""Shortcutting of found paths: shorter in the metric's units, still valid, same ends, same tree."""

import numpy as np
import pytest

from msv_planner.planning import (
    RRT,
    PathSimplifier,
    PlanQuery,
    SimplifiedPlanner,
    TableGrid,
    load_scene,
    make_estimator,
    planning_metric,
)
from msv_planner.planning.simplify import motion_length, shortcut


@pytest.fixture(scope="module")
def scene():
    return load_scene("random_boxes")


@pytest.fixture(scope="module")
def empty():
    return load_scene("narrow_passage", tunnel_width=3.0)  # the wall leaves a 3 m gap


def zigzag(start: np.ndarray, n: int = 6) -> list[np.ndarray]:
    """``n`` straight motions of the arrowhead zig-zagging along +x (0.3 m up or down each)."""
    points = [start + np.array([0.4 * k, 0.3 * (k % 2), 0.0]) for k in range(n + 1)]
    return [np.linspace(a, b, 5) for a, b in zip(points[:-1], points[1:])]


def test_shortcut_straightens_a_zigzag_in_free_space(empty):
    space = empty.space(planning_metric(empty.system, "riemannian"))
    checker = empty.checker()
    motions = zigzag(np.array([-1.2, -0.15, 0.0]))
    before = sum(motion_length(space, m) for m in motions)
    out, taken = shortcut(space, checker, motions, np.random.default_rng(0), attempts=50)
    after = sum(motion_length(space, m) for m in out)
    assert taken >= 1 and len(out) < len(motions)
    np.testing.assert_allclose(out[0][0], motions[0][0])
    np.testing.assert_allclose(out[-1][-1], motions[-1][-1])
    straight = np.linalg.norm(motions[-1][-1] - motions[0][0])
    assert straight <= after < before and after < 1.05 * straight
    for a, b in zip(out[:-1], out[1:]):  # still one motion after the other
        np.testing.assert_allclose(a[-1], b[0])


def test_shortcut_never_takes_an_invalid_edge(empty):
    space = empty.space(planning_metric(empty.system, "riemannian"))
    motions = zigzag(np.array([-1.2, -0.15, 0.0]))

    class Nothing:  # a checker that accepts no motion: nothing may change
        resolution = 0.01

        def motion_valid(self, path):
            return False

    out, taken = shortcut(space, Nothing(), motions, np.random.default_rng(0), attempts=50)
    assert taken == 0 and len(out) == len(motions)
    assert all(np.array_equal(a, b) for a, b in zip(out, motions))
    out, taken = shortcut(
        space, empty.checker(), motions, np.random.default_rng(0), 50, should_stop=lambda: True
    )
    assert taken == 0 and len(out) == len(motions)


def test_shortcut_cuts_a_corner_between_points_inside_motions(empty):
    """An L whose waypoint-to-waypoint shortcut (the diagonal) is blocked: only a cut between a
    point inside the first motion and one inside the second shortens it."""
    space = empty.space(planning_metric(empty.system, "riemannian"))
    corner = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    motions = [np.linspace(a, b, 11) for a, b in zip(corner[:-1], corner[1:])]

    class InsideCorner:  # a disc of radius 0.3 inside the corner, checked at every row
        def motion_valid(self, path):
            return bool(np.all(np.hypot(path[:, 0] - 0.5, path[:, 1] - 0.5) > 0.3))

    before = sum(motion_length(space, m) for m in motions)
    out, taken = shortcut(space, InsideCorner(), motions, np.random.default_rng(0), attempts=40)
    after = sum(motion_length(space, m) for m in out)
    assert taken >= 1 and after < 0.95 * before
    np.testing.assert_array_equal(out[0][0], corner[0])
    np.testing.assert_array_equal(out[-1][-1], corner[-1])
    for a, b in zip(out[:-1], out[1:]):  # still one motion after the other
        np.testing.assert_allclose(a[-1], b[0])
    assert all(InsideCorner().motion_valid(m) for m in out)


@pytest.mark.slow  # 10-65 s here: three plans of random_boxes per metric
@pytest.mark.parametrize("metric", ["riemannian", "msv"])
def test_planner_shortcuts_reduce_the_metric_length_and_keep_the_tree(
    scene, metric, cache, assert_collision_free, assert_ends
):
    system = scene.system
    metric_object = planning_metric(system, metric)
    estimator = make_estimator(system, metric_object, TableGrid.coarse(), cache, progress=False)
    space = scene.space(metric_object, estimator=estimator)
    plain = scene.planner(metric_object, space=space).solve(scene.start, scene.goal, seed=1)
    short = scene.planner(metric_object, space=space, shortcut_attempts=60)
    report = short.solve(scene.start, scene.goal, seed=1)
    again = short.solve(scene.start, scene.goal, seed=1)
    assert plain.solved and report.solved and report.nodes == plain.nodes
    assert report.raw_swept_volume == pytest.approx(plain.swept_volume)
    assert report.shortcuts > 0 and 0 < report.shortcut_time < report.planning_time
    assert motion_length(space, report.path) < motion_length(space, plain.path)
    if metric == "msv":  # shorter under MSV is less swept area
        assert report.swept_volume < report.raw_swept_volume
    assert_ends(scene, report.path)
    assert assert_collision_free(scene, report.path) > len(report.path)
    np.testing.assert_array_equal(again.path, report.path)  # deterministic for a seed


def test_bad_shortcut_attempts_raise(scene):
    space = scene.space(planning_metric(scene.system, "riemannian"))
    for bad in (-1, 2.5):
        with pytest.raises(ValueError, match="shortcut_attempts"):
            PathSimplifier(space, scene.checker(), bad)
        with pytest.raises(ValueError, match="shortcut_attempts"):
            scene.planner("riemannian", space=space, shortcut_attempts=bad)


def test_planners_return_the_trees_path_and_the_caller_shortcuts_it(empty):
    # OMPL's split: the planner finds, the simplifier shortens; neither knows of the other
    metric = planning_metric(empty.system, "riemannian")
    space = empty.space(metric)
    checker = empty.checker()
    plain = RRT(space, checker, empty.step_size(metric))
    with pytest.raises(TypeError):
        RRT(space, checker, 0.5, shortcut_attempts=10)  # not a planner's business any more
    found = plain.solve(empty.start, empty.goal, seed=2)
    assert found.solved and found.shortcuts == 0 and found.raw_swept_volume == found.swept_volume
    np.testing.assert_array_equal(found.path, _joined(found.motions))  # the path as edges
    simplifier = PathSimplifier(space, checker, 50)
    query = PlanQuery(empty.start, empty.goal, seed=2)
    short = simplifier.simplify(found, query)
    assert short.shortcuts > 0 and short.raw_swept_volume == found.swept_volume
    assert motion_length(space, short.path) < motion_length(space, found.path)
    np.testing.assert_array_equal(short.path[[0, -1]], found.path[[0, -1]])
    assert found.path is not short.path and found.shortcuts == 0  # the report given is unchanged
    # the composed planner is the same two steps (the same draws for the same seed)
    both = SimplifiedPlanner(plain, simplifier).plan(query)
    assert both.nodes == found.nodes
    np.testing.assert_array_equal(both.path, short.path)
    # nothing to shorten: an unsolved report comes back as it went
    failed = plain.solve(empty.start, empty.goal, seed=2, max_nodes=2)
    assert not failed.solved and simplifier.simplify(failed, query) is failed


def _joined(motions):
    """The motions' rows as one path, each shared end once."""
    return np.vstack([motions[0]] + [m[1:] for m in motions[1:]])


def test_geodesic_shortcuts_sweep_less_than_straight_edges(
    cache, assert_collision_free, assert_ends
):
    # a space that steers by straight joint segments (as the UR5's does): shortcuts along solved
    # geodesics afterwards sweep less, keep the path valid and its ends, and are deterministic
    scene = load_scene("arm_tight")
    metric = planning_metric(scene.system, "msv")
    estimator = make_estimator(scene.system, metric, TableGrid.coarse(), cache, progress=False)
    space = scene.space(metric, estimator=estimator, steering="line")
    checker = scene.checker()
    found = RRT(space, checker, scene.step_size(metric), connect=True).solve(
        scene.start, scene.goal, seed=3
    )
    assert found.solved
    query = PlanQuery(scene.start, scene.goal, seed=3)
    lines = PathSimplifier(space, checker, 40).simplify(found, query)
    both = PathSimplifier(space, checker, 40, geodesic_attempts=12)
    short = both.simplify(found, query)
    assert both.geodesic_space.steering == "geodesic" and not both.geodesic_space.tabulated_edges
    assert both.geodesic_space.stats["solved"] > 0  # geodesics were solved for its attempts
    assert short.shortcuts > lines.shortcuts
    assert short.swept_volume < lines.swept_volume  # each shortcut taken sweeps less
    assert_ends(scene, short.path)
    assert assert_collision_free(scene, short.path) > len(short.path)
    np.testing.assert_array_equal(both.simplify(found, query).path, short.path)
    with pytest.raises(ValueError, match="geodesic_attempts"):
        PathSimplifier(space, checker, 10, geodesic_attempts=-1)
    # the scene's planner takes the count, and plans with it end where they should
    planner = scene.planner(
        metric, connect=True, space=space, shortcut_attempts=40, geodesic_shortcut_attempts=12
    )
    np.testing.assert_array_equal(planner.plan(query).path, short.path)
