"""Huge finite inputs (issue 14, point 7): one magnitude rule for every model and interface.

Positions beyond +-1e6 m and angles beyond +-1e6 rad are refused with START_STATE_INVALID /
GOAL_STATE_INVALID (MoveIt's codes) by ComputeDistance, ComputeGeodesic and Plan; boxes beyond the
same bound with INVALID_OBSTACLE; inside the bound, answers are finite and consistent.
"""

from __future__ import annotations

import math

import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from shape_msgs.msg import SolidPrimitive

from msv_planner.ros.client import PlannerClient
from msv_planner.ros.process import NodeProcess
from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes

OVERRIDES = {
    "models": ["rod", "double_pendulum", "rod3d", "ur5"],
    "scenes": ["narrow_passage"],
    "planner.prepare_tables": False,
    "planner.estimator_grid": "coarse",
}
HUGE = 1e308
Q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]


@pytest.fixture(scope="module")
def client(ros_context, tmp_path_factory):
    folder = tmp_path_factory.mktemp("inputs")
    env = {"MSV_PLANNER_CACHE": str(folder / "cache")}
    process = NodeProcess(overrides=OVERRIDES, env=env, log_path=folder / "node.log").start()
    try:
        with PlannerClient(name="inputs_client") as planner_client:
            planner_client.wait_for_server(timeout=60)
            yield planner_client
    finally:
        code = process.stop()
    assert code == 0, process.output()


# (model, start, goal, which end is bad)
CASES = [
    ("double_pendulum", [HUGE, HUGE], [0.0, 0.0], "start"),
    ("double_pendulum", [1e17, 1e17], [0.0, 0.0], "start"),
    ("double_pendulum", [0.0, 0.0], [1e17, 0.5], "goal"),
    ("rod", [HUGE, 0.0, 0.0], [0.0, 0.0, 0.0], "start"),
    ("rod", [0.0, 0.0, 0.0], [0.0, 1e17, 0.0], "goal"),
    ("rod", [0.0, 0.0, 1e17], [0.0, 0.0, 0.0], "start"),
    ("rod3d", [HUGE, 0, 0, *Q[3:]], Q, "start"),
    ("rod3d", Q, [0, 0, 1e7, *Q[3:]], "goal"),
    ("ur5", [1e17] * 6, [0.0] * 6, "start"),
]
IDS = [f"{m}-{end}-{max(abs(x) for x in (s if end == 'start' else g)):g}" for m, s, g, end in CASES]


def expected_code(end: str) -> int:
    return ErrorCodes.START_STATE_INVALID if end == "start" else ErrorCodes.GOAL_STATE_INVALID


@pytest.mark.parametrize(("model", "start", "goal", "end"), CASES, ids=IDS)
@pytest.mark.parametrize("metric", ["msv", "riemannian"])
def test_distances_refuse_huge_inputs(client, model, start, goal, end, metric):
    response = client.compute_distance(model=model, metric=metric, start=start, goal=goal)
    assert not response.success
    assert response.error_code == expected_code(end), response.message
    assert "1e+06" in response.message and end in response.message


@pytest.mark.parametrize(("model", "start", "goal", "end"), CASES, ids=IDS)
def test_geodesics_refuse_huge_inputs(client, model, start, goal, end):
    response = client.compute_geodesic(model=model, metric="riemannian", start=start, goal=goal)
    assert not response.success
    assert response.error_code == expected_code(end), response.message


@pytest.mark.parametrize(("model", "start", "goal", "end"), CASES, ids=IDS)
def test_plans_refuse_huge_inputs(client, model, start, goal, end):
    status, result = client.plan(
        Plan.Goal(
            model=model, metric="riemannian", start=start, goal=goal, timeout=5.0, max_nodes=1000
        ),
        timeout=60.0,
    )
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == expected_code(end), result.message


def test_inside_the_bound_answers_are_finite_and_consistent(client):
    # d' is left invariant: the same relative motion far from the origin has the same length
    far = client.compute_distance(
        model="rod", metric="msv", start=[9e5, -9e5, 0.3], goal=[9e5 + 1.0, -9e5, 0.8]
    )
    near = client.compute_distance(
        model="rod", metric="msv", start=[0.0, 0.0, 0.3], goal=[1.0, 0.0, 0.8]
    )
    assert far.success and near.success, (far.message, near.message)
    assert math.isfinite(far.distance) and far.distance == pytest.approx(near.distance, rel=1e-3)
    geodesic = client.compute_geodesic(
        model="double_pendulum", metric="msv", start=[1e5, 0.0], goal=[1e5 + 0.5, 0.2]
    )
    assert geodesic.success and math.isfinite(geodesic.length) and geodesic.length > 0


def huge_box(center, size):
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = center
    pose.orientation.w = 1.0
    return SolidPrimitive(type=SolidPrimitive.BOX, dimensions=list(size)), pose


@pytest.mark.parametrize(
    ("model", "center", "size"),
    [
        ("rod", (HUGE, 0.0, 0.0), (1.0, 1.0, 1.0)),
        ("rod", (3.0, 3.0, 0.0), (HUGE, 1.0, 1.0)),
        ("rod3d", (0.0, 0.0, -HUGE), (1.0, 1.0, 1.0)),
        ("ur5", (2.0, 2.0, 2e6), (0.1, 0.1, 0.1)),
    ],
)
def test_boxes_beyond_the_bound_are_invalid_obstacles(client, model, center, size):
    nq = {"rod": 3, "rod3d": 7, "ur5": 6}[model]
    start = Q if nq == 7 else [0.0] * nq
    goal = [0.5, 0, 0, *Q[3:]] if nq == 7 else [0.5] + [0.0] * (nq - 1)
    primitive, pose = huge_box(center, size)
    status, result = client.plan(
        Plan.Goal(
            model=model,
            metric="riemannian",
            start=start,
            goal=goal,
            timeout=5.0,
            max_nodes=1000,
            obstacles=[primitive],
            obstacle_poses=[pose],
        ),
        timeout=60.0,
    )
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ErrorCodes.INVALID_OBSTACLE, result.message
    assert "obstacle 0" in result.message and "1e+06" in result.message
