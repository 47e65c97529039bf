"""Shared fixtures of the test suite: the d' table cache of the session, the independent re-checks
of planned paths (built without the planner's kinematics or checker), and the ``ros`` marker.

Markers (registered in pyproject.toml): ``slow`` (>= 10 s here; out of the default suite, run by
``bash scripts/test.sh -m slow``) and ``ros`` (every test under ``test/ros``, set here; ``-m 'not
ros'`` runs the library alone).
"""

from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import shapely
from shapely import affinity

from msv_planner.systems import wrap_angle

ROS_TESTS = Path(__file__).resolve().parent / "ros"
FINE = 0.005  # m, resolution of the independent re-checks (the planner checks at 0.01)
UR5_REACH = 2.0  # m: no point of a UR5 link is farther than this from any joint axis


def _is_ros(item) -> bool:
    return ROS_TESTS in Path(item.path).resolve().parents


def pytest_itemcollected(item):
    """Every test under test/ros is a ``ros`` test (before ``-m`` selects)."""
    if _is_ros(item):
        item.add_marker(pytest.mark.ros)


def pytest_collection_modifyitems(items):
    """The ROS test files first, each file's tests in their order: they hold the longest files, so
    ``scripts/test.sh``'s workers (one file at a time each) start them first and fill the end with
    the many short library files."""
    items.sort(key=lambda item: not _is_ros(item))  # stable


@pytest.fixture(scope="session")
def cache(tmp_path_factory):
    """One d' table cache for the session (the coarse table is built once, by the first user)."""
    return tmp_path_factory.getbasetemp() / "msv_planner_cache"


# ------------------------------------------------------------------ re-checks of planned paths
def body_in_world(scene, q):
    """Shapely polygons of the bodies at q, built without the planner's kinematics."""
    system = scene.system
    if system.kind == "se2":
        body = shapely.Polygon(system.bodies[0].shape.vertices)
        body = affinity.rotate(body, q[2], origin=(0, 0), use_radians=True)
        return [affinity.translate(body, q[0], q[1])]
    polygons, angle, origin = [], 0.0, np.zeros(2)
    for body, qi in zip(system.bodies, q):  # planar serial arm of unit links
        angle += qi
        shape = affinity.rotate(shapely.Polygon(body.shape.vertices), angle, (0, 0), True)
        polygons.append(affinity.translate(shape, *origin))
        origin = origin + np.array([np.cos(angle), np.sin(angle)])
    return polygons


def check_collision_free(scene, path, resolution=FINE):
    """Re-check a path: interpolate each step with system.interpolate until no vertex of any body
    moves more than ``resolution``, and test every configuration with shapely."""
    system = scene.system
    obstacles = shapely.union_all([shapely.Polygon(b.corners()) for b in scene.obstacles])
    frame = shapely.box(*scene.bounds.ravel())
    checked = 0
    for q0, q1 in zip(path[:-1], path[1:]):
        n = 1
        while True:
            qs = [system.interpolate(q0, q1, t) for t in np.linspace(0, 1, n + 1)]
            points = [np.vstack([p.exterior.coords for p in body_in_world(scene, q)]) for q in qs]
            if (
                max(np.linalg.norm(b - a, axis=1).max() for a, b in zip(points, points[1:]))
                <= resolution
            ):
                break
            n *= 2
        for q in qs:
            for polygon in body_in_world(scene, q):
                assert frame.covers(polygon), f"configuration {q} leaves the workspace"
                assert not polygon.intersects(obstacles), f"configuration {q} collides"
            checked += 1
    return checked


def check_ends(scene, path):
    """Starts at the start; ends at the goal, up to 2 pi on circular coordinates only: a bounded
    joint (UR5) must end exactly at the goal and stay within the scene's sampling box."""
    circular = scene.system.circular
    assert np.allclose(path[0], scene.start)
    delta = path[-1] - scene.goal
    delta[circular] = wrap_angle(delta[circular])
    assert np.allclose(delta, 0.0, atol=1e-9)
    bounded = np.isfinite(scene.system.lower) & ~circular
    assert np.array_equal(path[-1, bounded], scene.goal[bounded])
    lower, upper = scene.sampling_box()
    assert np.all(path[:, bounded] >= lower[bounded]) and np.all(path[:, bounded] <= upper[bounded])


def ur5_collider(scene):
    """``q -> bool``: pairwise coal.collide of the UR5's link boxes (Pinocchio placements) against
    the scene's boxes, without the planner's checker."""
    system = scene.system
    model, geometry = system.model, system.geometry_model
    data, geometry_data = model.createData(), pin.GeometryData(geometry)
    boxes = [
        (coal.Box(*box.size), coal.Transform3s(box.rotation(), np.asarray(box.center)))
        for box in scene.obstacles
    ]
    request = coal.CollisionRequest()

    def collides(q) -> bool:
        pin.framesForwardKinematics(model, data, system.to_pinocchio(q))
        pin.updateGeometryPlacements(model, data, geometry, geometry_data)
        for k, obj in enumerate(geometry.geometryObjects):
            link = coal.Transform3s(geometry_data.oMg[k].rotation, geometry_data.oMg[k].translation)
            for shape, placement in boxes:
                result = coal.CollisionResult()
                if coal.collide(obj.geometry, link, shape, placement, request, result):
                    return True
        return False

    return collides


def check_ur5_collision_free(scene, path, resolution=FINE):
    """Re-check a UR5 path: each step is split joint-linearly so that no link point moves more
    than ``resolution`` (sum_j |dq_j| * UR5_REACH per piece); limits and coal at every piece."""
    collides, checked = ur5_collider(scene), 0
    for q0, q1 in zip(path[:-1], path[1:]):
        pieces = max(1, int(np.ceil(np.abs(q1 - q0).sum() * UR5_REACH / resolution)))
        for t in np.arange(pieces) / pieces:
            q = q0 + t * (q1 - q0)
            assert np.all(np.abs(q) <= 2 * np.pi + 1e-9), f"{q} outside the joint limits"
            assert not collides(q), f"configuration {q.tolist()} collides"
            checked += 1
    assert not collides(path[-1])
    return checked + 1


@pytest.fixture(scope="session")
def assert_collision_free():
    """``(scene, path, resolution=FINE) -> configurations checked``; see check_collision_free."""
    return check_collision_free


@pytest.fixture(scope="session")
def assert_ends():
    """``(scene, path)``: the path joins the scene's start to its goal; see check_ends."""
    return check_ends


@pytest.fixture(scope="session")
def assert_ur5_collision_free():
    """``(scene, path, resolution=FINE) -> configurations checked``, with coal; see
    check_ur5_collision_free."""
    return check_ur5_collision_free
