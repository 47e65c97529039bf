"""Lazy PRM: collision-free paths, a roadmap reused across queries, invalidation, lazy edges."""

from __future__ import annotations

import numpy as np
import pytest

from msv_planner.planning import PRM, PlanStatus, TableGrid, load_scene, planning_metric
from msv_planner.planning.estimators import make_estimator


@pytest.fixture(scope="module")
def wide():
    return load_scene("narrow_passage", tunnel_width=1.0)  # a few seconds of roadmap


@pytest.fixture(scope="module")
def arm(cache):
    scene = load_scene("arm_tight")
    metric = planning_metric(scene.system, "msv")
    estimator = make_estimator(scene.system, metric, TableGrid.coarse(), cache, progress=False)
    return scene, scene.space(metric, estimator=estimator)


class CountingChecker:
    """The scene's checker, counting the motions it is asked about."""

    def __init__(self, checker):
        self.checker, self.motions = checker, 0

    def explain(self, q):
        return self.checker.explain(q)

    def valid_many(self, qs):
        return self.checker.valid_many(qs)

    def motion_valid(self, path):
        self.motions += 1
        return self.checker.motion_valid(path)

    def motion_valid_within(self, path, tolerance):
        return self.checker.motion_valid_within(path, tolerance)


def _prm(scene, metric="riemannian", checker=None, **kw):
    space = scene.space(planning_metric(scene.system, metric))
    return PRM(space, checker or scene.checker(), **kw)


@pytest.fixture(scope="module")
def solved(wide):
    """A PRM with a counting checker after its first query, its report and its query stats."""
    checker = CountingChecker(wide.checker())
    prm = _prm(wide, checker=checker)
    report = prm.solve(wide.start, wide.goal, seed=0, time_limit=60)
    return prm, checker, report, dict(prm.query_stats)


def test_paths_are_collision_free(wide, solved, assert_collision_free, assert_ends):
    _, _, report, _ = solved
    assert report.status is PlanStatus.EXACT, report.message
    assert_ends(wide, report.path)
    assert assert_collision_free(wide, report.path) > len(report.path)
    assert report.iterations > 0 and report.nodes == len(report.trees[0].nodes)


@pytest.mark.slow
def test_msv_paths_on_the_arm_are_collision_free(arm, assert_collision_free, assert_ends):
    scene, space = arm  # MSV with tabulated edges (repairs of near misses included)
    report = PRM(space, scene.checker()).solve(scene.start, scene.goal, seed=0, time_limit=120)
    assert report.solved, report.message
    assert_ends(scene, report.path)
    assert_collision_free(scene, report.path)
    assert report.metric == "msv" and report.swept_volume > 0


def test_the_second_query_reuses_the_roadmap(wide, solved, assert_collision_free):
    prm, checker, first, stats = solved
    assert first.solved
    built, vertices = stats["edges built"], len(prm.roadmap)
    assert built > 0 and stats["samples"] > 0
    assert checker.motions >= built  # every built edge was checked
    # the same query again: nothing sampled, built or checked
    motions = checker.motions
    again = prm.solve(wide.start, wide.goal, seed=1, time_limit=60)
    assert again.solved and np.allclose(again.path, first.path)
    assert prm.query_stats == {
        "samples": 0,
        "vertices": 0,
        "edges built": 0,
        "edges invalid": 0,
        "searches": 1,
    }
    assert checker.motions == motions
    # a new pair of ends: only the ends are joined; few edges built compared with the first query
    start, goal = np.array([-3.0, 2.0, 0.5]), np.array([3.0, -2.0, -1.0])
    assert wide.checker().explain(start) is None and wide.checker().explain(goal) is None
    other = prm.solve(start, goal, seed=2, time_limit=60)
    assert other.solved, other.message
    assert prm.query_stats["samples"] == 0 and prm.query_stats["vertices"] == 2
    assert len(prm.roadmap) == vertices + 2
    assert prm.query_stats["edges built"] < built
    assert_collision_free(wide, other.path)


def test_invalidate_drops_the_roadmap(wide, solved):
    first = solved[2]
    prm = _prm(wide)
    prm.solve(wide.start, wide.goal, seed=0, time_limit=60)
    assert prm.roadmap is not None
    prm.invalidate()
    assert prm.roadmap is None
    rebuilt = prm.solve(wide.start, wide.goal, seed=0, time_limit=60)
    assert prm.query_stats["samples"] > 0  # built again, and identically (same seed)
    assert np.array_equal(rebuilt.path, first.path) and rebuilt.nodes == first.nodes
    prm.checker = wide.checker()  # another checker object: the roadmap is not trusted
    assert prm.roadmap is None
    prm.solve(wide.start, wide.goal, seed=0, max_nodes=20)  # a small roadmap
    assert prm.roadmap is not None
    prm.space = wide.space(planning_metric(wide.system, "riemannian"))  # another space
    assert prm.roadmap is None


def test_lazy_checking_builds_fewer_edges_than_the_roadmap_has(solved):
    prm, checker, report, stats = solved
    assert report.solved
    assert stats["edges built"] < prm.roadmap.edge_count / 5
    assert checker.motions < prm.roadmap.edge_count / 5


def test_limits_and_cancellation(wide):
    blocked = load_scene("narrow_passage", tunnel_width=0.5)  # narrower than the body
    prm = _prm(blocked, batch=50)
    report = prm.solve(blocked.start, blocked.goal, seed=0, max_nodes=120)
    assert report.status is PlanStatus.NODE_LIMIT and report.path is None
    assert report.nodes == 120
    cancelled = _prm(wide).solve(wide.start, wide.goal, should_stop=lambda: True)
    assert cancelled.status is PlanStatus.CANCELLED and cancelled.path is None


def test_a_scene_builds_a_prm_by_name(wide):
    prm = wide.planner("riemannian", algorithm="prm", k=6)
    assert isinstance(prm, PRM) and prm.k == 6


def test_bad_arguments_are_refused(wide):
    space = wide.space(planning_metric(wide.system, "riemannian"))
    checker = wide.checker()
    for kw, word in (
        ({"k": 0}, "k must"),
        ({"batch": 1.5}, "batch must"),
        ({"max_edge": -1}, "max_edge"),
    ):
        with pytest.raises(ValueError, match=word):
            PRM(space, checker, **kw)
    prm = PRM(space, checker)
    with pytest.raises(ValueError, match="max_nodes"):
        prm.solve(wide.start, wide.goal, max_nodes=0)
    with pytest.raises(ValueError, match="time_limit"):
        prm.solve(wide.start, wide.goal, time_limit=0)
    with pytest.raises(ValueError, match="goal"):
        prm.solve(wide.start, [0.0, 2.0, 0.0])  # inside the wall
