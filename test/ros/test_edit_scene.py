"""``~/edit_scene`` over DDS (issue 15, point 5): objects added to a persistent scene block goals
that name it, removing them unblocks the goal, CLEAR empties it, a running goal keeps the objects
it started with, ``~/markers`` follows every edit, and bad edits are refused with a reason."""

from __future__ import annotations

import math
import time

import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from rclpy.qos import DurabilityPolicy, QoSProfile
from shape_msgs.msg import SolidPrimitive
from visualization_msgs.msg import Marker, MarkerArray

from msv_planner_msgs.action import Plan
from msv_planner_msgs.msg import ErrorCodes
from msv_planner_msgs.srv import EditScene

NODE_OVERRIDES = {"models": ["rod"], "scenes": ["narrow_passage"]}
ADD, REMOVE, CLEAR = EditScene.Request.ADD, EditScene.Request.REMOVE, EditScene.Request.CLEAR
GOAL = {
    "scene": "workcell",
    "model": "rod",
    "metric": "riemannian",
    "start": [0.0, 0.0, 0.0],
    "goal": [2.0, 0.0, 0.0],
    "timeout": 30.0,
    "max_nodes": 20000,
}


def shape(kind, dims, x, y):
    pose = Pose()
    pose.position.x, pose.position.y = float(x), float(y)
    pose.orientation.w = 1.0
    return SolidPrimitive(type=kind, dimensions=[float(d) for d in dims]), pose


def add(client, scene, **objects):
    """ADD ``id=(primitive, pose)`` objects to ``scene``."""
    ids = list(objects)
    return client.edit_scene(
        scene=scene,
        operation=ADD,
        ids=ids,
        primitives=[objects[i][0] for i in ids],
        poses=[objects[i][1] for i in ids],
    )


def plan(client, **fields):
    return client.plan(Plan.Goal(**(GOAL | fields)), timeout=120.0)


def latest_markers(client, timeout: float = 10.0) -> MarkerArray:
    got = []
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    subscription = client.node.create_subscription(
        MarkerArray, "/msv_planner/markers", got.append, qos
    )
    deadline = time.monotonic() + timeout
    while not got and time.monotonic() < deadline:
        client.executor.spin_once(timeout_sec=0.1)
    client.node.destroy_subscription(subscription)
    assert got, "no markers"
    return got[-1]


def test_add_blocks_the_goal_remove_unblocks_it_clear_empties(client):
    crate = shape(SolidPrimitive.BOX, [0.4, 0.4, 0.4], 2.0, 0.0)
    ball = shape(SolidPrimitive.SPHERE, [0.2], -2.0, 2.0)
    response = add(client, "workcell", crate=crate, ball=ball)
    assert response.success and response.error_code == ErrorCodes.SUCCESS, response.message
    assert list(response.ids) == ["ball", "crate"]
    markers = latest_markers(client)
    kinds = sorted(m.type for m in markers.markers if m.ns == "obstacles")
    assert kinds == sorted([Marker.CUBE, Marker.SPHERE])  # republished after the edit

    status, result = plan(client)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ErrorCodes.GOAL_IN_COLLISION, result.message
    assert "object 'crate' of scene 'workcell'" in result.message

    response = client.edit_scene(scene="workcell", operation=REMOVE, ids=["crate"])
    assert response.success and list(response.ids) == ["ball"], response.message
    status, result = plan(client)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert "1 obstacles" in result.message

    response = client.edit_scene(scene="workcell", operation=CLEAR)
    assert response.success and list(response.ids) == [], response.message
    assert not [m for m in latest_markers(client).markers if m.ns == "obstacles"]


def test_a_loaded_scene_keeps_its_own_obstacles_and_gains_objects(client):
    pillar = shape(SolidPrimitive.CYLINDER, [1.0, 0.3], 0.0, 1.5)
    response = add(client, "narrow_passage", pillar=pillar)
    assert response.success, response.message
    try:
        boxes = [m for m in latest_markers(client).markers if m.ns == "obstacles"]
        assert Marker.CYLINDER in {m.type for m in boxes} and len(boxes) >= 3
    finally:
        client.edit_scene(scene="narrow_passage", operation=CLEAR)


def test_a_running_goal_keeps_the_scene_it_started_with(client):
    walls = {  # a closed pen around the goal: the goal runs until its timeout
        f"wall{k}": shape(SolidPrimitive.BOX, size, 3.0 + dx, 3.0 + dy)
        for k, (size, dx, dy) in enumerate(
            [
                ([1.6, 0.2, 1], 0, 0.7),
                ([1.6, 0.2, 1], 0, -0.7),
                ([0.2, 1.6, 1], 0.7, 0),
                ([0.2, 1.6, 1], -0.7, 0),
            ]
        )
    }
    assert add(client, "pen", **walls).success
    started = []
    handle = client.send_plan(
        Plan.Goal(**(GOAL | {"scene": "pen", "goal": [3.0, 3.0, 0.0], "timeout": 3.0})),
        lambda feedback: started.append(feedback) if feedback.message == "planning" else None,
    )
    future = handle.get_result_async()
    while not started and not future.done():
        client.executor.spin_once(timeout_sec=0.1)
    extra = shape(SolidPrimitive.SPHERE, [0.1], -3.0, -3.0)
    assert add(client, "pen", extra=extra).success  # after the goal began planning
    response = client.spin_until(future, 60.0)
    assert response.result.error_code == ErrorCodes.TIMED_OUT, response.result.message
    assert "4 obstacles" in response.result.message  # its snapshot, not the 5 there are now
    client.edit_scene(scene="pen", operation=CLEAR)


@pytest.mark.parametrize(
    ("request_fields", "code", "words"),
    [
        ({"operation": REMOVE, "ids": ["ghost"]}, ErrorCodes.INVALID_OBJECT_NAME, "no object"),
        (
            {"operation": ADD, "ids": ["a", "b"]},
            ErrorCodes.INVALID_OBSTACLE,
            "one primitive and one pose",
        ),
        (
            {"operation": ADD, "ids": [""], "shape": ([0.1], SolidPrimitive.SPHERE)},
            ErrorCodes.INVALID_OBJECT_NAME,
            "non-empty",
        ),
        (
            {"operation": ADD, "ids": ["x"], "shape": ([0.1, -1, 0.1], SolidPrimitive.BOX)},
            ErrorCodes.INVALID_OBSTACLE,
            "3 positive finite dimensions",
        ),
        (
            {"operation": ADD, "ids": ["x"], "shape": ([0.1], SolidPrimitive.CONE)},
            ErrorCodes.INVALID_OBSTACLE,
            "supported primitives",
        ),
        ({"operation": CLEAR, "scene": "nowhere"}, ErrorCodes.INVALID_SCENE, "unknown scene"),
        ({"operation": 7}, ErrorCodes.FAILURE, "ADD (0), REMOVE (1) or CLEAR (2)"),
    ],
)
def test_bad_edits_are_refused_and_change_nothing(client, request_fields, code, words):
    assert add(client, "bench", keep=shape(SolidPrimitive.SPHERE, [0.1], 4.0, 4.0)).success
    fields = {"scene": "bench"} | request_fields
    dims, kind = fields.pop("shape", (None, None))
    if dims is not None:
        primitive, pose = shape(kind, dims, 0.0, 0.0)
        fields |= {"primitives": [primitive], "poses": [pose]}
    response = client.edit_scene(**fields)
    assert not response.success and response.error_code == code, response.message
    assert words in response.message
    after = client.edit_scene(scene="bench", operation=REMOVE, ids=["keep"])
    assert after.success, after.message  # the object was still there


def test_an_unknown_scene_in_a_goal_lists_the_scenes(client):
    status, result = plan(client, scene="nowhere")
    assert result.error_code == ErrorCodes.INVALID_SCENE and "narrow_passage" in result.message
    assert math.isfinite(result.planning_time)


def test_an_edit_makes_prm_plan_on_a_new_roadmap(client):
    client.edit_scene(scene="roadmaps", operation=CLEAR)
    post = shape(SolidPrimitive.BOX, (0.3, 0.3, 0.3), 1.0, 1.5)
    assert add(client, "roadmaps", post=post).success
    goal = GOAL | {"scene": "roadmaps", "planner_id": "prm"}
    status, first = plan(client, seed=1, **goal)
    assert status == GoalStatus.STATUS_SUCCEEDED, first.message
    status, again = plan(client, seed=2, **goal)
    assert status == GoalStatus.STATUS_SUCCEEDED and "kept from earlier goals" in again.message
    crate = shape(SolidPrimitive.BOX, (0.3, 0.3, 0.3), 1.0, -1.5)
    assert add(client, "roadmaps", crate=crate).success  # the scene changed: a new roadmap
    status, edited = plan(client, seed=3, **goal)
    assert status == GoalStatus.STATUS_SUCCEEDED, edited.message
    assert "kept from earlier goals" not in edited.message


def test_a_plans_markers_never_overwrite_a_later_edits(client):
    # a plan's markers follow its result from a background thread (many obstacles: a slow
    # build), a CLEAR sent right after the result publishes at once: the topic must keep the
    # CLEAR's (the plan's markers would bring back 1500 removed obstacles)
    far = {
        f"pebble{i}": shape(
            SolidPrimitive.BOX, [0.01, 0.01, 0.01], 3.0 + 0.02 * (i % 50), 3.0 + 0.02 * (i // 50)
        )
        for i in range(1500)
    }
    assert add(client, "crowd", **far).success
    status, result = plan(client, scene="crowd")
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    response = client.edit_scene(scene="crowd", operation=CLEAR)
    assert response.success, response.message
    time.sleep(3.0)  # longer than the plan's markers take to build here
    assert not [m for m in latest_markers(client).markers if m.ns == "obstacles"]
