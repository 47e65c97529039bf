"""Blended corners (msv_planner.planning.blends) and blended trajectories: the path stays within
the tolerance of its corners, is C^1, passes no corner its checker refuses, and the motion rests
only at the ends and at the corners left sharp; arms and free bodies."""

from __future__ import annotations

import numpy as np
import pytest

from msv_planner.metric import SweptVolumeMetric
from msv_planner.planning.blends import blended_sections
from msv_planner.planning.trajectory import (
    motion_limits,
    path_deviation,
    time_parameterize,
    trajectory_problems,
)
from msv_planner.systems import load_system

L_PATH = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0]])
L_STEPS = np.diff(L_PATH, axis=0)


def section_points(section, corners: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Points of a section of a Euclidean path (each piece in the frame of its corner)."""
    k, _ = section.locate(s)
    return corners[section.frames[k]] + section.local(s, 0)


def polyline_distance(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Distance of each point to the polyline through ``corners`` (Euclidean)."""
    best = np.full(len(points), np.inf)
    for a, b in zip(corners[:-1], corners[1:]):
        d = b - a
        t = np.clip((points - a) @ d / (d @ d), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * d), axis=1))
    return best


def test_a_blend_passes_at_the_tolerance_from_its_corner_and_is_tangent_to_both_segments():
    (section,) = blended_sections(L_STEPS, 0.05)
    assert section.arcs == 2
    np.testing.assert_allclose(section_points(section, L_PATH, [0.0])[0], L_PATH[0])
    end = section_points(section, L_PATH, [section.length])[0]
    np.testing.assert_allclose(end, L_PATH[-1], atol=1e-12)
    s = np.linspace(0.0, section.length, 4001)
    points = section_points(section, L_PATH, s)
    for corner in L_PATH[1:-1]:  # the nearest point of the path to the corner: the tolerance
        assert np.min(np.linalg.norm(points - corner, axis=1)) == pytest.approx(0.05, rel=1e-3)
    assert polyline_distance(points, L_PATH).max() <= 0.05 + 1e-9
    # C^1: unit tangents, continuous across piece boundaries, and the points' finite differences
    tangents = section.local(s, 1)
    np.testing.assert_allclose(np.linalg.norm(tangents, axis=1), 1.0)
    for boundary in section.starts[1:]:
        np.testing.assert_allclose(
            section.local(boundary - 1e-9, 1), section.local(boundary + 1e-9, 1), atol=1e-6
        )
    np.testing.assert_allclose(
        np.diff(points, axis=0) / np.diff(s)[:, None],
        section.local((s[:-1] + s[1:]) / 2, 1),
        atol=1e-3,
    )


def test_blends_never_take_more_than_half_a_segment():
    (section,) = blended_sections(L_STEPS, 10.0)  # tolerance far beyond the segments
    lines = section.lengths[np.isinf(section.radius)]
    assert np.all(lines >= -1e-12)
    points = section_points(section, L_PATH, np.linspace(0, section.length, 2001))
    assert polyline_distance(points, L_PATH).max() < 0.3


def test_a_refused_blend_is_retried_smaller_then_left_sharp():
    asked = []

    def only_small(k, points):  # the arc's points relative to its corner
        asked.append(k)
        return k == 1 and np.linalg.norm(points, axis=1).min() < 0.02

    sections = blended_sections(L_STEPS, 0.05, only_small)
    # corner 1: 0.05 refused, then 0.025 refused, 0.0125 accepted; corner 2 never accepted: a rest
    assert asked == [1, 1, 1, 2, 2, 2, 2]
    assert len(sections) == 2 and [s.arcs for s in sections] == [1, 0]
    points = section_points(sections[0], L_PATH, np.linspace(0, sections[0].length, 2001))
    assert np.min(np.linalg.norm(points - L_PATH[1], axis=1)) == pytest.approx(0.0125, rel=1e-3)
    end = section_points(sections[0], L_PATH, [sections[0].length])[0]
    np.testing.assert_allclose(end, L_PATH[2], atol=1e-12)
    assert len(blended_sections(L_STEPS, 0.0)) == 3  # no blends: a rest at every corner
    with pytest.raises(ValueError, match="tolerance"):
        blended_sections(L_STEPS, -1.0)


def test_a_curved_arm_geodesic_is_run_without_stopping_and_within_the_tolerance():
    system = load_system("double_pendulum")
    path = SweptVolumeMetric(system).geodesic(np.array([0.3, -1.0]), np.array([2.5, 1.2])).path
    limits = motion_limits(system, 3.0)
    exact = time_parameterize(system, path, limits)
    blended = time_parameterize(system, path, limits, blend_tolerance=0.05)
    t = blended
    assert (
        trajectory_problems(system, t.times, t.positions, t.velocities, t.accelerations, limits)
        == []
    )
    assert len(exact.waypoints) == len(path) and list(t.waypoints) == [0, len(t.times) - 1]
    np.testing.assert_array_equal(t.positions[[0, -1]], path[[0, -1]])
    assert np.all(np.linalg.norm(t.velocities[1:-1], axis=1) > 0)  # never at rest in between
    assert t.duration < 0.6 * exact.duration
    assert 0.01 < path_deviation(system, t.positions, path) <= 0.05 + 1e-9
    assert path_deviation(system, exact.positions, path) < 1e-9


def test_a_checker_that_refuses_every_blend_gives_the_exact_trajectory():
    system = load_system("double_pendulum")
    path = SweptVolumeMetric(system).geodesic(np.array([0.3, -1.0]), np.array([1.5, 0.2])).path
    limits = motion_limits(system, 3.0)
    refused = time_parameterize(
        system, path, limits, blend_tolerance=0.05, motion_valid=lambda q: False
    )
    exact = time_parameterize(system, path, limits)
    assert len(refused.waypoints) == len(exact.waypoints)
    np.testing.assert_allclose(refused.positions[refused.waypoints], path, atol=1e-12)
    assert refused.duration == pytest.approx(exact.duration, rel=1e-12)  # each segment exactly


def test_blends_are_checked_with_the_configurations_the_arm_passes_through():
    system = load_system("ur5")
    path = np.array(
        [
            [0.9, -1.0, 1.7, -2.27, -1.5708, 0.0],
            [0.3, -1.5, 1.2, -2.0, -1.2, 0.5],
            [-0.9, -1.0, 1.7, -2.27, -1.5708, 0.0],
        ]
    )
    seen = []
    timed = time_parameterize(
        system,
        path,
        motion_limits(system, 3.0),
        blend_tolerance=0.1,
        motion_valid=lambda q: seen.append(q) or True,
    )
    (arc,) = seen
    assert arc.shape[1] == 6 and np.linalg.norm(arc - path[1], axis=1).min() == pytest.approx(
        0.1,
        rel=5e-3,  # the arc's samples, ARC_CHECK_STEP apart
    )
    assert list(timed.waypoints) == [0, len(timed.times) - 1]


@pytest.mark.parametrize("name", ["rod", "rod3d"])
def test_a_free_body_geodesic_is_run_without_stopping_within_the_tolerance(name):
    system = load_system(name)
    if name == "rod":
        a, b = np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.6, 2.0])
    else:
        a = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
        b = np.array([0.8, 0.3, 0.2, 0.0, 0.38268343, 0.0, 0.92387953])  # 45 deg about y
    path = SweptVolumeMetric(system).geodesic(a, b).path
    limits = motion_limits(system, [1.0])
    exact = time_parameterize(system, path, limits)
    t = time_parameterize(system, path, limits, blend_tolerance=0.05)
    problems = trajectory_problems(
        system, t.times, t.positions, t.velocities, t.accelerations, limits
    )
    assert problems == []
    assert len(exact.waypoints) > 2 and list(t.waypoints) == [0, len(t.times) - 1]
    np.testing.assert_array_equal(t.positions[[0, -1]], path[[0, -1]])
    assert t.duration < 0.8 * exact.duration
    assert path_deviation(system, t.positions, path) <= 0.05 + 1e-6
    assert path_deviation(system, exact.positions, path) < 1e-9
    # time-optimal: a speed or an acceleration comes near its limit (the polytope of the norm
    # ball costs up to 6 % in space, the grid's uniform slow-down a few per cent more)
    from msv_planner.planning.trajectory import limited_quantities

    peak = max(
        np.max(limited_quantities(system, t.velocities) / limits.velocity),
        np.max(limited_quantities(system, t.accelerations) / limits.acceleration),
    )
    assert peak > 0.9


def test_the_arcs_hold_their_limits_to_their_ends_whatever_the_sampling():
    # toppra sees both sides of each grid point: without the arc's own side at its end the
    # profile overshot there and the duration depended on time_step (2.445 / 2.703 / 2.749 s)
    system = load_system("double_pendulum")
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    limits = motion_limits(system, 3.0)
    durations = [
        time_parameterize(system, path, limits, step, 0.05).duration for step in (0.05, 0.01, 0.001)
    ]
    assert max(durations) - min(durations) < 1e-3 * durations[0]
    assert durations[0] < time_parameterize(system, path, limits).duration


def test_segments_too_small_to_blend_rest_only_where_they_are(caplog):
    rod = load_system("rod")
    e = 1e-11
    path = np.array(
        [
            [0, 0, 0],
            [3, 0, 0.5],
            [3, 3, 1],
            [3 + e, 3, 1],
            [3 + e, 3 + e, 1 + e],
            [0, 3, 1.5],
            [0, 0, 0],
        ]
    )
    limits = motion_limits(rod, [1.0])
    t = time_parameterize(rod, path, limits, blend_tolerance=0.05)
    problems = trajectory_problems(rod, t.times, t.positions, t.velocities, t.accelerations, limits)
    assert problems == [] and np.all(np.isfinite(t.velocities))
    assert 2 < len(t.waypoints) < len(path)  # the tiny corners rest, the others are blended
    np.testing.assert_array_equal(t.positions[[0, -1]], path[[0, -1]])


def test_a_turn_of_nanoradians_is_blended_not_a_stop():
    system = load_system("double_pendulum")
    turn = 5e-9  # above corner_waypoints' 1e-9, below what arccos of a dot product resolves
    path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, turn], [3.0, 0.0]])
    t = time_parameterize(system, path, motion_limits(system, 3.0), blend_tolerance=0.05)
    assert list(t.waypoints) == [0, len(t.times) - 1]
