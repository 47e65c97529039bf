"""Systems layer: coordinates, Lie group round trips, F against physics and symbolic kinematics."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
import shapely
from shapely import affinity

from msv_planner.planning.motion import subdivide
from msv_planner.systems import (
    BUILTIN_SYSTEMS,
    UrdfError,
    load_system,
    planar_arm,
    planar_arm_urdf,
)
from msv_planner.systems.builders import PLANAR_ARM_THICKNESS
from msv_planner.systems.symbolic import symbolic_link_twists, symbolic_swept_volume_rate
from msv_planner.systems.urdf import arm_from_urdf

RNG = np.random.default_rng(7)


@pytest.fixture(scope="module", params=BUILTIN_SYSTEMS)
def system(request):
    return load_system(request.param)


def test_round_trips(system):
    for _ in range(20):
        q = system.random_configuration(RNG)
        v = RNG.uniform(-1, 1, size=system.nv)  # turns below pi: the log is the same vector
        assert np.allclose(system.difference(q, system.integrate(q, v)), v, atol=1e-9)
        assert np.allclose(
            system.to_pinocchio(system.from_pinocchio(system.to_pinocchio(q))),
            system.to_pinocchio(q),
        )
        q1 = system.random_configuration(RNG)
        assert np.allclose(system.difference(system.interpolate(q, q1, 1.0), q1), 0, atol=1e-9)


def test_batched_lie_group_operations_match_pinocchio_row_by_row(system):
    q0 = np.array([system.random_configuration(RNG) for _ in range(50)])
    q1 = np.array([system.random_configuration(RNG) for _ in range(50)])
    v = RNG.uniform(-1, 1, size=(50, system.nv)) * np.logspace(-9, 0, 50)[:, None]  # turns < pi
    model, to_pin = system.model, system.to_pinocchio
    logs = [pin.difference(model, to_pin(a), to_pin(b)) for a, b in zip(q0, q1)]
    assert np.allclose(system.difference_many(q0, q1), logs, atol=1e-7)  # SE(2) log: 1e-8 off
    reached = system.integrate_many(q0, v)
    exps = [pin.integrate(model, to_pin(a), w) for a, w in zip(q0, v)]
    assert np.allclose([to_pin(q) for q in reached], exps, atol=1e-12)  # angles as (cos, sin)
    assert np.allclose(system.difference_many(q0, reached), v, atol=1e-9)
    with pytest.raises(ValueError, match="configuration 2 contains NaN or inf"):
        system.validate_configurations(np.vstack([q0[:2], np.full(system.nq, np.inf)]))


def test_a_half_turn_step_is_subdivided_along_the_systems_own_interpolation():
    """Exactly pi: every checkpoint of the batched subdivision lies on ``system.interpolate``
    (the same turning direction), in order."""
    for name in ("arrowhead", "double_pendulum"):
        system = load_system(name)
        q0 = system.random_configuration(RNG)
        q1 = q0.copy()
        q1[system.circular] += np.pi
        refined = subdivide(system, np.array([q0, q1]), 0.05)[:-1]  # the last row is q1 itself
        turn = system.difference(q0, q1)
        k = int(np.flatnonzero(system.circular)[0])
        fractions = (refined[:, k] - q0[k]) / turn[k]
        assert len(refined) > 10 and np.all(np.diff(fractions) > 0) and fractions[-1] < 1
        expected = [system.interpolate(q0, q1, t) for t in fractions]
        assert np.allclose(refined, expected, atol=1e-9)


def test_norm_properties_of_f(system):
    for _ in range(20):
        q = system.random_configuration(RNG)
        v, w = RNG.normal(size=(2, system.nv))
        f = system.swept_volume_rate
        assert f(q, np.zeros(system.nv)) == 0.0
        assert f(q, v) > 0
        assert f(q, -2.5 * v) == pytest.approx(2.5 * f(q, v), rel=1e-12)
        assert f(q, v + w) <= f(q, v) + f(q, w) + 1e-12


def test_rigid_body_f_is_left_invariant():
    rod = load_system("rod")
    v = np.array([0.3, -1.0, 0.7])
    values = [rod.swept_volume_rate(rod.random_configuration(RNG), v) for _ in range(5)]
    assert np.allclose(values, values[0], rtol=1e-12)
    assert values[0] == pytest.approx(rod.bodies[0].shape.swept_volume_rate(v), rel=1e-12)


def test_rod_translating_along_its_axis_sweeps_width_times_speed():
    rod = load_system("rod")
    assert rod.swept_volume_rate(np.zeros(3), np.array([2.0, 0, 0])) == pytest.approx(0.1 * 2.0)


def _arm_area(system, q):
    polygons = []
    data = system.model.createData()
    pin.forwardKinematics(system.model, data, system.to_pinocchio(q))
    for body in system.bodies:
        placement = data.oMi[body.joint_id]
        xy = body.shape.vertices @ placement.rotation[:2, :2].T + placement.translation[:2]
        polygons.append(shapely.Polygon(xy))
    return polygons


@pytest.mark.parametrize("name", ["double_pendulum", "triple_pendulum"])
def test_planar_arm_f_matches_finite_difference_of_swept_area(name):
    """F = lim (area swept by each link between q and q + t v) / t, per link (links may overlap)."""
    system = load_system(name)
    t = 1e-6
    for _ in range(5):
        q = system.random_configuration(RNG)
        v = RNG.normal(size=system.nv)
        before, after = _arm_area(system, q), _arm_area(system, q + t * v)
        swept = sum(b.difference(a).area for a, b in zip(before, after))
        assert system.swept_volume_rate(q, v) == pytest.approx(swept / t, rel=1e-4)


def test_box_arm_3d_f_is_thickness_times_planar_f():
    urdf = planar_arm_urdf([1.0, 0.7, 0.5], width=0.12, thickness=0.03)
    planar, spatial = arm_from_urdf(urdf, planar=True), arm_from_urdf(urdf, planar=False)
    for _ in range(20):
        q = planar.random_configuration(RNG)
        v = RNG.normal(size=planar.nv)
        assert spatial.swept_volume_rate(q, v) == pytest.approx(
            0.03 * planar.swept_volume_rate(q, v), rel=1e-9
        )


def test_shipped_planar_arm_urdfs_match_their_definition():
    system = load_system("double_pendulum")
    built = planar_arm([1.0, 1.0], 0.1)
    assert PLANAR_ARM_THICKNESS > 0
    for _ in range(5):
        q, v = RNG.normal(size=2), RNG.normal(size=2)
        assert system.swept_volume_rate(q, v) == pytest.approx(built.swept_volume_rate(q, v))


@pytest.mark.parametrize("name", ["double_pendulum", "triple_pendulum"])
def test_symbolic_kinematics_agree_with_pinocchio(name):
    system = load_system(name)
    twists = symbolic_link_twists(system)
    rate = symbolic_swept_volume_rate(system)
    for _ in range(10):
        q, v = system.random_configuration(RNG), RNG.normal(size=system.nv)
        assert np.allclose(np.asarray(twists(q, v)).T, system.link_twists(q, v), atol=1e-12)
        assert float(rate(q, v, 1e-9)) == pytest.approx(system.swept_volume_rate(q, v), rel=1e-6)


def test_symbolic_kinematics_agree_on_a_spatial_arm():
    urdf = """<robot name="spatial"><link name="base"/>
    <link name="l1"><collision><origin xyz="0 0 0.2"/><geometry><box size="0.1 0.1 0.4"/></geometry>
    </collision></link><link name="l2"><collision><origin xyz="0.2 0 0" rpy="0.3 0 0"/>
    <geometry><box size="0.4 0.05 0.05"/></geometry></collision></link>
    <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.4"
    rpy="0.2 0.1 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
    </joint></robot>"""
    system = arm_from_urdf(urdf)
    twists = symbolic_link_twists(system)
    for _ in range(10):
        q, v = RNG.uniform(-3, 3, size=2), RNG.normal(size=2)
        assert np.allclose(np.asarray(twists(q, v)).T, system.link_twists(q, v), atol=1e-12)


def test_rigid_body_symbolic_f_matches_numeric():
    for name in ("arrowhead", "rod3d"):
        system = load_system(name)
        rate = symbolic_swept_volume_rate(system)
        q = system.random_configuration(RNG)
        v = RNG.normal(size=system.nv)
        assert float(rate(q, v, 1e-9)) == pytest.approx(system.swept_volume_rate(q, v), rel=1e-5)
        vs = ca.SX.sym("v", system.nv)
        gradient = ca.Function("g", [vs], [ca.jacobian(rate(q, vs, 1e-3), vs)])
        assert np.all(np.isfinite(np.asarray(gradient(v))))


def test_se2_configuration_coordinates():
    rod = load_system("rod")
    q = np.array([0.3, -0.2, 2.0])
    placement = rod.to_pinocchio(q)
    assert np.allclose(placement, [0.3, -0.2, np.cos(2.0), np.sin(2.0)])
    assert np.allclose(rod.from_pinocchio(placement), q)


@pytest.mark.parametrize(
    ("q", "message"),
    [
        ([0.0, 0.0], "shape"),
        ([0.0, np.nan, 0.0], "NaN"),
        ([0.0, 0.0, np.inf], "NaN or inf"),
    ],
)
def test_bad_configurations_are_named(q, message):
    with pytest.raises(ValueError, match=message):
        load_system("rod").validate_configuration(q)


def test_bad_quaternion_and_limits_are_named():
    with pytest.raises(ValueError, match="quaternion"):
        load_system("rod3d").validate_configuration([0, 0, 0, 0, 0, 0, 2.0])
    urdf = (
        planar_arm_urdf([1.0])
        .replace('type="continuous"', 'type="revolute"')
        .replace(
            '<axis xyz="0 0 1"/>',
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>',
        )
    )
    with pytest.raises(ValueError, match="outside its limits"):
        arm_from_urdf(urdf, planar=True).validate_configuration([1.5])


def test_unknown_system_and_bad_urdf_are_named(tmp_path):
    with pytest.raises(ValueError, match="unknown system 'banana'"):
        load_system("banana")
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(UrdfError, match="failed to parse"):
        load_system(broken)
    with pytest.raises(UrdfError, match="not found"):
        load_system(str(tmp_path / "missing.urdf"))


def test_urdf_without_geometry_is_rejected():
    with pytest.raises(UrdfError, match="no collision geometry"):
        arm_from_urdf('<robot name="bare"><link name="a"/></robot>')


def test_footprint_of_a_rotated_link_is_in_the_joint_frame():
    arm = planar_arm([2.0], width=0.2)
    polygon = shapely.Polygon(arm.bodies[0].shape.vertices)
    expected = affinity.translate(shapely.box(-1.0, -0.1, 1.0, 0.1), 1.0, 0.0)
    assert polygon.symmetric_difference(expected).area < 1e-12
