"""Issue 15 over DDS (node in its own process, this process a client): time-parameterised
trajectories (UR5, planar arm, free body), MoveIt-style goal fields, SPHERE / CYLINDER obstacles,
UR5 self-collision. Every returned path is re-checked here with fresh checkers.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from shape_msgs.msg import SolidPrimitive

import msv_planner.systems
from msv_planner.planning import load_scene, make_checker
from msv_planner.planning.obstacles import Cylinder3D, Disc, Sphere3D
from msv_planner.planning.trajectory import MotionLimits, trajectory_problems
from msv_planner.ros.conversions import (
    joint_trajectory_arrays,
    multi_dof_trajectory_arrays,
    resting_positions,
)
from msv_planner.systems import SE2Space, load_system
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes

DATA = Path(msv_planner.systems.__file__).parent / "data"
UR5_URDF, UR5_SRDF = DATA / "ur5.urdf", DATA / "ur5.srdf"
NODE_OVERRIDES = {
    "models": [str(UR5_URDF), "rod", "arrowhead", "double_pendulum"],
    "scenes": ["ur5_boxes", "arm_tight", "narrow_passage"],
}
LIMITS = {"timeout": 60.0, "max_nodes": 20000}
HALF = {"max_velocity_scaling_factor": 0.5, "max_acceleration_scaling_factor": 0.5}
FINE = 0.005  # m of vertex motion between re-checked configurations
ACCELERATION = 3.0  # trajectory.max_acceleration default (rad/s^2)


def plan(client, **fields):
    return client.plan(Plan.Goal(**(LIMITS | fields)), timeout=180.0)


def urdf_velocity_limits() -> np.ndarray:
    """The UR5's velocity limits read from its URDF by Pinocchio (rad/s)."""
    return np.asarray(pin.buildModelFromUrdf(str(UR5_URDF)).velocityLimit)


def check_arrays(system, arrays, limits) -> np.ndarray:
    """The trajectory keeps every promise; returns its waypoints (the points at rest)."""
    times = arrays["times"]
    assert arrays["velocities"].shape == arrays["accelerations"].shape == (len(times), system.nv)
    problems = trajectory_problems(
        system,
        times,
        arrays["positions"],
        arrays["velocities"],
        arrays["accelerations"],
        limits,
    )
    assert problems == []
    return resting_positions(arrays)


def self_collision_free(path: np.ndarray) -> None:
    """Pinocchio's own SRDF reader and collision pairs (not msv_planner's) at FINE steps."""
    system = load_system(str(UR5_URDF))
    model = pin.buildModelFromUrdf(str(UR5_URDF))
    geometry = pin.buildGeomFromUrdf(model, str(UR5_URDF), pin.COLLISION, package_dirs=[str(DATA)])
    geometry.addAllCollisionPairs()
    pin.removeCollisionPairs(model, geometry, str(UR5_SRDF))
    data, geometry_data = model.createData(), geometry.createData()
    adjacent = {(model.parents[j], j) for j in range(1, model.njoints)}
    checker = make_checker(system, [], np.array([[-5.0] * 3, [5.0] * 3]), resolution=FINE)
    for q in checker.checkpoints(path):
        pin.computeCollisions(model, data, geometry, geometry_data, q, False)
        for k, pair in enumerate(geometry.collisionPairs):
            a = geometry.geometryObjects[pair.first].parentJoint
            b = geometry.geometryObjects[pair.second].parentJoint
            if a == b or (a, b) in adjacent or (b, a) in adjacent:
                continue
            assert not geometry_data.collisionResults[k].isCollision(), (q, pair)


# ----------------------------------------------------------------------------- trajectories
def test_ur5_plan_at_half_the_limits(client):
    status, result = plan(client, scene="ur5_boxes", metric="msv", seed=0, **HALF)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    system = load_system(str(UR5_URDF))
    arrays = joint_trajectory_arrays(result.joint_trajectory)
    for point in result.joint_trajectory.points:
        assert len(point.velocities) == 6 and len(point.accelerations) == 6
    limits = MotionLimits(
        tuple(system.joint_names), 0.5 * urdf_velocity_limits(), np.full(6, 0.5 * ACCELERATION)
    )
    waypoints = check_arrays(system, arrays, limits)
    scene = load_scene("ur5_boxes")
    np.testing.assert_array_equal(waypoints[[0, -1]], [scene.start, scene.goal])
    # the same path as the planner's: every point lies on the segment between two waypoints
    checker = make_checker(system, scene.obstacles, scene.bounds, resolution=FINE, margin=0.0)
    assert checker.valid_many(checker.checkpoints(arrays["positions"])).all()
    self_collision_free(arrays["positions"])
    peak = np.max(np.abs(arrays["velocities"]) / limits.velocity)
    print(f"ur5: {result.message}; peak velocity {peak:.3f} of the scaled limit")


@pytest.mark.parametrize(
    ("fields", "kind"),
    [
        ({"scene": "arm_tight", "metric": "riemannian"}, "arm"),
        ({"scene": "narrow_passage", "metric": "riemannian"}, "se2"),
    ],
    ids=["planar_arm", "free_body"],
)
def test_planar_arm_and_free_body_at_half_the_limits(client, fields, kind):
    status, result = plan(client, seed=0, **fields, **HALF)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    scene = load_scene(fields["scene"])
    if kind == "arm":  # no URDF velocity limit: trajectory.default_max_velocity = 1 rad/s
        arrays = joint_trajectory_arrays(result.joint_trajectory)
        limits = MotionLimits(("joint1", "joint2"), np.full(2, 0.5), np.full(2, 1.5))
    else:  # trajectory.max_linear/angular_velocity = 1, accelerations 2
        arrays = multi_dof_trajectory_arrays(result.multi_dof_joint_trajectory, SE2Space())
        point = result.multi_dof_joint_trajectory.points[1]
        assert len(point.velocities) == 1 and len(point.accelerations) == 1
        limits = MotionLimits(("linear", "angular"), np.full(2, 0.5), np.full(2, 1.0))
    waypoints = check_arrays(scene.system, arrays, limits)
    np.testing.assert_allclose(waypoints[0], scene.start, atol=1e-9)


def test_geodesic_service_is_time_parameterised(client):
    response = client.compute_geodesic(
        model="ur5",
        metric="riemannian",
        start=[0.0] * 6,
        goal=[1.0, -0.5, 0.5, 0.0, 0.3, 0.0],
        max_velocity_scaling_factor=0.25,
    )
    assert response.success, response.message
    system = load_system(str(UR5_URDF))
    limits = MotionLimits(
        tuple(system.joint_names), 0.25 * urdf_velocity_limits(), np.full(6, ACCELERATION)
    )
    check_arrays(system, joint_trajectory_arrays(response.joint_trajectory), limits)
    bad = client.compute_geodesic(
        model="rod", start=[0, 0, 0], goal=[1, 0, 0], max_acceleration_scaling_factor=2.0
    )
    assert bad.error_code == ErrorCodes.INVALID_PLANNER_LIMITS and "(0, 1]" in bad.message


# ----------------------------------------------------------------------------- goal fields
ROD = {"model": "rod", "metric": "riemannian", "start": [0.0, 0.0, 0.0], "goal": [2.0, 1.0, 0.5]}


@pytest.mark.parametrize("planner_id", ["", "rrt", "rrt_connect", "rrt_star", "prm"])
def test_planner_ids(client, planner_id):
    fields = {"timeout": 3.0} if planner_id == "rrt_star" else {}  # anytime: it uses the timeout
    status, result = plan(client, planner_id=planner_id, seed=1, **(ROD | fields))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert f"({planner_id or 'rrt'}," in result.message


def test_a_prm_roadmap_is_kept_for_the_next_goal_on_the_same_obstacles(client):
    first_status, first = plan(client, planner_id="prm", seed=4, **ROD)
    assert first_status == GoalStatus.STATUS_SUCCEEDED, first.message
    other = ROD | {"goal": [-1.5, 1.0, 2.0]}
    status, second = plan(client, planner_id="prm", seed=5, **other)
    assert status == GoalStatus.STATUS_SUCCEEDED, second.message
    assert "vertices kept from earlier goals" in second.message
    assert second.nodes >= first.nodes  # the same roadmap, grown by the new ends at most


def core_plan(scene_name: str, metric_name: str, seed: int, **planner_options):
    """The planning layer's plan of a scene, as the node makes it (estimator, limits)."""
    from msv_planner.planning import make_estimator, planning_metric

    scene = load_scene(scene_name)
    metric = planning_metric(scene.system, metric_name)
    space = scene.space(metric, estimator=make_estimator(scene.system, metric))
    return scene.planner(metric, space=space, **planner_options).solve(
        scene.start, scene.goal, seed=seed, time_limit=60.0, max_nodes=20000
    )


def test_prm_paths_are_shortcut_as_every_planners_are(client):
    from msv_planner.ros.parameters import NodeParameters

    status, result = plan(client, scene="arm_tight", metric="riemannian", seed=2, planner_id="prm")
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    attempts = NodeParameters.defaults().planner_shortcut_attempts
    shortcut, raw = (
        core_plan("arm_tight", "riemannian", 2, algorithm="prm", shortcut_attempts=n)
        for n in (attempts, 0)
    )
    assert result.nodes == shortcut.nodes == raw.nodes  # the same roadmap
    assert result.swept_volume == pytest.approx(shortcut.swept_volume, rel=1e-9)
    assert result.swept_volume < raw.swept_volume


def test_rrt_connect_is_the_planning_layers_rrt_connect(client):
    status, result = plan(client, scene="ur5_boxes", metric="msv", seed=3, planner_id="rrt_connect")
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    expected = core_plan("ur5_boxes", "msv", 3, connect=True, shortcut_attempts=100)
    assert result.nodes == expected.nodes


@pytest.mark.parametrize(
    ("fields", "code", "words"),
    [
        (
            {"planner_id": "bit_star"},
            ErrorCodes.INVALID_PLANNER_ID,
            "valid planners are ['rrt', 'rrt_connect', 'rrt_star', 'prm']",
        ),
        ({"max_velocity_scaling_factor": 1.5}, ErrorCodes.INVALID_PLANNER_LIMITS, "(0, 1]"),
        ({"max_acceleration_scaling_factor": -0.1}, ErrorCodes.INVALID_PLANNER_LIMITS, "(0, 1]"),
        ({"max_velocity_scaling_factor": math.nan}, ErrorCodes.INVALID_PLANNER_LIMITS, "(0, 1]"),
    ],
)
def test_bad_goal_fields_are_refused(client, fields, code, words):
    status, result = plan(client, **ROD, **fields)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == code and words in result.message, result.message


# ----------------------------------------------------------------------------- primitives
def primitive(kind, dims, center, axis_angle=(0.0, (0.0, 0.0, 1.0))):
    angle, axis = axis_angle
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = map(float, center)
    s = math.sin(angle / 2)
    o = pose.orientation
    o.x, o.y, o.z, o.w = s * axis[0], s * axis[1], s * axis[2], math.cos(angle / 2)
    return SolidPrimitive(type=kind, dimensions=[float(d) for d in dims]), pose


def test_sphere_and_cylinder_are_avoided_by_a_free_body(client):
    ball = primitive(SolidPrimitive.SPHERE, [0.3], (1.0, 0.0, 0.7))  # z ignored in the plane
    post = primitive(SolidPrimitive.CYLINDER, [1.0, 0.3], (1.0, 0.9, 0.0))
    fields = ROD | {"goal": [2.0, 0.0, 0.0]}
    status, result = plan(
        client, seed=2, obstacles=[ball[0], post[0]], obstacle_poses=[ball[1], post[1]], **fields
    )
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    path = multi_dof_trajectory_arrays(result.multi_dof_joint_trajectory, SE2Space())["positions"]
    rod = load_system("rod")
    obstacles = [Disc((1.0, 0.0), 0.3), Disc((1.0, 0.9), 0.3)]
    bounds = np.array([[-5.0, -5.0], [5.0, 5.0]])
    checker = make_checker(rod, obstacles, bounds, resolution=FINE, margin=0.0)
    assert checker.valid_many(checker.checkpoints(path)).all()
    assert not checker.motion_valid(np.array([fields["start"], fields["goal"]]))  # in the way


def test_sphere_and_cylinder_are_avoided_by_the_ur5(client):
    scene = load_scene("ur5_boxes")
    ball = primitive(SolidPrimitive.SPHERE, [0.12], (0.45, 0.45, 0.45))
    bar = primitive(
        SolidPrimitive.CYLINDER, [0.8, 0.05], (-0.3, 0.55, 0.7), (math.pi / 2, (1, 0, 0))
    )
    status, result = plan(
        client,
        scene="ur5_boxes",
        metric="msv",
        seed=0,
        obstacles=[ball[0], bar[0]],
        obstacle_poses=[ball[1], bar[1]],
    )
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    path = joint_trajectory_arrays(result.joint_trajectory)["positions"]
    s = math.sin(math.pi / 4)
    obstacles = [
        *scene.obstacles,
        Sphere3D((0.45, 0.45, 0.45), 0.12),
        Cylinder3D((-0.3, 0.55, 0.7), 0.05, 0.8, (s, 0.0, 0.0, math.cos(math.pi / 4))),
    ]
    checker = make_checker(scene.system, obstacles, scene.bounds, resolution=FINE, margin=0.0)
    assert checker.valid_many(checker.checkpoints(path)).all()


# ----------------------------------------------------------------------------- self-collision
FOLDED = [0.0, -1.57, 2.9, 0.0, 0.0, 0.0]  # the forearm folded back into the base


@pytest.mark.parametrize("end", ["start", "goal"])
def test_ur5_self_collision_is_refused_naming_both_links(client, end):
    scene = load_scene("ur5_boxes")
    fields = {"start": FOLDED, "goal": scene.goal.tolist()}
    if end == "goal":
        fields = {"start": scene.start.tolist(), "goal": FOLDED}
    status, result = plan(client, model="ur5", metric="msv", **fields)
    assert status == GoalStatus.STATUS_ABORTED
    code = ErrorCodes.START_STATE_IN_COLLISION if end == "start" else ErrorCodes.GOAL_IN_COLLISION
    assert result.error_code == code, result.message
    assert "self-collision: links 'base_link' and 'forearm_link'" in result.message
