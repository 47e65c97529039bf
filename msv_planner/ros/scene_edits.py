"""Persistent planning scenes: named sets of objects edited through ``~/edit_scene``.

A scene here is a name and its objects, ``{id: (Primitive, pose)}`` (the plain values of
:mod:`msv_planner.ros.primitives`; no ROS types here): either one of the loaded
YAML scenes (whose own obstacles stay; edits add objects to them) or a scene made by its first ADD,
planned in the node's default workspace. A goal takes a :meth:`SceneEdits.snapshot` when it starts,
so later edits never reach a running goal. Edits are checked whole before any is applied.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

from msv_planner.ros.errors import ErrorCode, RequestError
from msv_planner.ros.primitives import Pose, Primitive, obstacles_from_values

#: ``msv_planner_msgs/EditScene`` operation codes (test/ros/test_ros_free.py checks them)
ADD, REMOVE, CLEAR = 0, 1, 2
OPERATIONS = {ADD: "ADD", REMOVE: "REMOVE", CLEAR: "CLEAR"}

Objects = tuple[tuple[str, Primitive, Pose], ...]


class SceneEdits:
    """The edited scenes, thread-safe. ``loaded`` maps a loaded scene's name to (is it spatial,
    its own obstacle count)."""

    def __init__(self, loaded: dict[str, tuple[bool, int]]) -> None:
        self.loaded = dict(loaded)
        self._objects: dict[str, dict[str, tuple[Primitive, Pose]]] = {}
        self._lock = threading.Lock()

    def known(self, scene: str) -> bool:
        """True for a loaded scene or one made by an edit."""
        with self._lock:
            return scene in self.loaded or scene in self._objects

    def names(self) -> list[str]:
        """Every scene a goal may name."""
        with self._lock:
            return sorted(set(self.loaded) | set(self._objects))

    def snapshot(self, scene: str) -> Objects:
        """The scene's objects now, ``((id, primitive, pose), ...)`` sorted by id."""
        with self._lock:
            objects = self._objects.get(scene, {})
            return tuple((key, *objects[key]) for key in sorted(objects))

    def apply(
        self,
        scene: str,
        operation: int,
        ids: Sequence[str],
        primitives: Sequence[Primitive],
        poses: Sequence[Pose],
        max_obstacles: int,
    ) -> list[str]:
        """Apply one edit; the scene's object ids after it. RequestError (nothing changed) when
        the edit is refused."""
        if not scene:
            raise RequestError(ErrorCode.INVALID_SCENE, "scene must be named (empty name)")
        if operation not in OPERATIONS:
            raise RequestError(
                ErrorCode.FAILURE,
                f"operation must be ADD (0), REMOVE (1) or CLEAR (2), got {operation}",
            )
        name = OPERATIONS[operation]
        with self._lock:
            exists = scene in self.loaded or scene in self._objects
            if name != "ADD" and not exists:
                raise RequestError(
                    ErrorCode.INVALID_SCENE,
                    f"{name}: unknown scene {scene!r}: scenes are "
                    f"{sorted(set(self.loaded) | set(self._objects))} (ADD makes a new one)",
                )
            objects = dict(self._objects.get(scene, {}))
            if name == "ADD":
                self._check_add(scene, objects, ids, primitives, poses, max_obstacles)
                objects.update(zip(ids, zip(primitives, poses)))
            else:
                if len(primitives) or len(poses):
                    raise RequestError(
                        ErrorCode.INVALID_OBSTACLE, f"{name} takes no primitives or poses"
                    )
                if name == "CLEAR":
                    if len(ids):
                        raise RequestError(ErrorCode.INVALID_OBJECT_NAME, "CLEAR takes no ids")
                    objects = {}
                else:
                    unknown = sorted({i for i in ids if i not in objects})
                    if unknown or not ids:
                        raise RequestError(
                            ErrorCode.INVALID_OBJECT_NAME,
                            f"REMOVE: no object {unknown or ids!r} in scene {scene!r} (objects: "
                            f"{sorted(objects)})"
                            if ids
                            else "REMOVE needs at least one id",
                        )
                    for key in ids:
                        objects.pop(key, None)
            self._objects[scene] = objects
            return sorted(objects)

    def _check_add(self, scene, objects, ids, primitives, poses, max_obstacles) -> None:
        if not (len(ids) == len(primitives) == len(poses)) or not ids:
            raise RequestError(
                ErrorCode.INVALID_OBSTACLE,
                f"ADD needs one primitive and one pose per id, at least one: got {len(ids)} ids, "
                f"{len(primitives)} primitives, {len(poses)} poses",
            )
        bad = [key for key in ids if not key or not key.strip()]
        repeated = sorted({key for key in ids if list(ids).count(key) > 1})
        if bad or repeated:
            raise RequestError(
                ErrorCode.INVALID_OBJECT_NAME,
                f"ADD: ids must be non-empty and distinct, got {list(ids)}",
            )
        spatial, own = self.loaded.get(scene, (True, 0))
        # a made scene's objects are checked as spatial shapes; planar goals check the plane
        obstacles_from_values(primitives, poses, spatial, names=[f"object {k!r}" for k in ids])
        count = own + len(set(objects) | set(ids))
        if count > max_obstacles:
            raise RequestError(
                ErrorCode.INVALID_OBSTACLE,
                f"scene {scene!r} would hold {count} obstacles, more than "
                f"planner.max_obstacles = {max_obstacles}",
            )


def objects_as_obstacles(
    objects: Objects, spatial: bool, stop: Callable[[], bool] | None = None
) -> tuple:
    """A snapshot's objects as planning-layer obstacles (INVALID_OBSTACLE naming the object)."""
    if not objects:
        return ()
    ids, primitives, poses = zip(*objects)
    names = [f"object {key!r} of the scene" for key in ids]
    return obstacles_from_values(list(primitives), list(poses), spatial, stop, names)
