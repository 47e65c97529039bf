"""RRT / RRT-Connect over a MotionSpace: valid paths, reproducibility, limits, cancellation, errors."""

import itertools
import types

import numpy as np
import pytest

from msv_planner.experiments.goal_extensions import GoalExtensionLog
from msv_planner.metric import path_swept_volume
from msv_planner.planning import (
    RRT,
    MotionSpace,
    Planner,
    PlanQuery,
    PlanStatus,
    TableGrid,
    load_scene,
    make_estimator,
    planning_metric,
)
from msv_planner.planning import rrt as rrt_module
from msv_planner.planning.estimators import LineSweepEstimator


@pytest.fixture(scope="module")
def wide():
    return load_scene("narrow_passage", tunnel_width=1.0)


@pytest.fixture(scope="module")
def blocked():
    return load_scene("narrow_passage", tunnel_width=0.5)  # narrower than the arrowhead: no path


@pytest.fixture(scope="module")
def riemannian_space(wide):
    return wide.space(planning_metric(wide.system, "riemannian"))


@pytest.fixture(scope="module")
def msv_space(wide, cache):
    metric = planning_metric(wide.system, "msv")
    estimator = make_estimator(wide.system, metric, TableGrid.coarse(), cache, progress=False)
    return wide.space(metric, estimator=estimator)


def solve(scene, space, seed=0, connect=False, **limits):
    planner = scene.planner(space.metric, connect=connect, space=space)
    return planner.solve(scene.start, scene.goal, seed=seed, **limits)


@pytest.mark.parametrize("connect", [False, True])
def test_riemannian_path_is_collision_free_and_ends_where_asked(
    wide, riemannian_space, connect, assert_collision_free, assert_ends
):
    report = solve(wide, riemannian_space, connect=connect, time_limit=30)
    assert report.status is PlanStatus.EXACT and report.solved
    assert "path found" in report.message
    assert_ends(wide, report.path)
    assert assert_collision_free(wide, report.path) > len(report.path)
    assert report.swept_volume == pytest.approx(path_swept_volume(wide.system, report.path))
    assert report.metric == "riemannian" and report.best_distance_to_goal == 0.0
    assert report.nodes == sum(len(t.nodes) for t in report.trees) >= 2


def test_same_seed_same_path_other_seed_other_path(wide, riemannian_space):
    first, again = (solve(wide, riemannian_space, seed=4, time_limit=30) for _ in range(2))
    other = solve(wide, riemannian_space, seed=5, time_limit=30)
    assert first.nodes == again.nodes and np.array_equal(first.path, again.path)
    assert not (first.nodes == other.nodes and np.array_equal(first.path, other.path))


@pytest.mark.parametrize("algorithm", ["rrt", "rrt_connect", "rrt_star", "prm"])
def test_every_planner_answers_a_query_object_as_its_keywords(wide, riemannian_space, algorithm):
    planner = wide.planner(riemannian_space.metric, algorithm=algorithm, space=riemannian_space)
    assert isinstance(planner, Planner)
    limits = {"seed": 4, "time_limit": 30, "max_nodes": 150}
    by_keywords = planner.solve(wide.start, wide.goal, **limits)
    if algorithm == "prm":
        planner.invalidate()  # the same query on a new roadmap
    by_query = planner.plan(PlanQuery(wide.start, wide.goal, **limits))
    assert by_keywords.solved and by_query.solved and by_keywords.nodes == by_query.nodes
    np.testing.assert_array_equal(by_keywords.path, by_query.path)
    with pytest.raises(ValueError, match="time_limit"):
        planner.plan(PlanQuery(wide.start, wide.goal, time_limit=0.0))


def test_msv_rrt_connect_path_is_collision_free(
    wide, msv_space, assert_collision_free, assert_ends
):
    report = solve(wide, msv_space, connect=True, time_limit=60)
    assert report.solved, report.message
    assert_ends(wide, report.path)
    assert_collision_free(wide, report.path)
    assert report.metric == "msv"


def test_msv_rrt_is_reproducible_and_steps_are_at_most_the_step_size(
    msv_space, wide, assert_collision_free, assert_ends
):
    scene = load_scene("narrow_passage", start=[-2.0, 0.0, 0.0], goal=[-2.0, 1.5, 1.0])
    report = solve(scene, msv_space, seed=1, time_limit=60)
    assert report.solved, report.message
    again = solve(scene, msv_space, seed=1, time_limit=60)
    assert again.nodes == report.nodes and np.array_equal(again.path, report.path)
    assert_ends(scene, report.path)
    assert_collision_free(scene, report.path)
    tree = report.trees[0]
    step = scene.step_size(msv_space.metric)
    for edge in tree.edges[1:]:
        assert msv_space.cumulative_length(edge)[-1] <= step * (1 + 1e-6)


def test_arm_path_is_collision_free(assert_collision_free, assert_ends):
    scene = load_scene("arm_tight")
    space = scene.space(planning_metric(scene.system, "riemannian"))
    report = solve(scene, space, seed=0, time_limit=30)
    assert report.solved, report.message
    assert_ends(scene, report.path)
    assert_collision_free(scene, report.path)


def test_unsolvable_problem_stops_at_its_node_limit(blocked):
    space = blocked.space(planning_metric(blocked.system, "riemannian"))
    report = solve(blocked, space, max_nodes=40, time_limit=60)
    assert report.status is PlanStatus.NODE_LIMIT and report.nodes == 40
    assert report.path is None and np.isnan(report.swept_volume)
    assert "no path found (node_limit)" in report.message
    assert report.best_distance_to_goal > 0


def test_unsolvable_problem_stops_at_its_time_limit(blocked, monkeypatch):
    """The limit is checked every iteration: the query stops at the first check past it. The
    planner's clock is a fake one that advances 1 ms per reading (no dependence on the load)."""
    readings = itertools.count()
    clock = types.SimpleNamespace(perf_counter=lambda: next(readings) * 1e-3)
    monkeypatch.setattr(rrt_module, "time", clock)
    space = blocked.space(planning_metric(blocked.system, "riemannian"))
    report = solve(blocked, space, time_limit=0.5, max_nodes=10**6)
    assert report.status is PlanStatus.TIMEOUT and not report.solved
    assert 0.5 <= report.planning_time < 0.51 and 1 < report.nodes < 500


@pytest.mark.parametrize("tabulated", [True, False])
def test_should_stop_cancels_an_msv_query_at_its_next_poll(blocked, msv_space, tabulated):
    """``should_stop`` is polled every iteration; the query returns at the first poll that says
    stop, without another step (nor another poll)."""
    space = MotionSpace(
        msv_space.system,
        msv_space.metric,
        msv_space.lower,
        msv_space.upper,
        estimator=msv_space.estimator,
        tabulated_edges=tabulated,
    )
    polls = []

    def should_stop():
        polls.append(len(polls) >= 30)
        return polls[-1]

    report = solve(blocked, space, time_limit=60, should_stop=should_stop)
    assert report.status is PlanStatus.CANCELLED and report.path is None
    assert len(polls) == 31 and 0 < report.iterations <= 31


def test_progress_reports_nodes_time_and_distance(blocked, riemannian_space):
    calls = []
    planner = blocked.planner(riemannian_space.metric, space=riemannian_space)
    planner.solve(
        blocked.start,
        blocked.goal,
        max_nodes=60,
        progress=lambda *args: calls.append(args),
        progress_period=0.0,
    )
    nodes, elapsed, best = map(np.array, zip(*calls))
    assert nodes[0] == 1 and nodes[-1] == 60 and np.all(np.diff(nodes) >= 0)
    assert np.all(np.diff(elapsed) >= 0)
    assert np.all(np.diff(best) <= 0) and np.all(best > 0)


def goal_steps(scene, space, goal_memory, seed=0, **limits):
    """Plan with a space that records each step toward the goal: (report, [(node bytes, valid)])."""
    checker = scene.checker()
    log = GoalExtensionLog(space, checker, scene.goal)
    planner = scene.planner(space.metric, space=log, checker=checker, goal_memory=goal_memory)
    report = planner.solve(scene.start, scene.goal, seed=seed, **limits)
    return report, [(node.tobytes(), valid) for node, valid in log.extensions]


def test_goal_memory_steps_toward_the_goal_once_per_node(assert_collision_free, assert_ends):
    """Textbook RRT retries refused goal steps from the same node (crossroad, a node beside the
    goal facing away); with goal memory no node steps toward the goal twice, and the path is
    still collision-free."""
    scene = load_scene("crossroad")
    space = scene.space(planning_metric(scene.system, "riemannian"))
    _, textbook = goal_steps(scene, space, goal_memory=False, time_limit=60)
    refused = [node for node, valid in textbook if not valid]
    assert len(set(refused)) < len(refused)
    report, remembered = goal_steps(scene, space, goal_memory=True, time_limit=60)
    nodes = [node for node, _ in remembered]
    assert len(nodes) == len(set(nodes)) and not all(valid for _, valid in remembered)
    assert report.solved, report.message
    assert_ends(scene, report.path)
    assert_collision_free(scene, report.path)


def test_goal_memory_explores_once_every_node_has_stepped_toward_the_goal(blocked):
    """Goal bias 1 in a tunnel too narrow for the body: the textbook RRT repeats the same failed
    goal step and never grows past it; with goal memory it explores (random samples) once every
    node has stepped toward the goal, and stops at its node limit."""
    space = blocked.space(planning_metric(blocked.system, "riemannian"))
    # the textbook RRT never grows, so it always ends at its time limit; the other must end at
    # its node limit, with time to spare however loaded the machine (no wall-clock race)
    cases = ((False, PlanStatus.TIMEOUT, 2.0), (True, PlanStatus.NODE_LIMIT, 120.0))
    for goal_memory, status, limit in cases:
        planner = blocked.planner(space.metric, space=space, goal_bias=1.0, goal_memory=goal_memory)
        report = planner.solve(blocked.start, blocked.goal, time_limit=limit, max_nodes=60)
        assert report.status is status, (goal_memory, report.message)
    assert report.nodes == 60


def test_a_tabulated_step_that_nearly_passes_is_solved_and_then_passes(
    cache, assert_collision_free
):
    """A pure translation through the 0.68 m tunnel at the arrowhead's best heading: the blend of
    the (coarse) table's geodesics strays into the walls, the solved geodesic passes. With an
    edge deviation larger than the blend's stray, the planner solves the refused step and
    reaches the goal in one step (the path re-checked at 5 mm); with none it refuses the step."""
    scene = load_scene("narrow_passage", tunnel_width=0.68)
    metric = planning_metric(scene.system, "msv")
    estimator = make_estimator(scene.system, metric, TableGrid.coarse(), cache, progress=False)
    a, b = np.array([-0.9, 0.165, 0.3367]), np.array([0.9, 0.165, 0.3367])
    checker = scene.checker()
    blend = scene.space(metric, estimator=estimator).edge(a, b)
    assert blend.tabulated and not checker.motion_valid(blend.path)
    assert checker.motion_valid_within(blend.path, 0.15)  # the stray: 10-15 cm (test_validator)
    for deviation, nodes in ((0.15, 2), (0.0, None)):
        space = scene.space(metric, estimator=estimator, edge_deviation=deviation)
        planner = RRT(space, checker, step_size=10.0, goal_bias=1.0)
        # without the solved step the tree must find its way through the tunnel: 28-64 nodes
        # (the RRT's path through it is chaotic in d' round-off), so the limit leaves room
        report = planner.solve(a, b, max_nodes=400, time_limit=60)
        assert report.solved, report.message
        if nodes:
            assert report.nodes == nodes and space.stats["solved from table"] == 1
            assert np.allclose(report.path[0], a) and np.allclose(report.path[-1], b)
            assert_collision_free(scene, report.path)
        else:
            assert report.nodes > 2 and space.stats["solved from table"] == 0


class SolveLog:
    """A motion space that records the ends of every ``solve_edge`` call."""

    def __init__(self, space) -> None:
        self._space, self.calls = space, []

    def __getattr__(self, name):
        return getattr(self._space, name)

    def solve_edge(self, a, b):
        self.calls.append((np.array(a), np.array(b)))
        return self._space.solve_edge(a, b)


def test_rrt_connect_solves_a_near_miss_connection_and_its_path_is_collision_free(
    cache, assert_collision_free, assert_ends
):
    """RRT-Connect solves tabulated connections too: some solve_edge call ends at a node of a
    tree (a connection target, where extensions end at samples); the path is still checked."""
    scene = load_scene("narrow_passage")
    metric = planning_metric(scene.system, "msv")
    estimator = make_estimator(scene.system, metric, TableGrid.coarse(), cache, progress=False)
    space = SolveLog(scene.space(metric, estimator=estimator, edge_deviation=0.1))
    # seed 1: a run with near-miss connections (seed 0 now connects in 21 nodes without any)
    report = RRT(space, scene.checker(), step_size=0.3, connect=True).solve(
        scene.start, scene.goal, seed=1, max_nodes=600, time_limit=60
    )
    assert report.solved, report.message
    nodes = np.vstack([tree.nodes for tree in report.trees])
    assert any((nodes == b).all(axis=1).any() for _, b in space.calls)
    assert_ends(scene, report.path)
    assert_collision_free(scene, report.path)


def test_goal_extension_log_counts_solved_goal_steps_without_changing_the_run(cache):
    """The tunnel translation of the test above, under the goal-extension log: the one refused
    tabulated goal step is counted as solved, and the run is the one without the log."""
    scene = load_scene("narrow_passage", tunnel_width=0.68)
    metric = planning_metric(scene.system, "msv")
    estimator = make_estimator(scene.system, metric, TableGrid.coarse(), cache, progress=False)
    a, b = np.array([-0.9, 0.165, 0.3367]), np.array([0.9, 0.165, 0.3367])
    checker = scene.checker()
    space = scene.space(metric, estimator=estimator, edge_deviation=0.15)
    log = GoalExtensionLog(space, checker, b)
    reports = [
        RRT(s, checker, step_size=10.0, goal_bias=1.0).solve(a, b, max_nodes=60, time_limit=30)
        for s in (log, space)
    ]
    assert log.solved == 1 and log.extensions and not log.extensions[0][1]
    assert reports[0].nodes == reports[1].nodes == 2
    assert np.array_equal(reports[0].path, reports[1].path)


def test_nearest_passes_over_excluded_nodes_and_checks_the_mask(riemannian_space, wide):
    index = riemannian_space.nearest_neighbors()
    for q in ([-2.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]):
        index.add(np.array(q))
    assert index.nearest(wide.goal)[0] == 2
    assert index.nearest(wide.goal, np.array([False, False, True]))[0] == 1
    for bad in ([True], [False] * 4, [True] * 3):
        with pytest.raises(ValueError, match="boolean mask of the 3 nodes"):
            index.nearest(wide.goal, np.array(bad))


def test_bad_start_goal_or_settings_raise(wide, riemannian_space):
    planner = wide.planner(riemannian_space.metric, space=riemannian_space)
    with pytest.raises(ValueError, match=r"start .* in collision with obstacle 0"):
        planner.solve([0.0, 1.5, 0.0], wide.goal)
    with pytest.raises(ValueError, match=r"goal .* out of bounds"):
        planner.solve(wide.start, [3.95, 0.0, 0.0])
    with pytest.raises(ValueError, match="goal has shape"):
        planner.solve(wide.start, [1.0, 0.0])
    with pytest.raises(ValueError, match="step_size"):
        RRT(riemannian_space, wide.checker(), step_size=0.0)
    with pytest.raises(ValueError, match="time_limit"):
        planner.solve(wide.start, wide.goal, time_limit=0)


# ----------------------------------------------------------------------------- UR5 among boxes
@pytest.fixture(scope="module")
def ur5_boxes():
    return load_scene("ur5_boxes")


@pytest.mark.parametrize(
    ("metric", "seed"),
    [("msv", 0), pytest.param("riemannian", 6, marks=pytest.mark.slow)],  # 9-23 s here
)
def test_ur5_plan_among_boxes_is_collision_free_rechecked_with_coal(
    ur5_boxes, metric, seed, assert_ends, assert_ur5_collision_free
):
    space = ur5_boxes.space(planning_metric(ur5_boxes.system, metric))
    report = solve(ur5_boxes, space, seed=seed, time_limit=60)
    assert report.solved, report.message
    assert_ends(ur5_boxes, report.path)
    checked = assert_ur5_collision_free(ur5_boxes, report.path)
    assert checked > 10 * len(report.path)
    assert report.swept_volume == pytest.approx(path_swept_volume(ur5_boxes.system, report.path))
    assert space.stats["solved" if metric == "riemannian" else "line"] > 0
    if metric == "msv":  # straight segments measured in m^3, no geodesic solved
        assert isinstance(space.estimator, LineSweepEstimator) and set(space.stats) == {"line"}
    print(f"ur5_boxes {metric} seed {seed}: {report.message}, {report.swept_volume:.4f} m^3")


def test_the_recheck_finds_the_straight_line_collision(ur5_boxes, assert_ur5_collision_free):
    line = np.array([ur5_boxes.start, ur5_boxes.goal])
    with pytest.raises(AssertionError, match="collides"):
        assert_ur5_collision_free(ur5_boxes, line)


@pytest.mark.slow
@pytest.mark.parametrize("metric", ["msv", "riemannian"])
@pytest.mark.parametrize(
    "name", ["random_boxes", "narrow_passage", "crossroad", "arm_cluttered", "arm_tight"]
)
def test_every_shipped_scene_is_solved(name, metric, assert_collision_free, assert_ends):
    """Default tables (built and cached on first use: minutes), RRT, one seed per scene."""
    scene = load_scene(name)
    space = scene.space(planning_metric(scene.system, metric))
    report = solve(scene, space, seed=0, time_limit=300)
    assert report.solved, report.message
    assert_ends(scene, report.path)
    assert_collision_free(scene, report.path)


def test_solved_edges_replace_tabulated_ones_by_the_polished_geodesic(cache):
    scene = load_scene("narrow_passage")
    metric = planning_metric(scene.system, "msv")
    estimator = make_estimator(scene.system, metric, TableGrid.coarse(), cache, progress=False)
    a, b = np.array([-0.9, 0.165, 0.3367]), np.array([0.9, 0.165, 0.3367])
    blend = scene.space(metric, estimator=estimator).edge(a, b)
    space = scene.space(metric, estimator=estimator, solved_edges=True)
    solved = space.edge(a, b)
    assert blend.tabulated and not solved.tabulated
    assert space.stats["solved from table"] == 1 and space.stats["tabulated"] == 0
    assert np.allclose(solved.path[0], a) and np.allclose(solved.path[-1], b)
    # the polished geodesic is the metric's own, and no longer than the blend it started from
    assert solved.length <= blend.length * (1 + 1e-9)
    assert solved.length == pytest.approx(path_swept_volume(scene.system, solved.path), rel=1e-9)
