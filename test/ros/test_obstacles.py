"""Obstacles in Plan goals (issue 14, points 3, 4, 9): many obstacles are set up in linear time,
within the goal's time limit and cancellably, and capped by ``planner.max_obstacles``; a start or
goal inside a request obstacle is refused at once, naming it; the action's comment says what is
true (BOX, SPHERE, CYLINDER). One node process for the module, its cache in a fresh folder.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from shape_msgs.msg import SolidPrimitive

from msv_planner.ros.client import PlannerClient
from msv_planner.ros.process import NodeProcess
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes

OVERRIDES = {
    "models": ["rod", "double_pendulum", "ur5", "rod3d"],
    "scenes": ["narrow_passage"],
    "planner.prepare_tables": False,
    "planner.max_obstacles": 10000,
}


@pytest.fixture(scope="module")
def node(ros_context, tmp_path_factory):
    folder = tmp_path_factory.mktemp("obstacles")
    env = {"MSV_PLANNER_CACHE": str(folder / "cache")}
    process = NodeProcess(overrides=OVERRIDES, env=env, log_path=folder / "node.log").start()
    yield process
    code = process.stop()
    assert code == 0, process.output()


@pytest.fixture(scope="module")
def client(node):
    with PlannerClient(name="obstacles_client") as planner_client:
        planner_client.wait_for_server(timeout=60)
        yield planner_client


def box(x, y, z=0.0, size=(0.02, 0.02, 0.02), yaw=0.0, kind=SolidPrimitive.BOX):
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = float(x), float(y), float(z)
    pose.orientation.z, pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return SolidPrimitive(type=kind, dimensions=[float(s) for s in size]), pose


def scattered(count: int, keep_out: float = 2.5, seed: int = 0, spatial: bool = False):
    """``count`` small boxes in the default workspace, none within ``keep_out`` m of the origin."""
    rng = np.random.default_rng(seed)
    primitives, poses = [], []
    while len(primitives) < count:
        x, y, z = rng.uniform(-4.9, 4.9, 3)
        if max(abs(x), abs(y)) < keep_out:
            continue
        primitive, pose = box(x, y, z if spatial else 0.0)
        primitives.append(primitive)
        poses.append(pose)
    return primitives, poses


def plan(client, wait: float = 120.0, **fields):
    goal = Plan.Goal(**({"timeout": 5.0, "max_nodes": 20000, "metric": "riemannian"} | fields))
    return client.plan(goal, timeout=wait)


ROD = {"model": "rod", "start": [0.0, 0.0, 0.0], "goal": [1.0, 0.5, 0.5]}
PENDULUM = {"model": "double_pendulum", "start": [0.0, 0.0], "goal": [1.0, -0.5]}


# ----------------------------------------------------------------------------- point 3
@pytest.mark.parametrize("problem", [ROD, PENDULUM], ids=["rod", "double_pendulum"])
@pytest.mark.parametrize("count", [1000, 10000])
def test_many_obstacles_are_answered_within_the_goal(client, problem, count):
    primitives, poses = scattered(count)
    sent = time.perf_counter()
    # the client waits 60 s at most: today's main gave no answer in 150 s for 10^4 boxes
    status, result = plan(
        client, wait=60.0, timeout=5.0, obstacles=primitives, obstacle_poses=poses, **problem
    )
    answered = time.perf_counter() - sent
    print(
        f"{problem['model']}: {count} obstacles answered in {answered:.2f} s, "
        f"planning_time {result.planning_time:.2f} s: {result.message}"
    )
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message  # far from every box
    assert result.planning_time <= 5.0 + 0.5  # the set-up is inside the goal's own time


def test_more_obstacles_than_max_obstacles_are_refused(client):
    primitives, poses = scattered(10001)
    status, result = plan(client, obstacles=primitives, obstacle_poses=poses, **ROD)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ErrorCodes.INVALID_OBSTACLE, result.message
    assert "planner.max_obstacles" in result.message and "10001" in result.message


def test_a_goal_with_many_obstacles_can_be_cancelled(client):
    primitives, poses = scattered(10000, seed=1)
    handle = client.send_plan(
        Plan.Goal(
            timeout=60.0,
            max_nodes=200000,
            metric="riemannian",
            obstacles=primitives,
            obstacle_poses=poses,
            model="rod",
            start=[0.0, 0.0, 0.0],
            goal=[2.0, 0.0, 0.0],
        ),
        timeout=60.0,
    )
    assert handle.accepted
    future = handle.get_result_async()
    sent = time.perf_counter()
    client.cancel(handle)
    response = client.spin_until(future, 30.0)
    print(f"cancel of a 10^4-obstacle goal answered in {time.perf_counter() - sent:.3f} s")
    assert response.result.error_code == ErrorCodes.PREEMPTED, response.result.message
    assert response.status == GoalStatus.STATUS_CANCELED


# ----------------------------------------------------------------------------- point 4
IN_COLLISION = [
    ("rod", [0.0, 0.0, 0.0], [2.0, 1.0, 0.3], box(2.0, 1.0, size=(0.05, 0.05, 0.05))),
    ("rod", [0.0, 0.0, 0.0], [2.0, 1.0, 0.3], box(2.0, 1.0, size=(3.0, 1.0, 1.0), yaw=0.3)),
    ("double_pendulum", [0.0, 0.0], [3.1, 0.0], box(-1.5, 0.0, size=(0.05, 0.05, 0.05))),
    ("double_pendulum", [0.0, 0.0], [3.1, 0.0], box(-1.2, 0.0, size=(1.6, 0.6, 0.5))),
    (
        "rod3d",
        [0.0, 0.0, 0.0, 0, 0, 0, 1.0],
        [2.0, 1.0, 0.5, 0, 0, 0, 1.0],
        box(2.0, 1.0, 0.5, size=(0.02, 0.02, 0.02)),
    ),
    (
        "rod3d",
        [0.0, 0.0, 0.0, 0, 0, 0, 1.0],
        [2.0, 1.0, 0.5, 0, 0, 0, 1.0],
        box(2.0, 1.0, 0.5, size=(2.0, 2.0, 2.0)),
    ),
]


@pytest.mark.parametrize(("model", "free", "inside", "obstacle"), IN_COLLISION)
@pytest.mark.parametrize("end", ["goal", "start"])
def test_an_end_inside_a_request_obstacle_is_refused_at_once_naming_it(
    client, model, free, inside, obstacle, end
):
    decoys = scattered(5, keep_out=4.0)  # the colliding one is obstacle 5
    primitives, poses = [*decoys[0], obstacle[0]], [*decoys[1], obstacle[1]]
    fields = {"start": inside, "goal": free} if end == "start" else {"start": free, "goal": inside}
    status, result = plan(
        client, timeout=60.0, model=model, obstacles=primitives, obstacle_poses=poses, **fields
    )
    assert status == GoalStatus.STATUS_ABORTED
    code = ErrorCodes.START_STATE_IN_COLLISION if end == "start" else ErrorCodes.GOAL_IN_COLLISION
    assert result.error_code == code, result.message
    assert "obstacle 5" in result.message and result.nodes == 0


# ----------------------------------------------------------------------------- point 9
def test_the_action_comment_says_which_primitives_are_supported(client):
    from ament_index_python.packages import get_package_share_directory

    text = (
        Path(get_package_share_directory("msv_planner_msgs")) / "action/Plan.action"
    ).read_text()
    comments = " ".join(line for line in text.splitlines() if line.startswith("#"))
    for supported in ("BOX (type 1", "SPHERE (type 2", "CYLINDER (type 3"):
        assert supported in comments
    assert "any other type (CONE, PRISM) is refused with INVALID_OBSTACLE" in comments
    for kind in (SolidPrimitive.CONE, SolidPrimitive.PRISM):
        primitive, pose = box(3.0, 3.0, size=(0.1, 0.1), kind=kind)
        status, result = plan(client, obstacles=[primitive], obstacle_poses=[pose], **ROD)
        assert result.error_code == ErrorCodes.INVALID_OBSTACLE
        assert "supported primitives are BOX (1), SPHERE (2), CYLINDER (3)" in result.message
