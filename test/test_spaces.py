"""Configuration spaces: the SE(2) frame change written once, closed forms against Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from msv_planner.systems import JointSpace, SE2Space, SE3Space, load_system


def _poses(rng, count):
    return np.column_stack([rng.uniform(-2, 2, (count, 2)), rng.uniform(-np.pi, np.pi, count)])


def test_se2_relative_and_compose_are_inverse_frame_changes():
    rng = np.random.default_rng(0)
    a, b = _poses(rng, 50), _poses(rng, 50)
    g = SE2Space.relative(a, b)
    assert np.all((g[:, 2] >= -np.pi) & (g[:, 2] < np.pi))
    back = SE2Space.compose(a, g)
    assert np.allclose(back[:, :2], b[:, :2], atol=1e-12)
    assert np.allclose(np.cos(back[:, 2] - b[:, 2]), 1.0)
    # against Pinocchio's SE(2) group: a^-1 b
    for pa, pb, pg in zip(a[:5], b[:5], g[:5]):
        ma = pin.SE3(pin.rpy.rpyToMatrix(0, 0, pa[2]), np.r_[pa[:2], 0.0])
        mb = pin.SE3(pin.rpy.rpyToMatrix(0, 0, pb[2]), np.r_[pb[:2], 0.0])
        rel = ma.actInv(mb)
        assert np.allclose(rel.translation[:2], pg[:2], atol=1e-12)


def test_se2_closed_forms_match_pinocchio():
    rod = load_system("rod")
    rng = np.random.default_rng(1)
    a, b = _poses(rng, 20), _poses(rng, 20)
    twists = rod.space.difference_many(a, b)
    for pa, pb, w in zip(a, b, twists):
        expected = pin.difference(rod.model, rod.to_pinocchio(pa), rod.to_pinocchio(pb))
        assert np.allclose(w, expected, atol=1e-7)  # Pinocchio's SE(2) log: about 1e-8
    reached = rod.integrate_many(a, twists)
    assert np.allclose(reached[:, :2], b[:, :2], atol=1e-12)
    assert np.allclose(np.cos(reached[:, 2] - b[:, 2]), 1.0)


def test_placing_a_body_is_the_frame_change_of_its_vertices():
    rod = load_system("rod")
    vertices = rod.bodies[0].shape.vertices
    pose = np.array([0.3, -0.2, 0.7])
    placed = SE2Space.place(pose, vertices)[0]
    expected = np.array([SE2Space.compose(pose, np.r_[v, 0.0])[:2] for v in vertices])
    assert np.allclose(placed, expected, atol=1e-15)


@pytest.mark.parametrize(
    ("name", "cls", "circular"),
    [
        ("rod", SE2Space, [False, False, True]),
        ("rod3d", SE3Space, [False] * 7),
        ("double_pendulum", JointSpace, [True, True]),
        ("ur5", JointSpace, [False] * 6),
    ],
)
def test_every_system_holds_its_space(name, cls, circular):
    system = load_system(name)
    assert isinstance(system.space, cls) and system.space.kind == system.kind
    assert list(system.circular) == circular
    q = system.random_configuration(np.random.default_rng(2))
    assert np.allclose(system.from_pinocchio(system.to_pinocchio(q)), q)


@pytest.mark.parametrize("name", ["double_pendulum", "ur5"])
def test_batched_joint_placements_match_pinocchio(name):
    from msv_planner.systems.batched import joint_placements_many

    system = load_system(name)
    rng = np.random.default_rng(4)
    q = np.array([system.random_configuration(rng) for _ in range(20)])
    rotations, translations = joint_placements_many(system, q)
    data = system.model.createData()
    for k, row in enumerate(q):
        pin.forwardKinematics(system.model, data, system.to_pinocchio(row))
        for j in range(system.model.njoints):
            assert np.allclose(rotations[k, j], data.oMi[j].rotation, atol=1e-12)
            assert np.allclose(translations[k, j], data.oMi[j].translation, atol=1e-12)


@pytest.mark.parametrize("name", ["rod", "rod3d"])
def test_free_body_poses_and_twists_round_trip(name):
    system = load_system(name)
    space = system.space
    assert space.rigid_body and system.is_rigid_body
    rng = np.random.default_rng(5)
    q = system.random_configuration(rng)
    position, quaternion = space.pose(q)
    assert len(position) == 3 and np.isclose(np.linalg.norm(quaternion), 1.0)
    back = space.from_pose(position, quaternion)
    assert np.allclose(system.difference(q, back), 0.0, atol=1e-12)
    v = rng.normal(size=system.nv)
    linear, angular = space.spatial_twist(v)
    assert np.allclose(space.from_spatial_twist(linear, angular), v)
    parts = space.twist_parts
    assert np.allclose(np.linalg.norm(linear), np.linalg.norm(v[parts[0]]))
    assert np.allclose(np.linalg.norm(angular), np.linalg.norm(v[parts[1]]))
    assert space.position_dims == parts[0].stop


def test_an_arm_is_no_free_body():
    space = load_system("double_pendulum").space
    assert not space.rigid_body and space.position_dims == 0 and space.twist_parts is None
    with pytest.raises(ValueError, match="not a free body"):
        space.pose(np.zeros(2))


@pytest.mark.parametrize("name", ["rod", "double_pendulum"])
def test_table_chart_line_ends_at_the_pair(name):
    """The chart line of a pair's table coordinates, taken back to the world from the pair's
    start, ends at the pair's end (up to 2 pi on the angles)."""
    system = load_system(name)
    space = system.space
    rng = np.random.default_rng(6)
    a, b = system.random_configuration(rng), system.random_configuration(rng)
    point = space.table_coordinates(a[None], b)
    start, displacement = space.chart_line(point)
    path = space.from_chart(a, np.vstack([start, start + displacement]))
    assert np.allclose(path[0], a)
    assert np.allclose(system.difference(path[-1], b), 0.0, atol=1e-9)
    assert len(space.table_periodic) == point.shape[1] == 3
