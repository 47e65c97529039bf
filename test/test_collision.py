"""Collision checking: boxes, bodies in the world, motion subdivision, shapely vs coal."""

import numpy as np
import pytest
import shapely
from shapely import affinity

from msv_planner.planning import Box, make_checker
from msv_planner.planning.motion import (
    interpolate_many,
    max_vertex_steps,
    subdivide,
    world_vertices,
)
from msv_planner.systems import load_system

RNG = np.random.default_rng(3)
BOUNDS = np.array([[-3.0, -3.0], [3.0, 3.0]])


@pytest.fixture(scope="module")
def arrowhead():
    return load_system("arrowhead")


@pytest.fixture(scope="module")
def arm():
    return load_system("double_pendulum")


def reference_polygon(system, q):
    """The free body at q with shapely's own affine transforms (independent of world_vertices)."""
    body = shapely.Polygon(system.bodies[0].shape.vertices)
    rotated = affinity.rotate(body, q[2], origin=(0, 0), use_radians=True)
    return affinity.translate(rotated, q[0], q[1])


def test_box_corners_rotate_about_the_centre():
    box = Box((1.0, 2.0), (2.0, 1.0), np.pi / 2)
    corners = box.corners()
    assert shapely.Polygon(corners).area == pytest.approx(2.0)
    assert np.allclose(corners.mean(axis=0), [1.0, 2.0])
    assert np.allclose(np.ptp(corners, axis=0), [1.0, 2.0])  # long side now along y


def test_world_vertices_match_shapely_transforms(arrowhead):
    q = np.array([0.4, -1.2, 2.1])
    expected = np.asarray(reference_polygon(arrowhead, q).exterior.coords)[:-1]
    assert np.allclose(world_vertices(arrowhead, q)[0], expected)


def test_arm_vertices_follow_the_links(arm):
    tip = world_vertices(arm, np.array([np.pi / 2, -np.pi / 2]))[0]
    assert np.isclose(tip[:, 1].max(), 1.05)  # link 1 points up (half width 0.05 at the elbow)
    assert np.isclose(tip[:, 0].max(), 1.0)  # link 2 points right from (0, 1)


def test_polygon_checker_agrees_with_shapely(arrowhead):
    boxes = [Box((0.0, 0.0), (1.0, 0.4), 0.3), Box((1.5, 1.0), (0.6, 0.6), 1.0)]
    checker = make_checker(arrowhead, boxes, BOUNDS)
    union = shapely.union_all([shapely.Polygon(b.corners()) for b in boxes])
    frame = shapely.box(*BOUNDS.ravel())
    configurations = np.c_[RNG.uniform(-3, 3, (400, 2)), RNG.uniform(-np.pi, np.pi, 400)]
    got = checker.valid_many(configurations)
    for q, ok in zip(configurations, got):
        body = reference_polygon(arrowhead, q)
        assert ok == (frame.covers(body) and not body.intersects(union))
    assert 0.2 < got.mean() < 0.9


def test_coal_and_shapely_agree_for_the_arm(arm):
    boxes = [Box((1.2, 0.5), (0.4, 0.3), 0.2), Box((-0.8, -1.1), (0.3, 0.5), 1.1)]
    coal_checker = make_checker(arm, boxes, BOUNDS)
    shapely_checker = make_checker(arm, boxes, BOUNDS, backend="shapely")
    assert type(coal_checker).__name__ == "CoalChecker"
    configurations = RNG.uniform(-np.pi, np.pi, (500, 2))
    a, b = coal_checker.valid_many(configurations), shapely_checker.valid_many(configurations)
    assert np.array_equal(a, b)
    assert 0.3 < a.mean() < 0.95
    q = configurations[~a][0]
    assert coal_checker.colliding_obstacles(q) == shapely_checker.colliding_obstacles(q)


def test_explain_names_the_problem(arrowhead):
    checker = make_checker(arrowhead, [Box((1.0, 1.0), (0.5, 0.5))], BOUNDS)
    assert checker.explain(np.array([-1.0, -1.0, 0.0])) is None
    assert "obstacle 0" in checker.explain(np.array([1.0, 1.0, 0.0]))
    assert "out of bounds" in checker.explain(np.array([2.9, 0.0, 0.0]))


@pytest.mark.parametrize("name", ["arrowhead", "double_pendulum"])
def test_interpolate_many_is_the_lie_group_interpolation(name):
    system = load_system(name)
    q0, q1 = system.random_configuration(RNG), system.random_configuration(RNG)
    t = np.array([0.0, 0.3, 0.8, 1.0])
    expected = np.array([system.interpolate(q0, q1, ti) for ti in t])
    assert np.allclose(interpolate_many(system, q0, q1, t), expected, atol=1e-12)


@pytest.mark.parametrize("name", ["arrowhead", "double_pendulum"])
def test_subdivision_bounds_vertex_motion(name):
    system = load_system(name)
    path = np.array([system.random_configuration(RNG) for _ in range(3)])
    path[:, :2] = np.clip(path[:, :2], -1, 1)
    fine = subdivide(system, path, 0.01)
    assert max_vertex_steps(system, fine).max() <= 0.01 + 1e-12
    for row in path:  # the original configurations are kept, in order
        assert np.any(np.all(np.isclose(fine, row), axis=1))
    assert np.allclose(fine[0], path[0]) and np.allclose(fine[-1], path[-1])


def test_motion_through_a_thin_wall_is_invalid(arrowhead):
    checker = make_checker(arrowhead, [Box((0.0, 0.0), (0.02, 4.0))], BOUNDS, resolution=0.01)
    path = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    assert checker.is_valid(path[0]) and checker.is_valid(path[1])
    assert not checker.motion_valid(path)
    assert checker.motion_valid(np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 2.0]]))


def test_bad_arguments_raise(arrowhead):
    with pytest.raises(ValueError, match="resolution"):
        make_checker(arrowhead, [], BOUNDS, resolution=0.0)
    with pytest.raises(ValueError, match="bounds"):
        make_checker(arrowhead, [], [[1, 1], [0, 0]])
    with pytest.raises(ValueError, match="backend"):
        make_checker(arrowhead, [], BOUNDS, backend="fcl")
