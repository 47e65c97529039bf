"""Collision checking: boxes, bodies in the world, motion subdivision, shapely vs coal."""

import coal
import numpy as np
import pinocchio as pin
import pytest
import shapely
from shapely import affinity

from msv_planner.planning import Box, Box3D, make_checker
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
    checker = make_checker(arrowhead, boxes, BOUNDS, margin=0.0)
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


def test_margin_keeps_clearance_from_obstacles_and_border(arrowhead):
    checker = make_checker(arrowhead, [Box((0.0, 0.0), (1.0, 1.0))], BOUNDS, resolution=0.02)
    assert checker.margin == pytest.approx(0.0101)

    def tip_gap(gap):  # the arrowhead's tip (body x = 0.5) at distance gap left of the box
        return np.array([-1.0 - gap, 0.0, 0.0])

    assert not checker.is_valid(tip_gap(0.005)) and checker.is_valid(tip_gap(0.011))
    assert "0.0101 m clearance margin" in checker.explain(tip_gap(0.005))
    assert make_checker(arrowhead, [Box((0.0, 0.0), (1.0, 1.0))], BOUNDS, margin=0.0).is_valid(
        tip_gap(0.005)
    )
    assert not checker.is_valid(np.array([2.495, 0.0, 0.0]))  # tip 5 mm from the border
    assert "margin" in checker.explain(np.array([2.495, 0.0, 0.0]))


def grazed_corner(checker, arrowhead):
    """A rotation in place of the arrowhead, and a 4 mm box whose corner points at the origin
    from 1 mm inside the tip's circle, between the first two configurations the checker tests."""
    path = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.4]])
    first, second = checker.checkpoints(path)[:2, 2]
    angle, size = 0.5 * (first + second), 0.004
    radius = 0.499 + size / np.sqrt(2)  # centre of the box, its near corner at 0.499 m
    box = Box((radius * np.cos(angle), radius * np.sin(angle)), (size, size), angle + np.pi / 4)
    return path, box


def test_without_margin_a_corner_between_checks_is_missed_with_it_not(arrowhead):
    no_margin = make_checker(arrowhead, [], BOUNDS, resolution=0.02, margin=0.0)
    path, box = grazed_corner(no_margin, arrowhead)
    exact = make_checker(arrowhead, [box], BOUNDS, resolution=0.0005, margin=0.0)
    assert not exact.motion_valid(path)  # the tip passes through the corner...
    assert make_checker(arrowhead, [box], BOUNDS, resolution=0.02, margin=0.0).motion_valid(path)
    assert not make_checker(arrowhead, [box], BOUNDS, resolution=0.02).motion_valid(path)


def test_valid_motions_are_collision_free_between_checks(arrowhead):
    """Motions accepted at resolution 0.02 (default margin) never touch an obstacle when
    re-checked every 0.5 mm without a margin."""
    boxes = [Box((0.0, 0.0), (0.6, 0.6), 0.4), Box((1.2, -0.9), (0.3, 1.0), 1.0)]
    checker = make_checker(arrowhead, boxes, BOUNDS, resolution=0.02)
    exact = make_checker(arrowhead, boxes, BOUNDS, resolution=0.0005, margin=0.0)
    accepted = 0
    for _ in range(300):
        start = np.r_[RNG.uniform(-1.5, 1.5, 2), RNG.uniform(-np.pi, np.pi)]
        path = np.array([start, start + RNG.normal(scale=[0.4, 0.4, 0.6])])
        if checker.is_valid(path[0]) and checker.motion_valid(path):
            accepted += 1
            assert exact.motion_valid(path)
    assert accepted > 50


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


def test_motion_valid_within_shrinks_the_obstacles_by_the_tolerance(arrowhead, arm):
    """A motion whose end puts the tip 1 cm into a box (shapely: the arrowhead; coal: the arm's
    tip) is refused; shrunk by 2 cm the box leaves 1 cm of clearance, more than the margin, so the
    motion passes; shrunk by 5 mm it still collides. Obstacles thinner than twice the tolerance
    are dropped."""
    box = Box((0.0, 0.0), (1.0, 1.0))
    checker = make_checker(arrowhead, [box], BOUNDS)
    path = np.array([[-1.5, 0.0, 0.0], [-0.99, 0.0, 0.0]])  # tip from x = -1.0 to -0.49
    assert not checker.motion_valid(path)
    assert checker.motion_valid_within(path, 0.02) and not checker.motion_valid_within(path, 0.005)
    thin = make_checker(arrowhead, [box, Box((-0.7, 0.0), (0.03, 2.0))], BOUNDS)
    assert not thin.motion_valid(path) and thin.motion_valid_within(path, 0.02)
    stretched = np.zeros((2, 2))  # both links along x: the tip at x = 2
    for backend in ("coal", "shapely"):
        arm_checker = make_checker(arm, [Box((2.49, 0.0), (1.0, 1.0))], BOUNDS, backend=backend)
        assert not arm_checker.motion_valid(stretched), backend
        assert arm_checker.motion_valid_within(stretched, 0.03), backend
        assert not arm_checker.motion_valid_within(stretched, 0.005), backend
    with pytest.raises(ValueError, match="tolerance"):
        checker.motion_valid_within(path, -0.01)


def test_bad_arguments_raise(arrowhead):
    with pytest.raises(ValueError, match="resolution"):
        make_checker(arrowhead, [], BOUNDS, resolution=0.0)
    with pytest.raises(ValueError, match="margin"):
        make_checker(arrowhead, [], BOUNDS, margin=-0.01)
    with pytest.raises(ValueError, match="bounds"):
        make_checker(arrowhead, [], [[1, 1], [0, 0]])
    with pytest.raises(ValueError, match="backend"):
        make_checker(arrowhead, [], BOUNDS, backend="fcl")


# ----------------------------------------------------------------------------- 3D boxes, UR5
BOUNDS_3D = np.array([[-2.0, -2.0, -1.0], [2.0, 2.0, 2.0]])
UR5_Q = np.array([0.9, -1.0, 1.7, -2.27, -1.5708, 0.0])


@pytest.fixture(scope="module")
def ur5():
    return load_system("ur5")


def rpy_matrix(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll), written out (independent of Box3D and Pinocchio)."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (np.cos, np.sin))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def links_overlap(ur5, q, center, size, rotation):
    """True when coal says some link box of the UR5 at q overlaps the box (pairwise coal.collide
    on Pinocchio's geometry placements, without the planner's checker)."""
    model, geometry = ur5.model, ur5.geometry_model
    data, geometry_data = model.createData(), pin.GeometryData(geometry)
    pin.framesForwardKinematics(model, data, ur5.to_pinocchio(q))
    pin.updateGeometryPlacements(model, data, geometry, geometry_data)
    box = coal.Box(*size)
    placement = coal.Transform3s(rotation, np.asarray(center, dtype=float))
    for k, obj in enumerate(geometry.geometryObjects):
        link = coal.Transform3s(geometry_data.oMg[k].rotation, geometry_data.oMg[k].translation)
        result = coal.CollisionResult()
        if coal.collide(obj.geometry, link, box, placement, coal.CollisionRequest(), result):
            return True
    return False


def tool_position(ur5, q):
    model, data = ur5.model, ur5.model.createData()
    pin.framesForwardKinematics(model, data, ur5.to_pinocchio(q))
    return data.oMf[model.getFrameId("tool0")].translation.copy()


def test_box3d_corners_follow_the_pose():
    box = Box3D.from_rpy((1.0, 2.0, 3.0), (2.0, 1.0, 0.5), (0.0, 0.0, np.pi / 2))
    corners = box.corners()
    assert np.allclose(corners.mean(axis=0), [1.0, 2.0, 3.0])
    assert np.allclose(np.ptp(corners, axis=0), [1.0, 2.0, 0.5])  # long side now along y
    rpy = (0.3, -0.7, 2.0)
    assert np.allclose(Box3D.from_rpy((0, 0, 0), (1, 1, 1), rpy).rotation(), rpy_matrix(*rpy))
    with pytest.raises(ValueError, match="positive"):
        Box3D((0.0, 0.0, 0.0), (1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="unit quaternion"):
        Box3D((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0, 2.0))


def test_a_box_at_the_end_effector_collides_one_above_it_does_not(ur5):
    tool = tool_position(ur5, UR5_Q)
    at_tool = Box3D(tuple(tool), (0.05, 0.05, 0.05))
    above = Box3D(tuple(tool + [0.0, 0.0, 0.6]), (0.05, 0.05, 0.05))  # inside a planar extrusion
    far = Box3D((1.5, -1.5, 1.5), (0.3, 0.3, 0.3))
    checker = make_checker(ur5, [at_tool, above, far], BOUNDS_3D)
    assert type(checker).__name__ == "CoalChecker"
    assert checker.colliding_obstacles(UR5_Q) == [0]
    assert not checker.is_valid(UR5_Q)
    assert "obstacle 0" in checker.explain(UR5_Q)
    assert make_checker(ur5, [above, far], BOUNDS_3D).is_valid(UR5_Q)


def test_a_rotated_slab_collides_only_at_its_pose(ur5):
    tool = tool_position(ur5, UR5_Q)
    size = (0.6, 0.02, 0.6)  # a thin slab through the tool point, its normal along y ...
    slab = Box3D.from_rpy(tuple(tool + [0.0, 0.15, 0.0]), size, (0.0, 0.0, 0.0))
    turned = Box3D.from_rpy(tuple(tool + [0.0, 0.15, 0.0]), size, (0.0, 0.0, np.pi / 2))
    for box in (slab, turned):  # ... 15 cm beside it: misses; turned about z: crosses the wrist
        expected = links_overlap(ur5, UR5_Q, box.center, box.size, box.rotation())
        assert make_checker(ur5, [box], BOUNDS_3D).is_valid(UR5_Q) == (not expected)
    assert not links_overlap(ur5, UR5_Q, slab.center, size, np.eye(3))
    assert links_overlap(ur5, UR5_Q, turned.center, size, rpy_matrix(0, 0, np.pi / 2))


def test_coal_checker_places_random_3d_boxes_where_coal_says(ur5):
    rng = np.random.default_rng(5)
    boxes = [
        Box3D.from_rpy(
            rng.uniform([-0.8, -0.8, 0.0], [0.8, 0.8, 1.0]),
            rng.uniform(0.05, 0.3, 3),
            rng.uniform(-np.pi, np.pi, 3),
        )
        for _ in range(60)
    ]
    checker = make_checker(ur5, boxes, BOUNDS_3D)
    hits = 0
    for _ in range(4):
        q = rng.uniform(-np.pi, np.pi, 6)
        expected = [
            i
            for i, b in enumerate(boxes)
            if links_overlap(
                ur5, q, b.center, b.size, rpy_matrix(*pin.rpy.matrixToRpy(b.rotation()))
            )
        ]
        assert checker.colliding_obstacles(q) == expected
        hits += len(expected)
    assert 0 < hits < 4 * len(boxes) / 2


def test_spatial_workspace_is_a_3d_box(ur5):
    q = np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0])  # upright: tool at z = 1.0
    assert make_checker(ur5, [], BOUNDS_3D).is_valid(q)
    low_ceiling = np.array([[-2.0, -2.0, -1.0], [2.0, 2.0, 0.8]])
    reason = make_checker(ur5, [], low_ceiling).explain(q)
    assert "out of bounds" in reason and "[-1, 0.8]" in reason


def test_obstacles_and_bounds_must_fit_the_system(ur5, arm):
    with pytest.raises(ValueError, match="takes Box3D"):
        make_checker(ur5, [Box((0.5, 0.5), (0.2, 0.2))], BOUNDS_3D)
    with pytest.raises(ValueError, match="takes 2D Box"):
        make_checker(arm, [Box3D((0.5, 0.5, 0.0), (0.2, 0.2, 0.2))], BOUNDS)
    with pytest.raises(ValueError, match="z_min"):
        make_checker(ur5, [], BOUNDS)


# ----------------------------------------------------------------------------- issue 14
def test_rod3d_is_checked_against_3d_boxes_with_coal():
    from msv_planner.planning.collision import CoalChecker

    rod3d = load_system("rod3d")  # 1 x 0.1 x 0.1 m along x
    bounds = np.array([[-3.0, -3.0, -3.0], [3.0, 3.0, 3.0]])
    inside = Box3D((0.3, 0.0, 0.0), (0.02, 0.02, 0.02))  # within the rod's volume: contained
    beside = Box3D((0.0, 0.2, 0.0), (0.1, 0.1, 0.1))  # 0.1 m away from its side
    checker = make_checker(rod3d, [beside, inside], bounds, margin=0.0)
    assert isinstance(checker, CoalChecker)
    identity = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    assert checker.colliding_obstacles(identity) == [1]
    turned = identity.copy()
    turned[3:] = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]  # along y: through both boxes
    assert checker.colliding_obstacles(turned) == [0]
    moved = identity + [0.0, 0.0, 1.0, 0, 0, 0, 0]
    assert checker.is_valid(moved) and not checker.is_valid(identity)
    assert "obstacle 1" in checker.explain(identity)


def test_many_boxes_are_indexed_once_and_agree_with_brute_force(arrowhead, arm):
    from msv_planner.planning.collision import box_corners
    from msv_planner.planning.motion import world_vertices

    rng = np.random.default_rng(0)
    boxes = [
        Box((float(x), float(y)), (0.05, 0.05), float(a))
        for x, y, a in zip(*rng.uniform(-4.9, 4.9, (2, 20000)), rng.uniform(-1, 1, 20000))
    ]
    bounds = np.array([[-5.0, -5.0], [5.0, 5.0]])
    checker = make_checker(arrowhead, boxes, bounds, margin=0.0)
    grown = shapely.polygons(box_corners(boxes))
    for _ in range(20):
        q = np.r_[rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi)]
        body = shapely.Polygon(world_vertices(arrowhead, q)[0])
        brute = np.flatnonzero(shapely.intersects(grown, body)).tolist()
        assert checker.colliding_obstacles(q) == brute
        assert checker.is_valid(q) == (not brute)
    arm_checker = make_checker(arm, boxes, bounds)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        hits = arm_checker.colliding_obstacles(q)
        assert arm_checker.is_valid(q) == (not hits)
        for i in hits[:3]:  # each named box collides on its own
            assert not make_checker(arm, [boxes[i]], bounds).is_valid(q)
