"""Time parameterisation (msv_planner.planning.trajectory): limits hold, the path is unchanged,
velocities agree with the positions, the motion is at rest at the waypoints and both ends."""

from __future__ import annotations

import numpy as np
import pytest

from msv_planner.planning.trajectory import (
    MotionLimits,
    TrajectoryError,
    motion_limits,
    time_parameterize,
    trajectory_problems,
)
from msv_planner.systems import load_system


def check_trajectory(system, path, trajectory, limits) -> None:
    """Every property the ROS layer promises of a trajectory."""
    t = trajectory
    assert (
        trajectory_problems(system, t.times, t.positions, t.velocities, t.accelerations, limits)
        == []
    )
    np.testing.assert_array_equal(t.positions[t.waypoints], path)
    np.testing.assert_array_equal(t.velocities[t.waypoints], 0.0)


def test_problems_are_found():
    rod = load_system("rod")
    limits = motion_limits(rod, [1.0])
    t = time_parameterize(rod, [[0, 0, 0], [1, 0, 0]], limits)
    fast = trajectory_problems(rod, t.times / 2, t.positions, t.velocities, t.accelerations, limits)
    assert any("disagree" in p for p in fast)
    over = trajectory_problems(rod, t.times, t.positions, 2 * t.velocities, t.accelerations, limits)
    assert any("velocity reaches" in p for p in over)
    moving = t.velocities.copy()
    moving[-1, 0] = 0.1
    assert "not at rest at the end" in trajectory_problems(
        rod, t.times, t.positions, moving, t.accelerations, limits
    )


UR5_PATH = np.array(
    [
        [0.9, -1.0, 1.7, -2.27, -1.5708, 0.0],
        [0.3, -1.5, 1.2, -2.0, -1.2, 0.5],
        [-0.9, -1.0, 1.7, -2.27, -1.5708, 0.0],
    ]
)


@pytest.mark.parametrize("factors", [(1.0, 1.0), (0.5, 0.5), (0.2, 1.0)])
def test_ur5_limits_hold_and_scale(factors):
    ur5 = load_system("ur5")
    limits = motion_limits(ur5, [3.0]).scaled(*factors)
    np.testing.assert_allclose(limits.velocity, 3.15 * factors[0])  # the URDF's limit, scaled
    trajectory = time_parameterize(ur5, UR5_PATH, limits, time_step=0.05)
    check_trajectory(ur5, UR5_PATH, trajectory, limits)
    assert np.all(np.diff(trajectory.times) <= 0.05 + 1e-12)
    # time-optimal: some joint reaches its velocity or acceleration limit
    peak = max(
        np.max(np.abs(trajectory.velocities) / limits.velocity),
        np.max(np.abs(trajectory.accelerations) / limits.acceleration),
    )
    assert peak > 0.99


def test_the_path_between_waypoints_is_the_straight_joint_segment():
    ur5 = load_system("ur5")
    trajectory = time_parameterize(ur5, UR5_PATH, motion_limits(ur5, [3.0]), 0.02)
    first, second = trajectory.waypoints[:2]
    a, b = UR5_PATH[0], UR5_PATH[1]
    for q in trajectory.positions[first:second]:
        t = np.dot(q - a, b - a) / np.dot(b - a, b - a)
        assert -1e-12 <= t <= 1 + 1e-12
        np.testing.assert_allclose(q, a + t * (b - a), atol=1e-12)


@pytest.mark.parametrize(
    ("name", "path"),
    [
        ("rod", [[0, 0, 0], [1, 0.5, 1.0], [2, 0, -0.5]]),
        ("rod3d", [[0, 0, 0, 0, 0, 0, 1], [1, 0.5, 0.2, 0, 0, np.sin(0.5), np.cos(0.5)]]),
        ("double_pendulum", [[0, 0], [1.0, -0.5], [2.0, 1.0]]),
    ],
)
def test_free_bodies_and_planar_arms(name, path):
    system = load_system(name)
    path = np.array(path, dtype=float)
    limits = motion_limits(system, [2.0], linear=(0.5, 1.0), angular=(0.8, 1.5)).scaled(0.5, 0.5)
    trajectory = time_parameterize(system, path, limits, 0.05)
    check_trajectory(system, path, trajectory, limits)
    if system.kind == "arm":  # no URDF velocity limit: the default (1 rad/s), scaled
        np.testing.assert_allclose(limits.velocity, 0.5)


def test_free_body_limits_are_speed_and_rotation_rate():
    rod = load_system("rod")
    limits = motion_limits(rod, [1.0], linear=(0.5, 1.0), angular=(0.8, 1.5))
    assert limits.names == ("linear", "angular")
    np.testing.assert_allclose(limits.velocity, [0.5, 0.8])
    np.testing.assert_allclose(limits.acceleration, [1.0, 1.5])
    pure_turn = time_parameterize(rod, [[0, 0, 0], [0, 0, 2.0]], limits)
    assert np.max(np.abs(pure_turn.velocities[:, 2])) == pytest.approx(0.8, rel=1e-3)
    np.testing.assert_allclose(pure_turn.velocities[:, :2], 0.0, atol=1e-15)


def test_repeated_and_single_waypoints():
    ur5 = load_system("ur5")
    limits = motion_limits(ur5, [3.0])
    doubled = np.repeat(UR5_PATH, 2, axis=0)
    trajectory = time_parameterize(ur5, doubled, limits)
    np.testing.assert_array_equal(trajectory.positions[trajectory.waypoints], UR5_PATH)
    still = time_parameterize(ur5, UR5_PATH[:1], limits)
    assert still.duration == 0 and len(still.times) == 1


def test_bad_input_is_refused_with_a_reason():
    ur5 = load_system("ur5")
    with pytest.raises(TrajectoryError, match="6 joints"):
        motion_limits(ur5, [1.0, 2.0])
    with pytest.raises(TrajectoryError, match="positive"):
        motion_limits(ur5, [0.0])
    with pytest.raises(TrajectoryError, match=r"\(0, 1\]"):
        motion_limits(ur5, [1.0]).scaled(1.5, 1.0)
    with pytest.raises(TrajectoryError, match="shape"):
        time_parameterize(ur5, np.zeros((3, 2)), motion_limits(ur5, [1.0]))
    with pytest.raises(TrajectoryError, match="values for"):
        MotionLimits(("a",), np.ones(2), np.ones(1))
