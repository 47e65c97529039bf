"""3D systems: SE(3) geodesics of rod3d, the 3D union bound, and the UR5 arm from URDF."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from msv_planner.metric import RiemannianMetric, SweptVolumeMetric, distance, geodesic
from msv_planner.metric.bounds import union_lower_bound_3d
from msv_planner.metric.riemannian import coordinate_difference
from msv_planner.metric.shooting_se3 import (
    SE3ShootingProblem,
    configurations_from_chart,
    long_way,
    placement_of_chart,
    relative_chart,
    se3_log,
)
from msv_planner.systems import load_system, planar_arm_urdf
from msv_planner.systems.batched import link_twists_many
from msv_planner.systems.symbolic import symbolic_link_twists, symbolic_swept_volume_rate
from msv_planner.systems.urdf import arm_from_urdf

RNG = np.random.default_rng(17)


def _action(system, path, substeps=1):
    """Action recomputed step by step from the system's own Lie group operations and F: each step
    cut into ``substeps`` pieces, midpoint rule (exact for free bodies, F being constant)."""
    total = 0.0
    for q0, q1 in zip(path[:-1], path[1:]):
        w = system.difference(q0, q1)
        for t in (np.arange(substeps) + 0.5) / substeps:
            total += system.swept_volume_rate(system.integrate(q0, t * w), w) / substeps
    return total


def _turned(system, path):
    """Total rotation angle (rad) of an SE(3) path: sum of the step rotation angles."""
    return sum(np.linalg.norm(system.difference(q0, q1)[3:]) for q0, q1 in zip(path, path[1:]))


@pytest.fixture(scope="module")
def rod3d():
    return load_system("rod3d")


@pytest.fixture(scope="module")
def rod3d_pairs(rod3d):
    rng = np.random.default_rng(3)
    msv = SweptVolumeMetric(rod3d)
    results = []
    for _ in range(3):
        a, b = rod3d.random_configuration(rng), rod3d.random_configuration(rng)
        results.append((a, b, msv.geodesic(a, b), msv.geodesic(b, a)))
    return results


# ---------------------------------------------------------------------- SE(3) closed forms
def test_closed_form_se3_log_matches_pinocchio_and_has_finite_derivatives():
    a, b = ca.SX.sym("a", 6), ca.SX.sym("b", 6)
    log = ca.Function("log", [a, b], [se3_log(a, b)])
    x = ca.vertcat(a, b)
    hessian = ca.Function("h", [a, b], [ca.hessian(ca.sumsqr(se3_log(a, b)), x)[0]])
    for scale in (0.0, 1e-9, 1e-4, 0.3, 1.5):
        ga = RNG.normal(size=6)
        gb = ga + scale * RNG.normal(size=6)
        expected = pin.log6(placement_of_chart(ga).actInv(placement_of_chart(gb))).vector
        assert np.allclose(np.asarray(log(ga, gb)).ravel(), expected, atol=1e-12)
        assert np.all(np.isfinite(np.asarray(hessian(ga, gb))))


def test_the_chart_represents_both_ways_round():
    g = np.r_[0.1, -0.2, 0.3, 0.0, 0.0, np.radians(170)]
    other = long_way(g)
    assert np.linalg.norm(other[3:]) == pytest.approx(np.radians(190))
    assert np.allclose(placement_of_chart(other).homogeneous, placement_of_chart(g).homogeneous)
    assert long_way(np.zeros(6)) is None


# ---------------------------------------------------------------------- rod3d geodesics
def test_rod3d_paths_start_and_end_exactly(rod3d_pairs):
    for a, b, forward, _ in rod3d_pairs:
        assert forward.success, forward.status
        assert np.array_equal(forward.path[0], a)
        assert np.array_equal(forward.path[-1], b)
        assert np.allclose(np.linalg.norm(forward.path[:, 3:], axis=1), 1.0)


def test_rod3d_length_is_the_recomputed_action(rod3d, rod3d_pairs):
    for _, _, forward, backward in rod3d_pairs:
        for result in (forward, backward):
            assert result.length == pytest.approx(_action(rod3d, result.path), rel=1e-12)


def test_rod3d_distance_is_symmetric_within_one_percent(rod3d_pairs):
    for _, _, forward, backward in rod3d_pairs:
        assert forward.length == pytest.approx(backward.length, rel=0.01)


def test_rod3d_bounds_hold(rod3d, rod3d_pairs):
    riemannian = RiemannianMetric(rod3d)
    for a, b, forward, _ in rod3d_pairs:
        bound = union_lower_bound_3d(rod3d, a, b, samples=5000)
        assert bound.bound <= bound.estimate
        assert bound.bound <= forward.length
        assert forward.length <= riemannian.geodesic(a, b).swept_volume * (1 + 1e-9)
        assert forward.upper_bound == pytest.approx(riemannian.geodesic(a, b).swept_volume)


def test_translation_along_the_rod3d_axis_sweeps_its_section_and_meets_the_union_bound(rod3d):
    a, b = rod3d.neutral(), np.r_[0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    exact = 0.1 * 0.1 * 0.3  # m^3: cross-section times distance = V(B_b minus B_a)
    assert geodesic(rod3d, a, b).length == pytest.approx(exact, rel=0.005)
    bound = union_lower_bound_3d(rod3d, a, b, samples=20000)
    assert abs(bound.estimate - exact) <= 4 * bound.standard_error
    assert bound.bound <= exact
    far = union_lower_bound_3d(rod3d, a, np.r_[5.0, 0, 0, 0, 0, 0, 1])
    assert far.estimate == far.bound == pytest.approx(0.01) and far.standard_error == 0


def test_rod3d_distance_to_itself_is_zero_and_left_invariant(rod3d):
    q = rod3d.random_configuration(RNG)
    assert distance(rod3d, q, q) == pytest.approx(0.0, abs=1e-12)  # q^-1 q: round-off
    a = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, np.sin(0.6), np.cos(0.6)]
    b = np.r_[0.4, 0.1, -0.2, np.sin(0.5), 0.0, 0.0, np.cos(0.5)]
    g = rod3d.random_configuration(RNG)
    moved = [rod3d.integrate(g, rod3d.difference(rod3d.neutral(), q)) for q in (a, b)]
    assert distance(rod3d, *moved) == pytest.approx(distance(rod3d, a, b), rel=1e-6)


def test_the_long_way_round_is_a_candidate_and_solvable(rod3d):
    """A 170 deg turn about z: both lifts are screened; the long one (190 deg) is a valid path.

    For rod3d the short way won in every case tried (24 turns of 0.5 to pi rad, some near pi);
    here the long-way solution is checked directly: it turns more than pi, ends exactly at the
    goal, and its length is the action of its path and not below the metric's answer.
    """
    a = rod3d.neutral()
    b = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, np.sin(np.radians(85)), np.cos(np.radians(85))]
    msv = SweptVolumeMetric(rod3d, steps=12)
    result = msv.geodesic(a, b)
    names = [name for name, _ in result.candidates]  # two lifts, the same guesses for each
    half = len(names) // 2
    assert len(names) == 2 * half and names[:half] == names[half:]
    assert "straight line" in names and "rotation bump z+0.5" in names
    assert _turned(rod3d, result.path) < np.pi
    # The straight turn about z is optimal here; the smoothed problem lands within 1e-3 of it (|f|
    # is smoothed at eps = 1e-3 s_ref and the top and bottom faces sit exactly at f = 0).
    straight = rod3d.swept_volume_rate(a, np.r_[0, 0, 0, 0, 0, 1.0]) * np.radians(170)
    assert result.length == pytest.approx(straight, rel=1e-3)

    problem = SE3ShootingProblem(rod3d, 12)
    start, goal = np.zeros(6), long_way(relative_chart(a, b))
    path = start + np.linspace(0, 1, 13)[:, None] * (goal - start)
    scale = 0.01
    for eps, reg in ((1e-1, 1e-2), (1e-2, 1e-4), (1e-3, 0.0)):
        path, status, _ = problem.solve(start, goal, path, eps * scale, reg)
    assert status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    configurations = configurations_from_chart(path, a)
    assert np.allclose(configurations[-1, :3], b[:3], atol=1e-12)
    assert np.allclose(configurations[-1, 3:], -b[3:], atol=1e-12)  # the other square root of b
    assert _turned(rod3d, configurations) > np.pi
    long_length = _action(rod3d, configurations)
    assert result.length <= long_length * (1 + 1e-9)


def test_union_bound_3d_rejects_planar_bodies():
    with pytest.raises(ValueError, match="SE\\(3\\) rigid body"):
        union_lower_bound_3d(load_system("rod"), np.zeros(3), np.ones(3))


# ---------------------------------------------------------------------- UR5 and 3D arms
@pytest.fixture(scope="module")
def ur5():
    return load_system("ur5")


def _dh_tool(q):
    """UR5 tool pose from the published DH parameters, in the DH base frame."""
    a = [0, -0.425, -0.39225, 0, 0, 0]
    d = [0.089159, 0, 0, 0.10915, 0.09465, 0.0823]
    alpha = [np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0]
    pose = np.eye(4)
    for qi, ai, di, al in zip(q, a, d, alpha):
        ct, st, ca_, sa = np.cos(qi), np.sin(qi), np.cos(al), np.sin(al)
        pose = pose @ np.array(
            [
                [ct, -st * ca_, st * sa, ai * ct],
                [st, ct * ca_, -ct * sa, ai * st],
                [0, sa, ca_, di],
                [0, 0, 0, 1],
            ]
        )
    return pose


def test_ur5_is_a_3d_arm_with_the_dh_kinematics(ur5):
    assert (ur5.kind, ur5.planar, ur5.nq) == ("arm", False, 6)
    assert np.allclose(ur5.upper, 2 * np.pi) and np.allclose(ur5.lower, -2 * np.pi)
    model, data = ur5.model, ur5.model.createData()
    tool = model.getFrameId("tool0")
    base = np.diag([-1.0, -1.0, 1.0])  # the DH base frame is base_link turned by pi about z
    for _ in range(5):
        q = ur5.random_configuration(RNG)
        pin.framesForwardKinematics(model, data, ur5.to_pinocchio(q))
        expected = _dh_tool(q)
        assert np.allclose(base @ data.oMf[tool].translation, expected[:3, 3], atol=1e-12)
        assert np.allclose(base @ data.oMf[tool].rotation, expected[:3, :3], atol=1e-12)


def test_ur5_integrate_reaches_far_configurations(ur5):
    for _ in range(20):
        q, q1 = ur5.random_configuration(RNG), ur5.random_configuration(RNG)
        assert np.allclose(ur5.difference(ur5.interpolate(q, q1, 1.0), q1), 0, atol=1e-9)


def test_ur5_symbolic_twists_and_f_match_pinocchio(ur5):
    twists, rate = symbolic_link_twists(ur5), symbolic_swept_volume_rate(ur5)
    for _ in range(5):
        q, v = ur5.random_configuration(RNG), RNG.normal(size=6)
        assert np.allclose(np.asarray(twists(q, v)).T, ur5.link_twists(q, v), atol=1e-12)
        assert float(rate(q, v, 1e-9)) == pytest.approx(ur5.swept_volume_rate(q, v), rel=1e-6)


def test_ur5_f_is_a_norm_on_joint_rates(ur5):
    for _ in range(10):
        q = ur5.random_configuration(RNG)
        v, w = RNG.normal(size=(2, 6))
        f = ur5.swept_volume_rate
        assert f(q, np.zeros(6)) == 0.0 and f(q, v) > 0
        assert f(q, -2.5 * v) == pytest.approx(2.5 * f(q, v), rel=1e-12)
        assert f(q, v + w) <= f(q, v) + f(q, w) + 1e-12


def test_thin_box_arm_symbolic_3d_f_is_thickness_times_planar_f():
    urdf = planar_arm_urdf([1.0, 0.7], width=0.12, thickness=0.03)
    planar, spatial = arm_from_urdf(urdf, planar=True), arm_from_urdf(urdf, planar=False)
    rate_2d, rate_3d = symbolic_swept_volume_rate(planar), symbolic_swept_volume_rate(spatial)
    for _ in range(5):
        q, v = RNG.normal(size=2), RNG.normal(size=2)
        assert float(rate_3d(q, v, 1e-9)) == pytest.approx(
            0.03 * float(rate_2d(q, v, 1e-9)), rel=1e-6
        )


def test_ur5_geodesic_ends_exactly_and_its_length_is_its_action(ur5):
    # Bounded joints have no lifts: one goal, the straight line and its perturbations as guesses.
    a = np.array([-5.0, -4.6, -5.2, -4.8, -5.1, -4.9])
    b = np.array([-4.4, -5.3, -4.6, -5.4, -4.5, -5.5])
    metric = SweptVolumeMetric(ur5, steps=8)
    result = metric.geodesic(a, b)
    assert result.success, result.status
    names = [name for name, _ in result.candidates]  # one lift: every guess once
    assert len(names) == len(set(names)) and "straight line" in names
    assert np.array_equal(result.path[0], a) and np.array_equal(result.path[-1], b)
    # the Gauss-Legendre rule of each step against a fine subdivision of it (0.1 %)
    assert result.length == pytest.approx(_action(ur5, result.path, substeps=32), rel=1e-3)
    assert result.length <= RiemannianMetric(ur5, steps=8).geodesic(a, b).length * (1 + 1e-9)


@pytest.mark.parametrize("name", ["ur5", "double_pendulum", "triple_pendulum"])
def test_batched_twists_and_f_match_pinocchio(name):
    system = load_system(name)
    q = np.array([system.random_configuration(RNG) for _ in range(40)])
    v = RNG.normal(size=(40, system.nv))
    expected = np.array([system.link_twists(qi, vi) for qi, vi in zip(q, v)])  # Pinocchio, per row
    assert np.allclose(link_twists_many(system, q, v), expected, atol=1e-12)
    if system.planar:
        expected = expected[..., [0, 1, 5]]
    rates = sum(b.shape.swept_volume_rate(expected[:, i]) for i, b in enumerate(system.bodies))
    assert np.allclose(system.swept_volume_rates(q, v), rates, rtol=1e-12)
    with pytest.raises(ValueError, match="expected q"):
        link_twists_many(system, q[:, :-1], v)


def test_ur5_joints_are_intervals_not_circles(ur5):
    """+-2 pi revolute joints: q and q + 2 pi are different joint states, so no wrapping, no lifts."""
    assert not ur5.circular.any()
    a = np.array([6.0, -6.0, 0.0, 3.0, -3.0, 0.0])
    b = np.array([-6.0, 6.0, 0.5, -3.0, 3.0, 2.0])
    assert np.allclose(coordinate_difference(ur5, a, b), b - a)  # the direct way, always
    riemannian = RiemannianMetric(ur5, steps=8)
    result = riemannian.geodesic(a, b)
    assert np.all(np.abs(result.path) <= 2 * np.pi + 1e-12)
    assert np.array_equal(result.path[-1], b) and not result.lift.size
    assert riemannian.dist(a, b) == pytest.approx(riemannian.dist(b, a), rel=1e-12)
    assert np.allclose(ur5.integrate(a, b - a), b)  # integrate never shifts a bounded joint by 2 pi
