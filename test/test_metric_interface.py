"""One metric interface: both metrics implement it, names resolve, lengths are in metric units."""

from __future__ import annotations

import numpy as np
import pytest

import msv_planner as msv
from msv_planner.metric import Metric, RiemannianMetric, SweptVolumeMetric, make_metric
from msv_planner.planning import MotionSpace, TableGrid, load_scene, make_estimator
from msv_planner.systems import load_system


@pytest.mark.parametrize("cls", [SweptVolumeMetric, RiemannianMetric])
def test_both_metrics_implement_the_interface(cls):
    system = load_system("rod")
    metric = cls(system)
    assert isinstance(metric, Metric)
    a, b = np.zeros(3), np.array([0.8, 0.2, 1.0])
    result = metric.geodesic(a, b, guess=None)
    assert metric.length(result.path) == pytest.approx(result.length, rel=1e-9)
    assert metric.step_lengths(result.path).shape == (len(result.path) - 1,)
    distances = metric.dist_many(np.array([a, a]), np.array([b, b]))
    assert distances == pytest.approx([metric.dist(a, b)] * 2, rel=1e-9)
    assert len(metric.geodesics(a, np.array([b, b]))) == 2


def test_riemannian_length_is_its_distance_and_swept_volume_is_beside_it():
    # the README's rod example: length used to be the swept volume (1.09) while distance was 2.17
    start, goal = [0, 0, 0], [1.5, 0, 1.57]
    result = msv.geodesic("rod", start, goal, metric="riemannian")
    assert result.length == pytest.approx(msv.distance("rod", start, goal, metric="riemannian"))
    assert result.swept_volume == pytest.approx(
        msv.path_swept_volume(load_system("rod"), result.path)
    )
    assert result.length != pytest.approx(result.swept_volume)
    swept = msv.geodesic("rod", start, goal)
    assert swept.swept_volume == swept.length  # the MSV metric's unit is the swept volume


@pytest.mark.parametrize("name", ["double_pendulum", "rod"])
def test_both_metrics_end_their_geodesics_exactly_at_the_goal(name):
    # a + (b - a) is not b in floating point: a UR5 plan ended at -1.5708000000000002
    rng = np.random.default_rng(3)
    system = load_system(name)
    for _ in range(20):
        a, b = rng.uniform(-3, 3, (2, system.nq))
        for metric in ("riemannian", "msv"):
            path = msv.geodesic(name, a, b, metric=metric, steps=6).path
            np.testing.assert_array_equal(path[0], a)
            lift = np.where(system.circular, np.rint((path[-1] - b) / (2 * np.pi)), 0.0)
            np.testing.assert_array_equal(path[-1], b + 2 * np.pi * lift)


def test_a_name_an_object_and_mistakes_resolve_or_are_refused():
    system = load_system("rod")
    metric = SweptVolumeMetric(system)
    assert make_metric(system, metric) is metric
    assert make_metric(load_system("rod"), metric) is metric  # another instance of the model
    with pytest.raises(ValueError, match="belongs to system 'rod'"):
        make_metric(load_system("arrowhead"), metric)
    with pytest.raises(TypeError, match="lacks norm, dist, dist_many"):
        make_metric(system, object())
    with pytest.raises(ValueError, match="unknown metric 'euclid'"):
        make_metric(system, "euclid")
    with pytest.raises(ValueError, match="apply to a metric name"):
        make_metric(system, metric, steps=10)


def test_a_scene_plans_with_a_metric_name():
    # used to fail later with "'str' object has no attribute 'geodesic'"
    scene = load_scene("crossroad")
    report = scene.planner("riemannian").solve(scene.start, scene.goal, seed=0, time_limit=60)
    assert report.solved
    space = MotionSpace(load_system("rod3d"), "msv")
    assert isinstance(space.metric, SweptVolumeMetric)
    assert space.metric.steps == 12  # the planning options


def test_a_space_says_before_it_builds_a_table_or_refuses_to(tmp_path, monkeypatch, caplog):
    # constructing a MotionSpace used to spend minutes building a d' table without a word
    from msv_planner.planning.estimators import TableNotBuilt

    monkeypatch.setenv("MSV_PLANNER_CACHE", str(tmp_path))
    system = load_system("arrowhead")
    with pytest.raises(TableNotBuilt, match="no d' table of 'arrowhead'"):
        MotionSpace(system, "msv", build_tables=False)
    assert not list(tmp_path.rglob("*.npz"))
    with caplog.at_level("WARNING"):
        make_estimator(system, make_metric(system, "msv", steps=12), TableGrid.coarse(), tmp_path)
    assert "building the d' table of arrowhead" in caplog.text


def test_every_public_name_is_documented():
    from pathlib import Path

    design = (Path(__file__).parents[1] / "docs" / "design.md").read_text()
    for name in msv.__all__:
        value = getattr(msv, name)
        assert (value.__doc__ or "").strip(), f"msv_planner.{name} has no docstring"
        assert name in design, f"msv_planner.{name} is not in docs/design.md"
