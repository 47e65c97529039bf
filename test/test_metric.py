"""Metric layer: MSV geodesics and d' against their defining properties and the Riemannian baseline."""

import numpy as np
import pytest

from msv_planner import metric
from msv_planner.metric import (
    RiemannianMetric,
    SweptVolumeMetric,
    distance,
    geodesic,
    path_swept_volume,
)
from msv_planner.metric.bounds import union_lower_bound
from msv_planner.metric.riemannian import coordinate_difference
from msv_planner.systems import load_system

PLANAR = ["rod", "arrowhead", "bracket", "double_pendulum", "triple_pendulum"]


@pytest.fixture(scope="module", params=PLANAR)
def pairs(request):
    system = load_system(request.param)
    rng = np.random.default_rng(3)
    msv = SweptVolumeMetric(system)
    results = []
    for _ in range(3):
        a, b = system.random_configuration(rng), system.random_configuration(rng)
        results.append((a, b, msv.geodesic(a, b), msv.geodesic(b, a)))
    return system, results


def test_paths_start_and_end_at_the_requested_configurations(pairs):
    system, results = pairs
    for a, b, forward, _ in results:
        assert forward.success, forward.status
        assert np.array_equal(forward.path[0], a)
        lift = np.zeros(system.nq)
        lift[system.circular] = 2 * np.pi * forward.lift
        assert np.allclose(forward.path[-1], b + lift, atol=1e-12)
        assert np.all(np.abs(np.diff(forward.path[:, system.circular], axis=0)) < np.pi)


def _fine_action(system, path, substeps=64):
    """The action of a path with each step subdivided along the chart geodesic (midpoint rule on
    ``substeps`` pieces): an independent reference for the length."""
    total = 0.0
    for q0, q1 in zip(path, path[1:]):
        w = system.difference(q0, q1)
        for t in (np.arange(substeps) + 0.5) / substeps:
            total += system.swept_volume_rate(system.integrate(q0, t * w), w) / substeps
    return total


def test_length_is_the_exact_action_of_the_returned_path(pairs):
    system, results = pairs
    for _, _, forward, _ in results:
        # arms: the Gauss-Legendre rule of each step against a fine subdivision (0.1 %)
        assert forward.length == pytest.approx(_fine_action(system, forward.path), rel=1e-3)


def test_arm_lengths_are_exact_actions_on_many_triple_pendulum_pairs():
    """The Gauss-Legendre rule is in the objective too, so the optimiser may place nodes where it
    errs low; on the triple pendulum (three links, kinks of |.| along most steps) a 3-point rule was
    0.2 % below the fine action on one of 21 pairs, the 4-point rule stays within 0.1 %."""
    system = load_system("triple_pendulum")
    rng = np.random.default_rng(11)
    msv = SweptVolumeMetric(system)
    for _ in range(8):
        a, b = system.random_configuration(rng), system.random_configuration(rng)
        result = msv.geodesic(a, b)
        assert result.length == pytest.approx(_fine_action(system, result.path), rel=1e-3)


def test_distance_is_symmetric_within_one_percent(pairs):
    _, results = pairs
    for _, _, forward, backward in results:
        assert forward.length == pytest.approx(backward.length, rel=0.01)


def test_msv_is_no_longer_than_the_riemannian_path(pairs):
    system, results = pairs
    riemannian = RiemannianMetric(system)
    for a, b, forward, _ in results:
        assert forward.length <= riemannian.geodesic(a, b).swept_volume * (1 + 1e-9)


@pytest.mark.parametrize("name", ["rod", "arrowhead", "bracket"])
def test_rigid_body_bounds(name):
    system = load_system(name)
    rng = np.random.default_rng(11)
    msv, riemannian = SweptVolumeMetric(system), RiemannianMetric(system)
    for _ in range(4):
        a = system.random_configuration(rng)
        b = system.random_configuration(rng)
        length = msv.geodesic(a, b).length
        assert union_lower_bound(system, a, b) <= length * (1 + 1e-9)
        assert length <= riemannian.geodesic(a, b).swept_volume * (1 + 1e-9)


def test_distance_to_itself_is_zero():
    for name in ("rod", "double_pendulum"):
        system = load_system(name)
        q = system.random_configuration(np.random.default_rng(0))
        assert distance(system, q, q) == 0.0  # exactly: no smoothing floor


def test_pure_translation_along_the_rod_axis_sweeps_width_times_distance():
    result = geodesic("rod", [0.0, 0.0, 0.0], [0.8, 0.0, 0.0])
    assert result.length == pytest.approx(0.1 * 0.8, rel=0.005)


def test_left_invariance_of_rigid_body_distance():
    system = load_system("arrowhead")
    rng = np.random.default_rng(5)
    a, b = system.random_configuration(rng), system.random_configuration(rng)
    g = np.array([0.4, -1.2, 2.1])
    moved = [system.integrate(g, system.difference(system.neutral(), q)) for q in (a, b)]
    assert distance(system, *moved) == pytest.approx(distance(system, a, b), rel=1e-6)


def test_the_long_way_round_is_found_when_it_is_shorter():
    """A 2-link arm going from elbow 170 deg to -170 deg: the short way (20 deg) is the lift."""
    system = load_system("double_pendulum")
    a = np.array([0.0, np.radians(170)])
    b = np.array([0.0, np.radians(-170)])
    result = geodesic(system, a, b)
    assert result.lift.tolist() == [0, 1]  # b's elbow reached through +180 deg
    shortest_angle = np.radians(20)
    assert result.length < system.swept_volume_rate(a, np.array([0.0, 1.0])) * shortest_angle * 1.01


@pytest.mark.parametrize("name", ["arrowhead", "double_pendulum"])
def test_a_warm_started_geodesic_keeps_the_ends_and_lift_of_its_guess(name):
    """geodesic(a, b, guess=path) polishes the guess instead of screening lifts and initial
    guesses: exact ends, the guess's winding, no longer than the guess, and within 1 % of the
    full solve when started from a perturbed straight line the short way round."""
    system = load_system(name)
    msv = SweptVolumeMetric(system, steps=12)
    rng = np.random.default_rng(6)
    a, b = system.random_configuration(rng), system.random_configuration(rng)
    cold = msv.geodesic(a, b)
    assert not cold.lift.any()  # the short way round, as the first guess below
    circular = system.circular
    delta = coordinate_difference(system, a, b)  # angles the short way
    fraction = np.linspace(0.0, 1.0, 9)[:, None]
    for winding in (0, 1):  # 1: every circular coordinate the long way round
        end = a + delta - np.where(circular, 2 * np.pi * np.sign(delta) * winding, 0.0)
        guess = a + fraction * (end - a) + 0.05 * np.sin(np.pi * fraction)
        warm = msv.geodesic(a, b, guess=guess)
        assert np.allclose(warm.path[0], a) and np.allclose(warm.path[-1], end, atol=1e-9)
        assert warm.length <= path_swept_volume(system, guess) + 1e-9
        if winding == 0:
            assert warm.length == pytest.approx(cold.length, rel=0.01)
            assert warm.iterations < cold.iterations
    turned = guess + np.where(circular, 2 * np.pi, 0.0)  # the same path, angles a turn up
    assert msv.geodesic(a, b, guess=turned).length == pytest.approx(warm.length, rel=1e-9)
    with pytest.raises(ValueError, match="guess must be a path"):
        msv.geodesic(a, b, guess=a)
    with pytest.raises(ValueError, match="guess must start at the start"):
        msv.geodesic(a, b, guess=guess + 0.1)


def test_warm_starts_are_refused_in_se3():
    system = load_system("rod3d")
    with pytest.raises(NotImplementedError, match="SE\\(2\\) and arms"):
        SweptVolumeMetric(system).geodesic(
            system.neutral(), system.neutral(), guess=np.tile(system.neutral(), (3, 1))
        )


def test_metric_interface_is_shared():
    system = load_system("rod")
    a, b = np.zeros(3), np.array([0.3, 0.2, 1.0])
    for m in (SweptVolumeMetric(system), RiemannianMetric(system)):
        assert m.dist(a, b) > 0
        assert m.geodesic(a, b, steps=8).path.shape == (9, 3)
        assert m.norm(a, np.array([1.0, 0.0, 0.0])) > 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"start": [0.0, 0.0], "goal": [0.0, 0.0, 0.0]}, "start has shape"),
        ({"start": [0.0, np.nan, 0.0], "goal": [0.0, 0.0, 0.0]}, "NaN"),
        ({"start": [0.0, 0.0, 0.0], "goal": [0.0, 0.0, 0.0], "steps": 1}, "steps"),
    ],
)
def test_bad_input_is_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        geodesic("rod", **kwargs)


def test_bad_metric_and_quaternion_are_named():
    with pytest.raises(ValueError, match="unknown metric"):
        metric.make_metric("rod", "manhattan")
    with pytest.raises(ValueError, match="quaternion"):
        RiemannianMetric(load_system("rod3d")).dist([0, 0, 0, 0, 0, 0, 2], [0, 0, 0, 0, 0, 0, 1])


@pytest.mark.parametrize("solver", ["newton", "ipopt"])
def test_non_convergence_is_reported_not_hidden(monkeypatch, solver):
    from msv_planner.metric import shooting, swept_volume

    monkeypatch.setitem(shooting.IPOPT_OPTIONS, "ipopt.max_iter", 1)
    monkeypatch.setattr(swept_volume, "NEWTON_REFINE", ((1e-2, 1e-4, 1, 1e-30),))
    msv = SweptVolumeMetric(load_system("arrowhead"), solver=solver)
    result = msv.geodesic([0.0, 0.0, 0.0], [1.0, 0.5, 2.5])
    assert not result.success
    assert result.status not in shooting.CONVERGED
    assert np.isnan(msv.dist_many([0.0, 0.0, 0.0], [[1.0, 0.5, 2.5]])[0])
    with pytest.raises(RuntimeError, match="did not converge"):
        msv.dist([0.0, 0.0, 0.0], [1.0, 0.5, 2.5])


def test_path_swept_volume_rejects_bad_paths():
    with pytest.raises(ValueError, match="path"):
        path_swept_volume(load_system("rod"), np.zeros(3))


def test_joint_outside_its_limits_is_named():
    from msv_planner.systems import planar_arm_urdf
    from msv_planner.systems.urdf import arm_from_urdf

    limited = planar_arm_urdf([1.0, 1.0]).replace('type="continuous"', 'type="revolute"')
    limited = limited.replace(
        '<axis xyz="0 0 1"/>',
        '<axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>',
    )
    system = arm_from_urdf(limited, planar=True)
    with pytest.raises(ValueError, match="goal: coordinate 1 = 2.5 outside its limits"):
        geodesic(system, [0.0, 0.0], [0.0, 2.5])
    result = geodesic(system, [0.0, -1.5], [0.0, 1.5])  # limits allow no lift: the only way
    assert result.success and result.lift.size == 0
    assert np.all(np.abs(result.path) <= 2.0 + 1e-12)
