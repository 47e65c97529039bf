"""Scene files: every shipped scene loads and is valid; bad files get a clear ValueError."""

import numpy as np
import pytest

from msv_planner.metric.riemannian import coordinate_difference, straight_line
from msv_planner.planning import Box3D, load_scene, scene_names

SHIPPED = {"random_boxes", "narrow_passage", "crossroad", "arm_cluttered", "arm_tight"}
GOOD = """
system: arrowhead
bounds: [[-3, -3], [3, 3]]
start: [-2, 0, 0]
goal: [2, 0, 0]
obstacles:
  - {center: [0, 2], size: [1, 1], yaw: 0.3}
"""


def write(tmp_path, text, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_shipped_scenes_are_listed():
    assert set(scene_names()) >= SHIPPED


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_scene_is_valid(name):
    scene = load_scene(name)
    checker = scene.checker()
    assert checker.is_valid(scene.start) and checker.is_valid(scene.goal)
    assert scene.system.name == ("double_pendulum" if name.startswith("arm") else "arrowhead")
    assert scene.obstacles
    assert set(scene.settings.step_size) == {"msv", "riemannian"}
    lower, upper = scene.sampling_box()
    assert np.all(np.isfinite(lower)) and np.all(upper > lower)


GOOD_3D = """
system: ur5
bounds: [[-1, -1, -0.05], [1, 1, 1.2]]
start: [0.9, -1.0, 1.7, -2.27, -1.5708, 0.0]
goal: [-0.9, -1.0, 1.7, -2.27, -1.5708, 0.0]
obstacles:
  - {center: [-0.5, 0.0, 0.3], size: [0.1, 0.4, 0.6], rpy: [0, 0, 0.1]}
"""


def test_ur5_boxes_is_a_3d_scene_whose_straight_line_collides():
    scene = load_scene("ur5_boxes")
    assert "ur5_boxes" in scene_names()
    assert scene.system.name == "ur5" and not scene.system.planar
    assert scene.bounds.shape == (2, 3)
    assert 3 <= len(scene.obstacles) <= 5 and all(isinstance(b, Box3D) for b in scene.obstacles)
    checker = scene.checker()
    assert checker.is_valid(scene.start) and checker.is_valid(scene.goal)
    delta = coordinate_difference(scene.system, scene.start, scene.goal)
    line = straight_line(scene.system, scene.start, delta, 20)
    assert not checker.motion_valid(line)
    assert set(scene.settings.step_size) == {"msv", "riemannian"}


def test_a_3d_scene_loads_boxes_with_rpy(tmp_path):
    scene = load_scene(write(tmp_path, GOOD_3D))
    (box,) = scene.obstacles
    assert box.center == (-0.5, 0.0, 0.3) and box.size == (0.1, 0.4, 0.6)
    assert np.allclose(box.quaternion, [0.0, 0.0, np.sin(0.05), np.cos(0.05)])


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("center: [-0.5, 0.0, 0.3]", "center: [-0.5, 0.0]", "obstacle 0 center"),
        ("rpy: [0, 0, 0.1]", "yaw: 0.1", "unknown keys"),
        ("[[-1, -1, -0.05], [1, 1, 1.2]]", "[[-1, -1], [1, 1]]", "bounds must be"),
        ("[[-1, -1, -0.05], [1, 1, 1.2]]", "[[-1, -1, 1], [1, 1, 0]]", "z_min"),
        ("obstacles:", "tunnel: {center: [0, 0], width: 1, length: 1}\nobstacles:", "planar"),
        ("center: [-0.5, 0.0, 0.3]", "center: [0.3, 0.55, 0.2]", "start .* collision"),
    ],
)
def test_bad_3d_scene_files_raise_a_clear_error(tmp_path, old, new, message):
    with pytest.raises(ValueError, match=message):
        load_scene(write(tmp_path, GOOD_3D.replace(old, new)))


def test_joint_range_bounds_the_sampling_of_an_arm(tmp_path):
    assert np.allclose(load_scene("ur5_boxes").sampling_box(), [[-3.1416] * 6, [3.1416] * 6])
    assert np.allclose(load_scene(write(tmp_path, GOOD_3D)).sampling_box()[1], 2 * np.pi)
    ranged = "joint_range: [[-3, -3, -3, -3, -3, -3], [3, 3, 3, 3, 3, 2]]\n"
    scene = load_scene(write(tmp_path, GOOD_3D + ranged))
    assert np.array_equal(scene.sampling_box()[1], [3, 3, 3, 3, 3, 2])


@pytest.mark.parametrize(
    ("joint_range", "message"),
    [
        ("[[-3, -3, -3, -3, -3], [3, 3, 3, 3, 3]]", "joint_range must be"),
        ("[[-7, -3, -3, -3, -3, -3], [3, 3, 3, 3, 3, 3]]", "leaves the joint limits"),
        ("[[3, -3, -3, -3, -3, -3], [-3, 3, 3, 3, 3, 3]]", "lower < upper"),
        (
            "[[-3, -3, -3, -3, -3, -3], [3, 3, 1, 3, 3, 3]]",
            "start .* outside the scene's joint_range",
        ),
    ],
)
def test_bad_joint_range_raises_a_clear_error(tmp_path, joint_range, message):
    with pytest.raises(ValueError, match=message):
        load_scene(write(tmp_path, GOOD_3D + f"joint_range: {joint_range}\n"))
    with pytest.raises(ValueError, match="joint_range is for arms"):
        load_scene(write(tmp_path, GOOD + "joint_range: [[-1, -1, -1], [1, 1, 1]]\n"))


def test_tunnel_width_override_moves_the_walls():
    for width in (0.7, 1.2):
        top, bottom = load_scene("narrow_passage", tunnel_width=width).obstacles
        assert top.center[1] - top.size[1] / 2 == pytest.approx(width / 2)
        assert bottom.center[1] + bottom.size[1] / 2 == pytest.approx(-width / 2)


def test_a_goal_in_a_wall_names_the_wall_in_plain_numbers():
    """The message a user reads: the wall's box as plain floats (not ``np.float64(2.2)``)."""
    scene = load_scene("narrow_passage")
    reason = scene.checker().explain(np.array([0.0, 2.0, 0.0]))
    assert reason is not None and "obstacle 0" in reason
    assert "np." not in reason and "Box(center=(0.0, 2.2)" in reason


def test_a_scene_loads_from_a_path_with_overrides(tmp_path):
    scene = load_scene(write(tmp_path, GOOD), goal=[2.0, 0.5, 1.0])
    assert np.allclose(scene.goal, [2.0, 0.5, 1.0])
    assert scene.obstacles[0].yaw == pytest.approx(0.3)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty"),
        ("# only a comment\n", "empty"),
        ("[1, 2]", "mapping"),
        ("system: arrowhead\nbounds: [[0, 0], [1, 1]]\n", "missing key 'start'"),
        (GOOD + "colour: red\n", "unknown keys"),
        (GOOD.replace("size: [1, 1]", "size: [1, -1]"), "obstacle 0: size must be positive"),
        (GOOD.replace("{center: [0, 2], size: [1, 1], yaw: 0.3}", "[0, 2]"), "obstacle 0 must be"),
        (GOOD.replace("center: [0, 2]", "center: [0]"), "obstacle 0 center"),
        (
            GOOD.replace("start: [-2, 0, 0]", "start: [0, 2, 0]"),
            "start .* in collision with obstacle 0",
        ),
        (GOOD.replace("goal: [2, 0, 0]", "goal: [2.9, 0, 0]"), "goal .* out of bounds"),
        (GOOD.replace("start: [-2, 0, 0]", "start: [-2, 0]"), "start must be"),
        (GOOD.replace("arrowhead", "teapot"), "unknown system"),
        ("system: [unclosed", "not valid YAML"),
    ],
)
def test_bad_scene_files_raise_a_clear_error(tmp_path, text, message):
    with pytest.raises(ValueError, match=message):
        load_scene(write(tmp_path, text))


def test_unknown_scene_and_override_raise():
    with pytest.raises(ValueError, match="unknown scene 'moon'.*narrow_passage"):
        load_scene("moon")
    with pytest.raises(ValueError, match="scene file not found"):
        load_scene("/nonexistent/scene.yaml")
    with pytest.raises(ValueError, match="unknown scene override 'width'"):
        load_scene("narrow_passage", width=1.0)
    with pytest.raises(ValueError, match="no tunnel"):
        load_scene("crossroad", tunnel_width=1.0)


def test_start_in_collision_through_an_override():
    with pytest.raises(ValueError, match="start .* in collision"):
        load_scene("narrow_passage", start=[0.0, 1.5, 0.0])
