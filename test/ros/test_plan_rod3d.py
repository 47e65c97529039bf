"""rod3d (an SE(3) body) plans among 3D boxes (issue 14, point 8), like the UR5: scene-less goals
with BOX obstacles at their full pose, in ``planner.workspace`` x ``planner.workspace_z``; every
returned path is re-checked here with a fresh coal checker, no clearance margin, 5 mm resolution.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from shape_msgs.msg import SolidPrimitive

from msv_planner.planning import Box3D, make_checker
from msv_planner.ros.client import PlannerClient
from msv_planner.ros.conversions import (
    multi_dof_trajectory_arrays,
    multi_dof_trajectory_to_path,
    resting_positions,
)
from msv_planner.ros.process import NodeProcess
from msv_planner.systems import SE3Space, load_system
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes

FINE = 0.005  # m of vertex motion between re-checked configurations
BOUNDS = np.array([[-3.0, -3.0, -1.0], [3.0, 3.0, 1.0]])
OVERRIDES = {
    "models": ["rod3d", "rod"],
    "scenes": ["narrow_passage"],
    "planner.prepare_tables": False,
    "planner.workspace": [-3.0, -3.0, 3.0, 3.0],
    "planner.workspace_z": [-1.0, 1.0],
}
IDENTITY = [0.0, 0.0, 0.0, 1.0]
START = [-1.5, 0.0, 0.0, *IDENTITY]
GOAL = [1.5, 0.3, 0.2, 0.0, 0.0, math.sin(0.6), math.cos(0.6)]  # turned 1.2 rad about z
# a wall across x = 0 with a square window off the straight line, and a tilted slab
BOXES = [
    ((0.0, 0.0, 0.625), (0.2, 6.0, 0.75), (0.0, 0.0, 0.0)),  # above the window
    ((0.0, 0.0, -0.625), (0.2, 6.0, 0.75), (0.0, 0.0, 0.0)),  # below it
    ((0.0, -1.65, 0.0), (0.2, 2.7, 0.5), (0.0, 0.0, 0.0)),  # left of it
    (
        (0.0, 1.75, 0.0),
        (0.2, 2.5, 0.5),
        (0.0, 0.0, 0.0),
    ),  # right: window y, z in [-.3, .5] x [-.25, .25]
    ((-0.8, 1.2, 0.0), (0.3, 0.3, 1.0), (0.3, -0.2, 0.5)),  # tilted and turned
]


@pytest.fixture(scope="module")
def client(ros_context, tmp_path_factory):
    folder = tmp_path_factory.mktemp("rod3d")
    env = {"MSV_PLANNER_CACHE": str(folder / "cache")}
    process = NodeProcess(overrides=OVERRIDES, env=env, log_path=folder / "node.log").start()
    try:
        with PlannerClient(name="rod3d_client") as planner_client:
            planner_client.wait_for_server(timeout=60)
            yield planner_client
    finally:
        code = process.stop()
    assert code == 0, process.output()


def primitive(center, size, rpy):
    box = Box3D.from_rpy(center, size, rpy)
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = box.center
    o = pose.orientation
    o.x, o.y, o.z, o.w = box.quaternion
    return SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(size)), pose, box


def plan(client, metric, seed=0, boxes=BOXES, **fields):
    made = [primitive(*b) for b in boxes]
    goal = Plan.Goal(
        model="rod3d",
        metric=metric,
        start=START,
        goal=GOAL,
        obstacles=[m[0] for m in made],
        obstacle_poses=[m[1] for m in made],
        timeout=120.0,
        max_nodes=50000,
        seed=seed,
        **fields,
    )
    status, result = client.plan(goal, timeout=300.0)
    return status, result, [m[2] for m in made]


@pytest.mark.parametrize(("metric", "seed"), [("msv", 0), ("riemannian", 1)])
def test_rod3d_plans_through_the_window_collision_free(client, metric, seed):
    status, result, obstacles = plan(client, metric, seed)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert result.success and result.error_code == ErrorCodes.SUCCESS
    assert not result.joint_trajectory.points
    path = multi_dof_trajectory_to_path(result.multi_dof_joint_trajectory, SE3Space())
    np.testing.assert_allclose(path[0], START, atol=1e-9)
    np.testing.assert_allclose(path[-1], GOAL, atol=1e-9)
    system = load_system("rod3d")
    checker = make_checker(system, obstacles, BOUNDS, resolution=FINE, margin=0.0)
    for q in path:
        assert checker.explain(q) is None, checker.explain(q)
    points = checker.checkpoints(path)
    assert checker.valid_many(points).all()
    waypoints = resting_positions(
        multi_dof_trajectory_arrays(result.multi_dof_joint_trajectory, SE3Space())
    )
    assert len(points) > 5 * len(waypoints)
    straight = np.array([START, GOAL])  # the wall is really in the way
    assert not checker.motion_valid(straight)
    assert np.isfinite(result.swept_volume) and result.swept_volume > 0
    print(f"rod3d {metric}: {result.message}, {result.swept_volume:.4f} m^3, {len(points)} checks")


def test_rod3d_goal_inside_a_box_is_refused_naming_it(client):
    status, result, _ = plan(
        client, "msv", boxes=[*BOXES, (GOAL[:3], (0.05, 0.05, 0.05), (0, 0, 0))]
    )
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ErrorCodes.GOAL_IN_COLLISION, result.message
    assert f"obstacle {len(BOXES)}" in result.message


def test_rod3d_leaving_the_workspace_is_refused(client):
    status, result, _ = plan(client, "riemannian", boxes=[])
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message  # free space: fine
    made = primitive(*BOXES[0])
    goal = Plan.Goal(
        model="rod3d",
        metric="msv",
        start=START,
        goal=[1.5, 0.0, 0.95, *IDENTITY],  # the rod's faces leave z_max = 1
        obstacles=[made[0]],
        obstacle_poses=[made[1]],
        timeout=10.0,
        max_nodes=100,
    )
    _, result = client.plan(goal, timeout=60.0)
    assert result.error_code == ErrorCodes.GOAL_VIOLATES_PATH_CONSTRAINTS, result.message
