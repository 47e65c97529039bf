"""The motion validator: edge checks and near-miss repair in one place, outside the planner."""

from __future__ import annotations

import numpy as np
import pytest

from msv_planner.planning import TableGrid, load_scene, make_estimator, planning_metric
from msv_planner.planning.validator import MotionValidator


@pytest.fixture(scope="module")
def tunnel(tmp_path_factory):
    """The 0.68 m tunnel, its coarse-table space, and a translation at the best heading whose
    tabulated blend strays into the walls by less than 15 cm while the geodesic passes (which of
    the coarse table's equally short geodesics a cell holds decides the stray: 10-15 cm since
    session 8's engine, same d')."""
    scene = load_scene("narrow_passage", tunnel_width=0.68)
    metric = planning_metric(scene.system, "msv")
    cache = tmp_path_factory.getbasetemp() / "msv_planner_cache"  # shared with the other tests
    estimator = make_estimator(scene.system, metric, TableGrid.coarse(), cache, progress=False)
    a, b = np.array([-0.9, 0.165, 0.3367]), np.array([0.9, 0.165, 0.3367])
    return scene, metric, estimator, a, b


def test_a_near_miss_is_repaired_and_the_repair_is_checked(tunnel):
    scene, metric, estimator, a, b = tunnel
    space = scene.space(metric, estimator=estimator, edge_deviation=0.15)
    validator = MotionValidator(space, scene.checker())
    blend = space.edge(a, b)
    assert blend.tabulated and not validator.valid(blend)
    step = validator.valid_step(a, b, blend, length=10.0)
    assert step is not None and not step.tabulated and validator.valid(step)
    assert np.allclose(step.path[-1], b) and space.stats["solved from table"] == 1
    half = validator.valid_step(a, b, space.truncate(blend, blend.length / 2), blend.length / 2)
    assert half is not None and half.length == pytest.approx(blend.length / 2, rel=0.05)


def test_no_repair_without_deviation_or_for_untabulated_edges(tunnel):
    scene, metric, estimator, a, b = tunnel
    strict = scene.space(metric, estimator=estimator, edge_deviation=0.0)
    validator = MotionValidator(strict, scene.checker())
    blend = strict.edge(a, b)
    assert validator.repaired(a, b, blend) is None
    assert validator.valid_step(a, b, blend, 10.0) is None
    loose = scene.space(metric, estimator=estimator, edge_deviation=0.1, tabulated_edges=False)
    validator = MotionValidator(loose, scene.checker())
    wall = np.array([0.0, 1.0, 0.0])  # an untabulated (solved) edge is never repaired
    edge = loose.edge(a, wall)
    assert not edge.tabulated and validator.repaired(a, wall, edge) is None
